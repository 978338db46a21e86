"""Landmarks from a resolved marker map: their positions in the static trial (the mean of markers,
hip-centre regressions, the neck above the hips), their trajectories through the motion (carried
by rigid marker clusters), and the gaps of the map's markers filled from their cluster-mates (m)."""

from __future__ import annotations

import numpy as np

from ..errors import UserError
from ..io.data import MarkerData
from ..io.trc import true_runs
from .hip_centre import HIP_METHODS, hip_landmark
from .markers import HEEL_FRACTION, LEG_OF_HEIGHT, TRUNK_OF_HEIGHT, MarkerMap, file_label
from .rigid import carry, carry_sagittal, fill_rigid_gap


def _mean_of(md: MarkerData, names, where) -> np.ndarray:
    for n in names:
        if n not in md.names:
            raise UserError(str(md.source or "markers"), f"marker {n!r} ({where}) is absent",
                            "check the marker map or the marker file")
    return np.nanmean(md.xyz[:, [md.names.index(n) for n in names], :].mean(axis=1), axis=0)


def legs_stature(lm: dict, sides: str = "rl") -> float | None:
    """The stature (m) the legs' landmarks {name: (3,) m} of ``sides`` give (thigh + shank =
    ``LEG_OF_HEIGHT`` × stature, Winter's proportions); None without hip, knee and ankle."""
    legs = [np.linalg.norm(lm[f"{s}_hip"] - lm[f"{s}_knee"]) + np.linalg.norm(lm[f"{s}_knee"] - lm[f"{s}_ankle"])
            for s in sides if all(f"{s}_{k}" in lm for k in ("hip", "knee", "ankle"))]
    return float(np.mean(legs)) / LEG_OF_HEIGHT if legs else None


def _height(out: dict, height_m: float | None, source, sides: str = "rl") -> float:
    if height_m:
        return float(height_m)
    stature = legs_stature(out, sides)
    if stature is None:
        raise UserError(str(source or "static"), "the body height is needed to place the neck above the hips",
                        "set height_m in the trial file, or give the map knee and ankle landmarks")
    return stature


def static_landmarks(mmap: MarkerMap, static: MarkerData, height_m: float | None = None,
                     motion: MarkerData | None = None, notes: list[str] | None = None,
                     height_sides: str = "rl") -> dict[str, np.ndarray]:
    """Landmark positions (3,) m in the static trial (averaged over its frames). ``height_m``
    (stature, m) is used by the 'above_hips' method; without it the stature is estimated from the
    leg landmarks of ``height_sides`` (Winter's proportions; "r" for a static pose taken from the
    walk, whose left ankle and foot come from another frame than its left knee). ``motion`` (the
    walk, oriented like ``static``) is what 'functional' hip centres are fitted to; their notes
    (which centre was used) go to ``notes``."""
    out = {}
    for name, lm in sorted(mmap.landmarks.items(), key=lambda kv: kv[1].static.get("method") == "above_hips"):
        st = lm.static
        method = st.get("method", "mid")
        if method in HIP_METHODS:
            out[name], note = hip_landmark(st, lambda names, n=name: _mean_of(static, names, n), motion)
            if note and notes is not None:
                notes.append(note)
        elif method == "above_hips":
            if "r_hip" not in out or "l_hip" not in out:
                raise UserError(mmap.source, f"landmark {name}: 'above_hips' needs the r_hip and l_hip landmarks",
                                "add them to the map")
            up = st.get("fraction_of_height", TRUNK_OF_HEIGHT) * _height(out, height_m, static.source, height_sides)
            out[name] = 0.5 * (out["r_hip"] + out["l_hip"]) + np.array([0.0, up, 0.0])
        elif method == "behind_ankle":
            # no heel marker: Plug-in Gait's HEE sits behind the ankle at the TOE marker's height
            a, toe = _mean_of(static, st["ankle"], name), _mean_of(static, st["toe"], name)
            d = a - toe
            d[1] = 0.0
            out[name] = a + st.get("fraction", HEEL_FRACTION) * d
            out[name][1] = toe[1]
        else:
            p = _mean_of(static, st["mid"], name) + np.asarray(st.get("offset_m", [0.0, 0.0, 0.0]), float)
            if "extend_from" in st:
                d = p - _mean_of(static, st["extend_from"], name)
                d[1] = 0.0
                if np.linalg.norm(d) > 1e-6:
                    p = p + st["extend_m"] * d / np.linalg.norm(d)
            out[name] = p
        if not np.all(np.isfinite(out[name])):
            raise UserError(str(static.source or "static"), f"landmark {name!r} has no data",
                            "the static trial must contain its markers in the same frames")
    return out


def motion_landmarks(mmap: MarkerMap, static: MarkerData, motion: MarkerData,
                     static_lm: dict[str, np.ndarray] | None = None) -> dict[str, np.ndarray]:
    """Landmark trajectories (n, 3) m during the motion, NaN where their markers are missing."""
    if static_lm is None:
        static_lm = static_landmarks(mmap, static)
    out = {}
    for name, lm in mmap.landmarks.items():
        estimates = []
        for cluster in lm.clusters:
            mot = np.stack([motion.marker(m) if m in motion.names else _absent(motion, m, name)
                            for m in cluster], axis=1)
            if len(cluster) == 1:
                offset = static_lm[name] - np.nanmean(static.marker(cluster[0]), axis=0)
                estimates.append(mot[:, 0, :] + offset)
            elif len(cluster) == 2 and lm.static.get("method") != "behind_ankle":
                estimates.append(mot.mean(axis=1))
            else:   # a rigid cluster, or behind_ankle's ankle → toe line turning in the sagittal plane
                st = np.stack([np.nanmean(static.marker(m), axis=0) for m in cluster])
                estimates.append((carry_sagittal if len(cluster) == 2 else carry)(st, mot, static_lm[name]))
        out[name] = np.nanmean(np.stack(estimates), axis=0) if len(estimates) > 1 else estimates[0]
    return out


def _absent(motion: MarkerData, marker: str, landmark: str):
    raise UserError(str(motion.source or "markers"), f"marker {marker!r} (needed for {landmark}) is absent",
                    "check the marker map or the marker file")


def fill_from_clusters(mmap: MarkerMap, motion: MarkerData,
                       span_s: tuple[float, float] | None = None) -> tuple[MarkerData, list[str]]:
    """Fill the gaps (NaN runs) of the markers the map uses from their rigid cluster-mates (the
    other markers of any >= 3-marker landmark cluster holding them; >= 3 visible). Returns the
    filled data and one note per filled gap. A gap of a landmark's marker that cannot be filled is
    a ``UserError`` naming the marker, the file and the time span, or, with ``span_s`` (s) given
    and the gap outside it, left as it is (one note lists all such gaps); a [markers]-only marker
    is left empty there (IK skips it), with a note."""
    groups = [set(c) for lm in mmap.landmarks.values() for c in lm.clusters if len(c) >= 3]
    needed = mmap.required_markers()
    used = needed | {m for v in mmap.segment_markers.values() for m in v}
    xyz = np.array(motion.xyz, float, copy=True)
    t = np.asarray(motion.time, float)
    notes, outside = [], []
    for m in [n for n in motion.names if n in used]:
        j = motion.names.index(m)
        missing = ~np.all(np.isfinite(xyz[:, j]), axis=1)
        if not missing.any() or missing.all():
            continue
        mates = sorted(set().union(*[g for g in groups if m in g]) - {m} & set(motion.names))
        idx = [motion.names.index(k) for k in mates]
        for a, b in true_runs(missing):
            span = f"{t[a]:.3f}–{t[b - 1]:.3f} s"
            if len(idx) >= 3 and fill_rigid_gap(xyz, j, idx, a, b):
                notes.append(f"{file_label(motion)}: marker {m} missing {span}, filled from its cluster ({', '.join(mates)})")
            elif m not in needed:
                notes.append(f"{file_label(motion)}: marker {m} missing {span}, not fitted there")
            elif span_s is not None and (t[b - 1] < span_s[0] or t[a] > span_s[1]):
                outside.append(f"{m} {span}")
            else:
                raise UserError(str(motion.source or "markers"), f"marker {m!r} is missing {span} ({b - a} frames) "
                                f"and cannot be filled: fewer than 3 of its rigid cluster-mates "
                                f"({', '.join(mates) or 'none in the marker map'}) are visible around the gap",
                                "fill the gap in the capture software, or choose a window without it")
    if outside:  # one note: a record whose markers leave the volume at its ends has many
        notes.insert(0, f"{file_label(motion)}: markers missing outside the stretch used, left empty there: "
                        + ", ".join(outside))
    return MarkerData(motion.time, motion.names, xyz, motion.rate_hz, motion.source), notes
