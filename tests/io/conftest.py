"""Helpers for the io tests: write small TRC files with known content."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest


def trc_text(time, names, xyz, *, units="mm", rate=None, num_frames=None, trailing_tab=True) -> str:
    """TRC text for (n,) time s and (n, nm, 3) coordinates in ``units``; NaN -> empty cell."""
    time = np.asarray(time, dtype=float)
    n, nm = len(time), len(names)
    rate = rate if rate is not None else 1.0 / float(np.median(np.diff(time)))
    tail = "\t" if trailing_tab else ""
    lines = [
        "PathFileType\t4\t(X/Y/Z)\ttest.trc",
        "DataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\tOrigDataRate\tOrigDataStartFrame\tOrigNumFrames",
        f"{rate:.2f}\t{rate:.2f}\t{num_frames if num_frames is not None else n}\t{nm}\t{units}\t{rate:.2f}\t1\t{n}",
        "Frame#\tTime\t" + "\t".join(f"{m}\t\t" for m in names),
        "\t\t" + "\t".join(f"X{i + 1}\tY{i + 1}\tZ{i + 1}" for i in range(nm)),
        "",
    ]
    for i in range(n):
        cells = ["" if np.isnan(v) else f"{v:.6f}" for v in np.asarray(xyz[i]).reshape(-1)]
        lines.append(f"{i + 1}\t{time[i]:.6f}\t" + "\t".join(cells) + tail)
    return "\n".join(lines) + "\n"


def smooth_markers(n=60, nm=3, rate=60.0):
    """(time, names, xyz in m): smooth known trajectories (sines), for gap tests."""
    t = np.arange(n) / rate
    names = [f"M{j + 1}" for j in range(nm)]
    xyz = np.empty((n, nm, 3))
    for j in range(nm):
        xyz[:, j, 0] = 0.5 + 0.2 * np.sin(2 * np.pi * 0.8 * t + j)
        xyz[:, j, 1] = 1.0 + 0.05 * np.cos(2 * np.pi * 1.1 * t + j)
        xyz[:, j, 2] = 0.1 * j + 0.02 * t
    return t, names, xyz


@pytest.fixture
def write_trc(tmp_path: Path):
    """write_trc(name, time, names, xyz_in_units, **trc_text kwargs) -> path."""

    def write(name, time, names, xyz, **kw) -> Path:
        path = tmp_path / name
        path.write_text(trc_text(time, names, xyz, **kw))
        return path

    return write


@pytest.fixture
def smooth():
    """(time, names, xyz) of 3 smooth markers over 60 frames at 60 Hz, in m."""
    return smooth_markers()
