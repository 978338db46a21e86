"""feet.toml: the soles and contact law of ``gaitfd.contact.foot`` as a commented TOML file
(written exactly, floats by repr; read with every problem a one-line UserError naming the key)."""

from __future__ import annotations

import math
import os
import tomllib
from dataclasses import fields
from pathlib import Path

import numpy as np

from gaitfd.errors import UserError
from gaitfd.io.atomic import atomic_write_text

from .foot import (
    N_KNOTS, OPTIONAL_PARAMS, SIDES, TOE_KEYS, ContactParams, Feet, FootShape, _param_problem,
    _toe_problem,
)


_PARAM_COMMENTS = {
    "k_h": "N/m^(3h)  hyper-volumetric pseudo-stiffness: f_n = k_h V^h + a_h V v_cn",
    "h": "-         volumetric exponent",
    "a_h": "N*s/m^4   damping (a_h V v_cn in N; V in m^3, v_cn in m/s)",
    "mu_f": "-         asymptotic friction coefficient: f_t = -mu_f atan(v_ct/v_s) f_n",
    "v_s": "m/s       friction shape velocity",
    "stiction_m": "m         stick-slip: bristle deflection at full friction (0: the paper's law)",
    "n_sole_points": "-         sole samples per foot (polyline clipped exactly at the ground)",
}


def _fmt(v: float) -> str:
    return repr(float(v))


def format_feet_toml(feet: Feet, comments: str | list[str] | tuple[str, ...] = ()) -> str:
    """The text of a feet.toml for ``feet`` (``comments``: extra lines for the header)."""
    if isinstance(comments, str):
        comments = comments.splitlines()
    lines = ["# gaitfd feet: foot-ground contact model (Mouzo et al. 2015, eq. 3 and Table 1)"]
    lines += [f"# {c}".rstrip() for c in comments]
    lines += [
        "#",
        "# Foot frame: origin at the ankle joint centre, x forward along the sole, y up (m).",
        "# Sole: natural cubic spline through the points (x[i], y[i]), heel to toe.",
        "# V = penetrated area x 1 m (planar model), in m^3.",
        "",
        "[contact]",
    ]
    p = feet.params
    for f in fields(p):
        v = getattr(p, f.name)
        text = str(int(v)) if f.name == "n_sole_points" else _fmt(v)
        lines.append(f"{f.name + ' = ' + text:<28}# {_PARAM_COMMENTS[f.name]}")
    for side, label in zip(SIDES, ("right", "left")):
        s = feet.shape(side)
        lines += [
            "",
            f"[feet.{side}]  # {label} foot",
            "x = [" + ", ".join(_fmt(v) for v in s.x) + "]  # m, foot frame",
            "y = [" + ", ".join(_fmt(v) for v in s.y) + "]  # m, foot frame",
        ]
        if s.toe_m > 0:
            lines += [f"toe_m = {_fmt(s.toe_m)}  # m, toe plate beyond the sole's end (hinged there)",
                      f"toe_ratio = {_fmt(s.toe_ratio)}  # -, of the foot's plantarflexion the toe follows",
                      f"toe_angle_rad = {_fmt(s.toe_angle_rad)}  # rad, the toe's direction (foot frame)"]
    return "\n".join(lines) + "\n"


def write_feet_toml(path: str | os.PathLike, feet: Feet,
                    comments: str | list[str] | tuple[str, ...] = ()) -> Path:
    """Write ``feet`` to ``path`` atomically (floats exactly, by repr); returns the path."""
    return atomic_write_text(path, format_feet_toml(feet, comments))


def _keys(where: str, table: dict, name: str, required: tuple[str, ...],
          optional: tuple[str, ...] = ()) -> None:
    for key in table:
        if key not in required and key not in optional:
            full = f"{name}.{key}" if name else key
            raise UserError(where, f"{full}: unknown key",
                            f"expected {', '.join(required + optional)}")
    for key in required:
        if key not in table:
            full = f"{name}.{key}" if name else key
            raise UserError(where, f"{full}: missing")


def _table(where: str, v, name: str) -> dict:
    if not isinstance(v, dict):
        raise UserError(where, f"{name}: must be a table, got {type(v).__name__}")
    return v


def _number_list(where: str, v, key: str) -> np.ndarray:
    if not isinstance(v, list):
        raise UserError(where, f"{key}: must be an array of numbers (m)")
    for i, e in enumerate(v):
        if isinstance(e, bool) or not isinstance(e, (int, float)):
            raise UserError(where, f"{key}[{i}]: must be a number, got {e!r}")
        if not math.isfinite(e):
            raise UserError(where, f"{key}[{i}]: must be finite, got {e}")
    return np.array(v, dtype=np.float64)


def parse_feet_toml(text: str, where: str = "feet.toml") -> Feet:
    """Parse and validate the text of a feet.toml; every problem is a UserError naming the key."""
    try:
        doc = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise UserError(where, f"not valid TOML: {exc}") from None
    _keys(where, doc, "", ("contact", "feet"))
    contact = _table(where, doc["contact"], "contact")
    names = tuple(f.name for f in fields(ContactParams) if f.name not in OPTIONAL_PARAMS)
    _keys(where, contact, "contact", names, OPTIONAL_PARAMS)
    for key in contact:
        problem = _param_problem(key, contact[key])
        if problem:
            raise UserError(where, f"contact.{key}: {problem}")
    params = ContactParams(**contact)
    feet_t = _table(where, doc["feet"], "feet")
    _keys(where, feet_t, "feet", SIDES)
    shapes = {}
    for side in SIDES:
        t = _table(where, feet_t[side], f"feet.{side}")
        _keys(where, t, f"feet.{side}", ("x", "y"), TOE_KEYS)
        x = _number_list(where, t["x"], f"feet.{side}.x")
        y = _number_list(where, t["y"], f"feet.{side}.y")
        if x.size < 4:
            raise UserError(where, f"feet.{side}.x: {x.size} points, need at least 4",
                            f"the paper uses {N_KNOTS}")
        if y.size != x.size:
            raise UserError(where, f"feet.{side}.y: {y.size} values for {x.size} in "
                            f"feet.{side}.x", "give one ordinate per abscissa")
        bad = np.flatnonzero(np.diff(x) <= 0)
        if bad.size:
            raise UserError(where, f"feet.{side}.x: not strictly increasing at index "
                            f"{bad[0] + 1}", "list the points from heel to toe")
        toe = {}
        for key in TOE_KEYS:
            if key in t:
                problem = _toe_problem(key, t[key])
                if problem:
                    raise UserError(where, f"feet.{side}.{key}: {problem}")
                toe[key] = t[key]
        shapes[side] = FootShape(x, y, **toe)
    return Feet(shapes["r"], shapes["l"], params)


def read_feet_toml(path: str | os.PathLike) -> Feet:
    """Read and validate a feet.toml (see ``format_feet_toml``); problems are UserErrors."""
    from gaitfd.io.sto import read_text_file

    return parse_feet_toml(read_text_file(path, kind="feet TOML file"), where=str(path))
