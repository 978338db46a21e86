"""Foot contacts and gait events from the vertical ground reaction, and analysis windows.

A contact is detected with hysteresis: it starts when fy rises to ``on_N`` and lasts until fy
falls below ``off_N``, so chatter between the two levels does not split it. Its reported start and
end are the first upward and the last downward crossing of ``on_N`` (linearly interpolated
between samples), so heel-strike and toe-off times depend on one level only (20 N by default).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from gaitfd.errors import UserError


@dataclass(frozen=True)
class ContactInterval:
    """One foot contact: start, end (s). ``open_start``/``open_end``: the contact was already on
    at the first valid sample / still on at the last one, so that end is not a gait event."""

    start: float
    end: float
    open_start: bool = False
    open_end: bool = False

    @property
    def duration(self) -> float:
        return self.end - self.start

    def contains(self, t) -> np.ndarray:
        """Bool mask: start ≤ t ≤ end."""
        t = np.asarray(t, dtype=float)
        return (t >= self.start) & (t <= self.end)


def _crossing(t0: float, t1: float, f0: float, f1: float, level: float) -> float:
    """Time where the line through (t0, f0), (t1, f1) reaches ``level``."""
    if f1 == f0:
        return t1
    return t0 + (level - f0) * (t1 - t0) / (f1 - f0)


def contact_intervals(
    time: np.ndarray,
    fy: np.ndarray,
    on_N: float = 20.0,
    off_N: float = 10.0,
    min_duration_s: float = 0.03,
) -> list[ContactInterval]:
    """Contact intervals of one foot from its vertical force ``fy`` (n,) N at ``time`` (n,) s.

    Hysteresis as in the module notes. NaN samples (no data) break a contact, and a contact next
    to them or to the record's ends is marked open. Closed contacts shorter than
    ``min_duration_s`` are dropped as spikes.
    """
    time = np.asarray(time, dtype=float)
    fy = np.asarray(fy, dtype=float)
    if fy.shape != time.shape:
        raise ValueError(f"fy has shape {fy.shape}, expected {time.shape}")
    if not off_N <= on_N:
        raise ValueError(f"off_N ({off_N}) must not exceed on_N ({on_N})")
    n = len(time)
    finite = np.isfinite(fy)
    above = finite & (np.where(finite, fy, -np.inf) >= on_N)
    breaks = ~finite | (np.where(finite, fy, np.inf) < off_N)
    padded = np.concatenate([[False], above, [False]])
    edges = np.flatnonzero(np.diff(padded.astype(np.int8)))
    runs = [[a, b - 1] for a, b in zip(edges[::2], edges[1::2])]  # first, last index above on_N
    merged: list[list[int]] = []
    for run in runs:
        if merged and not breaks[merged[-1][1] + 1 : run[0]].any():
            merged[-1][1] = run[1]
        else:
            merged.append(run)
    out = []
    for i0, i1 in merged:
        open_start = i0 == 0 or not finite[i0 - 1]
        open_end = i1 == n - 1 or not finite[i1 + 1]
        start = time[i0] if open_start else _crossing(time[i0 - 1], time[i0], fy[i0 - 1], fy[i0], on_N)
        end = time[i1] if open_end else _crossing(time[i1], time[i1 + 1], fy[i1], fy[i1 + 1], on_N)
        if not (open_start or open_end) and end - start < min_duration_s:
            continue
        out.append(ContactInterval(float(start), float(end), bool(open_start), bool(open_end)))
    return out


def contact_mask(intervals, time: np.ndarray) -> np.ndarray:
    """Bool (n,) array: ``time`` inside any of ``intervals``."""
    time = np.asarray(time, dtype=float)
    mask = np.zeros(time.shape, dtype=bool)
    for iv in intervals:
        mask |= iv.contains(time)
    return mask


@dataclass(frozen=True)
class FootEvents:
    """Events of one foot (s, ascending): heel strikes (contact starts) and toe-offs (ends),
    open contact ends excluded; ``intervals`` the contacts they come from."""

    heel_strikes: tuple[float, ...]
    toe_offs: tuple[float, ...]
    intervals: tuple[ContactInterval, ...] = ()

    @classmethod
    def from_intervals(cls, intervals) -> FootEvents:
        intervals = tuple(sorted(intervals, key=lambda iv: iv.start))
        hs = tuple(iv.start for iv in intervals if not iv.open_start)
        to = tuple(iv.end for iv in intervals if not iv.open_end)
        return cls(hs, to, intervals)


@dataclass(frozen=True)
class GaitEvents:
    """Gait events per foot: ``feet = {"r": FootEvents, "l": FootEvents}``."""

    feet: dict[str, FootEvents]

    def __getitem__(self, foot: str) -> FootEvents:
        return self.feet[foot]

    @classmethod
    def from_intervals(cls, intervals: Mapping[str, list[ContactInterval]]) -> GaitEvents:
        return cls({foot: FootEvents.from_intervals(ivs) for foot, ivs in intervals.items()})

    @classmethod
    def from_forces(cls, time, fy: Mapping[str, np.ndarray], on_N: float = 20.0, off_N: float = 10.0) -> GaitEvents:
        """Events from each foot's vertical force (n,) N."""
        return cls.from_intervals({f: contact_intervals(time, v, on_N, off_N) for f, v in fy.items()})


def _in_range(times, a: float, b: float) -> list[float]:
    return [t for t in times if a <= t <= b]


def default_window(
    events: GaitEvents, t_valid_start: float, t_valid_end: float, foot: str = "r"
) -> tuple[float, float]:
    """The first complete gait cycle of ``foot`` (heel strike → its next heel strike, with a
    toe-off between) inside [t_valid_start, t_valid_end] s, where both feet's forces are valid.
    Raises UserError if there is none."""
    fe = events[foot]
    hs = _in_range(fe.heel_strikes, t_valid_start, t_valid_end)
    for h0, h1 in zip(hs, hs[1:]):
        if any(h0 < to < h1 for to in fe.toe_offs):
            return float(h0), float(h1)
    side = {"r": "right", "l": "left"}.get(foot, foot)
    found = ", ".join(f"{t:.3f}" for t in fe.heel_strikes) or "none"
    raise UserError(
        "window",
        f"no complete {side} gait cycle (heel strike to heel strike) with valid forces between "
        f"{t_valid_start:.3f} and {t_valid_end:.3f} s ({side} heel strikes: {found})",
        "set [window] start_s and end_s in the trial file, or use a longer trial",
    )


def longest_window(events: GaitEvents, t_valid_start: float, t_valid_end: float) -> tuple[float, float]:
    """From the first to the last heel strike of either foot inside [t_valid_start, t_valid_end]
    s (several cycles when the trial has them). Raises UserError if fewer than two."""
    hs = sorted(t for fe in events.feet.values() for t in _in_range(fe.heel_strikes, t_valid_start, t_valid_end))
    if len(hs) < 2 or hs[-1] <= hs[0]:
        raise UserError(
            "window",
            f"fewer than two heel strikes with valid forces between {t_valid_start:.3f} and {t_valid_end:.3f} s",
            "set [window] start_s and end_s in the trial file",
        )
    return float(hs[0]), float(hs[-1])


def flight_phases(contacts: dict[str, tuple[ContactInterval, ...]], start: float, end: float,
                  min_s: float = 0.02) -> list[tuple[float, float]]:
    """Stretches of [start, end] (s) at least ``min_s`` long in which no foot's plate is loaded:
    a run's flight phases (a walk always has a foot on the ground)."""
    spans = sorted((max(c.start, start), min(c.end, end)) for cs in contacts.values() for c in cs
                   if c.end > start and c.start < end)
    out, t = [], start
    for a, b in spans:
        if a - t >= min_s:
            out.append((t, a))
        t = max(t, b)
    if end - t >= min_s:
        out.append((t, end))
    return out
