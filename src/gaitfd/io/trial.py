"""The trial file (TOML): what a user writes to bring a trial, validated strictly, then loaded.

Schema (every key optional unless marked *required*; paths are relative to the trial file)::

    name = "subject01_walk"          # required
    mass_kg = 72.6                   # kg; else a C3D's PROCESSING:Bodymass, else the plates weigh
    height_m = 1.80                  # m; a C3D's PROCESSING:Height when not given
    sex = "male"                     # "male" (default) or "female" (selects de Leva's tables)
    [markers]
    file = "walk.trc"                # required; .trc or .c3d
    static = "static.trc"            # static pose (.trc or .c3d)
    map = "opensim-gait"             # a marker map shipped in gaitfd/data/maps, a .toml path, or "auto"
    vertical_axis = "auto"           # the lab's up axis, "z", "y" or "auto" (C3D: the plates'; TRC: the
                                     # pelvis above the feet)
    [forces]
    file = "walk_grf.mot"            # required unless markers.file is a .c3d; .mot/.sto (or .c3d)
    external_loads = "walk_grf.xml"  # OpenSim ExternalLoads, OR the two tables below
    [forces.right]                   # column prefixes: prefix + x, y, z
    force = "ground_force_v"
    point = "ground_force_p"
    torque = "ground_torque_"        # optional (zero free torque)
    [forces.left]
    ...
    plates = {r = 0, l = 1}          # C3D forces only: 0-based force platform(s) per foot; without
                                     # it each plate contact goes to the foot on it (prep.plates)
    [treadmill]
    speed_mps = "auto"               # "auto" (default), a belt speed in m/s, or 0 for overground
    [window]
    start_s = "auto"                 # "auto" (default) or a time in s of the trial's own clock
    end_s = "auto"
    [filter]
    lowpass_hz = 6.0                 # marker low-pass cut-off, Hz
    hold_stance_feet = false         # true: the motion adjusted so that loaded feet do not slide
    [reference]
    ik = "ik.mot"                    # OpenSim results for comparison plots
    id = "id.sto"
    [calibration]
    feet = "feet.toml"               # calibrated feet / output weights to use
    weights = "weights.toml"

Every problem is a ``UserError`` whose ``where`` is ``<trial file>: <key>``.
"""

from __future__ import annotations

import difflib
import os
import tomllib
from dataclasses import dataclass, replace
from importlib import resources
from pathlib import Path

import numpy as np

from gaitfd.errors import UserError
from gaitfd.io.c3d import AXIS_MAPS, read_c3d
from gaitfd.io.data import ForceData, MarkerData
from gaitfd.io.external_loads import ForceColumns, read_external_loads
from gaitfd.io.force_table import load_forces
from gaitfd.io.sto import read_sto, read_text_file
from gaitfd.io.toml_checks import Checker, table
from gaitfd.io.trc import read_trc

DEFAULT_MAP = "auto"
SHIPPED_TRIAL = "subject01_walk"

_FOOT_COLUMNS = {"force": None, "point": None, "torque": None}
#: allowed keys; a dict value is a sub-table.
SCHEMA: dict = {
    "name": None, "mass_kg": None, "height_m": None, "sex": None,
    "markers": {"file": None, "static": None, "map": None, "vertical_axis": None},
    "forces": {"file": None, "external_loads": None, "right": _FOOT_COLUMNS, "left": _FOOT_COLUMNS,
               "plates": {"r": None, "l": None}},
    "treadmill": {"speed_mps": None},
    "window": {"start_s": None, "end_s": None},
    "filter": {"lowpass_hz": None, "hold_stance_feet": None},
    "reference": {"ik": None, "id": None},
    "calibration": {"feet": None, "weights": None},
}


@dataclass(frozen=True)
class TrialSpec:
    """A validated trial file. Paths are absolute; ``None`` means "not given" / "auto".

    mass_kg kg (None: from the C3D, set by :func:`load_trial`, else weighed by the plates);
    height_m m or None; sex "male" | "female"; marker_map: the map name or path as written ("auto"
    by default), marker_map_path: the map file (None for "auto"); vertical_axis: the markers' lab
    up axis ("auto", "z", "y");
    forces_file None when the forces come from the markers' C3D; for .mot/.sto forces one of
    external_loads / force_columns, or neither (the columns' names say the feet, or are plates:
    :func:`gaitfd.io.force_table.load_forces`); plate_feet: 0-based plates per foot (C3D) or
    None (default order r, l); treadmill_speed_mps None = auto, 0 = overground; window_start_s /
    window_end_s s or None = auto; lowpass_hz Hz; hold_stance_feet: adjust the motion so that
    loaded feet do not slide (``gaitfd.prep.stance_hold``).
    """

    path: Path
    name: str
    mass_kg: float | None
    height_m: float | None
    sex: str
    markers_file: Path
    static_file: Path | None
    marker_map: str
    marker_map_path: Path | None
    vertical_axis: str
    forces_file: Path | None
    external_loads: Path | None
    force_columns: dict[str, ForceColumns] | None
    plate_feet: dict[str, tuple[int, ...]] | None
    treadmill_speed_mps: float | None
    window_start_s: float | None
    window_end_s: float | None
    lowpass_hz: float
    hold_stance_feet: bool
    reference_ik: Path | None
    reference_id: Path | None
    calibration_feet: Path | None
    calibration_weights: Path | None

    @property
    def folder(self) -> Path:
        return self.path.parent


@dataclass(frozen=True)
class Trial:
    """A loaded trial: the spec and its data (SI units, OpenSim ground frame)."""

    spec: TrialSpec
    markers: MarkerData
    static: MarkerData | None
    forces: ForceData
    info: tuple[str, ...] = ()   # what was read from the files instead of the trial file


def default_trial_path() -> Path:
    """The trial.toml of the trial shipped inside the package (subject01_walk)."""
    return Path(str(resources.files("gaitfd").joinpath("data", SHIPPED_TRIAL, "trial.toml")))


def maps_folder() -> Path:
    """The folder of the marker maps shipped with gaitfd."""
    return Path(str(resources.files("gaitfd").joinpath("data", "maps")))


# --------------------------------------------------------------------------- load_trial_spec


def load_trial_spec(path: str | os.PathLike) -> TrialSpec:
    """Read and validate a trial file; every path in it is resolved relative to its folder."""
    path = Path(path)
    text = read_text_file(path, "TOML trial file")
    try:
        doc = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise UserError(path, f"not valid TOML: {exc}") from None
    c = Checker(path, SCHEMA)
    path = c.path
    c.unknown_keys(doc, SCHEMA)

    name = c.string(doc, "name", "name", required=True)
    mass = c.number(doc, "mass_kg", "mass_kg")
    _check_mass(c, mass)
    height = c.number(doc, "height_m", "height_m")
    _check_height(c, height)
    sex = c.string(doc, "sex", "sex", "male").lower()
    if sex not in ("male", "female"):
        raise c.err("sex", f"must be \"male\" or \"female\", got {doc['sex']!r}")

    if "markers" not in doc:
        raise c.err("markers", "missing (required): a [markers] table with file = ...")
    markers = doc["markers"]
    markers_file = c.file(markers, "file", "markers.file", required=True, suffixes=(".trc", ".c3d"))
    static_file = c.file(markers, "static", "markers.static", suffixes=(".trc", ".c3d"))
    marker_map = c.string(markers, "map", "markers.map", DEFAULT_MAP)
    map_path = _resolve_map(c, marker_map)
    vertical_axis = c.string(markers, "vertical_axis", "markers.vertical_axis", "auto").lower()
    if vertical_axis not in (*AXIS_MAPS, "auto"):
        raise c.err("markers.vertical_axis",
                    f"must be \"auto\", \"z\" or \"y\", got {markers['vertical_axis']!r}")

    forces_file, external_loads, columns, plates = _forces(c, table(doc, "forces"), markers_file)

    speed = c.auto_or_number(table(doc, "treadmill"), "speed_mps", "treadmill.speed_mps")
    window = table(doc, "window")
    start = c.auto_or_number(window, "start_s", "window.start_s")
    end = c.auto_or_number(window, "end_s", "window.end_s")
    if start is not None and end is not None and end <= start:
        raise c.err("window", f"end_s = {end:g} s is not after start_s = {start:g} s (window reversed)")
    lowpass = c.number(table(doc, "filter"), "lowpass_hz", "filter.lowpass_hz", 6.0)
    if lowpass <= 0:
        raise c.err("filter.lowpass_hz", f"must be > 0 Hz, got {lowpass:g}")
    hold = c.boolean(table(doc, "filter"), "hold_stance_feet", "filter.hold_stance_feet", False)
    ref, cal = table(doc, "reference"), table(doc, "calibration")
    return TrialSpec(
        path=path, name=name, mass_kg=mass, height_m=height, sex=sex,
        markers_file=markers_file, static_file=static_file, marker_map=marker_map,
        marker_map_path=map_path, vertical_axis=vertical_axis,
        forces_file=forces_file, external_loads=external_loads, force_columns=columns,
        plate_feet=plates, treadmill_speed_mps=speed, window_start_s=start, window_end_s=end,
        lowpass_hz=lowpass, hold_stance_feet=hold,
        reference_ik=c.file(ref, "ik", "reference.ik", suffixes=(".mot", ".sto")),
        reference_id=c.file(ref, "id", "reference.id", suffixes=(".mot", ".sto")),
        calibration_feet=c.file(cal, "feet", "calibration.feet", suffixes=(".toml",)),
        calibration_weights=c.file(cal, "weights", "calibration.weights", suffixes=(".toml",)),
    )


def _check_mass(c: Checker, mass: float | None, source: str = "") -> None:
    if mass is None:
        return
    if mass <= 0:
        raise c.err("mass_kg", f"must be > 0, got {mass:g}{source}")
    if mass > 500:
        raise c.err("mass_kg", f"{mass:g} kg{source} is not a plausible body mass", "give the mass in kg")


def _check_height(c: Checker, height: float | None, source: str = "") -> None:
    if height is None:
        return
    if height <= 0:
        raise c.err("height_m", f"must be > 0, got {height:g}{source}")
    if not 0.5 <= height <= 3:
        raise c.err("height_m", f"{height:g} m{source} is not a plausible height", "give the height in metres")


def _subject_from_c3d(c: Checker, spec: TrialSpec,
                      files: list[MarkerData | None]) -> tuple[TrialSpec, tuple[str, ...]]:
    """The spec with mass_kg and height_m the trial file leaves out taken from what its marker
    ``files`` state (C3D ``PROCESSING``; walk, then static), and a line saying so; without a mass
    anywhere, it stays None: the plates (:func:`gaitfd.prep.mass.mass_check`) or the dynamics will weigh the subject."""
    if spec.mass_kg is not None and spec.height_m is not None:
        return spec, ()
    c3ds = [md for md in files if md is not None and md.source is not None
            and Path(md.source).suffix.lower() == ".c3d"]
    stated: dict[str, tuple[float, str]] = {}
    for md in c3ds:
        for k, v in md.stated.items():
            stated.setdefault(k, (v, Path(md.source).name))
    mass, height, lines = spec.mass_kg, spec.height_m, []
    if mass is None and "mass_kg" in stated:
        mass, src = stated["mass_kg"]
        _check_mass(c, mass, f" (PROCESSING:Bodymass of {src})")
        lines.append(f"body mass {mass:g} kg from {src} (PROCESSING:Bodymass)")
    if height is None and "height_m" in stated:
        height, src = stated["height_m"]
        _check_height(c, height, f" (PROCESSING:Height of {src})")
        lines.append(f"height {height:g} m from {src} (PROCESSING:Height)")
    spec = replace(spec, mass_kg=None if mass is None else float(mass),
                   height_m=None if height is None else float(height))
    return spec, tuple(lines)


def _resolve_map(c: Checker, marker_map: str) -> Path | None:
    if marker_map == "auto":
        return None
    looks_like_path = marker_map.lower().endswith(".toml") or "/" in marker_map or os.sep in marker_map
    if looks_like_path:
        return c.file({"map": marker_map}, "map", "markers.map", suffixes=(".toml",))
    shipped = maps_folder()
    candidate = shipped / f"{marker_map}.toml"
    if candidate.is_file():
        return candidate
    known = sorted(p.stem for p in shipped.glob("*.toml")) if shipped.is_dir() else []
    near = difflib.get_close_matches(marker_map, known, n=1)
    hint = (f"did you mean {near[0]!r}? " if near else "") + (
        f"shipped maps: {', '.join(known)}; " if known else "") + "\"auto\", or the path of a map .toml file"
    raise c.err("markers.map", f"unknown marker map {marker_map!r}", hint)


def _forces(c: Checker, forces: dict, markers_file: Path):
    markers_c3d = markers_file.suffix.lower() == ".c3d"
    forces_file = c.file(forces, "file", "forces.file", suffixes=(".mot", ".sto", ".c3d"))
    if forces_file is None and not markers_c3d:
        raise c.err("forces.file", "missing (required unless markers.file is a .c3d)",
                    "give the ground reactions as an OpenSim .mot/.sto file")
    from_c3d = forces_file is None or forces_file.suffix.lower() == ".c3d"
    has_explicit = "right" in forces or "left" in forces
    if from_c3d:
        for key in ("external_loads", "right", "left"):
            if key in forces:
                raise c.err(f"forces.{key}", "only applies to .mot/.sto force files (C3D forces are "
                                             "assigned to feet with forces.plates)")
        return forces_file, None, None, _plates(c, forces)
    if "plates" in forces:
        raise c.err("forces.plates", "only applies to C3D force platforms")
    if "external_loads" in forces and has_explicit:
        raise c.err("forces", "give either external_loads or [forces.right]/[forces.left], not both")
    if "external_loads" in forces:
        xml = c.file(forces, "external_loads", "forces.external_loads", suffixes=(".xml",))
        return forces_file, xml, None, None
    if not has_explicit:
        return forces_file, None, None, None  # the columns' names say the feet (load_forces)
    columns = {}
    for foot, side in (("r", "right"), ("l", "left")):
        if side not in forces:
            raise c.err(f"forces.{side}", f"missing: [forces.{side}] is needed with [forces."
                                          f"{'left' if side == 'right' else 'right'}]")
        t = forces[side]
        columns[foot] = ForceColumns(
            force_identifier=c.string(t, "force", f"forces.{side}.force", required=True),
            point_identifier=c.string(t, "point", f"forces.{side}.point", required=True),
            torque_identifier=c.string(t, "torque", f"forces.{side}.torque"))
    return forces_file, None, columns, None


def _plates(c: Checker, forces: dict) -> dict[str, tuple[int, ...]] | None:
    if "plates" not in forces:
        return None
    table = forces["plates"]
    out = {}
    for foot in ("r", "l"):
        key = f"forces.plates.{foot}"
        if foot not in table:
            raise c.err(key, "missing: give the plate(s) of both feet, e.g. plates = {r = 0, l = 1}")
        value = table[foot]
        items = value if isinstance(value, list) else [value]
        if not items or any(isinstance(v, bool) or not isinstance(v, int) or v < 0 for v in items):
            raise c.err(key, f"must be a plate number ≥ 0 (0-based) or a list of them, got {value!r}")
        out[foot] = tuple(items)
    if set(out["r"]) & set(out["l"]):
        raise c.err("forces.plates", "the same plate is given to both feet")
    return out


# --------------------------------------------------------------------------- load_trial


def _read_markers(path: Path, spec: TrialSpec, vertical_axis: str) -> MarkerData:
    if path.suffix.lower() == ".c3d":
        return read_c3d(path, plate_feet=spec.plate_feet, vertical_axis=vertical_axis,
                        require_forces=False)[0]
    return read_trc(path)


def load_trial(spec: TrialSpec) -> Trial:
    """Read the trial's markers, static pose and ground reactions, and check they fit together."""
    c = Checker(spec.path, SCHEMA)
    if spec.markers_file.suffix.lower() == ".c3d" and spec.forces_file is None:
        markers, forces = read_c3d(spec.markers_file, plate_feet=spec.plate_feet,
                                   vertical_axis=spec.vertical_axis)
    else:
        markers = _read_markers(spec.markers_file, spec, spec.vertical_axis)
        if spec.forces_file.suffix.lower() == ".c3d":
            forces = read_c3d(spec.forces_file, plate_feet=spec.plate_feet,
                              vertical_axis=spec.vertical_axis)[1]
        else:
            columns = (read_external_loads(spec.external_loads) if spec.external_loads is not None
                       else spec.force_columns)
            forces = load_forces(spec.forces_file, columns)
    axis = forces.vertical_axis or spec.vertical_axis  # a static trial often has no plates: the walk's axis
    static = _read_markers(spec.static_file, spec, axis) if spec.static_file is not None else None
    for md in (markers, static):
        if md is not None and not np.isfinite(md.xyz).any():
            raise UserError(md.source, f"none of its {len(md.names)} markers is captured in any frame "
                                       "(every point is empty)")
    spec, lines = _subject_from_c3d(c, spec, [markers, static])
    for ref in (spec.reference_ik, spec.reference_id):  # read at the end of a run: check them now
        if ref is not None:
            read_sto(ref)

    t0, t1 = float(markers.time[0]), float(markers.time[-1])
    f0, f1 = float(forces.time[0]), float(forces.time[-1])
    if f1 <= t0 or f0 >= t1:
        raise UserError(forces.source or spec.forces_file,
                        f"forces cover t = {f0:g}–{f1:g} s but the markers t = {t0:g}–{t1:g} s: no overlap",
                        "both must use the same clock")
    frame = 1.0 / markers.rate_hz   # within a frame of the ends: the subject clamps it
    for key, value in (("window.start_s", spec.window_start_s), ("window.end_s", spec.window_end_s)):
        if value is not None and not (t0 - frame <= value <= t1 + frame):
            raise c.err(key, f"{value:g} s is outside the markers' time range {t0:g}–{t1:g} s")
    if spec.lowpass_hz >= markers.rate_hz / 2:
        raise c.err("filter.lowpass_hz", f"{spec.lowpass_hz:g} Hz is not below the markers' Nyquist "
                                         f"frequency {markers.rate_hz / 2:g} Hz")
    return Trial(spec=spec, markers=markers, static=static, forces=forces, info=lines)
