"""TRC marker files (the Motion Analysis / OpenSim text format) and marker gap filling.

Layout (tab-separated; trailing tabs and blank cells tolerated)::

    PathFileType  4  (X/Y/Z)  file.trc
    DataRate  CameraRate  NumFrames  NumMarkers  Units  ...
    60.00     60.00       151        41          mm     ...
    Frame#  Time  M1 _ _  M2 _ _ ...
                  X1 Y1 Z1 X2 Y2 Z2 ...
    1       0.000 ...

Coordinates are converted to metres from ``Units`` (mm, cm, m) and kept in the file's frame
(OpenSim files: x forward, y up, z right). An empty or NaN cell, or a marker at exactly (0, 0, 0),
is a missing marker.

Time: when the file's ``Time`` column is the ``DataRate`` grid rounded (every time within
5 % of a frame of ``t0 + i / DataRate``, as OpenSim's 3-decimal times are), the exact grid is used so
that differentiation does not see rounding noise; otherwise the file's times are kept.
"""

from __future__ import annotations

import os
import re
import warnings
from collections.abc import Sequence
from pathlib import Path

import numpy as np
from scipy.interpolate import CubicSpline

from gaitfd.errors import UserError
from gaitfd.io.data import MarkerData, marker_labels
from gaitfd.io.sto import read_text_file, regular_time

#: gaps up to this many frames are filled by a cubic spline; longer ones stay NaN.
MAX_GAP_FRAMES = 10

#: metres per unit, for the unit names found in TRC and C3D files (lower case).
LENGTH_UNITS = {
    "mm": 1e-3, "millimeter": 1e-3, "millimeters": 1e-3, "millimetre": 1e-3, "millimetres": 1e-3,
    "cm": 1e-2, "centimeter": 1e-2, "centimeters": 1e-2, "centimetre": 1e-2, "centimetres": 1e-2,
    "m": 1.0, "meter": 1.0, "meters": 1.0, "metre": 1.0, "metres": 1.0,
}

_AXIS_ROW = re.compile(r"^[XYZ]\d+$", re.IGNORECASE)


def length_scale(unit: str, where, key: str = "Units") -> float:
    """Metres per ``unit`` (mm, cm, m ...; a word cut short to 4 or more letters, as a C3D's
    fixed-width strings may store it: "mete", "millim"); a ``UserError`` for anything else."""
    u = unit.strip().lower()
    scale = LENGTH_UNITS.get(u)
    if scale is None and len(u) >= 4:
        scale = next((v for k, v in LENGTH_UNITS.items() if len(k) > 4 and k.startswith(u)), None)
    if scale is None:
        raise UserError(where, f"unknown length unit {key} = {unit!r}", "expected mm, cm or m")
    return scale


def _row_cells(line: str, keep_trailing: bool = False) -> list[str]:
    """Cells of one TRC row: split on tabs (blank cells kept), else on whitespace.

    Trailing blank cells are dropped unless ``keep_trailing`` (data rows: a missing last marker is
    written as trailing tabs, and a row cut short must still look short).
    """
    if "\t" in line:
        cells = [c.strip() for c in line.rstrip("\r\n").split("\t")]
    else:
        cells = line.split()
    while cells and cells[-1] == "" and not keep_trailing:
        cells.pop()
    return cells


def _frame_numbers(rows) -> tuple[int, int] | None:
    """(first, last) Frame# of the data rows when they count up one by one, else None."""
    try:
        first, last = (int(float(_row_cells(rows[k][1])[0])) for k in (0, -1))
    except (ValueError, IndexError):
        return None
    return (first, last) if last - first + 1 == len(rows) else None


def _positive(header: dict[str, str], key: str, path: Path, alt: str | None = None) -> float:
    text = header.get(key) or (header.get(alt) if alt else None)
    if text is None:
        raise UserError(path, f"header has no {key} value", "line 2 names the fields, line 3 holds their values")
    try:
        value = float(text)
    except ValueError:
        raise UserError(path, f"header {key} = {text!r} is not a number") from None
    if not np.isfinite(value) or value <= 0:
        raise UserError(path, f"header {key} = {text!r} must be a positive number")
    return value


def read_trc(path: str | os.PathLike, *, max_gap_frames: int = MAX_GAP_FRAMES) -> MarkerData:
    """Read a TRC file: marker trajectories in metres, gaps ≤ ``max_gap_frames`` filled.

    A marker that is empty in every frame stays NaN (the caller decides whether it is needed).
    """
    path = Path(path)
    lines = read_text_file(path, "TRC marker file").splitlines()
    if not lines[0].strip().lower().startswith("pathfiletype"):
        raise UserError(path, "not a TRC file: the first line does not start with 'PathFileType'",
                        "a .c3d file needs the .c3d extension")
    if len(lines) < 4:
        raise UserError(path, f"only {len(lines)} lines: the TRC header needs at least 4 (truncated?)")
    # header fields by name; runs of tabs or spaces separate them (OpenSim writes double tabs)
    keys, vals = lines[1].split(), lines[2].split()
    header = dict(zip(keys, vals))
    rate = _positive(header, "DataRate", path, alt="CameraRate")
    units = header.get("Units")
    if units is None:
        raise UserError(path, "header has no Units value", "expected mm, cm or m")
    scale = length_scale(units, path)

    name_cells = _row_cells(lines[3])
    if len(name_cells) < 2 or name_cells[0].lower().rstrip("#") != "frame" or name_cells[1].lower() != "time":
        raise UserError(path, "line 4 should start with 'Frame#' and 'Time' followed by the marker names")
    names = [c for c in name_cells[2:] if c]
    if not names:
        raise UserError(path, "no markers: line 4 names none")
    names = marker_labels(names, path)
    if "NumMarkers" in header:
        try:
            n_declared = int(float(header["NumMarkers"]))
        except ValueError:
            raise UserError(path, f"header NumMarkers = {header['NumMarkers']!r} is not a number") from None
        if n_declared != len(names):
            raise UserError(path, f"header says NumMarkers = {n_declared} but line 4 names {len(names)} markers")

    first = 4
    if len(lines) > 4:
        axis_cells = [c for c in _row_cells(lines[4]) if c]
        if axis_cells and _AXIS_ROW.match(axis_cells[0]):
            first = 5
    n_cols = 2 + 3 * len(names)
    rows = [(i + 1, lines[i]) for i in range(first, len(lines)) if lines[i].strip()]
    if not rows:
        raise UserError(path, "no data rows after the header (truncated?)")

    time = np.empty(len(rows))
    xyz = np.empty((len(rows), len(names), 3))
    for r, (lineno, text) in enumerate(rows):
        cells = _row_cells(text, keep_trailing=True)
        if len([c for c in cells if c]) == n_cols and len(cells) > n_cols and any(not c for c in cells[:n_cols]):
            cells = text.split()  # runs of separators, no blank cell: a whitespace-aligned row
        if len(cells) < n_cols:
            raise UserError(path, f"line {lineno}: {len(cells)} columns, the header says {n_cols} "
                                  f"(Frame#, Time and 3 per marker)", "the file looks truncated")
        if any(cells[n_cols:]):
            raise UserError(path, f"line {lineno}: {len(cells)} columns, more than the {n_cols} the header says")
        if r == len(rows) - 1 and r > 0 and len(cells) < len(_row_cells(rows[r - 1][1], keep_trailing=True)):
            # every row ends in a blank cell (trailing tab) except the last: it was cut short
            raise UserError(path, f"line {lineno}: the last row is shorter than the others",
                            "the file looks truncated")
        try:
            time[r] = float(cells[1])
        except ValueError:
            raise UserError(path, f"line {lineno}: Time {cells[1]!r} is not a number") from None
        vals = [c if c else "nan" for c in cells[2:n_cols]]
        try:
            xyz[r] = np.array(vals, dtype=float).reshape(len(names), 3)
        except ValueError:
            for j, c in enumerate(vals):
                try:
                    float(c)
                except ValueError:
                    raise UserError(path, f"line {lineno}: marker {names[j // 3]} {'XYZ'[j % 3]} = {c!r} "
                                          "is not a number") from None
            raise  # pragma: no cover

    if "NumFrames" in header:
        try:
            n_frames = int(float(header["NumFrames"]))
        except ValueError:
            n_frames = None
        if n_frames is not None and len(rows) < n_frames:
            frames = _frame_numbers(rows)
            if frames is None or frames[0] <= 1:
                raise UserError(path, f"header says NumFrames = {n_frames} but the file has {len(rows)} "
                                      "data rows", "the file looks truncated")
            # a stretch cut out of a longer record, its header left as it was (OpenSim reads it)
            warnings.warn(f"{path}: header says NumFrames = {n_frames} but the file holds frames "
                          f"{frames[0]}–{frames[1]} ({len(rows)} rows, every one complete): reading those")
        if n_frames is not None and len(rows) > n_frames:
            warnings.warn(f"{path}: header says NumFrames = {n_frames} but the file has {len(rows)} "
                          "data rows; reading all of them", stacklevel=2)

    if not np.all(np.isfinite(time)):
        bad = int(np.flatnonzero(~np.isfinite(time))[0])
        raise UserError(path, f"line {rows[bad][0]}: Time is not a finite number")
    step = np.diff(time)
    if np.any(step <= 0):
        k = int(np.flatnonzero(step <= 0)[0])
        raise UserError(path, f"time is not increasing: line {rows[k + 1][0]} has t = {time[k + 1]:g} s "
                              f"after t = {time[k]:g} s")
    if np.isinf(xyz).any():
        r = int(np.argwhere(np.isinf(xyz))[0][0])
        raise UserError(path, f"line {rows[r][0]}: infinite coordinate")

    time, file_rate = regular_time(time, rate)
    if abs(file_rate - rate) > 0.01 * rate:
        warnings.warn(f"{path}: DataRate = {rate:g} Hz but the Time column steps at "
                      f"{file_rate:g} Hz; using the Time column", stacklevel=2)
        rate = file_rate
    frames = np.arange(1, time.size + 1)
    filled: list = []
    xyz = fill_marker_gaps(time, names, xyz * scale, where=path, frames=frames,
                           max_gap_frames=max_gap_frames, report=filled)
    return MarkerData(time=time, names=tuple(names), xyz=xyz, rate_hz=float(rate), source=path,
                      filled=tuple(filled))


def true_runs(mask: np.ndarray) -> list[tuple[int, int]]:
    """(start, stop) index pairs (stop exclusive) of the True runs in a 1-D bool array."""
    padded = np.concatenate([[False], np.asarray(mask, bool), [False]])
    edges = np.flatnonzero(np.diff(padded.astype(np.int8)))
    return list(zip(edges[::2].tolist(), edges[1::2].tolist()))


def fill_marker_gaps(time: np.ndarray, names: Sequence[str], xyz: np.ndarray, *, where,
                     frames: np.ndarray | None = None,
                     max_gap_frames: int = MAX_GAP_FRAMES, report: list | None = None) -> np.ndarray:
    """Fill short marker gaps by a cubic spline over time; returns a new (n, nm, 3) array.

    A frame is missing for a marker when any of its coordinates is NaN, or all three are exactly 0
    (how some writers store a gap). Gaps of at most
    ``max_gap_frames`` frames are filled (edge gaps are extrapolated) with one ``warnings.warn``
    per marker naming the frames; longer gaps stay NaN (only the markers a marker map uses
    matter: :mod:`gaitfd.model.markers` fills them from their cluster or names them). A marker
    missing in every frame is left NaN. ``frames`` are the frame numbers shown in
    messages (default 1, 2, ...). With ``report`` (a list) the messages are appended to it as
    (marker, message) instead of warned (the readers: only the markers a map uses are worth a word).
    """
    xyz = np.array(xyz, dtype=float, copy=True)
    xyz[np.all(xyz == 0.0, axis=-1)] = np.nan
    frames = np.arange(1, time.size + 1) if frames is None else np.asarray(frames)
    for j, name in enumerate(names):
        missing = np.isnan(xyz[:, j, :]).any(axis=1)
        if not missing.any():
            continue
        if missing.all():
            xyz[:, j, :] = np.nan
            continue
        xyz[missing, j, :] = np.nan  # a frame with any coordinate missing is missing
        gaps = [(a, b) for a, b in true_runs(missing) if b - a <= max_gap_frames]
        if not gaps:
            continue
        valid = ~missing
        fill = np.zeros_like(missing)
        for a, b in gaps:
            fill[a:b] = True
        if valid.sum() == 1:
            xyz[fill, j, :] = xyz[valid, j, :][0]
        else:
            spline = CubicSpline(time[valid], xyz[valid, j, :], axis=0, extrapolate=True)
            xyz[fill, j, :] = spline(time[fill])
        spans = ", ".join(f"{frames[a]}" if b - a == 1 else f"{frames[a]}–{frames[b - 1]}" for a, b in gaps)
        edge = " (edge gaps extrapolated)" if gaps[0][0] == 0 or gaps[-1][1] == time.size else ""
        msg = (f"{where}: marker {name!r}: filled {int(fill.sum())} missing frame(s) "
               f"by cubic spline, frames {spans}{edge}")
        if report is None:
            warnings.warn(msg, stacklevel=3)
        else:
            report.append((name, msg))
    return xyz
