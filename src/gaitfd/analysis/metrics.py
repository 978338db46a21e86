"""Metrics of a simulated case against the captured motion and the measured/consistent forces."""

from __future__ import annotations

import numpy as np

from ..contact.foot import Feet
from ..contact.volumetric import contact_generalized_forces
from ..dynamics.matrix_r import bias_forces, mass_matrix
from ..model.kinematics import model_points_trajectory


def _rms(a, axis=None):
    return float(np.sqrt(np.mean(np.square(a), axis=axis))) if np.size(a) else float("nan")


def point_rmse(model, z_ref: np.ndarray, z_sim: np.ndarray) -> float:
    """The paper's Table 3 measure (m): RMS over time, over all model points and both coordinates."""
    n = min(len(z_ref), len(z_sim))
    return _rms(model_points_trajectory(model, z_sim[:n]) - model_points_trajectory(model, z_ref[:n]))


def base_residuals(model, feet: Feet, z, zd, zdd, u) -> np.ndarray:
    """(n, 3) base rows of M z̈ − Q − Q_contact − B u on a simulated trajectory (N, N, N·m): zero up to
    the Newton tolerance when the simulation needs no residual actuators."""
    out = np.empty((z.shape[0], 3))
    for i in range(z.shape[0]):
        r = mass_matrix(model, z[i]) @ zdd[i] - bias_forces(model, z[i], zd[i]) \
            - contact_generalized_forces(model, feet, z[i], zd[i])
        r[3:] -= u[i]
        out[i] = r[:3]
    return out


def case_metrics(model, feet: Feet, ref, result, measured: dict, consistent: dict, tau_id: np.ndarray,
                 t_id: np.ndarray) -> dict:
    """summary.json entry of one case. measured/consistent: foot → (m, 4) on the time base t_id of
    the inverse stage; tau_id (m, 14) inverse-dynamics torques with the consistent reactions."""
    tr = result.traj
    n = tr.t.shape[0]
    zr = ref.z[:n]
    coord_err = tr.z - zr
    names = model.coord_names
    bw = model.total_mass * model.gravity
    grf = {}
    for label, src in (("measured", measured), ("consistent", consistent)):
        per = {}
        for k, f in enumerate(("r", "l")):
            w = np.column_stack([np.interp(tr.t, t_id, src[f][:, c]) for c in range(4)])
            per[f] = {"normal": _rms(result.wrench[:, k, 1] - w[:, 1]),
                      "tangential": _rms(result.wrench[:, k, 0] - w[:, 0])}
        grf[label] = per
    tau_ref = np.column_stack([np.interp(tr.t, t_id, tau_id[:, j]) for j in range(3, model.ndof)])
    res = base_residuals(model, feet, tr.z, tr.zd, tr.zdd, result.u)
    simulated = float(tr.t[-1] - tr.t[0])
    pooled = lambda lab, comp: float(np.sqrt(np.mean([grf[lab][f][comp] ** 2 for f in ("r", "l")])))
    return {
        "completed": bool(tr.completed),
        "failure": None if tr.completed else {"time_s": tr.failure_time_s, "reason": tr.failure_reason},
        "simulated_s": simulated,
        "rmse_m": point_rmse(model, zr, tr.z),
        "wall_s": float(result.wall_s),
        "realtime_factor": simulated / result.wall_s if result.wall_s > 0 else None,
        "step_s": float(tr.h),
        "mean_newton_iterations": tr.mean_newton_iterations,
        "max_base_residual": float(np.abs(res).max()),
        "max_base_residual_components": {"x_force_N": float(np.abs(res[:, 0]).max()),
                                         "y_force_N": float(np.abs(res[:, 1]).max()),
                                         "trunk_moment_Nm": float(np.abs(res[:, 2]).max())},
        "coordinate_rmse": {nm: (_rms(coord_err[:, i]) * 100 if i < 2 else float(np.rad2deg(_rms(coord_err[:, i]))))
                            for i, nm in enumerate(names)},
        "coordinate_rmse_units": "x, y in cm; angles in deg",
        "joint_angle_rmse_deg": {nm: float(np.rad2deg(_rms(coord_err[:, i]))) for i, nm in enumerate(names) if i >= 2},
        "grf_rmse_N": {"normal": pooled("measured", "normal"), "tangential": pooled("measured", "tangential")},
        "grf_rmse_vs_consistent_N": {"normal": pooled("consistent", "normal"),
                                     "tangential": pooled("consistent", "tangential")},
        "grf_rmse_per_foot_N": grf,
        "vertical_force_rmse_percent_bw": {f: 100 * grf["measured"][f]["normal"] / bw for f in ("r", "l")},
        "peak_vertical_force_N": {f: float(result.wrench[:, k, 1].max()) for k, f in enumerate(("r", "l"))},
        "joint_torque_rmse_Nm": {names[3 + j]: _rms(result.u[:, j] - tau_ref[:, j]) for j in range(model.ndof - 3)},
    }
