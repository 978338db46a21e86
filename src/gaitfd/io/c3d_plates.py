"""One C3D force platform's wrench on the foot, in gaitfd's frame and SI units (ezc3d's force, moment
and centre of pressure, mended where a file states its plate parameters another way): Kistler
plates stating their surface depth positive, plates whose ORIGIN points the other way, plates not
zeroed; and the sum of several plates under one foot."""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

import numpy as np

from gaitfd.errors import UserError
from gaitfd.io.data import FootWrench, cop_on_surface, unloaded_baseline, without_unloaded_wrench
from gaitfd.io.trc import length_scale

_FORCE_UNITS = {"n": 1.0, "newton": 1.0, "newtons": 1.0, "kn": 1e3}


def plate_normal(corners: np.ndarray) -> np.ndarray:
    """Unit normal (3,) of a plate's surface from its corners (4, 3), in their frame (0 if degenerate)."""
    normal = np.cross(corners[0] - corners[1], corners[0] - corners[3])
    return normal / (np.linalg.norm(normal) or 1.0)


def plate_axes(corners: np.ndarray) -> np.ndarray:
    """(3, 3) the plate's unit axes as columns: x from corner 2 to 1, y from corner 3 to 2, z the
    surface normal (``plate_normal``), in the frame of its corners (4, 3)."""
    x, y = corners[0] - corners[1], corners[1] - corners[2]
    return np.column_stack([x / (np.linalg.norm(x) or 1.0), y / (np.linalg.norm(y) or 1.0), plate_normal(corners)])


def plate_types(fp: Mapping, n: int) -> list[int]:
    """FORCE_PLATFORM:TYPE per plate (0 where the file does not say)."""
    try:
        kinds = [int(v) for v in np.asarray(fp["TYPE"]["value"]).reshape(-1)]
    except (KeyError, ValueError, TypeError):
        kinds = []
    return (kinds + [0] * n)[:n]


def kistler_origin_flipped(fp: Mapping, k: int, kind: int) -> bool:
    """Whether ezc3d reads plate k's sensor offsets a, b with the wrong sign: a Kistler plate
    (type 3, ``kind``) whose FORCE_PLATFORM:ORIGIN states the surface depth az0 positive (c3d.org's
    Qualisys samples). ezc3d negates the whole ORIGIN then, as is right for the vector of types 2
    and 4, but a and b are distances; the plate's moments, centre of pressure and free moment come
    out point-mirrored about the plate's centre (the forces are right)."""
    try:
        return kind == 3 and float(np.asarray(fp["ORIGIN"]["value"], dtype=float)[2, k]) > 0.0
    except (KeyError, IndexError, ValueError):
        return False


ON_PLATE_MARGIN_M = 0.05   # a centre of pressure this far beyond a plate's edge still counts as on it
ON_PLATE_LOAD_N = 100.0    # N: loaded enough for a centre of pressure to count (a plate this loaded carries a foot)


def on_plate_fraction(point: np.ndarray, force: np.ndarray, corners: np.ndarray) -> float:
    """The fraction of the samples loaded above ``ON_PLATE_LOAD_N`` whose centre of pressure
    (n, 3) lies on the plate (its rectangle, corners (4, 3), widened by ``ON_PLATE_MARGIN_M``),
    in the plate's own axes; 1.0 when fewer than 10 samples are so loaded."""
    loaded = np.abs(force[:, 1]) >= ON_PLATE_LOAD_N
    if loaded.sum() < 10:
        return 1.0
    axes = plate_axes(corners)
    local = np.abs((point[loaded] - corners.mean(axis=0)) @ axes[:, :2])
    half = 0.5 * np.array([np.linalg.norm(corners[0] - corners[1]), np.linalg.norm(corners[1] - corners[2])])
    return float(np.all(local <= half + ON_PLATE_MARGIN_M, axis=1).mean())


def _reversed_origin_moment(pf: Mapping) -> np.ndarray:
    """(n, 3) ezc3d's moment about the plate's centre (its lab frame and units) as it would be with
    the in-plane offsets of FORCE_PLATFORM:ORIGIN (the transducer's x, y from the surface centre,
    in the plate's axes, ``plate_axes``) the other way round; the depth, which no centre of
    pressure tells, is kept as ezc3d took it."""
    axes = plate_axes(np.asarray(pf["corners"], dtype=float).T)
    o = axes[:, :2] @ np.asarray(pf["origin"], dtype=float).reshape(3)[:2]
    return np.asarray(pf["moment"], dtype=float).T + 2.0 * np.cross(o, np.asarray(pf["force"], dtype=float).T)


def plate_wrench(pf: Mapping, k: int, path: Path, rot: np.ndarray, unloaded_n: float, notes: list,
                 kistler_flipped: bool = False, kind: int = 2):
    """(force, point, torque, centre, corners (4, 3)) of one plate in gaitfd's frame, SI, acting on
    the foot. ``kistler_flipped``: ezc3d took this type-3 plate's a and b negative
    (``kistler_origin_flipped``); its moments are rebuilt with them positive. A plate of type 2 or
    4 (``kind``) whose centre of pressure lies off the plate in most loaded samples, and on it with
    its ORIGIN's x, y the other way round, is read so (a split-belt treadmill's file had every centre of
    pressure 1.6 m from the feet)."""
    fscale = _FORCE_UNITS.get(str(pf["unit_force"]).strip().lower())
    if fscale is None:
        raise UserError(path, f"force platform {k}: unknown force unit {pf['unit_force']!r}", "expected N")
    pscale = length_scale(str(pf["unit_position"]), path, key=f"force platform {k} position unit")
    corners = np.asarray(pf["corners"], dtype=float).T * pscale  # (4, 3) lab
    normal = rot @ plate_normal(corners)
    if abs(normal[1]) < 0.9:
        raise UserError(path, f"force platform {k} is not horizontal in the chosen frame",
                        "wrong vertical_axis? C3D labs are usually z up (vertical_axis = \"z\")")
    force = (np.asarray(pf["force"], dtype=float).T * fscale) @ rot.T
    with np.errstate(invalid="ignore"):  # ezc3d's CoP is NaN where the plate is unloaded; replaced below
        point = (np.asarray(pf["center_of_pressure"], dtype=float).T * pscale) @ rot.T
    torque = (np.asarray(pf["Tz"], dtype=float).T * fscale * pscale) @ rot.T
    centre = rot @ corners.mean(axis=0)

    def about_origin(m_raw: np.ndarray) -> np.ndarray:   # ezc3d's moment about the centre → ours, about the origin
        return (m_raw * fscale * pscale) @ rot.T + np.cross(centre, force)

    moment = None
    if kistler_flipped:
        # ezc3d's moment about the surface centre is m_ab' + F × o with m_ab' = −m_ab (a, b negated)
        # and o = az0 along the plate's z axis: the true one is −M' + 2 F × o
        raw_f, raw_m = np.asarray(pf["force"], dtype=float).T, np.asarray(pf["moment"], dtype=float).T
        o = float(np.asarray(pf["origin"], dtype=float)[2]) * plate_normal(np.asarray(pf["corners"], dtype=float).T)
        moment = about_origin(2.0 * np.cross(raw_f, o) - raw_m)
        point, torque = cop_on_surface(force, moment, centre, unloaded_n)
        notes.append(f"{path.name}: force platform {k} (Kistler, type 3) states its surface depth positive in "
                     f"FORCE_PLATFORM:ORIGIN; its sensor offsets a, b are kept positive (ezc3d negates them "
                     f"with it, which mirrors the centre of pressure about the plate's centre)")
    elif kind in (2, 4) and "moment" in pf and "origin" in pf:
        lab_corners = corners @ rot.T
        stated = on_plate_fraction(point, force, lab_corners)
        if stated < 0.5:
            alt = about_origin(_reversed_origin_moment(pf))
            alt_point, alt_torque = cop_on_surface(force, alt, centre, unloaded_n)
            reversed_ = on_plate_fraction(alt_point, force, lab_corners)
            if reversed_ >= 0.9:
                moment, point, torque = alt, alt_point, alt_torque
                notes.append(f"{path.name}: force platform {k}'s centre of pressure lies off the plate in "
                             f"{100 * (1 - stated):.0f} % of its loaded samples with FORCE_PLATFORM:ORIGIN as "
                             f"stated, on it in {100 * reversed_:.0f} % with its x, y offsets the other way round: read so")
    baseline = unloaded_baseline(force[:, 1])
    if baseline is not None and "moment" in pf:  # not zeroed: remove the unloaded wrench, then the CoP anew
        if moment is None:
            moment = about_origin(np.asarray(pf["moment"], dtype=float).T)
        force, moment = without_unloaded_wrench(force, moment, baseline)
        point, torque = cop_on_surface(force, moment, centre, unloaded_n)
        notes.append(f"{path.name}: force platform {k} reads {baseline:.0f} N while unloaded (not zeroed): "
                     f"its unloaded wrench is subtracted")
    loaded = np.abs(force[:, 1]) >= unloaded_n
    if loaded.any() and np.median(force[loaded, 1]) < 0:
        force, torque = -force, -torque
    point[~loaded] = centre
    torque[~loaded] = 0.0
    if not (np.isfinite(force).all() and np.isfinite(point).all() and np.isfinite(torque).all()):
        raise UserError(path, f"force platform {k}: non-finite values while loaded")
    return force, point, torque, centre, corners @ rot.T


def combine_wrenches(parts, unloaded_n: float) -> FootWrench:
    """Add several plates' wrenches, ``parts`` [(force, point, torque, centre)] (n, 3) arrays and (3,);
    the CoP is recomputed on their mean surface height."""
    if len(parts) == 1:
        f, p, t, _ = parts[0]
        return FootWrench(force=f, point=p, torque=t)
    force = sum(f for f, _, _, _ in parts)
    moment = sum(np.cross(p, f) + t for f, p, t, _ in parts)  # about the origin
    centre = np.mean([c for _, _, _, c in parts], axis=0)  # its y: the mean surface height
    point, torque = cop_on_surface(force, moment, centre, unloaded_n)
    return FootWrench(force=force, point=point, torque=torque)
