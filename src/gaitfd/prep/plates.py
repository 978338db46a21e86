"""Force plates to feet: each plate *contact* goes to the foot standing on it.

A contact is a run of a plate's vertical force above ``on_N`` (hysteresis, as the gait events).
It goes to the foot whose mid-foot point (mean of its ankle, heel and toe landmarks) is nearest,
horizontally, to the plate's centre of pressure over the contact's first ``EARLY_S`` (the foot
that landed on it: a child's short steps can bring the other foot onto the same plate before
the first one leaves); the CoP is read only while the plate is loaded (on an unloaded plate it
is meaningless). A foot may land on several plates and a
plate may carry either foot in turn. A contact during which no foot point (ankle, heel, toe) comes
within ``OVER_M`` of the plate's outline is no foot's (an unzeroed or drifting plate, something
else standing on it): it is left out (``foot`` "none"), with a note, rather than given to the
nearest foot half a metre away. When, during a contact, the *other* foot also stands on the
plate (its heel or toe inside the plate's outline and down on the ground), the plate's force can
no longer be split: from then to the contact's end both feet's forces are unknown (NaN), which
ends the usable window there.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from gaitfd.io.c3d_plates import combine_wrenches
from gaitfd.io.data import FootWrench, ForceData
from gaitfd.io.trc import true_runs
from gaitfd.prep.events import contact_intervals

FEET = ("r", "l")
EARLY_S = 0.1   # s: the start of a contact, whose centre of pressure says which foot landed
OVER_M = 0.05   # m: a foot point this near the plate's outline may stand on it


@dataclass(frozen=True)
class PlateContact:
    """One plate contact: plate (0-based), start_s / end_s, the foot it went to ("none": no foot
    over the plate, left out; the distances then to the nearer and the farther foot), the mean CoP
    distance to that foot's mid-foot point and to the other foot over the contact's first
    ``EARLY_S`` (m), and shared_from_s: when the
    other foot stepped onto the plate too (None if never)."""

    plate: int
    start_s: float
    end_s: float
    foot: str
    distance_m: float
    other_distance_m: float
    shared_from_s: float | None = None

    def as_dict(self) -> dict:
        return {"plate": self.plate, "start_s": round(self.start_s, 4), "end_s": round(self.end_s, 4),
                "foot": self.foot, "distance_m": round(self.distance_m, 4),
                "other_foot_distance_m": round(self.other_distance_m, 4),
                "shared_from_s": None if self.shared_from_s is None else round(self.shared_from_s, 4)}


def _inside(points: np.ndarray, corners: np.ndarray, margin: float = 0.0) -> np.ndarray:
    """(n,) bool: the horizontal (x, z) of points (n, 3) inside the plate's outline (4, 3)."""
    lo = corners[:, [0, 2]].min(axis=0) - margin
    hi = corners[:, [0, 2]].max(axis=0) + margin
    p = points[:, [0, 2]]
    return np.all((p >= lo) & (p <= hi), axis=1) & np.all(np.isfinite(p), axis=1)


def _down(time: np.ndarray, p: np.ndarray, above_m: float = 0.03, slow_mps: float = 1.0) -> np.ndarray:
    """(n,) bool: a foot point (n, 3) near its lowest height over the trial and moving slowly
    horizontally (on the ground, not a swing foot passing low)."""
    y = p[:, 1]
    finite = np.isfinite(y)
    if finite.sum() < 3:
        return np.zeros(y.shape, bool)
    low = np.percentile(y[finite], 5)
    speed = np.full(y.shape, np.inf)
    speed[finite] = np.hypot(*np.gradient(p[finite][:, [0, 2]], time[finite], axis=0).T)
    return finite & (np.where(finite, y, np.inf) < low + above_m) & (speed < slow_mps)


def assign_plates(forces: ForceData, time_m: np.ndarray, foot_points: dict[str, dict[str, np.ndarray]],
                  on_N: float = 20.0, off_N: float = 10.0, shrink_m: float = 0.02,
                  min_shared_s: float = 0.03) -> tuple[ForceData, list[PlateContact]]:
    """Per-foot wrenches from unassigned plates.

    ``time_m`` (nm,) s marker times; ``foot_points[foot]`` landmark name ("ankle", "heel", "toe")
    → (nm, 3) m trajectories in the same frame as the plates. Returns the forces with ``feet``
    set (zero where no plate carries the foot, NaN where a plate carries both) and the contacts.
    The other foot counts as on the plate when its heel or toe is down at least ``shrink_m`` inside
    the plate's outline for ``min_shared_s`` while no other plate carries it (markers sit behind
    and above the sole, so a foot landing next to a plate can reach over its edge).
    """
    time = np.asarray(forces.time, float)
    mid = {f: np.nanmean(np.stack(list(pts.values())), axis=0) for f, pts in foot_points.items()}
    on_plate_pts = {f: [p for k, p in pts.items() if k in ("heel", "toe")] for f, pts in foot_points.items()}
    masks = {f: [np.zeros(time.size, bool) for _ in forces.plates] for f in FEET}
    unknown = np.zeros(time.size, bool)
    found = []  # (plate, interval, foot, distances, frames)
    strays = []  # contacts with no foot over the plate
    for k, plate in enumerate(forces.plates):
        fy = plate.force[:, 1]
        for iv in contact_intervals(time, np.nan_to_num(fy, nan=0.0), on_N, off_N):
            sel = (time >= iv.start) & (time <= iv.end) & (fy >= on_N)
            if not sel.any():
                continue
            cop = np.c_[[np.interp(time_m, time[sel], plate.point[sel, j]) for j in range(3)]].T
            frames = (time_m >= iv.start) & (time_m <= iv.end)
            if not frames.any():  # a contact between two marker frames
                frames[np.argmin(np.abs(time_m - 0.5 * (iv.start + iv.end)))] = True
            early = frames & (time_m <= iv.start + EARLY_S)
            early = early if early.any() else frames
            dist = {}
            for f in FEET:
                d = np.hypot(*(cop[early] - mid[f][early])[:, [0, 2]].T)
                dist[f] = float(np.nanmean(d)) if np.isfinite(d).any() else np.inf
            corners = forces.plate_corners[k] if k < len(forces.plate_corners) else None
            if corners is not None and np.ptp(corners[:, [0, 2]], axis=0).min() > 0.1 and not any(
                    _inside(pt[frames], corners, margin=OVER_M).any() for pts in foot_points.values()
                    for pt in pts.values()):
                strays.append(PlateContact(k, iv.start, iv.end, "none", min(dist.values()), max(dist.values())))
                continue
            found.append((k, iv, min(FEET, key=lambda f: dist[f]), dist, frames))
    contacts: list[PlateContact] = strays
    for k, iv, foot, dist, frames in found:
        other = "l" if foot == "r" else "r"
        elsewhere = np.zeros(time_m.size, bool)  # the other foot carried by another plate
        for k2, iv2, foot2, _, _ in found:
            if k2 != k and foot2 == other:
                elsewhere |= (time_m >= iv2.start - 0.05) & (time_m <= iv2.end + 0.05)
        both = np.zeros(time_m.size, bool)
        for p in on_plate_pts[other]:
            both |= _inside(p, forces.plate_corners[k], margin=-shrink_m) & _down(time_m, p)
        both &= frames & ~elsewhere
        shared = None
        for a, b in true_runs(both):
            if time_m[b - 1] - time_m[a] >= min_shared_s:
                shared = float(time_m[a])
                break
        span = (time >= iv.start - 0.02) & (time <= iv.end + 0.02)
        masks[foot][k] |= span
        if shared is not None:
            unknown |= span & (time >= shared)
        contacts.append(PlateContact(k, iv.start, iv.end, foot, dist[foot], dist[other], shared))
    feet = {}
    for f in FEET:
        parts = []
        for k, (plate, corners) in enumerate(zip(forces.plates, forces.plate_corners)):
            m = masks[f][k]
            if not m.any():
                continue
            centre = corners.mean(axis=0)
            force = np.where(m[:, None], plate.force, 0.0)
            torque = np.where(m[:, None], plate.torque, 0.0)
            point = np.where(m[:, None], plate.point, centre)
            parts.append((force, point, torque, centre))
        if parts:
            w = combine_wrenches(parts, off_N)
        else:
            centre = np.mean([c.mean(axis=0) for c in forces.plate_corners], axis=0)
            z = np.zeros((time.size, 3))
            w = FootWrench(force=z, point=np.tile(centre, (time.size, 1)), torque=z.copy())
        if unknown.any():
            w = FootWrench(force=np.where(unknown[:, None], np.nan, w.force), point=w.point,
                           torque=np.where(unknown[:, None], np.nan, w.torque))
        feet[f] = w
    contacts.sort(key=lambda c: c.start_s)
    return replace(forces, feet=feet), contacts
