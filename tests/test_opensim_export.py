"""gaitfd export-opensim: the .osim model and .mot motions of a results folder. With the ``opensim``
package (the optional extra; CI sets GAITFD_REQUIRE_OPENSIM=1 so it never skips there), OpenSim
itself loads the model, reads the motions and places every joint centre and model point where
gaitfd's forward kinematics does."""

from __future__ import annotations

import os
import xml.etree.ElementTree as ET

import numpy as np
import pytest

from gaitfd.cli import main
from gaitfd.io.sto import read_sto
from gaitfd.model.kinematics import frames, model_points_trajectory


@pytest.fixture(scope="module")
def results_dir(tmp_path_factory):
    """A results folder with the files export-opensim reads (model, feet, reference, case 2)."""
    import gaitfd
    from gaitfd.contact.feet_toml import read_feet_toml, write_feet_toml
    from gaitfd.model.io import write_model_toml
    from gaitfd.results import write_case_files, write_reference_files

    run = gaitfd.run_trial(cases=(2,))
    d = tmp_path_factory.mktemp("res")
    m = run.subject.model
    write_model_toml(d / "model.toml", m)
    write_feet_toml(d / "feet.toml", read_feet_toml(run.subject.trial.spec.calibration_feet))
    write_reference_files(d, m, run.reference)
    write_case_files(d, m, run.cases[2])
    assert main(["export-opensim", str(d), "--quiet"]) == 0
    return d, run


def _z(table):
    z = np.array(table.data, float)
    z[:, 2:] = np.deg2rad(z[:, 2:])
    return z


def test_files_and_their_contents(results_dir):
    d, run = results_dir
    o = d / "opensim"
    assert sorted(p.name for p in o.iterdir()) == ["case2.mot", "gaitfd_model.osim", "l_sole.vtp",
                                                   "r_sole.vtp", "reference.mot"]
    root = ET.parse(o / "gaitfd_model.osim").getroot()
    m = run.subject.model
    bodies = root.findall(".//BodySet/objects/Body")
    assert [b.get("name") for b in bodies] == list(m.segment_names)
    assert sum(float(b.find("mass").text) for b in bodies) == pytest.approx(m.total_mass, rel=1e-12)
    thigh = bodies[m.seg("r_thigh")]
    assert np.allclose(np.fromstring(thigh.find("mass_center").text, sep=" ")[:2], m.com[m.seg("r_thigh")])
    assert float(thigh.find("inertia").text.split()[2]) == pytest.approx(m.inertia[m.seg("r_thigh")])
    coords = [c.get("name") for c in root.iter("Coordinate")]
    assert sorted(coords) == sorted(m.coord_names)
    for side in "rl":
        piece = ET.parse(o / f"{side}_sole.vtp").getroot().find(".//Piece")
        assert int(piece.get("NumberOfPoints")) > 100 and int(piece.get("NumberOfPolys")) > 100
    mot = read_sto(o / "case2.mot")
    assert mot.in_degrees and set(mot.names) == set(m.coord_names)
    k = [mot.names.index(c) for c in m.coord_names]
    assert np.allclose(np.deg2rad(mot.data[:, k[2:]]), run.cases[2].traj.z[:, 2:], atol=1e-8)


def test_export_needs_a_results_folder(tmp_path, capsys):
    assert main(["export-opensim", str(tmp_path)]) == 2
    assert "holds no model.toml" in capsys.readouterr().err
    assert list(tmp_path.iterdir()) == []


def _opensim():
    if os.environ.get("GAITFD_REQUIRE_OPENSIM"):
        import opensim  # CI: an import failure is a failure, not a skip

        return opensim
    return pytest.importorskip("opensim")


@pytest.mark.parametrize("motion", ["reference", "case2"])
def test_opensim_places_the_joints_where_gaitfd_does(results_dir, motion):
    osim = _opensim()
    d, run = results_dir
    m = run.subject.model
    model = osim.Model(str(d / "opensim" / "gaitfd_model.osim"))
    state = model.initSystem()
    assert model.getNumCoordinates() == m.ndof and model.getNumBodies() == m.nseg
    assert model.getTotalMass(state) == pytest.approx(m.total_mass, rel=1e-12)
    # the motion as OpenSim reads it (its own degrees-to-radians conversion)
    sto = osim.Storage(str(d / "opensim" / f"{motion}.mot"))
    model.getSimbodyEngine().convertDegreesToRadians(sto)
    cols = {}
    for name in m.coord_names:
        arr = osim.ArrayDouble()
        sto.getDataColumn(name, arr)
        cols[name] = np.array([arr.get(i) for i in range(arr.getSize())])
    ours = read_sto(d / ("reference_kinematics.sto" if motion == "reference" else f"{motion}_kinematics.sto"))
    z = _z(ours)
    assert len(cols["x"]) == len(z)
    worst = 0.0
    for i in np.linspace(0, len(z) - 1, 6).astype(int):
        for name in m.coord_names:
            model.getCoordinateSet().get(name).setValue(state, cols[name][i], False)
        model.realizePosition(state)
        _, origin = frames(m, z[i])
        for s, seg in enumerate(m.segment_names):       # joint centres = the bodies' origins
            p = model.getBodySet().get(seg).getPositionInGround(state)
            worst = max(worst, abs(p.get(0) - origin[s, 0]), abs(p.get(1) - origin[s, 1]))
        pts = model_points_trajectory(m, z[i:i + 1])[0]
        for k, name in enumerate(m.point_names):        # heels, toes, wrists, head top …
            p = model.getMarkerSet().get(name).getLocationInGround(state)
            worst = max(worst, abs(p.get(0) - pts[k, 0]), abs(p.get(1) - pts[k, 1]))
    assert worst <= 1e-6
    assert np.ptp(z[:, 0]) > 0.5                          # a real walk was compared, not one pose
