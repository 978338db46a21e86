"""The subject's planar model and motions for OpenSim: an ``.osim`` model (OpenSim 4 format) and
``.mot`` coordinate files, so a results folder opens in the OpenSim GUI.

The model is gaitfd's, unchanged: the trunk hangs from ground by a planar joint (coordinates
``trunk`` rotation about z, ``x``, ``y`` translations in the ground frame, at the hip joint centre),
every other segment by a pin joint about z at its joint centre, with the subject's masses, mass
centres and sagittal inertias (the two other principal moments, which a planar motion never
uses, are set equal to it). Coordinate names and signs are gaitfd's (angles counter-clockwise seen
from the right, as OpenSim). Right/left joints are drawn ``LATERAL_M`` apart along z (display
only: every rotation is about z, so x and y are unaffected). Segments are drawn as cylinders, the
soles as meshes (``<side>_sole.vtp``) and the model points as markers.
"""

from __future__ import annotations

import math
from pathlib import Path
from xml.sax.saxutils import escape

import numpy as np

from .io.atomic import atomic_write_text
from .io.sto import read_sto, write_sto

FOLDER = "opensim"
MODEL_FILE = "gaitfd_model.osim"
#: display offsets (m, along z = the subject's right) of the joints of right/left limbs
LATERAL_M = {"hip": 0.085, "shoulder": 0.18}
_COLOR = {"r": "0.85 0.35 0.3", "l": "0.3 0.45 0.85", "": "0.6 0.6 0.6"}


def _v(*xs) -> str:
    return " ".join(repr(float(x)) for x in xs)


def _side(name: str) -> str:
    return name[0] if name[:2] in ("r_", "l_") else ""


def _lateral(model, i: int) -> float:
    """z of segment i's joint in its parent frame (m): the hips and shoulders of each side."""
    name = model.segment_names[i]
    if model.parent[i] != 0 or not _side(name):
        return 0.0
    w = LATERAL_M["hip"] if name.endswith("thigh") else LATERAL_M["shoulder"]
    return w if _side(name) == "r" else -w


def _stick(model, i: int) -> str:
    """A cylinder from the segment's joint to its tip, on an offset frame of the body."""
    tip = model.tip[i]
    length = float(np.hypot(*tip))
    if length < 1e-6:
        return ""
    angle = math.atan2(tip[1], tip[0]) - math.pi / 2  # cylinders lie along their frame's y
    name = model.segment_names[i]
    return (f'<PhysicalOffsetFrame name="{name}_stick"><socket_parent>..</socket_parent>'
            f"<translation>{_v(tip[0] / 2, tip[1] / 2, 0)}</translation>"
            f"<orientation>{_v(0, 0, angle)}</orientation><attached_geometry>"
            f'<Cylinder name="{name}_cylinder"><Appearance><color>{_COLOR[_side(name)]}</color>'
            f"</Appearance><radius>{0.02 if name == 'trunk' else 0.015}</radius>"
            f"<half_height>{length / 2!r}</half_height></Cylinder></attached_geometry>"
            "</PhysicalOffsetFrame>")


def _body(model, i: int, soles: dict) -> str:
    name = model.segment_names[i]
    I = float(model.inertia[i])
    mesh = ""
    side = next((f for f, s in model.feet.items() if s == i), None)
    if side in soles:
        mesh = (f'<attached_geometry><Mesh name="{side}_sole"><Appearance><color>0.2 0.2 0.2'
                f"</color></Appearance><mesh_file>{soles[side]}</mesh_file></Mesh></attached_geometry>")
    return (f'<Body name="{name}"><mass>{float(model.mass[i])!r}</mass>'
            f"<mass_center>{_v(*model.com[i], 0)}</mass_center><inertia>{_v(I, I, I, 0, 0, 0)}</inertia>"
            f"{mesh}<components>{_stick(model, i)}</components></Body>")


def _coordinate(name: str, rotational: bool) -> str:
    lo, hi = (-math.pi, math.pi) if rotational else (-1000.0, 1000.0)
    return (f'<Coordinate name="{name}"><default_value>0</default_value><range>{_v(lo, hi)}</range>'
            "<clamped>false</clamped><locked>false</locked></Coordinate>")


def _joint(model, i: int) -> str:
    name = model.segment_names[i]
    if i == 0:
        coords = _coordinate(model.coord_names[2], True) + _coordinate(model.coord_names[0], False) \
            + _coordinate(model.coord_names[1], False)
        return (f'<PlanarJoint name="ground_{name}"><socket_parent_frame>/ground</socket_parent_frame>'
                f"<socket_child_frame>/bodyset/{name}</socket_child_frame>"
                f"<coordinates>{coords}</coordinates></PlanarJoint>")
    parent = model.segment_names[model.parent[i]]
    j = model.joint[i]
    coord = model.coord_names[2 + i]
    return (f'<PinJoint name="{coord}"><socket_parent_frame>{name}_joint_in_{parent}</socket_parent_frame>'
            f"<socket_child_frame>/bodyset/{name}</socket_child_frame>"
            f"<coordinates>{_coordinate(coord, True)}</coordinates><frames>"
            f'<PhysicalOffsetFrame name="{name}_joint_in_{parent}"><socket_parent>/bodyset/{parent}'
            f"</socket_parent><translation>{_v(j[0], j[1], _lateral(model, i))}</translation>"
            f"<orientation>0 0 0</orientation></PhysicalOffsetFrame></frames></PinJoint>")


def _markers(model) -> str:
    out = []
    for name, seg, p in zip(model.point_names, model.point_seg, model.point_local):
        out.append(f'<Marker name="{escape(name)}"><socket_parent_frame>/bodyset/{model.segment_names[seg]}'
                   f"</socket_parent_frame><location>{_v(p[0], p[1], 0)}</location><fixed>false</fixed></Marker>")
    return "".join(out)


def osim_text(model, soles: dict | None = None, title: str = "") -> str:
    """The OpenSim 4 model (XML text) of a gaitfd Model; ``soles`` {side: mesh file name}."""
    soles = soles or {}
    bodies = "".join(_body(model, i, soles) for i in range(model.nseg))
    joints = "".join(_joint(model, i) for i in range(model.nseg))
    floor = ('<attached_geometry><Brick name="floor"><Appearance><color>0.85 0.85 0.8</color>'
             "<opacity>0.5</opacity></Appearance><half_lengths>50 0.0005 0.5</half_lengths></Brick>"
             "</attached_geometry>")
    return ('<?xml version="1.0" encoding="UTF-8" ?>\n<OpenSimDocument Version="40000">\n'
            f'<Model name="{escape(model.name or "gaitfd")}"><credits>gaitfd planar 12-segment model'
            f"{escape(' of ' + title) if title else ''}</credits><length_units>meters</length_units>"
            f"<force_units>N</force_units><gravity>{_v(0, -model.gravity, 0)}</gravity>"
            f'<Ground name="ground">{floor}</Ground><BodySet name="bodyset"><objects>{bodies}</objects>'
            f'</BodySet><JointSet name="jointset"><objects>{joints}</objects></JointSet>'
            f'<MarkerSet name="markerset"><objects>{_markers(model)}</objects></MarkerSet></Model>\n'
            "</OpenSimDocument>\n")


def sole_vtp(shape, n: int = 60, half_width_m: float = 0.045) -> str:
    """VTK PolyData (XML) of a sole: the foot region between the sole spline and the ankle's
    height, extruded ±half_width_m along z (m, foot frame), as quads."""
    sole = shape.sole(n)
    top = max(0.0, float(sole[:, 1].max()) + 0.01)
    outline = np.vstack([sole, np.column_stack([sole[::-1, 0], np.full(n, top)])])  # 2n, ccw
    m = len(outline)
    pts = np.vstack([np.column_stack([outline, np.full(m, z)]) for z in (half_width_m, -half_width_m)])
    quads = [(k, (k + 1) % m, m + (k + 1) % m, m + k) for k in range(m)]           # the rim
    for z0 in (0, m):                                                               # both faces
        quads += [(z0 + k, z0 + k + 1, z0 + 2 * n - 2 - k, z0 + 2 * n - 1 - k) for k in range(n - 1)]
    conn = " ".join(str(i) for q in quads for i in q)
    offs = " ".join(str(4 * (k + 1)) for k in range(len(quads)))
    xyz = " ".join(f"{v:.6f}" for v in pts.ravel())
    return ('<?xml version="1.0"?>\n<VTKFile type="PolyData" version="0.1" byte_order="LittleEndian">'
            f'<PolyData><Piece NumberOfPoints="{len(pts)}" NumberOfVerts="0" NumberOfLines="0" '
            f'NumberOfStrips="0" NumberOfPolys="{len(quads)}"><Points><DataArray type="Float32" '
            f'NumberOfComponents="3" format="ascii">{xyz}</DataArray></Points><Polys>'
            f'<DataArray type="Int32" Name="connectivity" format="ascii">{conn}</DataArray>'
            f'<DataArray type="Int32" Name="offsets" format="ascii">{offs}</DataArray></Polys>'
            "</Piece></PolyData></VTKFile>\n")


def write_mot(path: Path, model, t, z, name: str) -> Path:
    """Coordinates z (n, 14) (m, rad) at times t (s) as an OpenSim motion (angles in degrees)."""
    data = np.array(z, float)
    data[:, 2:] = np.rad2deg(data[:, 2:])
    return write_sto(path, t, model.coord_names, data, name=name, in_degrees=True,
                     units="x, y in m; angles in deg")


def export_opensim(results_dir: str | Path) -> list[Path]:
    """Write ``<results_dir>/opensim/``: the model, the soles and one .mot per motion found
    (``reference.mot`` of the captured motion, ``case<K>.mot`` of each simulated case, ``ik.mot`` of
    the whole capture). Returns the paths written."""
    from .contact.feet_toml import read_feet_toml
    from .model.io import read_model_toml

    d = Path(results_dir)
    model = read_model_toml(d / "model.toml")
    out = d / FOLDER
    out.mkdir(exist_ok=True)
    written, soles = [], {}
    if (d / "feet.toml").exists():
        feet = read_feet_toml(d / "feet.toml")
        for side in ("r", "l"):
            soles[side] = f"{side}_sole.vtp"
            written.append(atomic_write_text(out / soles[side], sole_vtp(feet.shape(side))))
    written.insert(0, atomic_write_text(out / MODEL_FILE, osim_text(model, soles, d.name)))
    motions = [("ik.sto", "ik.mot")] + [("reference_kinematics.sto", "reference.mot")]
    motions += [(f"case{k}_kinematics.sto", f"case{k}.mot") for k in (1, 2, 3)]
    for src, dst in motions:
        if (d / src).exists():
            tab = read_sto(d / src)
            z = np.array(tab.data[:, [tab.names.index(c) for c in model.coord_names]], float)
            if tab.in_degrees:
                z[:, 2:] = np.deg2rad(z[:, 2:])
            written.append(write_mot(out / dst, model, tab.time, z, dst[:-4]))
    return written


def cmd_export_opensim(args, rep) -> int:
    """gaitfd export-opensim DIR."""
    from .errors import UserError

    d = Path(args.dir)
    if not (d / "model.toml").is_file():
        raise UserError(str(d), "holds no model.toml", "give a results folder written by 'gaitfd simulate' or 'gaitfd run'")
    with rep.stage("OpenSim model and motions"):
        paths = export_opensim(d)
    rep.info(f"open {d / FOLDER / MODEL_FILE} in OpenSim, then load the motions: "
             + ", ".join(p.name for p in paths if p.suffix == ".mot"))
    return 0
