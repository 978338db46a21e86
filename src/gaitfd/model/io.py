"""The model as a file: write/read a model TOML (every parameter, SI units) and a printable table."""

from __future__ import annotations

import tomllib
from pathlib import Path

import numpy as np

from ..errors import UserError
from ..io.atomic import atomic_write_text
from .segments import Model


def _arr(a) -> str:
    return "[" + ", ".join(_arr(v) if np.ndim(v) else repr(float(v)) for v in a) + "]"


def format_model_toml(model: Model) -> str:
    lines = [
        "# gaitfd planar model. Units: m, kg, kg·m², m/s². Frames: see gaitfd.model.segments.",
        f"name = {model.name!r}".replace("'", '"'),
        f"gravity = {model.gravity!r}",
        "feet = { " + ", ".join(f'{k} = {v}' for k, v in model.feet.items()) + " }",
        "",
    ]
    for i, s in enumerate(model.segment_names):
        lines += [
            "[[segment]]",
            f'name = "{s}"',
            f'coordinate = "{model.coord_names[2 + i] if i else "x, y, " + model.coord_names[2]}"',
            f"parent = {int(model.parent[i])}",
            f"joint_m = {_arr(model.joint[i])}            # proximal joint in the parent's frame",
            f"mass_kg = {float(model.mass[i])!r}",
            f"com_m = {_arr(model.com[i])}              # centre of mass in the segment's frame",
            f"inertia_kgm2 = {float(model.inertia[i])!r}   # about the CoM",
            f"tip_m = {_arr(model.tip[i])}",
            "",
        ]
    for kind, names, seg, loc in (("point", model.point_names, model.point_seg, model.point_local),
                                  ("marker", model.marker_names, model.marker_seg, model.marker_local)):
        for n, s, l in zip(names, seg, loc):
            lines += [f"[[{kind}]]", f'name = "{n}"', f"segment = {int(s)}", f"local_m = {_arr(l)}", ""]
    return "\n".join(lines)


def write_model_toml(path, model: Model) -> Path:
    return atomic_write_text(path, format_model_toml(model))


def read_model_toml(path) -> Model:
    path = Path(path)
    try:
        d = tomllib.loads(path.read_text())
    except FileNotFoundError:
        raise UserError(str(path), "not found", "give an existing model file") from None
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as e:
        raise UserError(str(path), f"not a valid model TOML ({e})", "write it with 'gaitfd model --write'") from None
    try:
        segs = d["segment"]
        names = tuple(s["name"] for s in segs)
        from .segments import COORDINATES

        coords = COORDINATES if len(names) == 12 else ("x", "y", *[s["name"] for s in segs])
        pts = d.get("point", [])
        mks = d.get("marker", [])
        return Model(
            name=d["name"], segment_names=names, coord_names=coords,
            parent=[s["parent"] for s in segs], joint=[s["joint_m"] for s in segs],
            mass=[s["mass_kg"] for s in segs], com=[s["com_m"] for s in segs],
            inertia=[s["inertia_kgm2"] for s in segs], tip=[s["tip_m"] for s in segs],
            point_names=tuple(p["name"] for p in pts), point_seg=np.array([p["segment"] for p in pts], np.int64),
            point_local=np.array([p["local_m"] for p in pts], float).reshape(-1, 2),
            marker_names=tuple(p["name"] for p in mks), marker_seg=np.array([p["segment"] for p in mks], np.int64),
            marker_local=np.array([p["local_m"] for p in mks], float).reshape(-1, 2),
            feet=dict(d.get("feet", {})), gravity=float(d.get("gravity", 9.81)),
        )
    except (KeyError, TypeError, ValueError) as e:
        raise UserError(str(path), f"invalid model ({e})", "write it with 'gaitfd model --write'") from None


def format_model_table(model: Model) -> str:
    """A one-screen table: segment, parent, length, mass, CoM, inertia."""
    head = f"{'segment':<12} {'parent':<12} {'length m':>9} {'mass kg':>8} {'CoM x,y (m)':>16} {'I kg·m²':>9}"
    rows = [f"model {model.name}: {model.nseg} segments, {model.ndof} coordinates, {model.total_mass:.1f} kg", head,
            "-" * len(head)]
    for i, s in enumerate(model.segment_names):
        p = model.segment_names[model.parent[i]] if model.parent[i] >= 0 else "(base)"
        L = float(np.hypot(*model.tip[i]))
        c = model.com[i]
        rows.append(f"{s:<12} {p:<12} {L:>9.3f} {model.mass[i]:>8.2f} {c[0]:>7.3f},{c[1]:>7.3f}  {model.inertia[i]:>9.4f}")
    rows.append(f"{len(model.marker_names)} markers fixed to segments; RMSE points: {', '.join(model.point_names)}")
    return "\n".join(rows)
