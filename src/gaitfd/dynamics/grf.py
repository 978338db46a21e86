"""Motion-consistent ground reactions: the smallest per-foot corrections of the measured wrenches
that make the inverse-dynamics base residuals vanish (as the IFToMM Gait 2D benchmark did).

A foot wrench is (fx, fy, px, mz): force N at the centre of pressure (px, 0) on the ground line and
the moment mz N·m about it. Its contribution to the base generalized forces (x, y, trunk) is
G · (fx, fy, mz) with G = [[1, 0, 0], [0, 1, 0], [y0, px − x0, 1]] for the base point (x0, y0).
"""

from __future__ import annotations

import numpy as np

MOMENT_ARM_M = 0.1  # a moment correction of 1 N·m costs as much as a force correction of 10 N


def consistent_wrenches(base_xy: np.ndarray, wrench: dict[str, np.ndarray], residual: np.ndarray,
                        contact: dict[str, np.ndarray], moment_arm_m: float = MOMENT_ARM_M):
    """Correct measured wrenches so the base residuals vanish.

    base_xy (n, 2) m: base point (hip) per sample; wrench: foot → (n, 4) [fx, fy, px, mz];
    residual (n, 3): base residuals (N, N, N·m) that the measured wrenches leave (M z̈ − Q − Q_ext);
    contact: foot → (n,) bool, feet that may carry load. Each loaded foot's correction is weighted
    by its share of the vertical load, so a barely loaded foot changes little. Returns
    (corrected: foot → (n, 4) with px kept and fx, fy, mz corrected; unresolved (n,) bool where no
    foot was in contact and the residual could not be removed).
    """
    feet = list(wrench)
    n = residual.shape[0]
    out = {f: wrench[f].copy() for f in feet}
    unresolved = np.zeros(n, bool)
    for i in range(n):
        cols, winv = [], []
        load = np.array([max(wrench[f][i, 1], 0.0) if contact[f][i] else 0.0 for f in feet])
        active = [k for k, f in enumerate(feet) if contact[f][i]]
        if not active:
            unresolved[i] = True
            continue
        total = load[active].sum()
        for k in active:
            f = feet[k]
            share = load[k] / total if total > 0 else 1.0 / len(active)
            share = max(share, 1e-3)
            px = wrench[f][i, 2]
            cols.append(np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0],
                                  [base_xy[i, 1], px - base_xy[i, 0], 1.0]]))
            winv.append(share * np.array([1.0, 1.0, moment_arm_m ** 2]))
        G = np.hstack(cols)
        Wi = np.concatenate(winv)
        A = (G * Wi) @ G.T
        dw = Wi * (G.T @ np.linalg.solve(A, residual[i]))
        for j, k in enumerate(active):
            f = feet[k]
            out[f][i, 0] += dw[3 * j]
            out[f][i, 1] += dw[3 * j + 1]
            out[f][i, 3] += dw[3 * j + 2]
    return out, unresolved


def base_contribution(base_xy: np.ndarray, w: np.ndarray) -> np.ndarray:
    """(n, 3) base generalized forces of a foot wrench series w (n, 4)."""
    fx, fy, px, mz = w.T
    return np.c_[fx, fy, base_xy[:, 1] * fx + (px - base_xy[:, 0]) * fy + mz]
