"""Trial preparation: sagittal projection, treadmill → overground, gait events and windows,
filtering and spline trajectories."""

from gaitfd.prep.events import (
    ContactInterval,
    FootEvents,
    GaitEvents,
    contact_intervals,
    contact_mask,
    default_window,
    longest_window,
)
from gaitfd.prep.prepare import (
    DEFAULT_FOOT_MARKERS,
    PreparedForces,
    prepare_forces,
    prepare_markers,
    resample,
    valid_range,
)
from gaitfd.prep.sagittal import WRENCH_COLUMNS, ground_level, project_markers, sagittal_wrench
from gaitfd.prep.signal import SplineTrajectory, lowpass
from gaitfd.prep.treadmill import estimate_belt_speed, to_overground

__all__ = [
    "ContactInterval", "FootEvents", "GaitEvents", "contact_intervals", "contact_mask",
    "default_window", "longest_window", "DEFAULT_FOOT_MARKERS", "PreparedForces", "prepare_forces",
    "prepare_markers", "resample", "valid_range", "WRENCH_COLUMNS", "ground_level",
    "project_markers", "sagittal_wrench", "SplineTrajectory", "lowpass", "estimate_belt_speed",
    "to_overground",
]
