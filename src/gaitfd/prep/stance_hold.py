"""Stance feet that stand still: the captured motion adjusted so that a loaded foot does not slide
(beyond the paper; in the manner of RRA, which adjusts the kinematics for the dynamics).

Along the captured motion the loaded feet slide 10–40 mm per stance on the model's rigid feet (the
markers sit on shoes and skin, and the shoe bends); a simulation that tracks that motion slides as
much, and its friction then pushes where the plates do not. Before the reference's spline is made,
the low-passed coordinates z (n, 14) at the marker times t get a smooth correction δz(t), a cubic
B-spline per coordinate with knots every KNOT_S, the least-squares solution of

    ∫ [ Σ_feet (w_f v_f / SLIP_MPS)²                         the loaded feet's slide
      + Σ_j (δz_j / SIZE_j)² + (δz̈_j / ACC_j)²               a small, smooth correction
      + Σ_feet (δy_heel / FOOT_Y_M)² + (δy_toe / FOOT_Y_M)²   heels and toes at their heights
      + (|δr_force| / (BASE_FORCE_MPS2 · mass))² + (δr_moment / BASE_MOMENT_NM)² ] dt

v_f (m/s): the horizontal velocity of the foot's material point at ground level, v_ox + ω o_y, the
same for every point at y = 0 of the rigid foot, so it needs neither the soles nor the centre of
pressure; w_f: the plates' load on the foot, 0 below LOAD_FROM of body weight, 1 from LOAD_FULL.
SIZE_j: SIZE_X_M, SIZE_Y_M for the base's x and y, SIZE_RAD for the angles; ACC_j: ACC_MPS2 and
ACC_RADPS2. The heels' and toes' heights decide the contacts; δr ≈ M[:3] δz̈ (M the mass matrix)
is the change of inverse dynamics' base residuals, so that the plates' forces still carry the
motion. Gauss–Newton (ITERATIONS), v_f linearised by finite differences (exact in ż, in which it
is linear), the normal equations sparse. On the shipped trial the correction is at most 6.8 mm (x)
/ 2.9 mm (y) / 1.4° (the right knee) and cuts the loaded feet's ground-level slide from 76 / 52 mm
over the trial to 3 / 2 mm. Opt-in (``[filter] hold_stance_feet``): on the overground corpus walks
it costs the vertical reactions (README, "Stance feet held").
"""

from __future__ import annotations

import numpy as np
from scipy import sparse
from scipy.interpolate import BSpline
from scipy.sparse.linalg import spsolve

from ..contact.foot import heel_toe_line
from ..dynamics.matrix_r import mass_matrix
from ..model.kinematics import frame_trajectory, ground_velocity, points_trajectory

KNOT_S = 0.04           # s between the correction's knots
SLIP_MPS = 1.6e-3       # m/s: the slide velocity that costs as much as SIZE or ACC
SIZE_X_M, SIZE_Y_M, SIZE_RAD = 0.01, 0.002, np.radians(1.0)   # the base's height sets the soles' load
ACC_MPS2, ACC_RADPS2 = 0.5, 2.0
FOOT_Y_M = 0.001        # the heels' and toes' heights move little: they set the contacts
BASE_FORCE_MPS2 = 0.1   # × body mass: the base residual forces of inverse dynamics move little
BASE_MOMENT_NM = 3.0    # and its trunk moment: the plates' forces must still carry the motion
LOAD_FROM, LOAD_FULL = 0.05, 0.10   # of body weight: the foot's weight ramps from 0 to 1
ITERATIONS = 3
FD_STEP = 1e-6


def slide_velocity(model, z, zd, seg: int) -> np.ndarray:
    """(n,) m/s segment ``seg``'s horizontal velocity at ground level along z, zd (n, ndof)
    (``model.kinematics.ground_velocity``)."""
    return ground_velocity(*frame_trajectory(model, z, zd)[1:])[:, seg]


def point_heights(model, z, seg: int, p) -> np.ndarray:
    """(n,) m the height of segment ``seg``'s point p (2,) m (segment frame) along z (n, ndof)."""
    return points_trajectory(model, z, [seg], [p])[:, 0, 1]


def load_weights(t, forces, bw: float) -> dict[str, np.ndarray]:
    """{foot: (n,) 0–1} how much each foot's slide counts at times t (s): its plates' vertical force
    (``PreparedForces``, NaN read as 0) ramped from LOAD_FROM to LOAD_FULL of body weight ``bw`` N."""
    out = {}
    for f in forces.feet:
        fy = np.interp(t, forces.time, np.nan_to_num(forces.feet[f][:, 1]), left=0.0, right=0.0)
        out[f] = np.clip((fy / bw - LOAD_FROM) / (LOAD_FULL - LOAD_FROM), 0.0, 1.0)
    return out


def _basis(t: np.ndarray):
    inner = np.linspace(t[0], t[-1], max(2, int(round((t[-1] - t[0]) / KNOT_S)) + 1))
    knots = np.r_[[inner[0]] * 3, inner, [inner[-1]] * 3]
    nb = len(knots) - 4
    bs = BSpline(knots, np.eye(nb), 3)
    return tuple(sparse.csr_matrix(b(t)) for b in (bs, bs.derivative(), bs.derivative(2)))


def _linear_rows(fn, q: np.ndarray, basis) -> sparse.csr_matrix:
    """(n, nb·nd) fn's (n,) linearisation in q (n, nd) by finite differences, each coordinate's
    derivative times the basis (n, nb), side by side (the unknowns ordered by coordinate)."""
    f0 = fn(q)
    cols = []
    for j in range(q.shape[1]):
        e = np.zeros(q.shape[1])
        e[j] = FD_STEP
        cols.append(sparse.diags((fn(q + e) - f0) / FD_STEP) @ basis)
    return sparse.hstack(cols, format="csr")


def _slide(model, z, zd, weights: dict, dt) -> dict:
    """{foot: m} ∫ |v_f| dt where the foot is fully loaded."""
    return {f: float(np.sum(np.abs(slide_velocity(model, z, zd, model.feet[f])) * (w >= 1.0) * dt))
            for f, w in weights.items()}


def hold_stance_feet(model, t: np.ndarray, z: np.ndarray, zd: np.ndarray, forces) -> tuple[np.ndarray, dict]:
    """(z + δz (n, ndof), report) for the motion z, zd (n, ndof) at t (n,) s; see the module.
    forces: the trial's ``PreparedForces`` (the plates' loads, overground frame). The report gives
    the correction's largest and RMS size per coordinate (m or rad) and the loaded feet's
    ground-level slide (m, :func:`_slide`) before and after."""
    t = np.asarray(t, dtype=float)
    nd = z.shape[1]
    weights = load_weights(t, forces, model.total_mass * model.gravity)
    dt = np.gradient(t)
    B, Bd, Bdd = _basis(t)
    nb = B.shape[1]
    size = np.full(nd, SIZE_RAD)
    acc = np.full(nd, ACC_RADPS2)
    size[:2], acc[:2] = (SIZE_X_M, SIZE_Y_M), ACC_MPS2
    W = sparse.diags(dt)
    reg = sparse.block_diag([(B.T @ W @ B) / s ** 2 + (Bdd.T @ W @ Bdd) / a ** 2 for s, a in zip(size, acc)],
                            format="csr")
    # the heels' and toes' heights, linear enough in δz over millimetres: rows fixed at z
    fixed = [sparse.diags(np.sqrt(dt) / FOOT_Y_M)
             @ _linear_rows(lambda q, seg=model.feet[f], p=p: point_heights(model, q, seg, p), z, B)
             for f in weights for p in heel_toe_line(model, f)]
    # inverse dynamics' base residuals (forces, trunk moment), δr ≈ M[:3] δz̈ (M the mass matrix,
    # slowly varying), so that the plates' forces still carry the motion
    M3 = np.array([mass_matrix(model, zi)[:3] for zi in z])
    for a, scale in enumerate((BASE_FORCE_MPS2 * model.total_mass,) * 2 + (BASE_MOMENT_NM,)):
        A = sparse.hstack([sparse.diags(M3[:, a, j]) @ Bdd for j in range(nd)], format="csr")
        fixed.append(sparse.diags(np.sqrt(dt) / scale) @ A)
    reg = reg + sum(H.T @ H for H in fixed)
    c = np.zeros(nb * nd)
    for _ in range(ITERATIONS):
        C = c.reshape(nd, nb).T
        zc, zdc = z + B @ C, zd + Bd @ C
        normal, rhs = reg.copy(), -(reg @ c)
        for f, w in weights.items():
            if not w.any():
                continue
            seg = model.feet[f]
            v0 = slide_velocity(model, zc, zdc, seg)
            J = (_linear_rows(lambda q: slide_velocity(model, q, zdc, seg), zc, B)
                 + _linear_rows(lambda qd: slide_velocity(model, zc, qd, seg), zdc, Bd))
            scale = w * np.sqrt(dt) / SLIP_MPS
            M = sparse.diags(scale) @ J
            normal = normal + M.T @ M
            rhs = rhs - M.T @ (scale * v0)
        c = c + spsolve(sparse.csc_matrix(normal), rhs)
    dz = B @ c.reshape(nd, nb).T
    dzd = Bd @ c.reshape(nd, nb).T
    names = model.coord_names
    report = {
        "max_abs": {k: float(v) for k, v in zip(names, np.abs(dz).max(axis=0))},
        "rms": {k: float(v) for k, v in zip(names, np.sqrt(np.mean(dz ** 2, axis=0)))},
        "units": "m for x and y, rad for the angles",
        "loaded_slide_m": {"before": _slide(model, z, zd, weights, dt),
                           "after": _slide(model, z + dz, zd + dzd, weights, dt)},
    }
    return z + dz, report
