"""A static pose taken from the walk itself, for trials captured without a static trial.

The static pose places the landmarks relative to their marker clusters and gives the feet (foot
flat, sole on the ground). A walk holds such a pose for each foot at mid-stance: the frame where
its heel and toe markers are both nearest their lowest heights, among the frames whose pelvis faces
the walking direction. The pose uses, for the markers of the left foot's landmarks, the left
foot's frame, and for every other marker the right foot's.
"""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np

from gaitfd.errors import UserError
from gaitfd.io.data import MarkerData


FACING_COS = np.cos(np.deg2rad(45.0))   # a frame's pelvis faces the walk's +x within 45°


def facing_forward(md: MarkerData, right: Iterable[str], left: Iterable[str]) -> np.ndarray:
    """(n,) bool: the frames whose pelvis (its right markers less its left ones, x forward, y up,
    z right) faces +x within 45° in the horizontal plane; all frames when none does."""
    lat = md.mean(right) - md.mean(left)
    with np.errstate(invalid="ignore"):
        ok = lat[:, 2] > FACING_COS * np.hypot(lat[:, 0], lat[:, 2])    # facing = y × lat = (lat_z, 0, −lat_x)
    return ok if ok.any() else np.ones(len(ok), bool)


def foot_flat_frame(md: MarkerData, heel: Iterable[str], toe: Iterable[str], usable: np.ndarray | None = None,
                    ground_y: float | None = None) -> int:
    """Index of the frame where the mean heel and mean toe markers are together lowest
    (each measured from its own 5th-percentile height), among the ``usable`` frames (all) where
    neither is below ``ground_y`` (m; the plates' surface): a foot standing lower than the plates
    (a walkway's lower floor at the record's start) does not stand on the model's ground. Where
    every frame is below it, all usable frames count."""
    def height(names):
        if not any(n in md.names for n in names):
            raise UserError(str(md.source or "markers"), f"no foot marker among {sorted(names)}",
                            "the marker map's heel and toe landmarks must be captured")
        return md.mean(names)[:, 1]

    h, t = height(list(heel)), height(list(toe))
    ok = np.isfinite(h) & np.isfinite(t) & (True if usable is None else usable)
    if not ok.any():
        raise UserError(str(md.source or "markers"), "no frame with both heel and toe markers")
    if ground_y is not None:
        on_ground = ok & (h >= ground_y) & (t >= ground_y)
        ok = on_ground if on_ground.any() else ok
    score = np.where(ok, (h - np.nanpercentile(h, 5)) + (t - np.nanpercentile(t, 5)), np.inf)
    return int(np.argmin(score))


def static_from_motion(md: MarkerData, feet: dict[str, tuple[list[str], list[str]]],
                       left_markers: Iterable[str],
                       usable: np.ndarray | None = None,
                       ground_y: float | None = None) -> tuple[MarkerData, dict[str, float]]:
    """A one-frame static pose from the walk ``md``. ``feet[foot]`` = (heel markers, toe markers);
    ``left_markers``: the markers taken from the left foot-flat frame; ``usable`` (n,) bool: the
    frames to choose from (``facing_forward``: a walk that turns, around a circuit, has foot-flat
    frames facing back); ``ground_y`` (m) the plates' surface (:func:`foot_flat_frame`). Returns
    the pose and the frame times used per foot (s)."""
    if not feet:
        raise UserError(str(md.source or "markers"), "no static trial, and the marker map has no heel and "
                        "toe landmarks to find a foot-flat pose in the walk",
                        "give [markers] static = ..., or add heel/toe landmarks to the map")
    frames = {f: foot_flat_frame(md, *feet[f], usable, ground_y) for f in feet}
    right = frames.get("r", next(iter(frames.values())))
    left = frames.get("l", right)
    xyz = md.xyz[right].copy()
    lefts = set(left_markers)
    for j, name in enumerate(md.names):
        if name in lefts:
            xyz[j] = md.xyz[left, j]
    pose = MarkerData(time=np.zeros(1), names=md.names, xyz=xyz[None], rate_hz=md.rate_hz, source=md.source)
    return pose, {f: float(md.time[i]) for f, i in frames.items()}
