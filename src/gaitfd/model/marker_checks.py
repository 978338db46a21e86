"""Checks of a marker file against a resolved marker map: every marker the map names is there with
data (:func:`check_marker_data`), and the pelvis stands above the feet along y (:func:`upright`,
which turns a z-up TRC)."""

from __future__ import annotations

import difflib
from pathlib import Path

import numpy as np

from ..errors import UserError
from ..io.data import AXIS_MAPS, MarkerData, turned_markers
from .markers import MarkerMap, file_label


def _pelvis_over_feet(mmap: MarkerMap, md: MarkerData) -> np.ndarray | None:
    """(3,) m the median over frames of the pelvis markers' mean position less the feet's, in the
    frames where both are seen (None when there are none). Frame by frame: over an 8 m walk whose
    markers are seen in different stretches (Codamotion's one-sided views), medians taken per
    marker group differed by 2 m along the walk, more than the pelvis's height."""
    lms = mmap.landmarks
    pelvis = md.mean(m for k in ("r_hip", "l_hip") if k in lms for c in lms[k].clusters for m in c)
    feet = md.mean(m for k in ("r_heel", "l_heel", "r_toe", "l_toe") if k in lms
                   for m in lms[k].static.get("mid", ()))
    d = pelvis - feet
    both = np.all(np.isfinite(d), axis=1)
    return np.median(d[both], axis=0) if both.any() else None


def _up(d: np.ndarray) -> str:
    """The signed lab axis ("y", "-z", …) d points along most."""
    k = int(np.argmax(np.abs(d)))
    return ("" if d[k] > 0 else "-") + "xyz"[k]


def upright(mmap: MarkerMap, md: MarkerData, vertical_axis: str = "auto") -> tuple[MarkerData, str | None]:
    """(md y up, note): a TRC (any file but a C3D, which its reader turns) whose pelvis stands above
    its feet along z, with ``vertical_axis`` "auto", or any TRC with "z", is turned into OpenSim's
    frame (``AXIS_MAPS["z"]``: (x, y, z) → (x, z, −y)), with a note. The pelvis must then stand
    above the feet along y: else a ``UserError`` naming the axis (e.g. a C3D read with the wrong
    vertical axis)."""
    d = _pelvis_over_feet(mmap, md)
    c3d = bool(md.source) and Path(md.source).suffix.lower() == ".c3d"
    note = None
    if not c3d and (vertical_axis == "z" or (vertical_axis == "auto" and d is not None and _up(d) == "z")):
        md = turned_markers(md, AXIS_MAPS["z"])
        d = None if d is None else AXIS_MAPS["z"] @ d
        note = (f"{file_label(md)}: the markers are z up (the pelvis above the feet along z): turned into "
                f"OpenSim's frame, y up ((x, y, z) → (x, z, −y))")
    if d is None or _up(d) == "y":
        return md, note
    hint = "set markers.vertical_axis in the trial file" if c3d else \
        "write the file in OpenSim's frame (y up), or set markers.vertical_axis = \"z\" for a z-up lab"
    raise UserError(str(md.source or "markers"), f"the pelvis markers stand {np.linalg.norm(d):.2f} m above "
                    f"the feet along {_up(d)}, not y: the file is not y up", hint)


def check_marker_data(mmap: MarkerMap, static: MarkerData, motion: MarkerData) -> None:
    """Every marker the map names must be in the static trial (landmark definitions and clusters)
    and every cluster marker in the motion, each with data in some frame (a marker left empty in
    every frame would make its landmark NaN, silently)."""
    need_static, need_motion = {}, {}
    for name, lm in mmap.landmarks.items():
        st = lm.static
        for m in (*st.get("mid", ()), *st.get("asis", ()), *st.get("sacral", ())):
            need_static.setdefault(m, name)
        for cluster in lm.clusters:
            for m in cluster:
                need_static.setdefault(m, name)
                need_motion.setdefault(m, name)
    map_name = Path(mmap.source).name
    for data, needed in ((static, need_static), (motion, need_motion)):
        where = str(data.source or "markers")
        for m, landmark in needed.items():
            if m not in data.names:
                unused = [n for n in data.names if n not in needed]
                near = difflib.get_close_matches(m, unused, n=1)
                raise UserError(where, f"marker {m!r} (needed for {landmark}) is absent",
                                (f"did you mean {near[0]!r}? " if near else "")
                                + f"check the marker map {map_name} or the marker file")
            if not np.isfinite(data.marker(m)).any():
                raise UserError(where, f"marker {m!r} (needed for {landmark}) has no data in any frame",
                                "every marker the marker map names must be captured")
