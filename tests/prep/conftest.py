"""Fixtures for the prep tests: a synthetic treadmill trial with known answers, and the shipped
subject01 trial (skipped when the package does not ship it yet)."""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest

from gaitfd.io.data import FootWrench, ForceData, MarkerData

SUBJECT01_DIR = Path(
    os.environ.get("GAITFD_SUBJECT01_DIR", Path(__file__).parents[2] / "src" / "gaitfd" / "data" / "subject01_walk")
)


def half_sine_force(t, stances, peak_N=800.0):
    """Vertical force (n,) N: a half sine of height ``peak_N`` over each (a, b) stance."""
    fy = np.zeros_like(t)
    for a, b in stances:
        s = (t > a) & (t < b)
        fy[s] = peak_N * np.sin(np.pi * (t[s] - a) / (b - a))
    return fy


def half_sine_crossings(a, b, level, peak_N=800.0):
    """Times where the half sine over (a, b) crosses ``level``: rise, fall (s)."""
    d = (b - a) / np.pi * np.arcsin(level / peak_N)
    return a + d, b - d


def foot_x(t, stances, speed, x_start=0.3, step=1.4, roll=0.15):
    """Treadmill-frame x (m) of a foot marker: moves back at ``speed`` in stance (plus a roll bump
    in the first and last ``roll`` fraction of each stance), swings forward in between."""
    x = np.full_like(t, np.nan)
    for k, (a, b) in enumerate(stances):
        s = (t >= a) & (t <= b)
        u = (t[s] - a) / (b - a)
        bump = 0.02 * np.where(u < roll, (roll - u) / roll, 0) ** 2 + 0.03 * np.where(u > 1 - roll, (u - 1 + roll) / roll, 0) ** 2
        x[s] = x_start + k * step - speed * t[s] + bump
    ok = np.isfinite(x)
    x[~ok] = np.interp(t[~ok], t[ok], x[ok])  # swing: straight back to the next foothold
    return x


@dataclass
class Synthetic:
    markers: MarkerData
    forces: ForceData
    speed: float
    stances: dict
    ground_y: float = -0.0075


@pytest.fixture
def synthetic():
    """Two feet, 600 Hz forces and 60 Hz markers, belt speed 1.3 m/s; swing fy noise < 5 N."""
    speed = 1.3
    stances = {"r": [(-0.4, 0.3), (0.9, 1.6), (2.2, 2.9)], "l": [(0.25, 0.95), (1.55, 2.25)]}
    rng = np.random.default_rng(0)
    tf = np.arange(0, 2.5 + 1e-9, 1 / 600)
    tm = np.arange(0, 2.5 + 1e-9, 1 / 60)
    feet, names, xyz = {}, [], []
    for foot, st in stances.items():
        fy = half_sine_force(tf, st)
        swing = fy == 0
        fy[swing] = rng.uniform(0, 5, swing.sum())
        fx = 0.2 * fy * np.cos(np.pi * tf)
        heel = foot_x(tf, st, speed)
        px = heel + 0.1
        force = np.column_stack([fx, fy, np.zeros_like(tf)])
        point = np.column_stack([px, np.full_like(tf, -0.0075), np.zeros_like(tf)])
        torque = np.column_stack([np.zeros_like(tf), np.zeros_like(tf), 0.01 * fy])
        feet[foot] = FootWrench(force, point, torque)
        side = foot.upper()
        for name, dx, y in (("Heel", 0.0, 0.05), ("Midfoot.Sup", 0.12, 0.08)):
            x = foot_x(tm, st, speed) + dx
            names.append(f"{side}.{name}")
            xyz.append(np.column_stack([x, np.full_like(tm, y), np.full_like(tm, 0.1 if foot == "r" else -0.1)]))
    markers = MarkerData(tm, tuple(names), np.stack(xyz, axis=1), 60.0)
    forces = ForceData(tf, feet, 600.0)
    return Synthetic(markers, forces, speed, stances)


def _read_table(path: Path, skip_to: str, names_row_offset: int):
    lines = path.read_text().splitlines()
    start = next(i for i, line in enumerate(lines) if line.strip().startswith(skip_to))
    return lines[start + names_row_offset], lines[start + names_row_offset + 1 :]


@pytest.fixture(scope="session")
def subject01():
    """(MarkerData, ForceData) of the shipped subject01 walk, parsed here with numpy so that these
    tests depend on the files only, not on the readers."""
    trc, mot = SUBJECT01_DIR / "subject01_walk.trc", SUBJECT01_DIR / "subject01_walk_grf.mot"
    if not (trc.is_file() and mot.is_file()):
        pytest.skip(f"the shipped subject01 trial is not in {SUBJECT01_DIR} yet")
    lines = trc.read_text().splitlines()
    names = [n for n in lines[3].split("\t")[2:] if n.strip()]
    rows = np.array([[float(v) for v in line.split("\t")[: 2 + 3 * len(names)]] for line in lines[5:] if line.strip()])
    markers = MarkerData(rows[:, 1], tuple(names), rows[:, 2:].reshape(len(rows), len(names), 3) / 1000.0, 60.0, trc)
    header, body = _read_table(mot, "endheader", 1)
    cols = header.split()
    data = np.loadtxt(body)
    c = {n: data[:, i] for i, n in enumerate(cols)}

    def wrench(prefix):
        get = lambda kind: np.column_stack([c[f"{prefix}ground_{kind}{ax}"] for ax in "xyz"])
        return FootWrench(get("force_v"), get("force_p"), get("torque_"))

    # subject01_walk_grf.xml: ground_force_* act on calcn_r, 1_ground_force_* on calcn_l
    forces = ForceData(c["time"], {"r": wrench(""), "l": wrench("1_")}, 600.0, mot)
    return markers, forces
