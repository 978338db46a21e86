"""The shipped trial as another lab would hand it over: the walk turned to run along another lab
axis, the static pose captured facing elsewhere, runs of tabs in the headers, an unlabelled marker
with a long gap, no belt-speed marker names of the shipped set. The subject must come out as from
the original files (same window, same coordinates)."""

from __future__ import annotations

import shutil
import warnings
from dataclasses import replace

import numpy as np
import pytest

from gaitfd.errors import UserError
from gaitfd.io.sto import read_sto, write_sto
from gaitfd.io.trc import read_trc
from gaitfd.io.trial import default_trial_path, load_trial, load_trial_spec
from gaitfd.subject import check_inputs, prepare_subject

DATA = default_trial_path().parent


def _rot_y(deg: float) -> np.ndarray:
    a = np.radians(deg)
    return np.array([[np.cos(a), 0, np.sin(a)], [0, 1, 0], [-np.sin(a), 0, np.cos(a)]])


def _write_trc(path, md, R, extra=None):
    xyz = md.xyz @ R.T * 1000.0
    names = list(md.names)
    if extra is not None:
        names.append(extra[0])
        xyz = np.concatenate([xyz, extra[1][:, None, :]], axis=1)
    n, nm = xyz.shape[:2]
    lines = ["PathFileType\t4\t(X/Y/Z)\tx.trc",
             "DataRate\t\tCameraRate\t\tNumFrames\t\tNumMarkers\t\tUnits",  # OpenSim's double tabs
             f"{md.rate_hz:.1f}\t\t{md.rate_hz:.1f}\t\t{n}\t\t{nm}\t\tmm",
             "Frame#\tTime\t" + "\t".join(f"{m}\t\t" for m in names),
             "\t\t" + "\t".join(f"X{i + 1}\tY{i + 1}\tZ{i + 1}" for i in range(nm)), ""]
    for i in range(n):
        cells = ["" if np.isnan(v) else f"{v:.5f}" for v in xyz[i].reshape(-1)]
        lines.append(f"{i + 1}\t{md.time[i]:.5f}\t" + "\t".join(cells))
    path.write_text("\n".join(lines) + "\n")


def _write_forces(d, R):
    """The shipped forces with every vector (force, point, torque) rotated by R, as d/grf.mot, and
    their ExternalLoads file as d/grf.xml."""
    grf = read_sto(DATA / "subject01_walk_grf.mot")
    data = grf.data.copy()
    for name in grf.names:
        if name.endswith("x"):
            block = [grf.names.index(name[:-1] + c) for c in "xyz"]
            data[:, block] = grf.data[:, block] @ R.T
    write_sto(d / "grf.mot", grf.time, grf.names, data, name="grf", in_degrees=False)
    shutil.copy(DATA / "subject01_walk_grf.xml", d / "grf.xml")


@pytest.fixture(scope="module")
def turned(tmp_path_factory):
    d = tmp_path_factory.mktemp("turned")
    walk, static = read_trc(DATA / "subject01_walk.trc"), read_trc(DATA / "subject01_static.trc")
    Rw, Rs = _rot_y(-90.0), _rot_y(180.0)  # walk along the lab's +z; static facing backwards
    junk = np.full((walk.time.size, 3), np.nan)
    junk[:5] = 1000.0  # an unlabelled marker, seen for 5 frames only
    _write_trc(d / "walk.trc", walk, Rw, extra=("*3", junk))
    _write_trc(d / "static.trc", static, Rs)
    _write_forces(d, Rw)
    (d / "trial.toml").write_text('name = "turned"\nmass_kg = 72.6\n[markers]\nfile = "walk.trc"\n'
                                  'static = "static.trc"\n[forces]\nfile = "grf.mot"\n'
                                  'external_loads = "grf.xml"\n')
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return load_trial(load_trial_spec(d / "trial.toml"))


def test_turned_trial_reads_as_the_original(turned):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        orig = check_inputs(load_trial(load_trial_spec(default_trial_path())))
        c = check_inputs(turned)
    assert c.inputs["heading"]["motion"]["heading_deg"] == pytest.approx(-90.0)
    assert abs(c.inputs["heading"]["static"]["heading_deg"]) == pytest.approx(180.0)
    assert c.window == pytest.approx(orig.window, abs=1e-9)
    assert c.forces.belt_speed_mps == pytest.approx(orig.forces.belt_speed_mps, abs=1e-9)
    assert c.forces.ground_y_m == pytest.approx(orig.forces.ground_y_m, abs=1e-9)
    for name in orig.static_lm:
        np.testing.assert_allclose(c.static_lm[name], orig.static_lm[name], atol=1e-6)
    np.testing.assert_allclose(c.forces.feet["r"], orig.forces.feet["r"], atol=1e-6)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        s = prepare_subject(turned, c)
        o = prepare_subject(load_trial(load_trial_spec(default_trial_path())), orig)
    assert s.model.total_mass == pytest.approx(o.model.total_mass)
    np.testing.assert_allclose(s.z, o.z, atol=1e-5)  # TRC rounding (1e-5 mm) only
    # the captured markers the simulated ones are scored against are the turned ones, as the IK's
    from gaitfd.analysis.metrics import captured_markers
    (ts, ms), (to, mo) = captured_markers(s), captured_markers(o)
    np.testing.assert_allclose(ts, to)
    for name in o.model.marker_names:
        np.testing.assert_allclose(ms[name], mo[name], atol=1e-6)


@pytest.fixture(scope="module")
def z_up(tmp_path_factory):
    """The shipped trial written in a z-up lab (markers, static and forces), as Cortex or OpenSim's
    C3DFileAdapter write it: read with no setting."""
    from gaitfd.io.data import AXIS_MAPS

    d = tmp_path_factory.mktemp("z_up")
    to_lab = AXIS_MAPS["z"].T   # y up → the z-up lab: (x, y, z) → (x, −z, y)
    for name in ("subject01_walk.trc", "subject01_static.trc"):
        _write_trc(d / name, read_trc(DATA / name), to_lab)
    _write_forces(d, to_lab)
    text = ('name = "z_up"\nmass_kg = 72.6\n[markers]\nfile = "subject01_walk.trc"\n'
            'static = "subject01_static.trc"\n[forces]\nfile = "grf.mot"\nexternal_loads = "grf.xml"\n')
    (d / "trial.toml").write_text(text)
    (d / "y.toml").write_text(text.replace("[forces]", 'vertical_axis = "y"\n[forces]'))
    return d


def test_z_up_trial_reads_as_the_original(z_up):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        orig = check_inputs(load_trial(load_trial_spec(default_trial_path())))
        trial = load_trial(load_trial_spec(z_up / "trial.toml"))
        c = check_inputs(trial)
    assert trial.forces.vertical_axis == "z"
    assert c.inputs["heading"]["motion"]["vertical_axis"] == "z"
    turned = [n for n in c.notes if "turned into OpenSim's frame, y up" in n]
    assert len(turned) == 3, c.notes   # the walk, the static pose, the forces
    assert c.window == pytest.approx(orig.window, abs=1e-9)
    assert c.forces.ground_y_m == pytest.approx(orig.forces.ground_y_m, abs=1e-9)
    for name in orig.static_lm:
        np.testing.assert_allclose(c.static_lm[name], orig.static_lm[name], atol=1e-6)
    for foot in "rl":
        np.testing.assert_allclose(c.forces.feet[foot], orig.forces.feet[foot], atol=1e-6)
    with pytest.raises(UserError) as e, warnings.catch_warnings():
        warnings.simplefilter("ignore")
        check_inputs(load_trial(load_trial_spec(z_up / "y.toml")))
    assert "stand" in e.value.what and "above the feet along z, not y" in e.value.what


@pytest.fixture(scope="module")
def split_belt(tmp_path_factory):
    """The shipped walk as an instrumented split-belt treadmill writes it: one C3D (z-up lab, mm),
    each belt a 2 m type-2 plate recording the force on the plate; a C3D static; no plate, belt
    speed or axis in the trial file."""
    ezc3d = pytest.importorskip("ezc3d")
    from gaitfd.io.data import AXIS_MAPS

    d = tmp_path_factory.mktemp("split_belt")
    to_lab, n = AXIS_MAPS["z"].T, 150     # 150 frames at 60 Hz, 1,500 force samples at 600 Hz

    def with_points(md, frames):
        c = ezc3d.c3d()
        pts = np.ones((4, len(md.names), frames))
        pts[:3] = (md.xyz[:frames] @ to_lab.T * 1000.0).transpose(2, 1, 0)
        c["data"]["points"] = pts
        c["parameters"]["POINT"]["RATE"]["value"] = np.array([md.rate_hz])
        c["parameters"]["POINT"]["LABELS"]["value"] = list(md.names)
        c.add_parameter("POINT", "UNITS", ["mm"])
        return c

    def int_param(c, name, value):
        c.add_parameter("FORCE_PLATFORM", name, np.asarray(value, float))
        c["parameters"]["FORCE_PLATFORM"][name]["type"] = ezc3d.ezc3d.INT
        c["parameters"]["FORCE_PLATFORM"][name]["value"] = np.asarray(value).astype(int)

    walk, static = read_trc(DATA / "subject01_walk.trc"), read_trc(DATA / "subject01_static.trc")
    grf = read_sto(DATA / "subject01_walk_grf.mot")
    block = lambda p: grf.data[:10 * n, [grf.names.index(p + a) for a in "xyz"]] @ to_lab.T  # noqa: E731
    c, channels, corners = with_points(walk, n), [], []
    for (y0, y1), pre in (((-520.0, -20.0), ""), ((-20.0, 480.0), "1_")):   # right belt at lab y < 0
        z = -7.5   # mm: the belts' surface, where the .mot's centres of pressure lie
        corner = np.array([[1500.0, y1, z], [-500.0, y1, z], [-500.0, y0, z], [1500.0, y0, z]])
        force = block(pre + "ground_force_v")
        point = np.where(force[:, 2:] > 1.0, block(pre + "ground_force_p") * 1000.0, corner.mean(axis=0))
        moment = np.cross(point - corner.mean(axis=0), -force) - block(pre + "ground_torque_") * 1000.0
        channels.append(np.vstack([-force.T, moment.T]))            # N and N·mm on the plate
        corners.append(corner.T)
    c["parameters"]["ANALOG"]["RATE"]["value"] = np.array([600.0])
    c["parameters"]["ANALOG"]["LABELS"]["value"] = [f"{q}{k}" for k in (1, 2) for q in ("Fx", "Fy", "Fz", "Mx", "My", "Mz")]
    c["data"]["analogs"] = np.vstack(channels)[None]
    int_param(c, "USED", [2])
    int_param(c, "TYPE", [2, 2])
    int_param(c, "ZERO", [1, 0])
    c.add_parameter("FORCE_PLATFORM", "CORNERS", np.stack(corners, axis=2))
    c.add_parameter("FORCE_PLATFORM", "ORIGIN", np.zeros((3, 2)))
    int_param(c, "CHANNEL", np.arange(1, 13).reshape(2, 6).T)
    c.add_parameter("FORCE_PLATFORM", "CAL_MATRIX", np.zeros((6, 6, 2)))
    c.write(str(d / "walk.c3d"))
    with_points(static, static.time.size).write(str(d / "static.c3d"))
    (d / "trial.toml").write_text('name = "split_belt"\nmass_kg = 72.6\n[markers]\nfile = "walk.c3d"\n'
                                  'static = "static.c3d"\n')
    return d


def test_split_belt_treadmill_c3d_reads_as_the_original(split_belt):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        orig = check_inputs(load_trial(load_trial_spec(default_trial_path())))
        c = check_inputs(load_trial(load_trial_spec(split_belt / "trial.toml")))
    assert c.window == pytest.approx(orig.window, abs=1e-9)
    assert c.forces.belt_speed_mps == pytest.approx(orig.forces.belt_speed_mps, abs=1e-6)
    assert c.forces.ground_y_m == pytest.approx(orig.forces.ground_y_m, abs=1e-6)
    for name in orig.static_lm:
        np.testing.assert_allclose(c.static_lm[name], orig.static_lm[name], atol=1e-6)
    for foot in "rl":   # each foot's sagittal wrench (fx, fy N; moment about x = 0 on the ground, N·m)
        got, ref = c.forces.feet[foot], orig.forces.feet[foot][:1500]    # (1,500 of 1,501 samples)
        np.testing.assert_allclose(got[:, :2], ref[:, :2], atol=1e-3)
        # the .mot's horizontal free torques (≤ 7 N·m) go into a plate's centre of pressure
        np.testing.assert_allclose(got[:, 3] + got[:, 2] * got[:, 1], ref[:, 3] + ref[:, 2] * ref[:, 1], atol=1e-3)


def test_no_window_names_the_marker_gaps_that_cropped_the_walk(tmp_path):
    """Markers the map uses missing for most of the walk leave too short a stretch for any
    window: the error says so, not only that no step is measured."""
    walk = read_trc(DATA / "subject01_walk.trc")
    xyz = walk.xyz.copy()
    for m in ("R.Heel", "R.Toe.Tip"):  # with both gone, their foot cluster cannot rebuild them
        xyz[(walk.time > 0.25) & (walk.time < 2.3), walk.names.index(m)] = np.nan
    _write_trc(tmp_path / "walk.trc", replace(walk, xyz=xyz), np.eye(3))
    shutil.copy(DATA / "subject01_static.trc", tmp_path / "static.trc")
    _write_forces(tmp_path, np.eye(3))
    (tmp_path / "trial.toml").write_text('name = "gaps"\nmass_kg = 72.6\n[markers]\nfile = "walk.trc"\n'
                                         'static = "static.trc"\n[forces]\nfile = "grf.mot"\n'
                                         'external_loads = "grf.xml"\n')
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        trial = load_trial(load_trial_spec(tmp_path / "trial.toml"))
        with pytest.raises(UserError, match=r"no measured stance lasts 0.3 s.*; walk.trc: markers the map uses "
                                            r"have gaps too long to fill: R.Heel \(122 frames in 0.267–2.283 s\).*"
                                            r"t = 0.000–0.250 s"):
            check_inputs(trial)


def test_without_a_mass_or_a_whole_step_the_dynamics_weigh_the_subject(trial_copy):
    # the plates' record cut to 0.45–1.10 s: one heel strike (right, 0.618 s) and no whole step
    d = trial_copy.parent
    grf = read_sto(d / "subject01_walk_grf.mot")
    keep = (grf.time >= 0.45) & (grf.time <= 1.10)
    write_sto(d / "subject01_walk_grf.mot", grf.time[keep], grf.names, grf.data[keep], name="grf",
              in_degrees=False)
    text = trial_copy.read_text()
    trial_copy.write_text("\n".join(line for line in text.splitlines() if not line.startswith("mass_kg")) + "\n")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        subject = prepare_subject(load_trial(load_trial_spec(trial_copy)))
    report = subject.inputs["mass_check"]
    assert report["stated_kg"] is None and report["plates_kg"] is None
    # the stated 72.6 kg (the plates over the whole steps of the uncut record: 72.85 kg)
    assert subject.model.total_mass == pytest.approx(72.6, rel=0.02) == report["model_kg"]
    assert any("weighs the subject at" in str(w.message) for w in caught)
