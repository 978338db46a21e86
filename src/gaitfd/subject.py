"""From a trial to the subject's model and captured motion: preparation (sagittal, overground,
ground at y = 0), gait events and window, the scaled model, planar IK and the smoothed coordinates
z(t) with analytic derivatives."""

from __future__ import annotations

import warnings
from dataclasses import dataclass, field, replace

import numpy as np

from .contact.sole_height import soles_from_walk
from .errors import UserError
from .io.data import MarkerData, turned_markers
from .io.trial import Trial
from .model import ik
from .model.kinematics import com_height
from .model.landmarks import fill_from_clusters, motion_landmarks, static_landmarks
from .model.map_roles import foot_markers, pelvis_sides, static_names
from .model.marker_checks import check_marker_data, upright
from .model.markers import (
    MarkerMap, choose_marker_map, load_marker_map, match_marker_case, missing_segments, resolve_marker_map,
)
from .model.scaling import asymmetry_notes, build_subject_model, foot_landmark_locals, stated_height_off
from .model.segments import Model
from .prep.events import flight_phases
from .prep.heading import find_heading, rotate_forces
from .prep.marker_span import complete_span, used_span
from .prep.mass import dynamics_check, mass_check, weigh_by_dynamics
from .prep.plates import assign_plates
from .prep.prepare import PreparedForces, prepare_forces
from .prep.sagittal import check_level_ground, ground_level
from .prep.signal import SplineTrajectory, lowpass
from .prep.stance_hold import hold_stance_feet
from .prep.static_pose import facing_forward, static_from_motion
from .prep.treadmill import to_overground, travel_speed
from .prep.window import SIDE, choose_window, foot_down


SOLE_SHIFT_WARN_M = 0.015  # a sole moved more than this by the walk's foot-flat frames is warned about
PROVISIONAL_KG = 70.0      # the model's mass while the dynamics weigh the subject (IK does not use it)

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
    low-pass filtered (then the stance feet held, ``prep.stance_hold``, when the trial asks for it);
    motion: spline of z (value/d1/d2 at any time);
    marker_rmse_m: per IK target (landmarks and markers) RMS residual, m; notes: warnings shown;
    inputs: how the input was read (heading, static pose, plates, window and why, mass check);
    sole_ends: {side: ``SoleEnds``} the toes and heel rounding the walk asks of the default soles
    ({}: none; ``gaitfd.contact.toe``, ``gaitfd.contact.sole_height``); markers: the captured
    markers as the IK took them (turned so that the subject walks along +x, gaps filled, cut to
    the frames used; m, lab origin; ``trial.markers`` holds them as the file has them).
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
    inputs: dict = field(default_factory=dict)
    sole_ends: dict = field(default_factory=dict)
    markers: MarkerData | None = None

    @property
    def belt_speed_mps(self) -> float:
        return self.forces.belt_speed_mps

    def reference(self, t) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(z, ż, z̈) of the captured motion at times t (s): shapes t.shape + (14,)."""
        return self.motion.value(t), self.motion.d1(t), self.motion.d2(t)


def overground_xy(traj: dict[str, np.ndarray], time: np.ndarray, v: float, ground_y: float):
    """{name: (n, 2) m} of lab trajectories {name: (n, 3)} at time (s) in the overground frame of
    the coordinates: the belt's travel at v m/s added to x, the ground at y = 0."""
    return {k: np.c_[to_overground(time, a[:, 0], v), a[:, 1] - ground_y] for k, a in traj.items()}


def _window(trial: Trial, forces: PreparedForces, markers: MarkerData, marker_span, points):
    """(start, end) s, the automatic choice (None if there is none and both ends are given),
    and whether the window came from it."""
    spec = trial.spec
    t_lo = max(forces.valid_start_s, marker_span[0])
    t_hi = min(forces.valid_end_s, marker_span[1])
    start, end = spec.window_start_s, spec.window_end_s
    t = markers.time
    v, g = forces.belt_speed_mps, forces.ground_y_m
    down = {f: foot_down(t, [np.c_[to_overground(t, p[k][:, 0], v), p[k][:, 1] - g]
                             for k in ("heel", "toe") if k in p]) for f, p in points.items()}
    loaded = {f: np.interp(t, forces.time, np.nan_to_num(forces.column(f, "fy"), nan=0.0)) >= forces.off_N
              for f in forces.feet}
    known = np.ones(t.size, bool)
    for f in forces.feet:
        known &= np.interp(t, forces.time, np.isfinite(forces.column(f, "fy")).astype(float)) > 0.999
    hs = {f: forces.events[f].heel_strikes for f in forces.feet}
    try:
        choice = choose_window(t, down, loaded, known, hs, t_lo, t_hi, where=f"{spec.path}: window")
    except UserError:
        if start is None or end is None:
            raise
        choice = None
    if start is None or end is None:
        start = choice.start_s if start is None else start
        end = choice.end_s if end is None else end
        auto = True
    else:
        auto = False
    # an end written to the ms that lies within a frame past the data (1.78 for 1.7795) is that end
    frame = 1.0 / markers.rate_hz
    start = t_lo if t_lo - frame <= start < t_lo else start
    end = t_hi if t_hi < end <= t_hi + frame else end
    if not (t_lo - 1e-9 <= start < end <= t_hi + 1e-9):
        src = trial.forces.source.name if trial.forces.source is not None else "the force file"
        raise UserError(f"{spec.path}: window", f"{start:.4g}–{end:.4g} s is not inside the span "
                        f"{t_lo:.4f}–{t_hi:.4f} s where markers and forces exist (forces: {src}, "
                        f"valid {forces.valid_start_s:.3f}–{forces.valid_end_s:.3f} s)",
                        "set [window] start_s < end_s inside that span")
    return (float(start), float(end)), choice, auto


@dataclass(frozen=True)
class CheckedInputs:
    """What :func:`check_inputs` found (reused by :func:`prepare_subject`): the marker map, the
    motion markers (walking along +x, cropped to the frames where every marker the map uses is
    captured) and the static pose used (its own heading; taken from the walk when the trial has
    none), their landmarks, the prepared forces, the window; ``inputs`` what was decided and
    why (JSON-able, for summary.json), ``notes`` the warnings and ``info`` what to tell the user."""

    mmap: MarkerMap
    markers: MarkerData
    static: MarkerData
    static_lm: dict[str, np.ndarray]
    motion_lm: dict[str, np.ndarray]
    forces: PreparedForces
    window: tuple[float, float]
    inputs: dict = field(default_factory=dict)
    notes: tuple[str, ...] = ()
    info: tuple[str, ...] = ()
    facing: np.ndarray | None = None    # (n,) bool: the motion frames whose pelvis faces the walk (static_pose)


def _orient(mmap, markers, static, forces):
    """Rotate each file so that its subject walks/faces +x; returns (markers, static, forces, info)."""
    feet = [(h[0], t[0]) for h, t in foot_markers(mmap).values() if h and t]
    info = {}
    hm = find_heading(markers, *pelvis_sides(mmap, markers, static))
    markers, forces = turned_markers(markers, hm.R), rotate_forces(forces, hm.R)
    info["motion"] = {"heading_deg": round(hm.angle_deg, 2) + 0.0, "from": hm.source}
    if forces.vertical_axis:
        info["motion"]["vertical_axis"] = forces.vertical_axis
    if static is not None:
        hs = find_heading(static, *pelvis_sides(mmap, static), feet=feet)
        static = turned_markers(static, hs.R)
        info["static"] = {"heading_deg": round(hs.angle_deg, 2) + 0.0, "from": hs.source}
    return markers, static, forces, info


def _foot_points(mlm: dict[str, np.ndarray]) -> dict[str, dict[str, np.ndarray]]:
    return {f: {k: mlm[f"{f}_{k}"] for k in ("ankle", "heel", "toe") if f"{f}_{k}" in mlm} for f in "rl"}


def check_inputs(trial: Trial) -> CheckedInputs:
    """The cheap first part of :func:`prepare_subject`: everything that can be wrong with the
    user's input (marker map, the markers it needs, forces against the window) raises a
    ``UserError`` here, in well under a second, before any IK or output."""
    spec = trial.spec
    notes: list[str] = []
    info: list[str] = []
    inputs: dict = {}
    static = trial.static if trial.static is not None else trial.markers
    if spec.marker_map_path is None:
        mmap, line = choose_marker_map(static, trial.markers)
        info.append(line)
    else:
        mmap = load_marker_map(spec.marker_map_path)
    inputs["marker_map"] = mmap.name if spec.marker_map_path is None else spec.marker_map
    trial = replace(trial, markers=match_marker_case(mmap, trial.markers),
                    static=match_marker_case(mmap, trial.static))
    static = trial.static if trial.static is not None else trial.markers
    info.extend(trial.info)
    inputs["subject"] = {"mass_kg": spec.mass_kg, "height_m": spec.height_m, "from_files": list(trial.info)}
    mmap, map_notes = resolve_marker_map(mmap, static, trial.markers)
    notes.extend(map_notes)
    check_marker_data(mmap, static, trial.markers)
    ups = [upright(mmap, md, spec.vertical_axis) if md is not None else (None, None)
           for md in (trial.markers, trial.static)]
    trial = replace(trial, markers=ups[0][0], static=ups[1][0])
    notes.extend(note for _, note in ups if note)
    used = mmap.required_markers() | mmap.static_markers() | {m for ms in mmap.segment_markers.values() for m in ms}
    for md in (trial.markers, trial.static):
        notes.extend(msg for name, msg in (md.filled if md is not None else ()) if name in used)
    notes.extend(trial.forces.notes)
    markers, static, raw_forces, inputs["heading"] = _orient(mmap, trial.markers, trial.static, trial.forces)
    check_level_ground(raw_forces)
    if ups[0][1]:
        inputs["heading"]["motion"]["vertical_axis"] = "z"
    markers, gap_notes = fill_from_clusters(mmap, markers, complete_span(mmap, markers))
    notes.extend(gap_notes)
    n_notes = len(notes)
    markers, marker_span = used_span(mmap, markers, notes)
    # a crop of the markers is often why no window or no whole step is found: the error says so
    # (a window given in the trial file outside the span is told the span by its own error)
    given = spec.window_start_s is not None and spec.window_end_s is not None
    span_note = notes[-1] if len(notes) > n_notes and not given else ""
    pelvis_r, pelvis_l = pelvis_sides(mmap, markers, static)
    facing = facing_forward(markers, pelvis_r, pelvis_l)
    from_walk = static is None
    if from_walk:
        feet = foot_markers(mmap)
        left = {m for n, lm in mmap.landmarks.items() if n in ("l_ankle", "l_heel", "l_toe")
                for m in (*static_names(lm), *(x for c in lm.clusters for x in c))}
        static, frames = static_from_motion(markers, feet, left, facing, ground_level(raw_forces))
        inputs["static_pose"] = {"from": "the walk (no static trial)", "foot_flat_frames_s": frames}
    else:
        inputs["static_pose"] = {"from": str(trial.spec.static_file)}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # all-NaN frames of missing markers
        hip_notes: list[str] = []
        slm = static_landmarks(mmap, static, spec.height_m, motion=markers, notes=hip_notes,
                               height_sides="r" if from_walk else "rl")
        mlm = motion_landmarks(mmap, static, markers, slm)
    if hip_notes:
        info.extend(hip_notes)
        inputs["hip_centres"] = hip_notes
    if stated_height_off(spec.height_m, trial.info, slm, notes):
        inputs["subject"]["height_m"] = None   # what the model is built with
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            slm = static_landmarks(mmap, static, None, motion=markers, height_sides="r" if from_walk else "rl")
            mlm = motion_landmarks(mmap, static, markers, slm)
    points = _foot_points(mlm)
    if raw_forces.plates and not raw_forces.feet:
        raw_forces, contacts = assign_plates(raw_forces, markers.time, points)
        inputs["plates"] = [c.as_dict() for c in contacts]
        for c in contacts:
            if c.foot == "none":
                notes.append(f"force platform {c.plate} is loaded at {c.start_s:.3f}–{c.end_s:.3f} s with no foot over "
                             f"it (its centre of pressure {c.distance_m * 100:.0f} cm from the nearer foot): "
                             "not a foot's, left out (an unzeroed plate, something else on it?)")
                continue
            info.append(f"plate {c.plate}: {c.start_s:.3f}–{c.end_s:.3f} s → {SIDE[c.foot]} foot "
                         f"(CoP {c.distance_m * 100:.0f} cm from it, {c.other_distance_m * 100:.0f} cm from the other)"
                         + (f"; both feet on it from {c.shared_from_s:.3f} s" if c.shared_from_s is not None else ""))
    speed = "auto" if spec.treadmill_speed_mps is None else spec.treadmill_speed_mps
    inputs["pelvis_speed_mps"] = travel_speed(markers.time, markers.mean([*pelvis_r, *pelvis_l]))
    # the rear foot stands still in mid-stance (the toe tip rolls with the shoe)
    foot_x = {f: np.column_stack([p[k][:, 0] for k in ("heel", "ankle") if k in p]) for f, p in points.items()}
    forces = prepare_forces(raw_forces, markers, speed, foot_x=foot_x, travel_mps=inputs["pelvis_speed_mps"])
    try:
        window, choice, auto = _window(trial, forces, markers, marker_span, points)
        inputs["window"] = {"start_s": window[0], "end_s": window[1],
                            "reason": choice.reason if auto else "given in the trial file"}
        if choice is not None:
            inputs["window"]["heel_strikes_s"] = choice.heel_strikes
            inputs["window"]["longest_measured_s"] = list(choice.longest) if choice.longest else None
            if choice.warning and auto:
                notes.append(choice.warning)
        inputs["mass_check"] = mass_check(spec, forces, window, notes,
                                          whole_steps=choice.longest if choice is not None else None)
    except UserError as e:
        if not span_note:
            raise
        raise UserError(e.where, f"{e.what}; {span_note}", e.hint) from None
    inputs["ground_y_m"] = forces.ground_y_m
    flights = flight_phases(forces.contacts, *window)
    if flights:
        a, b = max(flights, key=lambda f: f[1] - f[0])
        notes.append(f"{len(flights)} flight phase(s) in the window (no foot loaded; the longest "
                     f"{(b - a) * 1000:.0f} ms from {a:.3f} s): a run? gaitfd's model, contact law and "
                     "defaults are made and measured for walking")
        inputs["flight_phases_s"] = [[round(a, 4), round(b, 4)] for a, b in flights]
    h = inputs["heading"]
    info.insert(0, "walking direction: " + "; ".join(
        f"{k} {round(v['heading_deg'])}° from the file's +x ({v['from']}"
        + (f"; lab {v['vertical_axis']} up" if "vertical_axis" in v else "") + ")" for k, v in h.items()))
    info.append(f"window {window[0]:.3f}–{window[1]:.3f} s: {inputs['window']['reason']}")
    for n in notes:
        warnings.warn(n)
    return CheckedInputs(mmap, markers, static, slm, mlm, forces, window, inputs, tuple(notes), tuple(info), facing)


def prepare_subject(trial: Trial, checked: CheckedInputs | None = None) -> Subject:
    """Build the model and the captured motion of a loaded trial (no output is written).

    ``checked``: the result of :func:`check_inputs` for this trial, when already computed.
    """
    spec = trial.spec
    notes = []
    c = checked if checked is not None else check_inputs(trial)
    mmap, static, slm, mlm, forces, window = c.mmap, c.static, c.static_lm, c.motion_lm, c.forces, c.window
    notes.extend(c.notes)
    neutral = missing_segments(mmap)
    if neutral:
        what = (f"segment {neutral[0]} has no landmarks; its joint stays" if len(neutral) == 1 else
                f"segments {', '.join(neutral)} have no landmarks; their joints stay")
        msg = f"marker map {c.inputs['marker_map']}: {what} neutral"
        warnings.warn(msg)
        notes.append(msg)
    markers = c.markers
    for msg in asymmetry_notes(mlm, markers.source.name if markers.source else "the walk"):
        warnings.warn(msg)
        notes.append(msg)
    mass = c.inputs.get("mass_check", {}).get("model_kg", spec.mass_kg)
    built_kg = PROVISIONAL_KG if mass is None else mass
    model, _ = build_subject_model(mmap, static, built_kg,
                                   spec.sex, forces.ground_y_m, c.inputs["subject"]["height_m"], name=spec.name,
                                   motion_lm=mlm,
                                   static_lm=slm)
    t = np.asarray(markers.time, float)
    v, g = forces.belt_speed_mps, forces.ground_y_m
    lxy = overground_xy(mlm, t, v, g)
    mxy = overground_xy({n: markers.xyz[:, i, :] for i, n in enumerate(markers.names)}, t, v, g)

    free = np.ones(model.ndof, bool)
    fixed = []
    for seg in missing_segments(mmap):
        coord = _SEGMENT_COORD[seg]
        if coord is None:
            raise UserError(f"marker map {c.inputs['marker_map']}", "the trunk needs r_hip, l_hip and neck landmarks",
                            "add them to the map")
        free[model.coord(coord)] = False
        fixed.append(coord)
    targets = ik.landmark_targets(model, lxy, foot_local=foot_landmark_locals(slm))
    first = int(np.argmax(np.all(np.isfinite(targets.data), axis=(1, 2))))
    z0 = ik.initial_guess(model, lxy, first)
    z0[~free] = 0.0
    pass1 = ik.solve_ik(model, targets, z0, free)
    model = ik.calibrate_markers(model, pass1.z, mxy, mmap.segment_markers)
    both = ik.concat_targets(targets, ik.marker_targets(model, mxy)) if model.marker_names else targets
    res = ik.solve_ik(model, both, pass1.z[0], free)
    z_ik = res.z
    z_f = lowpass(z_ik, markers.rate_hz, spec.lowpass_hz, axis=0)
    motion = SplineTrajectory(t, z_f)
    n_notes = len(notes)
    mass_report = dynamics_check(c.inputs.get("mass_check", {}), *weigh_by_dynamics(
        t, com_height(model, z_f), forces.time, sum(np.nan_to_num(forces.column(f, "fy")) for f in forces.feet),
        window, spec.lowpass_hz), spec, window, notes)
    for msg in notes[n_notes:]:
        warnings.warn(msg)
    if mass_report["model_kg"] != built_kg:   # the dynamics weighed the subject: scale the segments
        k = mass_report["model_kg"] / built_kg
        model = model.replace(mass=model.mass * k, inertia=model.inertia * k)
    held = None
    if spec.hold_stance_feet:
        z_f, held = hold_stance_feet(model, t, z_f, motion.d1(t), forces)
        motion = SplineTrajectory(t, z_f)
    fy = {f: np.nan_to_num(np.interp(t, forces.time, forces.feet[f][:, 1], left=0.0, right=0.0)) for f in forces.feet}
    model, ends, sole_report = soles_from_walk(model, t, z_f, fy, c.facing)
    inputs = {**c.inputs, **sole_report, "mass_check": mass_report, "stance_hold": held}
    for f, r in sole_report["soles_from_stance"].items():
        if r["moved"] and max(abs(r["heel_shift_m"]), abs(r["toe_shift_m"])) > SOLE_SHIFT_WARN_M:
            msg = (f"{spec.path}: the {f} foot's sole sits {1000 * r['heel_shift_m']:+.0f} mm (heel) / "
                   f"{1000 * r['toe_shift_m']:+.0f} mm (toe) off where the walk's foot-flat frames put it; moved there")
            warnings.warn(msg)
            notes.append(msg)
    return Subject(trial, model, mmap, forces, window, t, z_ik, z_f, motion,
                   dict(zip(res.names, map(float, res.rmse_m))), tuple(fixed), tuple(notes), inputs, ends,
                   markers)

