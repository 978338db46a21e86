"""The markers a resolved marker map gives each role in a marker file: the pelvis's right and left
sides (for the heading and the facing frames), each foot's heel and toe markers."""

from __future__ import annotations

import warnings

import numpy as np

from gaitfd.io.data import MarkerData
from gaitfd.model.markers import MarkerMap


def static_names(lm) -> list[str]:
    """The markers that define a landmark in the static pose (every marker list of its spec)."""
    out = []
    for key, value in lm.static.items():
        if key != "coefficients" and isinstance(value, (list, tuple)):
            out.extend(v for v in value if isinstance(v, str))
    return out


def pelvis_sides(mmap: MarkerMap, md: MarkerData, static: MarkerData | None = None) -> tuple[list[str], list[str]]:
    """Right and left pelvis markers of the file ``md`` for its heading: the hip landmarks' ASIS
    pair (regressions) or their own markers; a motion without the hips' own markers in any frame
    (virtual hip centres of the static only) gets the hip clusters' markers in mirrored pairs about
    the hip centres' mid-plane in ``static``; else every right/left landmark's markers."""
    hips = [mmap.landmarks.get(n) for n in ("r_hip", "l_hip")]
    if all(hips):
        st = hips[0].static
        if "asis" in st and len(st["asis"]) == 2:
            right, left = [st["asis"][0]], [st["asis"][1]]
            if len(st.get("psis", ())) == 2:
                right.append(st["psis"][0])
                left.append(st["psis"][1])
            return right, left
        mids = [list(st.get("mid", ())), list(hips[1].static.get("mid", ()))]
        if all(mids):
            lateral = md.mean(mids[0]) - md.mean(mids[1])
            if np.isfinite(lateral).all(axis=1).any():       # both hip centres seen in some frame
                return mids[0], mids[1]
            if static is not None:
                sided = _sided_by_hips(static, mids, {m for h in hips for c in h.clusters for m in c if m in md.names})
                if sided is not None:
                    return sided
    right = [m for n, lm in mmap.landmarks.items() if n.startswith("r_") for m in static_names(lm)]
    left = [m for n, lm in mmap.landmarks.items() if n.startswith("l_") for m in static_names(lm)]
    return right, left


def _sided_by_hips(static: MarkerData, mids, names, margin_m: float = 0.03, mirror_m: float = 0.04):
    """(right, left) of ``names`` in mirrored pairs: each right marker (at least ``margin_m`` to the
    right of the mid-plane between the hip centres, the means of the markers ``mids[side]``, in the
    static pose) with the left one nearest its mirror image, within ``mirror_m``, so that the pairs'
    mean lateral vector points across the pelvis (an ASIS against an ASIS and a PSIS would turn
    it); None when no pair is found."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # markers absent from the static
        hr, hl = (np.nanmedian(static.mean(m), axis=0) for m in mids)
        pos = {m: np.nanmedian(static.mean([m]), axis=0) for m in sorted(names)}
    u = (hr - hl) / (np.linalg.norm(hr - hl) + 1e-12)
    side = {m: float((p - 0.5 * (hr + hl)) @ u) for m, p in pos.items() if np.isfinite(p).all()}
    lefts = [m for m, d in side.items() if d <= -margin_m]
    right, left = [], []
    for m in (m for m, d in side.items() if d >= margin_m):
        image = pos[m] - 2.0 * side[m] * u
        gaps = {k: float(np.linalg.norm(pos[k] - image)) for k in lefts if k not in left}
        k = min(gaps, key=gaps.get, default=None)
        if k is not None and gaps[k] <= mirror_m:
            right.append(m)
            left.append(k)
    return (right, left) if right else None


def foot_markers(mmap: MarkerMap) -> dict[str, tuple[list[str], list[str]]]:
    """Per foot ("r", "l"), its heel landmark's and toe landmark's static markers."""
    out = {}
    for f in "rl":
        heel, toe = mmap.landmarks.get(f"{f}_heel"), mmap.landmarks.get(f"{f}_toe")
        if heel is not None and toe is not None:
            out[f] = (static_names(heel), static_names(toe))
    return out
