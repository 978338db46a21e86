"""Rigid marker clusters: the best-fit rotation between two poses of a cluster (Kabsch) and points
carried with it; gaps in one marker filled from its cluster-mates."""

from __future__ import annotations

import numpy as np


def kabsch(ref: np.ndarray, cur: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Rigid fits cur ≈ R (ref − c_ref) + c_cur of a cluster: ref (k, 3) or (n, k, 3), cur (n, k, 3)
    m. Returns R (n, 3, 3), c_ref (n, 3), c_cur (n, 3)."""
    cur = np.asarray(cur, float)
    ref = np.broadcast_to(np.asarray(ref, float), cur.shape)
    cr, cm = ref.mean(axis=1), cur.mean(axis=1)
    A = ref - cr[:, None, :]
    B = cur - cm[:, None, :]
    H = np.einsum("nki,nkj->nij", A, B)
    U, _, Vt = np.linalg.svd(H)
    d = np.sign(np.linalg.det(np.einsum("nij,njk->nik", U, Vt)))
    D = np.zeros((len(d), 3, 3))
    D[:, 0, 0] = 1.0
    D[:, 1, 1] = 1.0
    D[:, 2, 2] = np.where(d == 0, 1.0, d)
    R = np.einsum("nji,njk,nlk->nil", Vt, D, U)               # R = V D Uᵀ
    return R, cr, cm


def carry(static_pts: np.ndarray, motion_pts: np.ndarray, static_target: np.ndarray) -> np.ndarray:
    """static_target (3,) carried rigidly with a cluster: static_pts (k, 3), motion_pts (n, k, 3) m;
    returns (n, 3), NaN in frames where a cluster marker is missing."""
    out = np.full((motion_pts.shape[0], 3), np.nan)
    ok = np.all(np.isfinite(motion_pts), axis=(1, 2))
    if ok.any():
        R, cs, cm = kabsch(static_pts, motion_pts[ok])
        out[ok] = cm + np.einsum("nij,nj->ni", R, static_target - cs)
    return out


def carry_sagittal(static_pts: np.ndarray, motion_pts: np.ndarray, static_target: np.ndarray) -> np.ndarray:
    """static_target (3,) carried with the line through two markers in the sagittal (x, y) plane:
    static_pts (2, 3), motion_pts (n, 2, 3) m (x forward, y up). The offset from the first marker
    turns by the line's angle in that plane (its lateral z part is kept): for a planar model the
    pose of a segment that two markers span. Returns (n, 3), NaN where a marker is missing."""
    d0 = static_pts[1] - static_pts[0]
    d = motion_pts[:, 1] - motion_pts[:, 0]
    a = np.arctan2(d[:, 1], d[:, 0]) - np.arctan2(d0[1], d0[0])
    o = static_target - static_pts[0]
    c, s = np.cos(a), np.sin(a)
    return motion_pts[:, 0] + np.column_stack([c * o[0] - s * o[1], s * o[0] + c * o[1], np.full_like(a, o[2])])


def _estimate_from(xyz, j, mates, ref, frames):
    """Marker j at ``frames``, carried from reference frame ``ref`` by the mates visible in both."""
    vis_ref = np.all(np.isfinite(xyz[ref, mates]), axis=1)
    out = np.full((len(frames), 3), np.nan)
    for i, f in enumerate(frames):
        use = [m for m, v in zip(mates, vis_ref) if v and np.all(np.isfinite(xyz[f, m]))]
        if len(use) >= 3:
            R, cr, cm = kabsch(xyz[ref, use], xyz[f, use][None])
            out[i] = cm[0] + R[0] @ (xyz[ref, j] - cr[0])
    return out


def fill_rigid_gap(xyz: np.ndarray, j: int, mates: list[int], a: int, b: int) -> bool:
    """Fill frames [a, b) of marker j in xyz (n, nm, 3) in place from its rigid cluster-mates: the
    estimates carried from the last frame before and the first frame after the gap (where marker j
    and at least 3 mates are visible) are blended linearly across the gap. Returns False (xyz
    untouched) when some gap frame cannot be estimated."""
    n = xyz.shape[0]
    vis_j = np.all(np.isfinite(xyz[:, j]), axis=1)

    def good(f):
        return vis_j[f] and sum(np.all(np.isfinite(xyz[f, m])) for m in mates) >= 3

    before = next((f for f in range(a - 1, -1, -1) if good(f)), None)
    after = next((f for f in range(b, n) if good(f)), None)
    if before is None and after is None:
        return False
    frames = np.arange(a, b)
    est = [_estimate_from(xyz, j, mates, r, frames) for r in (before, after) if r is not None]
    if len(est) == 2:
        w = ((frames - before) / (after - before))[:, None]
        e0, e1 = est
        both = np.isfinite(e0[:, 0]) & np.isfinite(e1[:, 0])
        fill = np.where(both[:, None], (1 - w) * e0 + w * e1, np.where(np.isfinite(e0), e0, e1))
    else:
        fill = est[0]
    if not np.all(np.isfinite(fill)):
        return False
    xyz[a:b, j] = fill
    return True
