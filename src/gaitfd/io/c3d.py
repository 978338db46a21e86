"""C3D files (markers + force platforms) read with ezc3d, returned in OpenSim's frame and SI units.

Frames. C3D labs are usually z up; gaitfd (like OpenSim) wants x forward, y up, z to the right.
``vertical_axis="z"`` maps every lab vector (x, y, z) to (x, z, -y): the lab's z becomes y (up)
and the lab's y becomes -z (a rotation, so right-handed frames stay right-handed; subjects walking
along +x have their right side at +z). ``"y"`` keeps the lab frame as it is (the lab is already
y up). ``"auto"`` (default) takes the axis the force plates' surfaces face (z without plates).
The walking direction is found later (:mod:`gaitfd.prep.heading`).

Force platforms (ezc3d ``extract_forceplat_data=True``, types 1–4; type 3: Kistler's eight channels)
give force, centre of pressure (CoP) and free moment ``Tz`` per platform in the lab frame. Each foot
gets the wrench *acting on the foot*: when a plate reports the force on the plate (vertical
component negative while loaded), force and free moment are negated. Where the vertical force is
below ``unloaded_n`` the CoP is undefined: the point is set to the plate centre and the free moment
to 0. Plates are assigned to feet with ``plate_feet`` (0-based plate numbers, e.g. ``{"r": 1, "l":
0}``, or lists of plates for overground walks over several plates, whose wrenches are added and
whose CoP is recomputed on the plates' mean surface height). Without ``plate_feet`` the plates are
returned unassigned (``ForceData.plates``): :mod:`gaitfd.prep.plates` gives each plate contact to
the foot standing on it.

A marker is missing where its residual is negative, or at exactly (0, 0, 0) (the gap filler's
rule, :func:`gaitfd.io.trc.fill_marker_gaps`). Time starts at 0 at the first stored frame, for markers and
analog data alike.
"""

from __future__ import annotations

import os
import warnings
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np

from gaitfd.errors import UserError
from gaitfd.io.c3d_plates import (ON_PLATE_LOAD_N, combine_wrenches, kistler_origin_flipped, plate_normal,
                                  plate_types, plate_wrench)
from gaitfd.io.data import (AXIS_MAPS, FootWrench, ForceData, MarkerData, check_one_level, drop_duplicate_markers,
                            marker_labels)
from gaitfd.io.trc import MAX_GAP_FRAMES, fill_marker_gaps, length_scale

#: POINT groups that hold model outputs, not markers (Vicon Plug-in Gait etc.).
_NON_MARKER_GROUPS = ("ANGLES", "FORCES", "MOMENTS", "POWERS", "SCALARS", "REACTIONS")


def _labels(group: Mapping, key: str = "LABELS") -> list[str]:
    out: list[str] = []
    i = 1
    while True:
        name = key if i == 1 else f"{key}{i}"
        if name not in group:
            return out
        out.extend(str(v).strip() for v in group[name]["value"])
        i += 1


def _value(group: Mapping, key: str, default=None):
    if key not in group:
        return default
    value = group[key]["value"]
    if isinstance(value, list):
        return value[0] if value else default
    arr = np.asarray(value).reshape(-1)
    return arr[0] if arr.size else default


def _open(path: Path):
    import ezc3d

    if not path.exists():
        raise UserError(path, "file not found", "expected a C3D file; check the path")
    if path.is_dir():
        raise UserError(path, "is a folder, not a file", "expected a C3D file")
    if path.stat().st_size == 0:
        raise UserError(path, "file is empty", "expected a C3D file")
    try:
        return ezc3d.c3d(str(path), extract_forceplat_data=True)
    except Exception as first:  # noqa: BLE001 - ezc3d raises plain RuntimeError/ValueError
        try:
            ezc3d.c3d(str(path))
        except Exception as exc:  # noqa: BLE001
            raise UserError(path, f"cannot read the C3D file: {exc}") from None
        raise UserError(path, f"cannot read the force platforms: {first}",
                        "give the ground reactions as an OpenSim .mot file in [forces] file") from None


def plates_vertical_axis(c3d, path: Path) -> str:
    """The lab's up axis, "z" or "y": the one the force plates' surfaces face ("z" without plates)."""
    fp = c3d["parameters"]["FORCE_PLATFORM"] if "FORCE_PLATFORM" in c3d["parameters"] else {}
    corners = np.asarray(fp["CORNERS"]["value"], dtype=float) if "CORNERS" in fp else np.empty(0)
    if corners.ndim != 3 or corners.shape[:2] != (3, 4) or not corners.shape[2]:
        return "z"
    normals = [np.abs(plate_normal(corners[:, :, k].T)) for k in range(corners.shape[2])]
    axes = [int(np.argmax(n)) for n in normals if n.max() > 0]
    if not axes:
        return "z"
    if len(set(axes)) > 1 or axes[0] == 0:
        raise UserError(path, "the force plates do not face one lab axis (y or z)",
                        "give markers.vertical_axis = \"z\" or \"y\" in the trial file")
    return "y" if axes[0] == 1 else "z"


def _stated_subject(params: Mapping) -> dict[str, float]:
    """What a C3D file states about its subject (Vicon, pyCGM2: ``PROCESSING:Bodymass`` kg,
    ``PROCESSING:Height`` mm or m, in any case): {"mass_kg": …, "height_m": …}, each only when given and > 0."""
    proc = params["PROCESSING"] if "PROCESSING" in params else {}
    names = {k.upper(): k for k in proc if isinstance(k, str)}  # C3D names are case-blind: BodyMass too
    out = {}
    for key, name in (("mass_kg", "BODYMASS"), ("height_m", "HEIGHT")):
        try:
            v = float(_value(proc, names.get(name, name), 0.0))
        except (TypeError, ValueError):
            continue
        if np.isfinite(v) and v > 0:
            out[key] = v / 1000.0 if key == "height_m" and v > 10 else v
    return out


def _guessed_scale(xyz: np.ndarray, path: Path) -> float:
    """Metres per unit of a C3D without POINT:UNITS, from how far its markers spread (a walk spans
    0.5–20 m: mm above 500 units, m below 50), with a warning; an error when it is unclear."""
    spread = np.nanmax(np.nanmax(xyz, axis=(1, 2)) - np.nanmin(xyz, axis=(1, 2))) if np.isfinite(xyz).any() else np.nan
    scale = 1e-3 if spread > 500 else 1.0 if spread < 50 else None
    if scale is None:
        raise UserError(path, f"POINT:UNITS is missing and the markers' spread ({spread:.4g}) does not tell mm from m",
                        "write POINT:UNITS (mm or m) into the C3D file")
    warnings.warn(f"{path}: POINT:UNITS is missing; the markers spread over {spread:.4g} units, read as "
                  f"{'mm' if scale == 1e-3 else 'm'}")
    return scale


def _markers(c3d, path: Path, rot: np.ndarray, max_gap_frames: int) -> MarkerData:
    point = c3d["parameters"]["POINT"]
    labels = _labels(point)
    data = np.asarray(c3d["data"]["points"], dtype=float)
    if data.ndim == 3 and data.shape[1] < len(labels):
        labels = labels[:data.shape[1]]  # POINT:USED counts the points; labels past it name none
    if data.ndim != 3 or data.shape[1] != len(labels):
        raise UserError(path, f"POINT:LABELS names {len(labels)} points but the data has "
                              f"{data.shape[1] if data.ndim == 3 else 0}")
    skip = {name for g in _NON_MARKER_GROUPS for name in _labels(point, g)}
    keep = [i for i, name in enumerate(labels) if name and name not in skip]
    if not keep:
        raise UserError(path, "no markers (POINT:LABELS is empty)")
    names = marker_labels([labels[i] for i in keep], path, duplicates_ok=True)
    units = _value(point, "UNITS")
    if units is None or not str(units).strip():
        scale = _guessed_scale(data[:3, keep, :], path)
    else:
        scale = length_scale(str(units), path, key="POINT:UNITS")
    rate = float(_value(point, "RATE", 0.0) or c3d["header"]["points"]["frame_rate"])
    if not rate > 0:
        raise UserError(path, "POINT:RATE is not a positive number")
    xyz = np.moveaxis(data[:3, keep, :], 0, -1).transpose(1, 0, 2).copy()  # (n, nm, 3)
    residuals = np.asarray(c3d["data"]["meta_points"]["residuals"], dtype=float)
    if residuals.size:
        xyz[residuals[0][keep].T < 0] = np.nan
    n = xyz.shape[0]
    if n == 0:
        raise UserError(path, "no frames")
    time = np.arange(n) / rate
    descriptions = _labels(point, "DESCRIPTIONS")
    names, xyz, filled = drop_duplicate_markers(names, xyz, path, [descriptions[i] if i < len(descriptions) else ""
                                                                   for i in keep])
    xyz = fill_marker_gaps(time, names, xyz * scale, where=path, max_gap_frames=max_gap_frames, report=filled)
    xyz = xyz @ rot.T
    return MarkerData(time=time, names=tuple(names), xyz=xyz, rate_hz=rate, source=path, filled=tuple(filled),
                      stated=_stated_subject(c3d["parameters"]))


def _plate_map(plate_feet, n_plates: int, path: Path) -> dict[str, list[int]]:
    where = f"{path} (plate_feet)"
    if set(plate_feet) != {"r", "l"}:
        raise UserError(where, f"keys must be 'r' and 'l', got {sorted(plate_feet)}")
    out: dict[str, list[int]] = {}
    for foot in ("r", "l"):
        value = plate_feet[foot]
        plates = [value] if isinstance(value, (int, np.integer)) else list(value)
        if not plates:
            raise UserError(where, f"no plate for foot {foot!r}")
        for p in plates:
            if isinstance(p, bool) or not isinstance(p, (int, np.integer)) or not 0 <= p < n_plates:
                raise UserError(where, f"plate {p!r} for foot {foot!r} does not exist",
                                f"the file has plates 0–{n_plates - 1} (0-based)")
        out[foot] = [int(p) for p in plates]
    used = out["r"] + out["l"]
    if len(set(used)) != len(used):
        raise UserError(where, "a plate is assigned twice")
    return out


def read_c3d(path: str | os.PathLike, *, plate_feet: Mapping[str, int | Sequence[int]] | None = None,
             vertical_axis: str = "auto", require_forces: bool = True, unloaded_n: float = 10.0,
             max_gap_frames: int = MAX_GAP_FRAMES) -> tuple[MarkerData, ForceData]:
    """Read markers (m) and per-foot ground reactions (N, m, N·m) from a C3D file.

    See the module docstring for frames, plate assignment and signs. With ``require_forces=False``
    a file without force platforms gives a ``ForceData`` with no feet.
    """
    path = Path(path)
    if vertical_axis not in (*AXIS_MAPS, "auto"):
        raise UserError(f"{path} (vertical_axis)", f"unknown vertical axis {vertical_axis!r}",
                        "expected \"auto\", \"z\" or \"y\"")
    c3d = _open(path)
    if vertical_axis == "auto":
        vertical_axis = plates_vertical_axis(c3d, path)
    rot = AXIS_MAPS[vertical_axis]
    markers = _markers(c3d, path, rot, max_gap_frames)

    platforms = list(c3d["data"]["platform"]) if "platform" in c3d["data"] else []
    analog_rate = float(c3d["header"]["analogs"]["frame_rate"])
    signals = bool(c3d["header"]["analogs"]["size"])
    if not platforms or not signals:
        if require_forces:
            what = (f"{len(platforms)} force platform(s) but no analog signals (ANALOG:USED = 0)" if platforms
                    else "no force platforms (FORCE_PLATFORM:USED = 0)")
            raise UserError(path, what, "give the ground reactions as an OpenSim .mot file in [forces] file")
        return markers, ForceData(time=markers.time.copy(), feet={}, rate_hz=markers.rate_hz, source=path,
                                  vertical_axis=vertical_axis)
    if not analog_rate > 0:
        raise UserError(path, "the analog rate is not a positive number")
    notes: list[str] = []
    fp = c3d["parameters"]["FORCE_PLATFORM"]
    kinds = plate_types(fp, len(platforms))
    flipped = [kistler_origin_flipped(fp, k, kinds[k]) for k in range(len(platforms))]
    if plate_feet is None:
        parts = [plate_wrench(platforms[k], k, path, rot, unloaded_n, notes, flipped[k], kinds[k])
                 for k in range(len(platforms))]
        n = parts[0][0].shape[0]
        plates = tuple(FootWrench(force=f, point=p, torque=t) for f, p, t, *_ in parts)
        corners = tuple(c for *_, c in parts)
        forces = ForceData(time=np.arange(n) / analog_rate, feet={}, rate_hz=analog_rate, source=path,
                           plates=plates, plate_corners=corners, vertical_axis=vertical_axis, notes=tuple(notes))
        return markers, forces
    mapping = _plate_map(plate_feet, len(platforms), path)
    wrenches = {k: plate_wrench(platforms[k], k, path, rot, unloaded_n, notes, flipped[k], kinds[k])
                for k in sorted(set(mapping["r"] + mapping["l"]))}
    n = next(iter(wrenches.values()))[0].shape[0]
    check_one_level({f"force platform {k}": float(w[3][1]) for k, w in wrenches.items()
                     if np.max(np.nan_to_num(w[0][:, 1]), initial=0.0) >= ON_PLATE_LOAD_N}, path)
    feet = {foot: combine_wrenches([wrenches[k][:4] for k in mapping[foot]], unloaded_n) for foot in ("r", "l")}
    forces = ForceData(time=np.arange(n) / analog_rate, feet=feet, rate_hz=analog_rate, source=path,
                       vertical_axis=vertical_axis, notes=tuple(notes))
    return markers, forces
