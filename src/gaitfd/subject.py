"""From a trial to the subject's model and captured motion: preparation (sagittal, overground,
ground at y = 0), gait events and window, the scaled model, planar IK and the smoothed coordinates
z(t) with analytic derivatives."""

from __future__ import annotations

import warnings
from dataclasses import dataclass, field

import numpy as np

from .errors import UserError
from .io.data import MarkerData
from .io.trial import Trial
from .model import ik
from .model.markers import (
    MarkerMap, load_marker_map, missing_segments, motion_landmarks, static_landmarks,
)
from .model.scaling import build_subject_model, foot_landmark_locals
from .model.segments import Model
from .prep.events import default_window
from .prep.prepare import PreparedForces, prepare_forces
from .prep.signal import SplineTrajectory, lowpass
from .prep.treadmill import to_overground

# the coordinates each segment's landmarks drive (fixed at neutral when they are missing)
_SEGMENT_COORD = {
    "trunk": None, "r_thigh": "r_hip", "r_shank": "r_knee", "r_foot": "r_ankle", "l_thigh": "l_hip",
    "l_shank": "l_knee", "l_foot": "l_ankle", "head": "neck", "r_upper_arm": "r_shoulder",
    "r_forearm": "r_elbow", "l_upper_arm": "l_shoulder", "l_forearm": "l_elbow",
}


@dataclass(frozen=True)
class Subject:
    """Everything the later stages need about the subject and the captured motion.

    model: the scaled 12-segment model with calibrated markers; forces: prepared per-foot ground
    reactions; window (start_s, end_s); time (n,) s marker frames; z_ik (n, 14) raw IK; z (n, 14)
    low-pass filtered; motion: spline of the filtered z (value/d1/d2 at any time);
    marker_rmse_m: per IK target (landmarks and markers) RMS residual, m; notes: warnings shown.
    """

    trial: Trial
    model: Model
    mmap: MarkerMap
    forces: PreparedForces
    window: tuple[float, float]
    time: np.ndarray
    z_ik: np.ndarray
    z: np.ndarray
    motion: SplineTrajectory
    marker_rmse_m: dict[str, float]
    fixed_coords: tuple[str, ...] = ()
    notes: tuple[str, ...] = field(default_factory=tuple)

    @property
    def belt_speed_mps(self) -> float:
        return self.forces.belt_speed_mps

    def reference(self, t) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(z, ż, z̈) of the captured motion at times t (s): shapes t.shape + (14,)."""
        return self.motion.value(t), self.motion.d1(t), self.motion.d2(t)


def _overground_xy(traj: dict[str, np.ndarray], time: np.ndarray, v: float, ground_y: float):
    return {k: np.c_[to_overground(time, a[:, 0], v), a[:, 1] - ground_y] for k, a in traj.items()}


def _window(trial: Trial, forces: PreparedForces, markers: MarkerData) -> tuple[float, float]:
    spec = trial.spec
    t_lo = max(forces.valid_start_s, float(markers.time[0]))
    t_hi = min(forces.valid_end_s, float(markers.time[-1]))
    start, end = spec.window_start_s, spec.window_end_s
    if start is None or end is None:
        auto = default_window(forces.events, t_lo, t_hi)
        start = auto[0] if start is None else start
        end = auto[1] if end is None else end
    if not (t_lo - 1e-9 <= start < end <= t_hi + 1e-9):
        raise UserError(f"{spec.path}: window", f"{start:.3f}–{end:.3f} s is not inside the span "
                        f"{t_lo:.3f}–{t_hi:.3f} s where markers and forces exist",
                        "set [window] start_s < end_s inside that span")
    return float(start), float(end)


def prepare_subject(trial: Trial) -> Subject:
    """Build the model and the captured motion of a loaded trial (no output is written)."""
    spec = trial.spec
    notes = []
    mmap = load_marker_map(spec.marker_map_path if spec.marker_map_path else spec.marker_map)
    for seg in missing_segments(mmap):
        msg = f"marker map {spec.marker_map}: segment {seg} has no landmarks; its joint stays neutral"
        warnings.warn(msg)
        notes.append(msg)
    markers = trial.markers
    static = trial.static if trial.static is not None else markers
    speed = "auto" if spec.treadmill_speed_mps is None else spec.treadmill_speed_mps
    forces = prepare_forces(trial.forces, markers, speed)
    window = _window(trial, forces, markers)

    slm = static_landmarks(mmap, static)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # all-NaN frames of missing markers
        mlm = motion_landmarks(mmap, static, markers, slm)
    model, _ = build_subject_model(mmap, static, spec.mass_kg, spec.sex, forces.ground_y_m,
                                   spec.height_m, name=spec.name, motion_lm=mlm)
    t = np.asarray(markers.time, float)
    v, g = forces.belt_speed_mps, forces.ground_y_m
    lxy = _overground_xy(mlm, t, v, g)
    mxy = _overground_xy({n: markers.xyz[:, i, :] for i, n in enumerate(markers.names)}, t, v, g)

    free = np.ones(model.ndof, bool)
    fixed = []
    for seg in missing_segments(mmap):
        c = _SEGMENT_COORD[seg]
        if c is None:
            raise UserError(f"marker map {spec.marker_map}", "the trunk needs r_hip, l_hip and neck landmarks",
                            "add them to the map")
        free[model.coord(c)] = False
        fixed.append(c)
    targets = ik.landmark_targets(model, lxy, foot_local=foot_landmark_locals(slm))
    first = int(np.argmax(np.all(np.isfinite(targets.data), axis=(1, 2))))
    z0 = ik.initial_guess(model, lxy, first)
    z0[~free] = 0.0
    pass1 = ik.solve_ik(model, targets, z0, free)
    model = ik.calibrate_markers(model, pass1.z, mxy, mmap.segment_markers)
    both = ik.concat_targets(targets, ik.marker_targets(model, mxy))
    res = ik.solve_ik(model, both, pass1.z[0], free)
    z_ik = res.z
    z_f = lowpass(z_ik, markers.rate_hz, spec.lowpass_hz, axis=0)
    motion = SplineTrajectory(t, z_f)
    return Subject(trial, model, mmap, forces, window, t, z_ik, z_f, motion,
                   dict(zip(res.names, map(float, res.rmse_m))), tuple(fixed), tuple(notes))
