"""From a trial to the subject's model and captured motion: preparation (sagittal, overground,
ground at y = 0), gait events and window, the scaled model, planar IK and the smoothed coordinates
z(t) with analytic derivatives."""

from __future__ import annotations

import difflib
import warnings
from dataclasses import dataclass, field
from pathlib import Path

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
        try:
            auto = default_window(forces.events, t_lo, t_hi)
        except UserError as e:  # name the trial file, as every other window message does
            raise UserError(f"{spec.path}: window", e.what, e.hint) from None
        start = auto[0] if start is None else start
        end = auto[1] if end is None else end
    if not (t_lo - 1e-9 <= start < end <= t_hi + 1e-9):
        src = trial.forces.source.name if trial.forces.source is not None else "the force file"
        raise UserError(f"{spec.path}: window", f"{start:.3f}–{end:.3f} s is not inside the span "
                        f"{t_lo:.3f}–{t_hi:.3f} s where markers and forces exist (forces: {src}, "
                        f"valid {forces.valid_start_s:.3f}–{forces.valid_end_s:.3f} s)",
                        "set [window] start_s < end_s inside that span")
    return float(start), float(end)


def _check_markers(mmap: MarkerMap, static: MarkerData, motion: MarkerData) -> None:
    """Every marker the map names must be in the static trial (landmark definitions and clusters)
    and every cluster marker in the motion, each with data in some frame (a marker left empty in
    every frame would make its landmark NaN, silently)."""
    need_static, need_motion = {}, {}
    for name, lm in mmap.landmarks.items():
        st = lm.static
        for m in (*st.get("mid", ()), *st.get("asis", ()), *st.get("sacral", ())):
            need_static.setdefault(m, name)
        for cluster in lm.clusters:
            for m in cluster:
                need_static.setdefault(m, name)
                need_motion.setdefault(m, name)
    map_name = Path(mmap.source).name
    for data, needed in ((static, need_static), (motion, need_motion)):
        where = str(data.source or "markers")
        for m, landmark in needed.items():
            if m not in data.names:
                unused = [n for n in data.names if n not in needed]
                near = difflib.get_close_matches(m, unused, n=1)
                raise UserError(where, f"marker {m!r} (needed for {landmark}) is absent",
                                (f"did you mean {near[0]!r}? " if near else "")
                                + f"check the marker map {map_name} or the marker file")
            if not np.isfinite(data.marker(m)).any():
                raise UserError(where, f"marker {m!r} (needed for {landmark}) has no data in any frame",
                                "every marker the marker map names must be captured")


@dataclass(frozen=True)
class CheckedInputs:
    """What :func:`check_inputs` found (reused by :func:`prepare_subject`): the marker map, the
    static pose used, its landmarks, the landmark trajectories, the prepared forces, the window."""

    mmap: MarkerMap
    static: MarkerData
    static_lm: dict[str, np.ndarray]
    motion_lm: dict[str, np.ndarray]
    forces: PreparedForces
    window: tuple[float, float]


def check_inputs(trial: Trial) -> CheckedInputs:
    """The cheap first part of :func:`prepare_subject`: everything that can be wrong with the
    user's input (marker map, the markers it needs, forces against the window) raises a
    ``UserError`` here, in well under a second, before any IK or output."""
    spec = trial.spec
    mmap = load_marker_map(spec.marker_map_path if spec.marker_map_path else spec.marker_map)
    markers = trial.markers
    static = trial.static if trial.static is not None else markers
    _check_markers(mmap, static, markers)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # all-NaN frames of missing markers
        slm = static_landmarks(mmap, static)
        mlm = motion_landmarks(mmap, static, markers, slm)
    speed = "auto" if spec.treadmill_speed_mps is None else spec.treadmill_speed_mps
    forces = prepare_forces(trial.forces, markers, speed)
    window = _window(trial, forces, markers)
    return CheckedInputs(mmap, static, slm, mlm, forces, window)


def prepare_subject(trial: Trial, checked: CheckedInputs | None = None) -> Subject:
    """Build the model and the captured motion of a loaded trial (no output is written).

    ``checked``: the result of :func:`check_inputs` for this trial, when already computed.
    """
    spec = trial.spec
    notes = []
    c = checked if checked is not None else check_inputs(trial)
    mmap, static, slm, mlm, forces, window = c.mmap, c.static, c.static_lm, c.motion_lm, c.forces, c.window
    for seg in missing_segments(mmap):
        msg = f"marker map {spec.marker_map}: segment {seg} has no landmarks; its joint stays neutral"
        warnings.warn(msg)
        notes.append(msg)
    markers = trial.markers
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
