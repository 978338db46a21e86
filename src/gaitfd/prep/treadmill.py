"""Treadmill belt speed and the Galilean change to an overground frame.

Sign convention: a belt speed v > 0 (m/s) means the belt surface moves backwards (−x) under a
subject who walks forwards (+x). The overground frame moves with the belt surface, so in it the
stance foot stands still and x_overground = x + v·(t − t0).
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from gaitfd.errors import UserError
from gaitfd.io.trc import true_runs


def estimate_belt_speed(
    time: np.ndarray,
    foot_marker_x: Mapping[str, np.ndarray],
    contact_mask: Mapping[str, np.ndarray],
    mid_fraction: float = 0.5,
) -> float:
    """Belt speed (m/s, > 0 for a belt moving backwards) from stance-foot markers.

    ``time`` (n,) s; ``foot_marker_x[foot]`` (n,) or (n, m) x of that foot's markers (m);
    ``contact_mask[foot]`` (n,) True while the foot is in contact. The speed is the median of
    −dx/dt (``np.gradient``) over the central ``mid_fraction`` of every stance phase, all markers
    and feet pooled: heel strike and push-off, where the foot rolls, are left out. Stances cut by
    the record's start or end are used only when no complete stance exists. NaN samples are
    ignored. ≈ 0 for overground walking.
    """
    time = np.asarray(time, dtype=float)
    if not 0.0 < mid_fraction <= 1.0:
        raise ValueError(f"mid_fraction must be in (0, 1], got {mid_fraction}")
    closed, cut = [], []
    for foot, x in foot_marker_x.items():
        if foot not in contact_mask:
            raise ValueError(f"no contact mask for foot {foot!r}")
        x = np.asarray(x, dtype=float).reshape(len(time), -1)
        mask = np.asarray(contact_mask[foot], dtype=bool)
        if mask.shape != time.shape:
            raise ValueError(f"contact_mask[{foot!r}] has shape {mask.shape}, expected {time.shape}")
        v = -np.gradient(x, time, axis=0)
        for i0, i1 in true_runs(mask):
            length = i1 - i0
            drop = int(round(length * (1.0 - mid_fraction) / 2.0))
            a, b = i0 + drop, i1 - drop
            if b <= a:
                continue
            (cut if i0 == 0 or i1 == len(time) else closed).append(v[a:b].ravel())
    samples = np.concatenate(closed or cut or [np.empty(0)])
    samples = samples[np.isfinite(samples)]
    if samples.size == 0:
        raise UserError(
            "treadmill.speed_mps",
            "cannot estimate the belt speed: no stance samples of the foot markers",
            'set [treadmill] speed_mps to a number (0 for overground) instead of "auto"',
        )
    return float(np.median(samples))


def travel_speed(time: np.ndarray, centre: np.ndarray, over_s: float = 1.0) -> float:
    """The median horizontal travel of ``centre`` (n, 3) m (the pelvis, y up) over ``over_s`` s (at
    most half the record), per second (m/s): its sway averages out, ≈ 0 on a treadmill (the shipped
    walk: 0.04), the walking speed overground, round a circuit too."""
    time = np.asarray(time, dtype=float)
    if time.size < 3:
        return 0.0
    rate = (time.size - 1) / (time[-1] - time[0])
    k = max(1, int(round(min(over_s, 0.5 * (time[-1] - time[0])) * rate)))
    xz = np.asarray(centre, dtype=float)[:, [0, 2]]
    step = np.linalg.norm(xz[k:] - xz[:-k], axis=1) / (time[k:] - time[:-k])
    step = step[np.isfinite(step)]
    return float(np.median(step)) if step.size else 0.0


def to_overground(time: np.ndarray, x: np.ndarray, speed_mps: float, t0: float = 0.0) -> np.ndarray:
    """Overground x (m): x + v·(t − t0). ``x`` is (n,) or (n, ...) with time along axis 0."""
    time = np.asarray(time, dtype=float)
    x = np.asarray(x, dtype=float)
    shift = float(speed_mps) * (time - float(t0))
    return x + shift.reshape((-1,) + (1,) * (x.ndim - 1))
