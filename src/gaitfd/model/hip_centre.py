"""Hip joint centres from pelvis markers by published regressions, or functionally from the walk
(the thigh's centre of rotation in the pelvis), in the pelvis frame: origin at the ASIS midpoint,
z̄ from the left to the right ASIS, x̄ forward (from the back markers towards the ASIS midpoint,
orthogonal to z̄), ȳ = z̄ × x̄ up."""

from __future__ import annotations

import numpy as np

from ..errors import UserError
from .rigid import kabsch

BELL = (0.19, 0.30, 0.36)  # posterior, inferior, lateral fractions of the inter-ASIS width (Bell 1990)


def pelvis_frame(r_asis: np.ndarray, l_asis: np.ndarray, back: np.ndarray):
    """Origin (3,) and axes ex, ey, ez (3,) of the pelvis frame from the right and left ASIS and the
    back point (the PSIS midpoint or a sacral marker), m."""
    origin = 0.5 * (r_asis + l_asis)
    ez = (r_asis - l_asis) / np.linalg.norm(r_asis - l_asis)
    ex = origin - back
    ex = ex - ez * (ex @ ez)
    ex /= np.linalg.norm(ex)
    return origin, ex, np.cross(ez, ex), ez


def bell_hip(r_asis, l_asis, back, side: str, coefficients=BELL) -> np.ndarray:
    """Hip centre (3,) m: posterior, inferior and lateral offsets from the ASIS midpoint as fractions
    of the inter-ASIS width (Bell, Pedersen & Brand 1990, J Biomech 23:617)."""
    origin, ex, ey, ez = pelvis_frame(r_asis, l_asis, back)
    w = np.linalg.norm(r_asis - l_asis)
    post, inf, lat = coefficients
    return origin + w * (-post * ex - inf * ey + (lat if side == "r" else -lat) * ez)


def harrington_hip(r_asis, l_asis, back, side: str) -> np.ndarray:
    """Hip centre (3,) m by Harrington et al. (2007, J Biomech 40:595, "Prediction of the hip joint
    centre in adults, children, and patients with cerebral palsy based on magnetic resonance
    imaging"), the regression on pelvic width PW (inter-ASIS distance) and depth PD (ASIS midpoint
    to PSIS midpoint, or to the sacral marker), in mm, in the pelvis frame at the ASIS midpoint:
        x = −0.24 PD − 9.9 (anterior),  y = −0.30 PW − 10.9 (superior),  z = ±(0.33 PW + 7.3)
    (lateral; + right). Marker positions are used as given (no marker-radius correction)."""
    origin, ex, ey, ez = pelvis_frame(r_asis, l_asis, back)
    pw = 1000.0 * np.linalg.norm(r_asis - l_asis)
    pd = 1000.0 * np.linalg.norm(origin - back)
    x = -0.24 * pd - 9.9
    y = -0.30 * pw - 10.9
    z = (0.33 * pw + 7.3) * (1.0 if side == "r" else -1.0)
    return origin + 1e-3 * (x * ex + y * ey + z * ez)


# a functional fit is kept only above this flexion range, deg (the error of functional hip centres
# grows steeply below 20–30°: Piazza et al. 2004, J Biomech 37:349; Camomilla et al. 2006)
MIN_FLEXION_DEG = 25.0
MAX_RESIDUAL_M = 0.015   # RMS misfit of the rigid-joint model above which the fit is rejected, m


def pelvis_frames(r_asis: np.ndarray, l_asis: np.ndarray, back: np.ndarray):
    """:func:`pelvis_frame` of every frame: origins (n, 3) and rotations (n, 3, 3) whose columns
    are ex, ey, ez (pelvis coordinates p_local = Rᵀ (p − origin)), m."""
    per = [pelvis_frame(r, l, b) for r, l, b in zip(r_asis, l_asis, back)]
    return np.array([p[0] for p in per]), np.array([np.column_stack(p[1:]) for p in per])


def functional_centre(thigh: np.ndarray, lateral_m: float):
    """Centre of rotation of the thigh markers ``thigh`` (n, k, 3), expressed in pelvis coordinates
    (m), with its medio-lateral coordinate fixed at ``lateral_m``: the axis direction is what a
    walk determines worst, and the planar model does not use it.

    k >= 3 markers: SCoRE (Ehrig et al. 2006, J Biomech 39:2798), the point fixed in both the pelvis
    and the thigh: c = R_t(t) c_t + d_t(t) solved by linear least squares for c (x, y) and c_t.
    k < 3: every marker keeps its distance from the centre (sphere fit with the ML coordinate
    fixed, algebraic least squares, one radius per marker). One robust pass: frames whose misfit
    exceeds 3 median misfits are dropped and the fit repeated.
    Returns (centre (3,), RMS misfit m, flexion range deg (5–95 % of the thigh's sagittal angle))."""
    n, k, _ = thigh.shape
    if k >= 3:
        R = kabsch(np.nanmean(thigh, axis=0), thigh)[0]  # thigh rotations from its mean shape
        ref = thigh.mean(axis=1)                         # (n, 3) cluster centroid
        ang = np.degrees(np.arctan2(R[:, 1, 0], R[:, 0, 0]))
    else:
        ref = thigh[:, 0]
        ang = None
    keep = np.ones(n, bool)
    for _ in range(2):
        if k >= 3:
            # c − R c_t' = ref, with c_t' = c_t measured from the centroid of the mean shape
            m = int(keep.sum())
            A = np.zeros((3 * m, 5))
            A[:, 0:2] = np.tile(np.eye(3)[:, :2], (m, 1))
            A[:, 2:5] = -R[keep].reshape(3 * m, 3)
            b = (ref[keep] - lateral_m * np.array([0.0, 0.0, 1.0])).reshape(-1)
            sol = np.linalg.lstsq(A, b, rcond=None)[0]
            c = np.array([sol[0], sol[1], lateral_m])
            err = np.linalg.norm(c - np.einsum("nij,j->ni", R, sol[2:5]) - ref, axis=1)
        else:
            rhs, rows = [], []
            for j in range(k):
                p = thigh[keep, j]
                blk = np.zeros((len(p), 2 + k))
                blk[:, 0:2] = 2.0 * p[:, :2]
                blk[:, 2 + j] = 1.0
                rows.append(blk)
                rhs.append(p[:, 0] ** 2 + p[:, 1] ** 2 + (p[:, 2] - lateral_m) ** 2)
            sol = np.linalg.lstsq(np.vstack(rows), np.concatenate(rhs), rcond=None)[0]
            c = np.array([sol[0], sol[1], lateral_m])
            radii = [np.sqrt(max(sol[2 + j] + sol[0] ** 2 + sol[1] ** 2, 0.0)) for j in range(k)]
            err = np.sqrt(np.mean([(np.linalg.norm(thigh[:, j] - c, axis=1) - radii[j]) ** 2 for j in range(k)], axis=0))
        med = np.median(err[keep])
        new = err <= 3.0 * med
        if new.sum() < 0.5 * n or np.array_equal(new, keep):
            break
        keep = new
    if ang is None:
        v = thigh[:, 0] - c
        ang = np.degrees(np.arctan2(v[:, 0], -v[:, 1]))
    rom = float(np.diff(np.percentile(ang, [5, 95]))[0])
    return c, float(np.sqrt(np.mean(err[keep] ** 2))), rom


HIP_METHODS = ("bell", "harrington", "functional")
MAX_SHIFT_M = 0.03   # a functional centre this far (sagittal) from the regression's is rejected, m
MIN_FRAMES = 30


def check_hip_table(where: str, st: dict, method: str) -> tuple[str, ...]:
    """Validate a hip-centre method table of a marker map; returns its allowed keys."""
    fmt = "see the README's marker-map format"
    back = [k for k in ("psis", "sacral") if k in st]
    names = lambda v: isinstance(v, list) and bool(v) and all(isinstance(m, str) for m in v)  # noqa: E731
    number = lambda v: isinstance(v, int | float) and not isinstance(v, bool)  # noqa: E731
    if (st.get("side") not in ("r", "l") or not names(st.get("asis")) or len(st["asis"]) != 2
            or len(back) != 1 or not names(st[back[0]]) or (back == ["psis"] and len(st["psis"]) != 2)):
        raise UserError(where, f"{method} needs side = 'r'|'l', asis = [right, left] and either "
                        "psis = [right, left] or sacral = [markers]", fmt)
    keys = ("side", "asis", "psis", "sacral")
    if method == "bell":
        co = st.get("coefficients", BELL)
        if not isinstance(co, list | tuple) or len(co) != 3 or not all(number(v) and 0 <= v < 1 for v in co):
            raise UserError(where + ".coefficients", "must be 3 fractions of the inter-ASIS width",
                            "[posterior, inferior, lateral], e.g. [0.19, 0.30, 0.36] (Bell 1990)")
        return keys + ("coefficients",)
    if method == "functional":
        if not names(st.get("thigh")):
            raise UserError(where + ".thigh", "functional needs thigh = [marker names]",
                            "list the thigh markers (3 or more rigid ones, or e.g. the thigh and knee markers)")
        for key, lo, hi in (("min_flexion_deg", 5.0, 90.0), ("max_shift_m", 0.0, 0.2)):
            if key in st and not (number(st[key]) and lo <= st[key] <= hi):
                raise UserError(f"{where}.{key}", f"must be a number in {lo:g}–{hi:g}", fmt)
        return keys + ("thigh", "min_flexion_deg", "max_shift_m")
    return keys


def hip_landmark(st: dict, static_mean, motion=None) -> tuple[np.ndarray, str]:
    """Hip centre (3,) m in the static trial by the map's table ``st`` (method bell, harrington or
    functional); ``static_mean(names)`` gives the static mean position (3,) of markers, ``motion``
    (MarkerData, oriented like the static trial) is the walk a functional centre is fitted to.
    Returns the point and a note: for 'functional', which method placed it and why ('' otherwise).

    'functional': the thigh markers' centre of rotation in the pelvis (:func:`functional_centre`)
    over every frame of ``motion`` where they and the pelvis markers are seen, its medio-lateral
    coordinate Harrington's. It falls back to Harrington's centre when the flexion range is below
    ``min_flexion_deg``, the rigid-joint misfit above MAX_RESIDUAL_M, or the centre further than
    ``max_shift_m`` from Harrington's in the sagittal plane (soft-tissue artefact)."""
    method = st.get("method")
    ra, la = (static_mean([m]) for m in st["asis"])
    back_names = st["psis"] if "psis" in st else st["sacral"]
    back = static_mean(back_names)
    if method == "bell":
        return bell_hip(ra, la, back, st["side"], st.get("coefficients", BELL)), ""
    h = harrington_hip(ra, la, back, st["side"])
    if method == "harrington":
        return h, ""
    o, ex, ey, ez = pelvis_frame(ra, la, back)
    R0 = np.column_stack([ex, ey, ez])
    h_loc = R0.T @ (h - o)
    label = f"{st['side']}_hip functional centre"
    thigh = st["thigh"]
    need = [*st["asis"], *back_names, *thigh]
    if motion is None or any(m not in motion.names for m in need):
        return h, f"{label}: no walk with the thigh markers {', '.join(thigh)}; Harrington's used"
    pts = {m: motion.marker(m) for m in need}
    bk = np.mean([pts[m] for m in back_names], axis=0)
    mo, mR = pelvis_frames(pts[st["asis"][0]], pts[st["asis"][1]], bk)
    P = np.stack([np.einsum("nji,nj->ni", mR, pts[m] - mo) for m in thigh], axis=1)
    ok = np.all(np.isfinite(P), axis=(1, 2))
    if ok.sum() < MIN_FRAMES:
        return h, f"{label}: thigh and pelvis markers seen together in {ok.sum()} frames; Harrington's used"
    c, res, rom = functional_centre(P[ok], float(h_loc[2]))
    shift = float(np.linalg.norm(c[:2] - h_loc[:2]))
    fit = (f"flexion range {rom:.0f}°, misfit {1000 * res:.1f} mm RMS, {1000 * shift:.0f} mm from "
           f"Harrington's, over {ok.sum()} frames")
    if rom < st.get("min_flexion_deg", MIN_FLEXION_DEG):
        return h, f"{label} rejected ({fit}: flexion range too small); Harrington's used"
    if res > MAX_RESIDUAL_M:
        return h, f"{label} rejected ({fit}: misfit too large); Harrington's used"
    if shift > st.get("max_shift_m", MAX_SHIFT_M):
        return h, f"{label} rejected ({fit}: too far from the regression); Harrington's used"
    return o + R0 @ c, f"{label} used ({fit})"
