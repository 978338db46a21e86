"""The stretch of a marker record that IK can use: the longest run of frames in which every marker
a marker map needs is captured (markers leave the volume at a walk's ends; a gap too long to fill
inside the record leaves its longer side)."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np

from gaitfd.errors import UserError
from gaitfd.io.data import MarkerData
from gaitfd.io.trc import true_runs
from gaitfd.model.markers import MarkerMap


def _complete_runs(mmap: MarkerMap, markers: MarkerData) -> tuple[list[int], list[tuple[int, int]]]:
    """The indices of the markers the map uses, and the (start, stop) frame runs in which every one
    of them is captured."""
    used = [markers.index(m) for m in sorted(mmap.required_markers()) if m in markers.names]
    return used, true_runs(np.all(np.isfinite(markers.xyz[:, used, :]), axis=(1, 2)))


def _longest(runs: list[tuple[int, int]]) -> tuple[int, int]:
    return max(runs, key=lambda r: r[1] - r[0])


def complete_span(mmap: MarkerMap, markers: MarkerData) -> tuple[float, float] | None:
    """(first, last) time s of the longest stretch in which every marker the map uses is captured
    (None if never)."""
    runs = _complete_runs(mmap, markers)[1]
    if not runs:
        return None
    a, b = _longest(runs)
    return float(markers.time[a]), float(markers.time[b - 1])


def used_span(mmap: MarkerMap, markers: MarkerData, notes: list[str]):
    """The markers cropped to the longest stretch of frames in which every marker the map uses is
    captured (markers often leave the volume at a walk's ends; a gap too long to fill inside the
    record leaves the longer side), with a note when that is not the whole record."""
    where = str(markers.source or "markers")
    used, runs = _complete_runs(mmap, markers)
    if not runs:
        raise UserError(where, "no frame in which every marker the marker map uses is captured",
                        "check the marker map against the marker file")
    a, b = _longest(runs)
    n = markers.time.size
    if len(runs) > 1:
        gaps = []
        for j in used:
            miss = np.flatnonzero(~np.isfinite(markers.xyz[runs[0][0]:runs[-1][1], j, :]).all(axis=1)) + runs[0][0]
            if miss.size:
                gaps.append(f"{markers.names[j]} ({miss.size} frames in "
                            f"{markers.time[miss[0]]:.3f}–{markers.time[miss[-1]]:.3f} s)")
        notes.append(f"{Path(where).name}: markers the map uses have gaps too long to fill: {', '.join(gaps)}; "
                     f"using the longest stretch with all of them, t = {markers.time[a]:.3f}–"
                     f"{markers.time[b - 1]:.3f} s")
    elif b - a < n:
        notes.append(f"{Path(where).name}: markers the map uses are missing at the record's ends; using "
                     f"t = {markers.time[a]:.3f}–{markers.time[b - 1]:.3f} s")
    if b - a < n:
        markers = replace(markers, time=markers.time[a:b].copy(), xyz=markers.xyz[a:b].copy())
    return markers, (float(markers.time[0]), float(markers.time[-1]))
