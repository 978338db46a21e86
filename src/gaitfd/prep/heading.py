"""Walking direction: the rotation about the vertical that makes a trial's progression +x.

Labs walk their subjects along any horizontal direction (often the lab's Y axis), and static poses
are often captured facing elsewhere. The readers return data y up; each file then gets its own
heading, found from the subject's pelvis (and feet):

- the subject's right, r(t) = mean of the right-side pelvis markers − mean of the left-side ones
  (horizontal part); the pelvis forward is up × r, its median over the frames;
- for a walk that progresses (the pelvis centre travels ≥ ``min_travel_m``), the direction of that
  travel, when it agrees with the pelvis forward within 60° (a subject walking backwards keeps the
  pelvis forward); on a treadmill or in a static pose the pelvis forward itself;
- a pelvis forward within ``snap_deg`` (10°) of a lab axis is taken as that axis: a treadmill's
  belts and a lab's walkway run along an axis, and the pelvis is a few degrees off it, turning
  with each step (a travel direction is measured well and is kept as it is);
- the feet (toe ahead of heel) only check the sign: a static pose whose feet point against its
  pelvis is reported.

The rotation R (3, 3) maps a vector of the file to gaitfd's frame: new = R @ old, with rows
(forward, up, right), so x is forward, y up, z to the subject's right.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, replace

import numpy as np

from gaitfd.errors import UserError
from gaitfd.io.data import ForceData, MarkerData, turned_wrench

UP = np.array([0.0, 1.0, 0.0])


@dataclass(frozen=True)
class Heading:
    """R (3, 3) file → gaitfd frame; angle_deg the file's forward measured from its +x towards −z
    (a walk along the lab's +Y of a z-up lab reads 90°); source "travel" | "pelvis"."""

    R: np.ndarray
    angle_deg: float
    source: str


def _horizontal_unit(v: np.ndarray) -> np.ndarray | None:
    h = np.array([v[0], 0.0, v[2]])
    n = np.linalg.norm(h)
    return h / n if n > 1e-9 and np.isfinite(n) else None


def find_heading(md: MarkerData, right: Sequence[str], left: Sequence[str], *,
                 feet: Sequence[tuple[str, str]] = (), min_travel_m: float = 0.5,
                 snap_deg: float = 10.0) -> Heading:
    """The heading of one marker file (y up) from its right/left pelvis markers (names; absent
    ones are skipped) and optional (heel, toe) marker pairs for the sign check."""
    where = str(md.source or "markers")
    r, l = md.mean(right), md.mean(left)
    lateral = r - l
    ok = np.all(np.isfinite(lateral), axis=1)
    if not ok.any():
        raise UserError(where, "cannot find the walking direction: no frame with both left and right "
                               f"pelvis markers ({', '.join(right)} / {', '.join(left)})",
                        "check the marker map's hip landmarks")
    fwd_frames = np.c_[lateral[ok, 2], np.zeros(ok.sum()), -lateral[ok, 0]]  # up × lateral
    fwd_frames /= np.linalg.norm(fwd_frames, axis=1, keepdims=True) + 1e-12
    forward = _horizontal_unit(np.median(fwd_frames, axis=0))
    if forward is None:
        raise UserError(where, "cannot find the walking direction: the pelvis markers are not side by side",
                        "check the marker map's left/right hip landmarks")
    source = "pelvis"
    ang = np.arctan2(forward[2], forward[0])
    axis = np.round(ang / (np.pi / 2)) * (np.pi / 2)
    if abs(ang - axis) <= np.radians(snap_deg):
        forward = np.array([np.cos(axis), 0.0, np.sin(axis)])
        source = "pelvis, on the lab axis"
    centre = 0.5 * (r + l)
    valid = np.flatnonzero(ok)
    travel = centre[valid[-1]] - centre[valid[0]]
    t_dir = _horizontal_unit(travel)
    if t_dir is not None and np.hypot(travel[0], travel[2]) >= min_travel_m:
        if t_dir @ forward > 0.5:
            forward, source = t_dir, "travel"
    for heel, toe in feet:
        if heel in md.names and toe in md.names:
            d = np.nanmedian(md.marker(toe) - md.marker(heel), axis=0)
            d = _horizontal_unit(d)
            if d is not None and d @ forward < 0:
                raise UserError(where, f"the feet ({heel} → {toe}) point against the pelvis "
                                       "(right/left pelvis markers swapped?)",
                                "check the marker map's left/right landmarks")
    right_dir = np.cross(forward, UP)
    R = np.vstack([forward, UP, right_dir])
    angle = float(np.degrees(np.arctan2(-forward[2], forward[0])))
    return Heading(R=R, angle_deg=angle, source=source)


def rotate_forces(fd: ForceData, R: np.ndarray) -> ForceData:
    """The same ground reactions (feet and unassigned plates) in the rotated frame."""
    return replace(fd, feet={f: turned_wrench(w, R) for f, w in fd.feet.items()},
                   plates=tuple(turned_wrench(w, R) for w in fd.plates),
                   plate_corners=tuple(c @ R.T for c in fd.plate_corners))
