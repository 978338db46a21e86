"""The ground reactions of an OpenSim .mot/.sto force table, per foot or per force plate
(``load_forces``): the columns from an ExternalLoads file (:mod:`gaitfd.io.external_loads`), from
[forces.right]/[forces.left], or from their names alone (``columns_by_name``, ``plate_columns``).

Forces are in N, points in m, torques in N·m (the OpenSim convention; no unit is stated in these
files). Force columns read from their names alone may also come as OpenSim's C3D tools write
them: a plate's fixed origin with its moments, in mm and N·mm (:func:`_in_si`).
"""

from __future__ import annotations

import os
import re
from dataclasses import replace
from pathlib import Path

import numpy as np

from gaitfd.errors import UserError
from gaitfd.io.data import (AXIS_MAPS, FootWrench, ForceData, cop_on_surface, turned_wrench, unloaded_baseline,
                            without_unloaded_wrench)
from gaitfd.io.external_loads import FEET, ForceColumns
from gaitfd.io.sto import read_sto, regular_time

#: below this vertical force (N) a NaN point of application is harmless (foot unloaded).
UNLOADED_N = 1.0
#: a plate read from a .mot carries a contact above this vertical force (N), as in gaitfd.prep.plates.
LOADED_N = 20.0
#: at a centre of pressure the torque about the horizontal axes is zero; beyond this (N·m, while
#: loaded over 5 × LOADED_N) a file's torques are moments about some other point.
HORIZONTAL_TORQUE_MAX_NM = 20.0


_SIDE_TOKEN = {"r": "r", "right": "r", "l": "l", "left": "l"}


def _words(prefix: str) -> list[str]:
    return [w for w in re.split(r"[^a-z]+", prefix.lower()) if w]


def _side(prefix: str) -> str | None:
    """"r" or "l" when a column prefix names one side (``ground_force_r_v``, ``L_GRF_F``), else None."""
    sides = {_SIDE_TOKEN[w] for w in _words(prefix) if w in _SIDE_TOKEN}
    return sides.pop() if len(sides) == 1 else None


def triples(names) -> list[str]:
    """The prefixes of the column names that come as x, y, z (or X, Y, Z) triples, sorted."""
    have = set(names)
    return sorted(n[:-1] for n in have if n[-1:] in ("x", "X")
                  and {n[:-1] + a for a in ("yz" if n[-1] == "x" else "YZ")} <= have)


def columns_by_name(names, path) -> dict[str, ForceColumns]:
    """{"r", "l": ForceColumns} from column names that say the side (OpenSim's and AddBiomechanics'
    ``ground_force_r_vx``, ``ground_force_r_px``, ``ground_torque_r_x``; ``R_GRF_Fx`` style too):
    per side one force, one point and at most one torque triple. A ``UserError`` naming what was
    found when the names do not tell."""
    found: dict[str, dict[str, list[str]]] = {"r": {}, "l": {}}
    for prefix in triples(names):
        side = _side(prefix)
        if side is None:
            continue
        words = _words(prefix)
        text = "_".join(words)
        kind = ("torque" if "torque" in text or "moment" in words or words[-1] in ("m", "t")
                else "point" if "cop" in words or words[-1] == "p" or "point" in text
                else "force" if "force" in text or "grf" in words or words[-1] in ("v", "f") else None)
        if kind:
            found[side].setdefault(kind, []).append(prefix)
    out = {}
    for foot in FEET:
        k = found[foot]
        if len(k.get("force", [])) != 1 or len(k.get("point", [])) != 1 or len(k.get("torque", [])) > 1:
            seen = ", ".join(f"{f}: {kind} {p}" for f in FEET for kind, ps in found[f].items() for p in ps)
            raise UserError(path, "the column names do not say which force, point and torque belong to which foot"
                            + (f" (found {seen})" if seen else ""),
                            "add external_loads = \"<OpenSim ExternalLoads>.xml\" or [forces.right] and "
                            "[forces.left] tables with force, point (and torque) column prefixes")
        out[foot] = ForceColumns(k["force"][0], k["point"][0], (k.get("torque") or [None])[0])
    return out


#: OpenSim's C3DFileAdapter labels each plate's force, point and moment f1, p1, m1 (f2 …).
_ADAPTER_FORCE = re.compile(r"^f(\d+)_?$")


def plate_columns(names) -> list[ForceColumns]:
    """One ForceColumns per force plate when the names pair each force with its point but say no
    side: OpenSim's ``ground_force_v`` / ``ground_force_p`` / ``ground_torque_`` (``1_…``, ``2_…``
    for the other plates), osimC3D's ``ground_force_1_v`` / ``ground_force_1_p`` /
    ``ground_moment_1_m``, C3DFileAdapter's ``f1_`` / ``p1_`` / ``m1_``. [] when there is none."""
    def order(f):  # ground_force_v, 1_ground_force_v, 2_ground_force_v …
        digits = re.findall(r"\d+", f)
        return (int(digits[0]) if digits else -1, f)

    have, out = set(triples(names)), []
    forces = [t for t in have if (t.endswith("v") and "force" in _words(t)) or _ADAPTER_FORCE.match(t)]
    for f in sorted(forces, key=order):
        if _ADAPTER_FORCE.match(f):
            point, torques = "p" + f[1:], ["m" + f[1:]]
        else:
            point, torques = f[:-1] + "p", [f.replace("force_v", "torque_"), f[:-1].replace("force", "moment") + "m"]
        if point in have:
            out.append(ForceColumns(f, point, next((t for t in torques if t != f and t in have), None)))
    return out


def _axes_as_xyz(table):
    """The table with columns named P_1, P_2, P_3 (an OpenSim Vec3 table flattened with its default
    suffixes) renamed P_x, P_y, P_z."""
    have = set(table.names)
    rename = {n: n[:-1] + "xyz"[int(n[-1]) - 1] for n in table.names
              if re.search(r"_[123]$", n) and {n[:-1] + a for a in "123"} <= have}
    if not rename:
        return table
    return replace(table, names=tuple(rename.get(n, n) for n in table.names))


MM_ABOVE_M = 30.0   # a centre of pressure farther than this from the origin (m) is in mm
FIXED_POINT_M = 1e-9


def _in_si(w: FootWrench, what: str, path: Path, notes: list) -> FootWrench:
    """A wrench read from the names alone, as OpenSim's GRF files give it: on the foot, at the centre
    of pressure, in m and N·m. OpenSim's C3D tools also write a plate's reaction on the plate
    (vertical force negative: negated), at its origin (a point that stays put while loaded: the
    centre of pressure follows from the moments), with the plate not zeroed (its unloaded wrench
    subtracted, as ``gaitfd.io.c3d`` does), in mm and N·mm (converted)."""
    force, point, torque = w.force, w.point, w.torque
    fy = force[:, 1]
    peak = float(np.max(np.abs(fy)))
    if peak < LOADED_N:
        return w
    if fy[np.argmax(np.abs(fy))] < 0:
        force, torque = -force, -torque
        notes.append(f"{path}: {what}: the vertical force is negative while loaded: read as the force on "
                     f"the plate, and turned into the force on the foot")
    loaded = np.abs(force[:, 1]) >= max(LOADED_N, 0.1 * peak)
    fixed = np.ptp(point[loaded], axis=0).max() <= FIXED_POINT_M * max(1.0, float(np.abs(point[loaded]).max()))
    if fixed and not np.any(torque[loaded]):
        raise UserError(path, f"{what}: the point of application does not move while loaded and there is no moment",
                        "give the centre of pressure, or the moments about that point")
    baseline = unloaded_baseline(force[:, 1])
    if fixed or baseline is not None:
        moment = torque + np.cross(point, force)   # about the origin
        centre = point[loaded][0] if fixed else np.median(point[loaded], axis=0)
        if baseline is not None:
            force, moment = without_unloaded_wrench(force, moment, baseline)
            notes.append(f"{path}: {what} reads {baseline:.0f} N while unloaded (not zeroed): its unloaded "
                         f"wrench is subtracted")
        point, torque = cop_on_surface(force, moment, centre, UNLOADED_N)
        if fixed:
            notes.append(f"{path}: {what}: the point of application is fixed (a plate's origin): the centre of "
                         f"pressure is computed from the moments, on the horizontal plane through that point")
        loaded = np.abs(force[:, 1]) >= max(LOADED_N, 0.1 * peak)
    far = float(np.abs(point[loaded][:, [0, 2]]).max())
    if far > MM_ABOVE_M:
        point, torque = point * 1e-3, torque * 1e-3
        notes.append(f"{path}: {what}: points read as mm and moments as N·mm (in m, the centre of pressure "
                     f"would lie {far:.0f} m from the origin)")
    return FootWrench(force=force, point=point, torque=torque)


PLATE_MARGIN_M = 0.1  # a plate read from a .mot is the box its loaded CoP covers, this much wider


def _wrench(table, cols: ForceColumns, path: Path) -> FootWrench:
    def block(prefix: str) -> np.ndarray:
        return np.column_stack([table.column(prefix + a) for a in "xyz"])

    force, point = block(cols.force_identifier), block(cols.point_identifier)
    torque = block(cols.torque_identifier) if cols.torque_identifier else np.zeros_like(force)
    unloaded = np.abs(force[:, 1]) < UNLOADED_N
    for arr in (point, torque):
        arr[np.isnan(arr).any(axis=1) & unloaded] = 0.0
    for arr, prefix in ((force, cols.force_identifier), (point, cols.point_identifier),
                        (torque, cols.torque_identifier)):
        bad = ~np.isfinite(arr)
        if bad.any():
            r, c = np.argwhere(bad)[0]
            raise UserError(path, f"column {prefix}{'xyz'[c]} is not finite at t = {table.time[r]:g} s")
    return FootWrench(force=force, point=point, torque=torque)


def _free_moment_only(w: FootWrench, what: str, path: Path, notes: list) -> FootWrench:
    """The wrench with its torque's horizontal components zeroed, with a note, where they exceed
    HORIZONTAL_TORQUE_MAX_NM while loaded (y up): at a centre of pressure only the vertical free
    moment is left, and a planar model would take the rest (about the lateral axis) as an ankle
    moment. AddBiomechanics' export of Camargo et al.'s walks gives the centre of pressure with
    moments up to 1,538 N·m about the horizontal axes; inverse dynamics then had joint moments of
    1,700 N·m."""
    loaded = w.force[:, 1] > 5.0 * LOADED_N
    horizontal = np.abs(w.torque[loaded][:, [0, 2]]) if loaded.any() else np.zeros((0, 2))
    peak = float(horizontal.max()) if horizontal.size else 0.0
    if peak <= HORIZONTAL_TORQUE_MAX_NM:
        return w
    notes.append(f"{path}: {what}: its torque about the horizontal axes reaches {peak:.0f} N·m while loaded, "
                 f"where a centre of pressure has none (moments about another point?): only the vertical "
                 f"free moment is kept; check the file")
    torque = w.torque.copy()
    torque[:, [0, 2]] = 0.0
    return replace(w, torque=torque)


def _outline(w: FootWrench, on_N: float = LOADED_N) -> np.ndarray:
    """(4, 3) m corners of the horizontal box the plate's loaded CoP covers, PLATE_MARGIN_M wider."""
    loaded = w.force[:, 1] >= on_N
    cop = w.point[loaded] if loaded.any() else w.point[:1]
    lo, hi = cop[:, [0, 2]].min(axis=0) - PLATE_MARGIN_M, cop[:, [0, 2]].max(axis=0) + PLATE_MARGIN_M
    y = float(np.median(cop[:, 1]))
    return np.array([[hi[0], y, hi[1]], [lo[0], y, hi[1]], [lo[0], y, lo[1]], [hi[0], y, lo[1]]])


def _up_axis(wrenches: dict[str, FootWrench], path: Path) -> str:
    """"y" or "z": the axis every loaded force {columns: wrench} is largest along (a force never
    above 100 N says nothing); a ``UserError`` when one is largest along x, or they disagree."""
    axes = {}
    for name, w in wrenches.items():
        rms = np.sqrt(np.nanmean(np.square(w.force), axis=0))
        if np.nanmax(np.abs(w.force)) > 100.0:
            axes[name] = "xyz"[int(np.argmax(rms))]
            if axes[name] == "x":
                raise UserError(path, f"the force columns {name}… are largest along x ({rms[0]:.0f} N RMS, "
                                      f"{max(rms[1], rms[2]):.0f} N along y or z): neither y nor z is up",
                                "write the forces in OpenSim's frame (y up), as the markers")
    if len(set(axes.values())) > 1:
        raise UserError(path, "the forces are not up along one axis: " + ", ".join(f"{n}… along {a}" for n, a in axes.items()),
                        "write every force in one lab frame")
    return next(iter(axes.values()), "y")


def load_forces(mot_path: str | os.PathLike,
                columns: dict[str, ForceColumns] | list[ForceColumns] | None) -> ForceData:
    """Read the ground reactions from an OpenSim .mot/.sto file (N, m, N·m, ground), per foot.
    ``columns`` None: from the column names (:func:`columns_by_name`); names that say no side but
    pair forces with points (:func:`plate_columns`) give force plates instead, which
    ``gaitfd.prep.plates`` hands to the feet standing on them (each plate's outline: the box its
    loaded centre of pressure covers); a list: those columns are the plates (an ExternalLoads file
    with several forces on one foot, :func:`gaitfd.io.external_loads.read_external_loads`).

    Forces largest along z (a z-up lab, as OpenSim's C3DFileAdapter writes it) are turned into
    OpenSim's frame, y up (``AXIS_MAPS["z"]``, with a note; ``vertical_axis`` "z"); largest along x
    is an error. A NaN point of application is replaced by 0 where the foot carries less than
    ``UNLOADED_N`` (its torque then set to 0 too); any other NaN is an error.
    """
    path = Path(mot_path)
    table = read_sto(path)
    plates, notes, from_names = [], [], columns is None
    xml_plates = isinstance(columns, list)
    if xml_plates:
        plates, columns = columns, {}
    elif columns is None:
        table = _axes_as_xyz(table)
        plates = [] if any(map(_side, triples(table.names))) else plate_columns(table.names)
        columns = {} if plates else columns_by_name(table.names, path)
    for key, cols in [*columns.items(), *((f"plate {k}", c) for k, c in enumerate(plates))]:
        for name in cols.columns():
            if not table.has(name):
                what = f"the {'right' if key == 'r' else 'left'} foot's" if key in FEET else f"{key}'s"
                raise UserError(path, f"no column {name!r} ({what} force data)",
                                "check the identifiers in the ExternalLoads file or [forces.right]/[forces.left]")
    if table.time.size < 2:
        raise UserError(path, "force data needs at least 2 rows")
    step = np.diff(table.time)
    if np.any(step <= 0):
        k = int(np.flatnonzero(step <= 0)[0])
        raise UserError(path, f"time is not increasing: row {k + 2} has t = {table.time[k + 1]:g} s "
                              f"after t = {table.time[k]:g} s")
    time, rate = regular_time(table.time)
    raw = {c.force_identifier: _wrench(table, c, path) for c in (*columns.values(), *plates)}
    axis = _up_axis(raw, path)
    if axis == "z":
        raw = {k: turned_wrench(w, AXIS_MAPS["z"]) for k, w in raw.items()}
        notes.append(f"{path}: the forces are largest along z (a z-up lab): turned into OpenSim's frame, "
                     f"y up ((x, y, z) → (x, z, −y))")
    vertical = "z" if axis == "z" else None

    def checked(w: FootWrench, what: str) -> FootWrench:   # from the names alone: maybe a C3D tool's form
        return _free_moment_only(_in_si(w, what, path, notes) if from_names else w, what, path, notes)

    if plates:
        wrenches = tuple(checked(raw[c.force_identifier], f"plate {c.force_identifier}") for c in plates)
        why = ("the ExternalLoads file applies several forces to one foot ("
               + ", ".join(f"{c.force_identifier} on {c.body}" for c in plates) + "): read as force plates"
               if xml_plates else "the force columns' names say no side")
        notes.insert(0, f"{path}: {why}: {len(plates)} force plate(s) "
                        f"({', '.join(c.force_identifier for c in plates)}) go to the feet standing on them")
        return ForceData(time=time, feet={}, rate_hz=rate, source=path, plates=wrenches,
                         plate_corners=tuple(_outline(w) for w in wrenches), vertical_axis=vertical,
                         notes=tuple(notes))
    feet = {foot: checked(raw[cols.force_identifier], f"the {'right' if foot == 'r' else 'left'} foot's force")
            for foot, cols in columns.items()}
    return ForceData(time=time, feet=feet, rate_hz=rate, source=path, vertical_axis=vertical, notes=tuple(notes))
