"""Metrics of a simulated case against the captured motion and the measured/consistent forces."""

from __future__ import annotations

import numpy as np

from ..contact.foot import Feet
from ..dynamics.grf import base_contribution
from ..dynamics.matrix_r import bias_forces, mass_matrix
from ..model.kinematics import model_points_trajectory, points_world
from .contact_timing import contact_timing, plate_strikes, replay_inputs, simulated_span


def _rms(a, axis=None):
    return float(np.sqrt(np.mean(np.square(a), axis=axis))) if np.size(a) else float("nan")


def point_rmse(model, z_ref: np.ndarray, z_sim: np.ndarray) -> float:
    """The paper's Table 3 measure (m): RMS over time, over all model points and both coordinates."""
    n = min(len(z_ref), len(z_sim))
    return _rms(model_points_trajectory(model, z_sim[:n]) - model_points_trajectory(model, z_ref[:n]))


def captured_markers(subject) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """(time (n,) s, {marker: (n, 2) m}) of the captured markers that the model carries, in the
    overground frame of the coordinates (ground at y = 0); NaN where a marker was missing."""
    from ..subject import overground_xy

    mk, f = subject.markers, subject.forces
    t = np.asarray(mk.time, float)
    traj = {name: mk.xyz[:, mk.names.index(name), :] for name in subject.model.marker_names}
    return t, overground_xy(traj, t, f.belt_speed_mps, f.ground_y_m)


def marker_rmse(model, t, z, markers) -> dict:
    """RMS distance (m) between the model's markers placed by coordinates z (n, 14) at times t (s)
    and the captured ones ``(time, {name: (m, 2)})``, at the capture frames inside t: per marker
    and pooled over all of them."""
    tm, xy = markers
    sel = (tm >= t[0] - 1e-9) & (tm <= t[-1] + 1e-9)
    zs = np.column_stack([np.interp(tm[sel], t, z[:, j]) for j in range(z.shape[1])])
    sim = np.stack([points_world(model, zi, model.marker_seg, model.marker_local) for zi in zs])
    per, sq = {}, []
    for k, name in enumerate(model.marker_names):
        d2 = np.sum((sim[:, k] - xy[name][sel]) ** 2, axis=1)
        d2 = d2[np.isfinite(d2)]
        per[name] = float(np.sqrt(d2.mean())) if d2.size else None
        sq.append(d2)
    allsq = np.concatenate(sq) if sq else np.zeros(0)
    return {"mean_m": float(np.sqrt(allsq.mean())) if allsq.size else None, "per_marker_m": per,
            "frames": int(sel.sum())}


def grf_errors(t, wrench, t_ref, ref: dict, bw: float, cop_min_fraction: float = 0.1) -> dict:
    """GRF errors of simulated wrenches (n, 2, 4) [fx, fy, px, mz] at t against ``ref`` {foot:
    (m, 4)} at t_ref: RMSE per component in % of body weight ``bw`` (N) per foot and pooled, and
    the centre-of-pressure error (m) where both the simulated and the reference vertical force
    exceed ``cop_min_fraction`` of body weight."""
    out = {"vertical": {}, "horizontal": {}, "cop_rmse_m": {}, "cop_samples": {}}
    for k, f in enumerate(("r", "l")):
        w = np.column_stack([np.interp(t, t_ref, ref[f][:, c]) for c in range(4)])
        out["vertical"][f] = 100 * _rms(wrench[:, k, 1] - w[:, 1]) / bw
        out["horizontal"][f] = 100 * _rms(wrench[:, k, 0] - w[:, 0]) / bw
        both = (wrench[:, k, 1] > cop_min_fraction * bw) & (w[:, 1] > cop_min_fraction * bw)
        out["cop_rmse_m"][f] = _rms(wrench[both, k, 2] - w[both, 2]) if both.any() else None
        out["cop_samples"][f] = int(both.sum())
    for comp in ("vertical", "horizontal"):
        out[comp]["both"] = float(np.sqrt(np.mean([out[comp][f] ** 2 for f in ("r", "l")])))
    return out


def stance_slip(model, t, z, zd, wrench, feet=None, min_fraction: float = 0.1) -> dict:
    """Per foot, the slip (m) of each simulated stance (normal force above ``min_fraction`` of body
    weight): the sliding path ∫|v_x| dt of the foot's material point under the centre of pressure
    (its velocity along the ground; zero for a foot that rolls without sliding, whatever its CoP
    does). With ``feet`` that have toes, a CoP ahead of the hinge is the toe's material point."""
    from ..contact.foot import feet_arrays
    from ..contact.toe import _toe_frame
    from ..model.kinematics import frame_trajectory, ground_velocity

    bw = model.total_mass * model.gravity
    theta, origin, omega, vorigin = frame_trajectory(model, z, zd)
    fa = feet_arrays(model, feet) if feet is not None else None
    dt = np.gradient(t) if t.shape[0] > 1 else np.zeros(1)
    out = {}
    for k, f in enumerate(("r", "l")):
        seg = model.feet[f]
        loaded = wrench[:, k, 1] > min_fraction * bw
        vx = ground_velocity(origin, omega, vorigin)[:, seg]   # of any point at y = 0
        if fa is not None and fa.toe[k, 1, 0] > 0:
            for i in np.flatnonzero(loaded):
                r = _toe_frame(fa.hinge[k], *origin[i, seg], theta[i, seg], *vorigin[i, seg], omega[i, seg])
                if wrench[i, k, 2] > r[0]:
                    vx[i] = r[3] + r[5] * r[1]
        speed = np.where(loaded, np.abs(vx), 0.0)
        edges = np.flatnonzero(np.diff(np.r_[0, loaded.astype(np.int8), 0]))
        out[f] = [float(np.sum(speed[a:b] * dt[a:b])) for a, b in zip(edges[::2], edges[1::2])]
    return out


def captured_stance_slip(subject, feet: Feet, t_force, measured: dict, h: float = 1e-3) -> dict:
    """:func:`stance_slip` (m, per foot and stance) of the captured motion itself on ``feet`` over
    the subject's window: each foot loaded where its plate's force {foot: (m, 4) at t_force s}
    reads above 10 % BW, under the contact model's centre of pressure along the kinematic replay.
    A simulation that tracked the motion exactly would slide this much."""
    from ..contact.volumetric import contact_series

    t, z, zd, meas, (w0, w1) = replay_inputs(subject, t_force, measured, h=h)
    k = (t >= w0 - 1e-9) & (t <= w1 + 1e-9)
    t, z, zd = t[k], z[k], zd[k]
    wrench = contact_series(subject.model, feet, z, zd)
    wrench[:, :, 1] = meas[k]
    return stance_slip(subject.model, t, z, zd, wrench, feet)


def start_peak_ratio(t, fy, t_ref, fy_ref, span_s: float = 0.05, min_N: float = 1.0):
    """Simulated over measured peak vertical force (N, both on their own times s) in the first
    ``span_s`` of the simulation; None where the measured foot carries less than ``min_N`` then."""
    a, b = t[0] - 1e-9, t[0] + span_s + 1e-9
    meas = fy_ref[(t_ref >= a) & (t_ref <= b)]
    peak = float(meas.max()) if meas.size else 0.0
    return float(fy[(t >= a) & (t <= b)].max()) / peak if peak >= min_N else None


def landing_peak_ratios(t, fy, fy_meas, bw: float, span_s: float = 0.05) -> list[dict]:
    """Each heel strike of the plates inside a simulation (in its scored span,
    :func:`~gaitfd.analysis.contact_timing.simulated_span`, with ``span_s`` of it left): {"time_s",
    "ratio"}, the simulated over the measured peak vertical force in the ``span_s`` after it (fy,
    fy_meas (n,) N on the simulation's t (n,) s; bw N). The window's own first landing is
    :func:`start_peak_ratio`'s."""
    out = []
    start = simulated_span(t)[0]
    for ts in plate_strikes(t, fy_meas, bw):
        if ts >= start and ts + span_s <= t[-1] + 1e-9:
            k = (t >= ts - 1e-9) & (t <= ts + span_s + 1e-9)
            out.append({"time_s": float(ts), "ratio": float(fy[k].max() / fy_meas[k].max())})
    return out


def worst_landing(landings) -> dict | None:
    """The entry of :func:`landing_peak_ratios` with the largest ratio (None for no landing)."""
    return max(landings or [], key=lambda e: e["ratio"], default=None)


def base_residuals(model, z, zd, zdd, wrench) -> np.ndarray:
    """(n, 3) base rows of M z̈ − Q − Q_contact on a simulated trajectory (N, N, N·m), Q_contact from
    the feet's recorded wrenches (n, 2, 4) [fx, fy, px, mz] (the joint torques have no base rows):
    zero up to the Newton tolerance when the simulation needs no residual actuators."""
    out = np.empty((z.shape[0], 3))
    for i in range(z.shape[0]):
        out[i] = (mass_matrix(model, z[i]) @ zdd[i] - bias_forces(model, z[i], zd[i]))[:3]
    for k in range(wrench.shape[1]):
        out -= base_contribution(z[:, :2], wrench[:, k])
    return out


def case_metrics(model, feet: Feet, ref, result, measured: dict, consistent: dict, tau_id: np.ndarray,
                 t_id: np.ndarray, markers=None) -> dict:
    """summary.json entry of one case. measured/consistent: foot → (m, 4) on the time base t_id of
    the inverse stage; tau_id (m, 14) inverse-dynamics torques with the consistent reactions;
    markers: the captured markers (:func:`captured_markers`) for the marker RMSE."""
    tr = result.traj
    n = tr.t.shape[0]
    zr = ref.z[:n]
    coord_err = tr.z - zr
    names = model.coord_names
    bw = model.total_mass * model.gravity
    grf = {}
    fn_meas = np.zeros((tr.t.shape[0], 2))   # the plates' normal forces on the simulation's grid
    for label, src in (("measured", measured), ("consistent", consistent)):
        per = {}
        for k, f in enumerate(("r", "l")):
            w = np.column_stack([np.interp(tr.t, t_id, src[f][:, c]) for c in (0, 1)])
            if label == "measured":
                fn_meas[:, k] = w[:, 1]
            per[f] = {"normal": _rms(result.wrench[:, k, 1] - w[:, 1]),
                      "tangential": _rms(result.wrench[:, k, 0] - w[:, 0])}
        grf[label] = per
    tau_ref = np.column_stack([np.interp(tr.t, t_id, tau_id[:, j]) for j in range(3, model.ndof)])
    res = base_residuals(model, tr.z, tr.zd, tr.zdd, result.wrench)
    simulated = float(tr.t[-1] - tr.t[0])
    pooled = lambda lab, comp: float(np.sqrt(np.mean([grf[lab][f][comp] ** 2 for f in ("r", "l")])))
    in_win = (t_id >= tr.t[0] - 1e-9) & (t_id <= ref.t[-1] + 1e-9)
    peak_meas = {f: float(measured[f][in_win, 1].max()) if in_win.any() else 0.0 for f in ("r", "l")}
    slips = stance_slip(model, tr.t, tr.z, tr.zd, result.wrench, feet)
    return {
        "completed": bool(tr.completed),
        "lost": bool(result.lost),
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
        "peak_vertical_force_ratio": {f: (float(result.wrench[:, k, 1].max()) / peak_meas[f] if peak_meas[f] > 0 else None)
                                      for k, f in enumerate(("r", "l"))},
        "start_peak_vertical_force_ratio": {f: start_peak_ratio(tr.t, result.wrench[:, k, 1], t_id, measured[f][:, 1],
                                                                 min_N=0.02 * bw) for k, f in enumerate(("r", "l"))},
        "landing_peak_vertical_force_ratio": {f: landing_peak_ratios(tr.t, result.wrench[:, k, 1], fn_meas[:, k], bw)
                                              for k, f in enumerate(("r", "l"))},
        "stance_slip_m": {f: (max(slips[f]) if slips[f] else 0.0) for f in ("r", "l")},
        "stance_slip_per_stance_m": slips,
        "joint_torque_rmse_Nm": {names[3 + j]: _rms(result.u[:, j] - tau_ref[:, j]) for j in range(model.ndof - 3)},
        "grf_percent_bw": {"measured": grf_errors(tr.t, result.wrench, t_id, measured, bw),
                           "consistent": grf_errors(tr.t, result.wrench, t_id, consistent, bw)},
        "marker_rmse": marker_rmse(model, tr.t, tr.z, markers) if markers is not None else None,
        "contact_timing": {"note": "the simulated feet against the plates; events within 20 ms of the "
                                   "simulation's ends are not scored (the other side of them is not simulated)",
                           **contact_timing(tr.t, result.wrench[:, :, 1], fn_meas, bw, simulated_span(tr.t))},
    }


GRF_WARN_PCT_BW = 20.0   # a foot's vertical GRF RMSE (% BW) beyond this is warned about …
PEAK_WARN_RATIO = 1.5    # … and so is a simulated peak vertical force beyond this × the measured one


def grf_problems(case: dict) -> list[str]:
    """Why a case's simulated ground reactions (its :func:`case_metrics`) do not match the plates,
    one phrase per foot and kind (empty when they do): a vertical RMSE beyond GRF_WARN_PCT_BW,
    a peak beyond PEAK_WARN_RATIO × the measured one (in the window, in its first 50 ms, and in the
    first 50 ms of a landing inside it: the worst one)."""
    out = []
    for f, side in zip(("r", "l"), ("right", "left")):
        v = (case.get("vertical_force_rmse_percent_bw") or {}).get(f)
        if v is not None and v > GRF_WARN_PCT_BW:
            out.append(f"{side} vertical force {v:.0f} % BW RMS off")
        for key, where in (("peak_vertical_force_ratio", "peak"), ("start_peak_vertical_force_ratio", "first-50-ms peak")):
            r = (case.get(key) or {}).get(f)
            if r is not None and r > PEAK_WARN_RATIO:
                out.append(f"{side} {where} {r:.1f} × the measured one")
        worst = worst_landing((case.get("landing_peak_vertical_force_ratio") or {}).get(f))
        if worst is not None and worst["ratio"] > PEAK_WARN_RATIO:
            out.append(f"{side} landing at {worst['time_s']:.2f} s: its first-50-ms peak {worst['ratio']:.1f} × "
                       f"the measured one")
    return out
