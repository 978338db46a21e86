"""Planar inverse kinematics: per-frame weighted least-squares fit of the 14 coordinates to the
sagittal landmarks and markers (Gauss–Newton, warm-started from the previous frame)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit

from ..errors import UserError
from .kinematics import _frames, _point, _point_jacobian
from .segments import Model

# landmark name → model point name (bilateral hips and shoulders share one planar point)
LANDMARK_POINT = {"r_hip": "hip", "l_hip": "hip", "r_shoulder": "shoulder", "l_shoulder": "shoulder"}


@njit(cache=True)
def _residual_jacobian(parent, joint, seg, local, w, target, z, theta, origin, r, J, Jp, p):
    """Weighted residuals r (2k,) = √w (point(z) − target) and their Jacobian J (2k, ndof);
    targets that are NaN get zero rows."""
    _frames(parent, joint, z, theta, origin)
    for i in range(seg.shape[0]):
        if not (np.isfinite(target[i, 0]) and np.isfinite(target[i, 1])):
            r[2 * i] = 0.0
            r[2 * i + 1] = 0.0
            J[2 * i, :] = 0.0
            J[2 * i + 1, :] = 0.0
            continue
        _point(theta, origin, seg[i], local[i, 0], local[i, 1], p)
        _point_jacobian(parent, origin, seg[i], p[0], p[1], Jp)
        sw = np.sqrt(w[i])
        r[2 * i] = sw * (p[0] - target[i, 0])
        r[2 * i + 1] = sw * (p[1] - target[i, 1])
        for k in range(Jp.shape[1]):
            J[2 * i, k] = sw * Jp[0, k]
            J[2 * i + 1, k] = sw * Jp[1, k]


@dataclass(frozen=True)
class IKTargets:
    """What IK fits: names (k,), seg (k,), local (k, 2) m, weight (k,), data (n, k, 2) m."""

    names: tuple[str, ...]
    seg: np.ndarray
    local: np.ndarray
    weight: np.ndarray
    data: np.ndarray


@dataclass(frozen=True)
class IKResult:
    """z (n, ndof) fitted coordinates (m, rad); rmse_m (k,) per target; iterations (n,)."""

    z: np.ndarray
    names: tuple[str, ...]
    rmse_m: np.ndarray
    iterations: np.ndarray


def landmark_targets(model: Model, landmarks_xy: dict[str, np.ndarray], weight: float = 1.0,
                     foot_local: dict[str, np.ndarray] | None = None) -> IKTargets:
    """Targets for the model points that the landmarks (n, 2) correspond to. Heel and toe landmarks
    are markers above the sole: their foot-frame positions come from ``foot_local`` (name → (2,) m)."""
    names, seg, local, data = [], [], [], []
    foot_local = foot_local or {}
    for name, xy in landmarks_xy.items():
        pname = LANDMARK_POINT.get(name, name)
        if pname not in model.point_names:
            continue
        j = model.point_names.index(pname)
        names.append(name)
        seg.append(model.point_seg[j])
        local.append(foot_local.get(name, model.point_local[j]))
        data.append(xy)
    return IKTargets(tuple(names), np.array(seg, np.int64), np.array(local, float).reshape(-1, 2),
                     np.full(len(names), weight), np.stack(data, axis=1))


def initial_guess(model: Model, lm: dict[str, np.ndarray], frame: int) -> np.ndarray:
    """Coordinates from landmark geometry alone (segment axes between joint centres)."""
    z = np.zeros(model.ndof)

    def get(name):
        v = lm.get(name)
        return None if v is None or not np.all(np.isfinite(v[frame])) else v[frame]

    def axis_angle(a, b):  # absolute angle of a segment whose −y axis points from a to b
        d = b - a
        return float(np.arctan2(d[0], -d[1]))

    hips = [h for h in (get("r_hip"), get("l_hip")) if h is not None]
    if not hips:
        raise UserError("markers", f"no hip landmark in frame {frame}", "check the pelvis markers")
    hip = np.mean(hips, axis=0)
    z[0:2] = hip
    theta = np.zeros(model.nseg)
    neck = get("neck")
    if neck is not None:
        tn = model.joint[model.seg("head")]
        theta[0] = axis_angle(neck, hip) - float(np.arctan2(-tn[0], tn[1]))
    chain = {
        "r_thigh": ("r_hip", "r_knee"), "r_shank": ("r_knee", "r_ankle"),
        "l_thigh": ("l_hip", "l_knee"), "l_shank": ("l_knee", "l_ankle"),
        "r_upper_arm": ("r_shoulder", "r_elbow"), "r_forearm": ("r_elbow", "r_wrist"),
        "l_upper_arm": ("l_shoulder", "l_elbow"), "l_forearm": ("l_elbow", "l_wrist"),
    }
    for s, (a, b) in chain.items():
        pa, pb = get(a), get(b)
        theta[model.seg(s)] = axis_angle(pa, pb) if pa is not None and pb is not None else theta[model.parent[model.seg(s)]]
    for s in "rl":
        h, t = get(f"{s}_heel"), get(f"{s}_toe")
        i = model.seg(f"{s}_foot")
        if h is not None and t is not None:
            j_h = model.point_names.index(f"{s}_heel")
            j_t = model.point_names.index(f"{s}_toe")
            dl = model.point_local[j_t] - model.point_local[j_h]
            d = t - h
            theta[i] = float(np.arctan2(d[1], d[0]) - np.arctan2(dl[1], dl[0]))  # refined by the fit
        else:
            theta[i] = theta[model.parent[i]]
    hd, nk = get("head_top"), neck
    i = model.seg("head")
    theta[i] = axis_angle(hd, nk) if hd is not None and nk is not None else theta[0]
    z[2] = theta[0]
    for i in range(1, model.nseg):
        z[2 + i] = theta[i] - theta[model.parent[i]]
    return z


def solve_ik(model: Model, targets: IKTargets, z0: np.ndarray, free: np.ndarray | None = None,
             tol: float = 1e-10, max_iter: int = 30) -> IKResult:
    """Gauss–Newton (with Levenberg damping) fit of z per frame, warm-started from the previous one."""
    n, k = targets.data.shape[0], targets.data.shape[1]
    nd = model.ndof
    free = np.ones(nd, bool) if free is None else np.asarray(free, bool)
    theta = np.empty(model.nseg)
    origin = np.empty((model.nseg, 2))
    r = np.empty(2 * k)
    J = np.empty((2 * k, nd))
    Jp = np.empty((2, nd))
    p = np.empty(2)
    Z = np.empty((n, nd))
    iters = np.zeros(n, np.int64)
    z = np.array(z0, float)
    for f in range(n):
        tgt = np.ascontiguousarray(targets.data[f])
        lam = 1e-6
        for it in range(max_iter):
            _residual_jacobian(model.parent, model.joint, targets.seg, targets.local, targets.weight,
                               tgt, z, theta, origin, r, J, Jp, p)
            cost = r @ r
            Jf = J[:, free]
            A = Jf.T @ Jf
            g = Jf.T @ r
            dz = np.linalg.solve(A + lam * np.diag(np.diag(A) + 1e-12), -g)
            zt = z.copy()
            zt[free] += dz
            _residual_jacobian(model.parent, model.joint, targets.seg, targets.local, targets.weight,
                               tgt, zt, theta, origin, r, J, Jp, p)
            if r @ r <= cost:
                z = zt
                lam = max(lam * 0.3, 1e-9)
                if np.max(np.abs(dz)) < 1e-9 or cost - r @ r < tol * max(cost, 1e-12):
                    break
            else:
                lam *= 10.0
        iters[f] = it + 1
        Z[f] = z
    rmse = target_rmse(model, targets, Z)
    return IKResult(Z, targets.names, rmse, iters)


def target_rmse(model: Model, targets: IKTargets, Z: np.ndarray) -> np.ndarray:
    """RMS distance (k,) m between each target and its model point over the frames where it exists."""
    from .kinematics import points_world

    err = np.empty(targets.data.shape[:2])
    for f in range(Z.shape[0]):
        pts = points_world(model, Z[f], targets.seg, targets.local)
        err[f] = np.linalg.norm(pts - targets.data[f], axis=1)
    return np.sqrt(np.nanmean(err ** 2, axis=0))


def calibrate_markers(model: Model, Z: np.ndarray, marker_xy: dict[str, np.ndarray],
                      segment_markers: dict[str, tuple[str, ...]]) -> Model:
    """Attach markers to segments at their mean local position over the fitted frames (the planar
    projection of a marker is only approximately rigid, so it is calibrated on the motion itself)."""
    names, seg, local = [], [], []
    for sname, markers in segment_markers.items():
        s = model.seg(sname)
        for m in markers:
            if m not in marker_xy:
                continue
            xy = marker_xy[m]
            loc = []
            for f in range(Z.shape[0]):
                if not np.all(np.isfinite(xy[f])):
                    continue
                theta = np.empty(model.nseg)
                origin = np.empty((model.nseg, 2))
                _frames(model.parent, model.joint, Z[f], theta, origin)
                c, sn = np.cos(theta[s]), np.sin(theta[s])
                d = xy[f] - origin[s]
                loc.append((c * d[0] + sn * d[1], -sn * d[0] + c * d[1]))
            if loc:
                names.append(m)
                seg.append(s)
                local.append(np.mean(loc, axis=0))
    return model.replace(marker_names=tuple(names), marker_seg=np.array(seg, np.int64),
                         marker_local=np.array(local, float).reshape(-1, 2))


def marker_targets(model: Model, marker_xy: dict[str, np.ndarray], weight: float = 1.0) -> IKTargets:
    data = np.stack([marker_xy[m] for m in model.marker_names], axis=1)
    return IKTargets(model.marker_names, model.marker_seg, model.marker_local,
                     np.full(len(model.marker_names), weight), data)


def concat_targets(a: IKTargets, b: IKTargets) -> IKTargets:
    return IKTargets(a.names + b.names, np.concatenate([a.seg, b.seg]),
                     np.concatenate([a.local, b.local]), np.concatenate([a.weight, b.weight]),
                     np.concatenate([a.data, b.data], axis=1))
