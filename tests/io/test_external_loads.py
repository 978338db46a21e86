"""ExternalLoads XML → per-foot column prefixes, and the force table built from them."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from gaitfd.errors import UserError
from gaitfd.io.external_loads import ForceColumns, foot_of_body, read_external_loads
from gaitfd.io.force_table import load_forces
from gaitfd.io.trial import default_trial_path

DATA = default_trial_path().parent
XML = DATA / "subject01_walk_grf.xml"
MOT = DATA / "subject01_walk_grf.mot"


def _force(name, body, prefix="", disabled="false"):
    return f"""<ExternalForce name="{name}">
  <isDisabled>{disabled}</isDisabled>
  <applied_to_body>{body}</applied_to_body>
  <force_expressed_in_body>ground</force_expressed_in_body>
  <point_expressed_in_body>ground</point_expressed_in_body>
  <force_identifier>{prefix}ground_force_v</force_identifier>
  <point_identifier>{prefix}ground_force_p</point_identifier>
  <torque_identifier>{prefix}ground_torque_</torque_identifier>
</ExternalForce>"""


def _xml(tmp_path, *forces, name="loads.xml"):
    path = tmp_path / name
    path.write_text('<?xml version="1.0" encoding="UTF-8" ?>\n<OpenSimDocument Version="30000">'
                    '<ExternalLoads name="x"><objects>' + "".join(forces) + "</objects></ExternalLoads>"
                    "</OpenSimDocument>\n")
    return path


def test_shipped_xml():
    cols = read_external_loads(XML)
    assert list(cols) == ["r", "l"]
    assert cols["r"] == ForceColumns("ground_force_v", "ground_force_p", "ground_torque_", "calcn_r")
    assert cols["l"].force_identifier == "1_ground_force_v"
    assert cols["l"].point_identifier == "1_ground_force_p"
    assert cols["l"].torque_identifier == "1_ground_torque_"
    assert cols["r"].columns()[:3] == ["ground_force_vx", "ground_force_vy", "ground_force_vz"]


def test_load_shipped_forces():
    f = load_forces(MOT, read_external_loads(XML))
    assert f.time.shape == (1501,) and f.rate_hz == pytest.approx(600.0)
    np.testing.assert_allclose(f.time, np.arange(1501) / 600.0, atol=1e-12)
    assert f.feet["r"].force[:, 1].max() == pytest.approx(804.86, abs=0.01)
    assert f.feet["l"].force[:, 1].max() == pytest.approx(810.84, abs=0.01)
    # first row: 1_ground_force_px = 0.81009656, ground_torque_y = 13.53783445
    assert f.feet["l"].point[0, 0] == pytest.approx(0.81009656)
    assert f.feet["r"].torque[0, 1] == pytest.approx(13.53783445)
    assert np.all(f.feet["r"].point[:, 1] == -0.0075)


@pytest.mark.parametrize("body,foot", [("calcn_r", "r"), ("calcn_l", "l"), ("foot_r", "r"), ("toes_l", "l"),
                                       ("r_foot", "r"), ("calcnR", "r"), ("footl", "l"), ("Foot_Left", "l"),
                                       ("pelvis", None), ("calcn", None)])
def test_foot_of_body(body, foot):
    assert foot_of_body(body) == foot


def test_disabled_force_is_skipped_and_other_bodies_work(tmp_path):
    path = _xml(tmp_path, _force("a", "foot_l", "1_"), _force("old", "calcn_r", "9_", disabled="true"),
                _force("b", "toes_r"))
    cols = read_external_loads(path)
    assert cols["r"].force_identifier == "ground_force_v" and cols["r"].body == "toes_r"
    assert cols["l"].force_identifier == "1_ground_force_v"


def test_malformed_xml(tmp_path):
    path = tmp_path / "broken.xml"
    path.write_text("<OpenSimDocument><ExternalLoads><objects></ExternalLoads>")
    with pytest.raises(UserError) as e:
        read_external_loads(path)
    assert "broken.xml" in e.value.where and e.value.what.startswith("malformed XML") and "line 1" in e.value.what


def test_doctype_refused(tmp_path):
    path = tmp_path / "evil.xml"
    path.write_text('<?xml version="1.0"?><!DOCTYPE x [<!ENTITY a "aaaa">]><x>&a;</x>')
    with pytest.raises(UserError) as e:
        read_external_loads(path)
    assert "evil.xml" in e.value.where and "DOCTYPE or ENTITY" in e.value.what


def test_no_external_force(tmp_path):
    with pytest.raises(UserError) as e:
        read_external_loads(_xml(tmp_path))
    assert e.value.what == "no <ExternalForce> element"


def test_several_forces_on_one_foot_are_force_plates(tmp_path):
    """OpenSim adds the forces applied to one body (one ExternalForce per plate of a walkway);
    AddBiomechanics writes every plate on talus_r. Either way: every enabled force, as a plate."""
    path = _xml(tmp_path, _force("right", "calcn_r"), _force("left", "calcn_l", "1_"),
                _force("again", "toes_r", "2_"))
    plates = read_external_loads(path)
    assert isinstance(plates, list) and [c.body for c in plates] == ["calcn_r", "calcn_l", "toes_r"]
    assert sorted(c.force_identifier for c in plates) == ["1_ground_force_v", "2_ground_force_v", "ground_force_v"]
    # all on one foot, none on the other: plates as well (the feet standing on them take them)
    assert len(read_external_loads(_xml(tmp_path, _force("a", "talus_r"), _force("b", "talus_r", "1_")))) == 2


def test_a_foot_missing(tmp_path):
    with pytest.raises(UserError) as e:
        read_external_loads(_xml(tmp_path, _force("right", "calcn_r")))
    assert e.value.what == "no enabled ExternalForce on the left foot"


def test_unknown_body(tmp_path):
    with pytest.raises(UserError) as e:
        read_external_loads(_xml(tmp_path, _force("x", "pelvis")))
    assert "cannot tell the foot of body 'pelvis'" in e.value.what


def test_missing_column_named(tmp_path):
    cols = read_external_loads(XML)
    cols = {"r": cols["r"], "l": ForceColumns("2_ground_force_v", "1_ground_force_p", "1_ground_torque_")}
    with pytest.raises(UserError) as e:
        load_forces(MOT, cols)
    assert "subject01_walk_grf.mot" in e.value.where
    assert e.value.what == "no column '2_ground_force_vx' (the left foot's force data)"


def test_nan_point_while_unloaded_is_zeroed(tmp_path):
    path = tmp_path / "grf.mot"
    rows = ["0\t0\t0\t0\tNaN\tNaN\tNaN", "0.01\t1\t500\t0\t0.2\t0\t0.1", "0.02\t0\t0.5\t0\tNaN\t0\tNaN"]
    path.write_text("grf\nendheader\ntime\tfx\tfy\tfz\tpx\tpy\tpz\n" + "\n".join(rows) + "\n")
    cols = ForceColumns("f", "p")
    f = load_forces(path, {"r": cols, "l": cols})
    np.testing.assert_array_equal(f.feet["r"].point[:, 0], [0.0, 0.2, 0.0])
    np.testing.assert_array_equal(f.feet["r"].torque, np.zeros((3, 3)))
    rows[1] = "0.01\t1\t500\t0\tNaN\t0\t0.1"
    path.write_text("grf\nendheader\ntime\tfx\tfy\tfz\tpx\tpy\tpz\n" + "\n".join(rows) + "\n")
    with pytest.raises(UserError) as e:
        load_forces(path, {"r": cols, "l": cols})
    assert e.value.what == "column px is not finite at t = 0.01 s"


def test_columns_by_name():
    from gaitfd.io.force_table import columns_by_name

    xyz = lambda *ps: [p + a for p in ps for a in "xyz"]  # noqa: E731
    cols = columns_by_name(["time"] + xyz("R_GRF_F", "R_GRF_COP", "L_GRF_F", "L_GRF_COP", "R_GRF_M", "L_GRF_M"), "a.mot")
    assert (cols["r"].force_identifier, cols["r"].point_identifier, cols["r"].torque_identifier) == \
        ("R_GRF_F", "R_GRF_COP", "R_GRF_M")
    cols = columns_by_name(xyz("ground_force_r_v", "ground_force_r_p", "ground_force_l_v", "ground_force_l_p"), "b.mot")
    assert cols["l"].point_identifier == "ground_force_l_p" and cols["l"].torque_identifier is None
    with pytest.raises(UserError, match="do not say.*found r: point ground_force_r_p, r: force ground_force_r_v"):
        columns_by_name(xyz("ground_force_r_v", "ground_force_r_p", "ground_force_v", "ground_force_p"), "c.mot")
    with pytest.raises(UserError, match="do not say"):  # two forces on one side
        columns_by_name(xyz("r_force_1_v", "r_force_2_v", "r_cop", "l_force_v", "l_cop"), "d.mot")


def _moment_about_origin(w):
    return w.torque + np.cross(w.point, w.force)


@pytest.mark.parametrize("style", ["osimC3D", "C3DFileAdapter"])
def test_plates_as_opensims_c3d_tools_write_them(tmp_path, style):
    """Plates as osimC3D.writeMOT (``ground_force_1_vx``, ``ground_moment_1_mx``) or C3DFileAdapter
    (``f1_1``, ``p1_1``, ``m1_1``) write them with ForceLocation 0: each plate's origin, fixed, with
    the moment about it, in mm and N·mm. Read back: the same wrench (force, and moment about any
    point), with the centre of pressure on the plane of the origin."""
    feet = load_forces(MOT, read_external_loads(XML))
    origins = {"r": np.array([0.8, -0.0075, 0.25]), "l": np.array([0.8, -0.0075, -0.25])}
    cols = {}
    for k, foot in enumerate("rl", start=1):
        w, o = feet.feet[foot], origins[foot]
        moment = _moment_about_origin(w) - np.cross(o, w.force)
        names = ((f"ground_force_{k}_v", f"ground_force_{k}_p", f"ground_moment_{k}_m") if style == "osimC3D"
                 else (f"f{k}_", f"p{k}_", f"m{k}_"))
        axes = "xyz" if style == "osimC3D" else "123"
        for name, block in zip(names, (w.force, np.tile(1000 * o, (len(w.force), 1)), 1000 * moment)):
            cols.update({name + a: block[:, j] for j, a in enumerate(axes)})
    path = tmp_path / "plates.mot"
    with path.open("w") as f:
        f.write(f"nColumns={len(cols) + 1}\nnRows={feet.time.size}\nendheader\n" + "\t".join(["time", *cols]) + "\n")
        np.savetxt(f, np.column_stack([feet.time, *cols.values()]), delimiter="\t", fmt="%.10g")
    plates = load_forces(path, None)
    assert plates.feet == {} and len(plates.plates) == 2
    assert sum("fixed" in n for n in plates.notes) == 2 and sum("read as mm" in n for n in plates.notes) == 2
    for foot, plate in zip("rl", plates.plates):
        w = feet.feet[foot]
        loaded = w.force[:, 1] >= 20.0
        np.testing.assert_allclose(plate.force, w.force, rtol=1e-8, atol=1e-6)
        np.testing.assert_allclose(_moment_about_origin(plate)[loaded], _moment_about_origin(w)[loaded], atol=1e-4)
        np.testing.assert_allclose(plate.point[loaded, 1], -0.0075)
        assert np.abs(plate.torque[loaded][:, [0, 2]]).max() < 1e-9   # all of the moment is in the CoP but the free one


def test_a_fixed_point_without_moments_is_refused(tmp_path):
    xyz = lambda *ps: [p + a for p in ps for a in "xyz"]  # noqa: E731
    t = np.linspace(0, 1, 11)
    data = np.column_stack([t, np.zeros(11), np.full(11, 700.0), np.zeros(11), np.full((11, 3), 0.5)])
    path = tmp_path / "fixed.mot"
    path.write_text("endheader\n" + "\t".join(["time", *xyz("ground_force_v", "ground_force_p")]) + "\n"
                    + "\n".join("\t".join(f"{v:g}" for v in row) for row in data) + "\n")
    with pytest.raises(UserError, match="does not move while loaded and there is no moment"):
        load_forces(path, None)


OPENSIM_C3D = Path(__file__).resolve().parents[1] / "data" / "opensim_c3d"


def _y_up(src, dst):
    """An OpenSim table of the z-up lab's vectors (columns ``*_1``, ``*_2``, ``*_3``) turned y up, as
    osimC3D's rotateData('x', -90) turns it: (x, y, z) -> (x, z, -y)."""
    lines = src.read_text().splitlines()
    k = next(i for i, line in enumerate(lines) if line.strip() == "endheader")
    names = lines[k + 1].split()
    data = np.loadtxt(lines[k + 2:])
    out = data.copy()
    for c, n in enumerate(names):
        if n.endswith("_2"):
            out[:, c] = data[:, names.index(n[:-1] + "3")]
        elif n.endswith("_3"):
            out[:, c] = -data[:, names.index(n[:-1] + "2")]
    with dst.open("w") as f:
        f.write("\n".join(lines[:k + 1]) + "\n" + "\t".join(names) + "\n")
        np.savetxt(f, out, delimiter="\t", fmt="%.8f")
    return dst


def test_opensims_own_c3d_adapter_output(tmp_path):
    """OpenSim's C3DFileAdapter output for walking2.c3d, plates at their origins and at the centre of
    pressure: read from the names alone, both give the same wrenches on the feet; the origin's one
    is turned into the CoP form (both plates read 14 and 20 N unloaded, subtracted). As written
    (z up) it reads as turned y up by osimC3D's rotation."""
    origin = load_forces(_y_up(OPENSIM_C3D / "std_walking2_grfs.sto", tmp_path / "origin.sto"), None)
    cop = load_forces(_y_up(OPENSIM_C3D / "std_cop_walking2_grfs.sto", tmp_path / "cop.sto"), None)
    z_up = load_forces(OPENSIM_C3D / "std_walking2_grfs.sto", None)
    assert z_up.vertical_axis == "z" and origin.vertical_axis is None
    assert any("largest along z (a z-up lab): turned into OpenSim's frame" in n for n in z_up.notes)
    for a, b in zip(z_up.plates, origin.plates):
        np.testing.assert_allclose(a.force, b.force, atol=1e-6)
        np.testing.assert_allclose(a.point, b.point, atol=1e-9)
        np.testing.assert_allclose(a.torque, b.torque, atol=1e-9)
    assert len(origin.plates) == len(cop.plates) == 2
    assert sum("not zeroed" in n for n in origin.notes) == 2 and sum("fixed" in n for n in origin.notes) == 2
    for a, b in zip(origin.plates, cop.plates):
        loaded = b.force[:, 1] > 20.0
        assert 5 <= loaded.sum() <= 20 and b.force[:, 1].max() > 500     # stances of a walk, on the foot
        np.testing.assert_allclose(a.force, b.force, atol=1e-6)
        np.testing.assert_allclose(a.point[loaded], b.point[loaded], atol=1e-6)
        np.testing.assert_allclose(a.torque[loaded], b.torque[loaded], atol=1e-6)
        assert 0.0 < np.abs(b.point[loaded][:, [0, 2]]).max() < 2.0      # m, not mm


def test_a_plate_never_stepped_on_is_no_axis_problem(tmp_path):
    """Three plates, the third never loaded (noise larger across than up): read, not refused."""
    feet = load_forces(MOT, read_external_loads(XML))
    rng = np.random.default_rng(0)
    cols = {}
    for k, w in enumerate((feet.feet["r"], feet.feet["l"], None), start=1):
        n = feet.time.size
        f = w.force if w else rng.normal(0, [2.0, 0.5, 2.0], (n, 3))
        p = w.point if w else np.zeros((n, 3))
        cols.update({f"ground_force_{k}_v{a}": f[:, j] for j, a in enumerate("xyz")})
        cols.update({f"ground_force_{k}_p{a}": p[:, j] for j, a in enumerate("xyz")})
    path = tmp_path / "three.mot"
    with path.open("w") as fh:
        fh.write("endheader\n" + "\t".join(["time", *cols]) + "\n")
        np.savetxt(fh, np.column_stack([feet.time, *cols.values()]), delimiter="\t", fmt="%.10g")
    assert len(load_forces(path, None).plates) == 3


def test_forces_along_x_or_along_two_axes_are_refused(tmp_path):
    """A loaded force largest along x is no lab's up axis; forces up along different axes in one
    file are two lab frames. Both stop with one line naming the columns."""
    from gaitfd.io.sto import read_sto, write_sto

    grf = read_sto(MOT)
    cols = {n: i for i, n in enumerate(grf.names)}
    for name, pre, axis in (("x_up.mot", "ground_force_v", "x"), ("mixed.mot", "1_ground_force_v", "z")):
        data = grf.data.copy()   # that force's y column exchanged with its x or z one
        data[:, [cols[pre + axis], cols[pre + "y"]]] = grf.data[:, [cols[pre + "y"], cols[pre + axis]]]
        write_sto(tmp_path / name, grf.time, grf.names, data, name="grf", in_degrees=False)
    with pytest.raises(UserError, match=r"ground_force_v… are largest along x .*neither y nor z is up"):
        load_forces(tmp_path / "x_up.mot", read_external_loads(XML))
    with pytest.raises(UserError, match=r"not up along one axis: ground_force_v… along y, 1_ground_force_v… along z"):
        load_forces(tmp_path / "mixed.mot", read_external_loads(XML))


def test_an_external_loads_file_with_every_plate_on_one_foot_reads_plates(tmp_path):
    """AddBiomechanics' ExternalLoads puts both plates on talus_r: gaitfd reads the shipped walk's
    two forces as plates (to be handed to the feet standing on them), the same wrenches."""
    feet = load_forces(MOT, read_external_loads(XML))
    xml = _xml(tmp_path, _force("ForcePlate1", "talus_r"), _force("ForcePlate2", "talus_r", "1_"))
    plates = load_forces(MOT, read_external_loads(xml))
    assert plates.feet == {} and len(plates.plates) == 2
    assert ("applies several forces to one foot (ground_force_v on talus_r, 1_ground_force_v on talus_r)"
            in plates.notes[0])
    for foot, plate in zip("rl", plates.plates):
        np.testing.assert_array_equal(plate.force, feet.feet[foot].force)
        np.testing.assert_array_equal(plate.point, feet.feet[foot].point)


def test_torques_about_the_horizontal_axes_at_a_centre_of_pressure_are_dropped(tmp_path):
    """At a centre of pressure only the vertical free moment is left; a file whose torques reach
    300 N·m about the horizontal axes (moments about another point) keeps that one, with a note;
    the shipped walk's (≤ 7 N·m) stay as they are."""
    path = tmp_path / "grf.mot"
    rows = ["0\t0\t0\t0\t0\t0\t0\t0\t0\t0", "0.01\t10\t600\t0\t0.2\t0\t0.1\t300\t4\t-250",
            "0.02\t10\t700\t0\t0.21\t0\t0.1\t280\t5\t-260"]
    path.write_text("grf\nendheader\ntime\tfx\tfy\tfz\tpx\tpy\tpz\tmx\tmy\tmz\n" + "\n".join(rows) + "\n")
    cols = ForceColumns("f", "p", "m")
    f = load_forces(path, {"r": cols, "l": cols})
    np.testing.assert_array_equal(f.feet["r"].torque, [[0, 0, 0], [0, 4, 0], [0, 5, 0]])
    assert any("reaches 300 N·m while loaded" in n for n in f.notes)
    shipped = load_forces(MOT, read_external_loads(XML))
    assert not any("horizontal axes" in n for n in shipped.notes)
    assert np.abs(shipped.feet["r"].torque[:, [0, 2]]).max() > 0.5            # kept, not zeroed
