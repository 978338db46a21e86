"""Trial file: strict validation (each error names the key) and loading the shipped trial."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

from gaitfd.errors import UserError
from gaitfd.io.trial import default_trial_path, load_trial, load_trial_spec


def edit(trial: Path, pattern: str, repl: str, count: int = 1) -> Path:
    text = trial.read_text()
    new, n = re.subn(pattern, repl, text, count=count, flags=re.MULTILINE)
    assert n, f"pattern {pattern!r} not in the trial file"
    trial.write_text(new)
    return trial


def error_of(trial: Path) -> UserError:
    with pytest.raises(UserError) as e:
        load_trial(load_trial_spec(trial))
    return e.value


def test_default_trial_is_inside_the_package():
    path = default_trial_path()
    assert path.is_file() and path.name == "trial.toml"
    assert path.parent.name == "subject01_walk" and path.parent.parent.name == "data"
    assert (path.parent / "ATTRIBUTION.md").is_file()


def test_shipped_trial_loads():
    spec = load_trial_spec(default_trial_path())
    assert spec.name == "subject01_walk" and spec.mass_kg == 72.6 and spec.sex == "male"
    assert spec.height_m is None and spec.lowpass_hz == 6.0 and spec.hold_stance_feet is False
    assert spec.treadmill_speed_mps is None and spec.window_start_s is None and spec.window_end_s is None
    assert spec.marker_map == "opensim-gait" and spec.marker_map_path.name == "opensim-gait.toml"
    assert spec.markers_file.is_absolute() and spec.markers_file.parent == spec.folder
    assert spec.reference_ik.name == "ik_reference.mot" and spec.reference_id.name == "id_reference.sto"
    trial = load_trial(spec)
    m, f = trial.markers, trial.forces
    assert m.xyz.shape == (151, 41, 3) and m.rate_hz == 60.0
    assert trial.static is not None and trial.static.xyz.shape == (300, 49, 3)
    assert f.time.shape == (1501,) and f.rate_hz == pytest.approx(600.0)
    assert f.feet["r"].force[:, 1].max() == pytest.approx(805.0, abs=0.5)
    assert f.feet["l"].force[:, 1].max() == pytest.approx(811.0, abs=0.5)
    # pelvis markers around 1 m high, in metres
    assert 0.9 < np.nanmean(m.marker("V.Sacral")[:, 1]) < 1.2


def test_trial_copy_fixture_gives_an_independent_copy(trial_copy):
    spec = load_trial_spec(trial_copy)
    assert spec.folder == trial_copy.parent.resolve() != default_trial_path().parent
    assert spec.forces_file == trial_copy.parent.resolve() / "subject01_walk_grf.mot"


def test_typo_key_suggests_the_valid_one(trial_copy):
    e = error_of(edit(trial_copy, r"^mass_kg", "mas_kg"))
    assert e.where == f"{trial_copy}: mas_kg"
    assert e.what == "unknown key" and e.hint == "did you mean 'mass_kg'?"


def test_key_in_the_wrong_table_suggests_its_table(trial_copy):
    e = error_of(edit(trial_copy, r"^sex = .*$", 'sex = "male"\nlowpass_hz = 5.0'))
    assert e.where.endswith(": lowpass_hz") and e.hint == "did you mean 'filter.lowpass_hz'?"


def test_typo_in_a_table(trial_copy):
    e = error_of(edit(trial_copy, r"^external_loads", "external_load"))
    assert e.where.endswith(": forces.external_load") and e.hint == "did you mean 'forces.external_loads'?"


@pytest.mark.parametrize("value,what", [("-72.6", "must be > 0, got -72.6"), ("0", "must be > 0, got 0"),
                                        ('"72.6"', "must be a number, got a string ('72.6')"),
                                        ("7260", "7260 kg is not a plausible body mass")])
def test_bad_mass(trial_copy, value, what):
    e = error_of(edit(trial_copy, r"^mass_kg = .*$", f"mass_kg = {value}"))
    assert e.where.endswith(": mass_kg") and e.what == what


def test_height_and_sex(trial_copy):
    e = error_of(edit(trial_copy, r"^sex = .*$", 'sex = "male"\nheight_m = 180'))
    assert e.where.endswith(": height_m") and "not a plausible height" in e.what and "metres" in e.hint
    e = error_of(edit(trial_copy, r"^height_m = 180", "height_m = -1.8"))
    assert e.what == "must be > 0, got -1.8"
    edit(trial_copy, r"^height_m = -1.8\n", "")
    e = error_of(edit(trial_copy, r'^sex = "male"', 'sex = "M"'))
    assert e.where.endswith(": sex") and e.what == "must be \"male\" or \"female\", got 'M'"


def test_missing_required(trial_copy):
    e = error_of(edit(trial_copy, r"^name = .*\n", ""))
    assert e.where.endswith(": name") and e.what == "missing (required)"


def test_reversed_window(trial_copy):
    edit(trial_copy, r'^start_s = "auto"', "start_s = 1.8")
    e = error_of(edit(trial_copy, r'^end_s = "auto"', "end_s = 0.6"))
    assert e.where.endswith(": window") and "window reversed" in e.what


def test_negative_window_and_outside_the_data(trial_copy):
    e = error_of(edit(trial_copy, r'^start_s = "auto"', "start_s = -0.5"))
    assert e.where.endswith(": window.start_s") and e.what == "must be ≥ 0, got -0.5"
    e = error_of(edit(trial_copy, r"^start_s = -0.5", "start_s = 4.0"))
    assert e.where.endswith(": window.start_s") and "outside the markers' time range 0–2.5 s" in e.what


def test_a_window_end_within_a_frame_of_the_data_is_the_data_end(trial_copy):
    """An end written to the ms (2.51 s) up to one frame (1/60 s) past the record's end (2.5 s) is
    that end; two frames past it is an error naming the key."""
    from gaitfd.subject import prepare_subject

    edit(trial_copy, r'^start_s = "auto"', "start_s = 0.6")
    subject = prepare_subject(load_trial(load_trial_spec(edit(trial_copy, r'^end_s = "auto"', "end_s = 2.51"))))
    assert subject.window == (0.6, 2.5)
    e = error_of(edit(trial_copy, r"^end_s = 2.51", "end_s = 2.534"))
    assert e.where.endswith(": window.end_s") and "outside the markers' time range 0–2.5 s" in e.what


@pytest.mark.parametrize("value,what", [('"fast"', "must be \"auto\" or a number, got 'fast'"),
                                        ("-1.1", "must be ≥ 0, got -1.1"),
                                        ("true", "must be \"auto\" or a number, got True")])
def test_bad_treadmill_speed(trial_copy, value, what):
    e = error_of(edit(trial_copy, r'^speed_mps = "auto"', f"speed_mps = {value}"))
    assert e.where.endswith(": treadmill.speed_mps") and e.what == what


def test_treadmill_number_and_overground(trial_copy):
    assert load_trial_spec(edit(trial_copy, r'^speed_mps = "auto"', "speed_mps = 1.12")).treadmill_speed_mps == 1.12
    assert load_trial_spec(edit(trial_copy, r"^speed_mps = 1.12", "speed_mps = 0")).treadmill_speed_mps == 0.0


def test_lowpass(trial_copy):
    e = error_of(edit(trial_copy, r"^lowpass_hz = 6.0", "lowpass_hz = 0"))
    assert e.where.endswith(": filter.lowpass_hz") and e.what == "must be > 0 Hz, got 0"
    e = error_of(edit(trial_copy, r"^lowpass_hz = 0", "lowpass_hz = 40"))
    assert "not below the markers' Nyquist frequency 30 Hz" in e.what


def test_hold_stance_feet_is_a_boolean(trial_copy):
    e = error_of(edit(trial_copy, r"^lowpass_hz = 6.0", 'lowpass_hz = 6.0\nhold_stance_feet = "no"'))
    assert e.where.endswith(": filter.hold_stance_feet") and e.what == "must be true or false, got a string ('no')"
    assert load_trial_spec(edit(trial_copy, r'^hold_stance_feet = "no"', "hold_stance_feet = true")).hold_stance_feet is True


def test_missing_file_names_the_key(trial_copy):
    e = error_of(edit(trial_copy, r'^file = "subject01_walk.trc"', 'file = "walk2.trc"'))
    assert e.where.endswith(": markers.file")
    assert e.what == f"file not found: {trial_copy.parent.resolve() / 'walk2.trc'}"
    assert "relative to the trial file" in e.hint


def test_wrong_extension(trial_copy):
    e = error_of(edit(trial_copy, r'^file = "subject01_walk.trc"', 'file = "ATTRIBUTION.md"'))
    assert e.where.endswith(": markers.file") and "unsupported extension" in e.what and ".trc or .c3d" in e.hint


def test_unknown_marker_map(trial_copy):
    e = error_of(edit(trial_copy, r'^map = "opensim-gait"', 'map = "opensim-giat"'))
    assert e.where.endswith(": markers.map") and e.what == "unknown marker map 'opensim-giat'"
    assert "did you mean 'opensim-gait'?" in e.hint
    (trial_copy.parent / "mine.toml").write_text("# a user map\n")
    spec = load_trial_spec(edit(trial_copy, r'^map = "opensim-giat"', 'map = "./mine.toml"'))
    assert spec.marker_map_path == trial_copy.parent.resolve() / "mine.toml"


def test_explicit_columns_equal_external_loads(trial_copy):
    via_xml = load_trial(load_trial_spec(trial_copy)).forces
    edit(trial_copy, r"^external_loads = .*$",
         '[forces.right]\nforce = "ground_force_v"\npoint = "ground_force_p"\ntorque = "ground_torque_"\n'
         '[forces.left]\nforce = "1_ground_force_v"\npoint = "1_ground_force_p"\ntorque = "1_ground_torque_"')
    spec = load_trial_spec(trial_copy)
    assert spec.external_loads is None and spec.force_columns["l"].force_identifier == "1_ground_force_v"
    explicit = load_trial(spec).forces
    for foot in "rl":
        np.testing.assert_array_equal(explicit.feet[foot].force, via_xml.feet[foot].force)
        np.testing.assert_array_equal(explicit.feet[foot].torque, via_xml.feet[foot].torque)
    e = error_of(edit(trial_copy, r'^force = "1_ground_force_v"', 'force = "2_ground_force_v"'))
    assert e.where.endswith("subject01_walk_grf.mot") and "no column '2_ground_force_vx'" in e.what


@pytest.mark.filterwarnings("ignore:.*force plate")
def test_forces_without_xml_take_the_feet_from_the_column_names(trial_copy):
    """Without external_loads, columns whose names say the side (``ground_force_r_v``) go to that
    foot; names that say none (the shipped file's ``ground_force_v``, ``1_ground_force_v``) are
    force plates, handed to the feet standing on them (test_subject_from_plates_of_a_mot)."""
    via_xml = load_trial(load_trial_spec(trial_copy)).forces
    plates = load_trial(load_trial_spec(edit(trial_copy, r"^external_loads = .*\n", ""))).forces
    assert plates.feet == {} and len(plates.plates) == len(plates.plate_corners) == 2
    for k, foot in enumerate("rl"):  # ground_force_v is the right foot's, 1_ground_force_v the left's
        np.testing.assert_array_equal(plates.plates[k].force, via_xml.feet[foot].force)
        assert plates.plate_corners[k].shape == (4, 3)
    mot = trial_copy.parent / "subject01_walk_grf.mot"
    names = {"ground_force_v": "ground_force_r_v", "ground_force_p": "ground_force_r_p",
             "ground_torque_": "ground_torque_r_", "1_ground_force_v": "ground_force_l_v",
             "1_ground_force_p": "ground_force_l_p", "1_ground_torque_": "ground_torque_l_"}
    lines = mot.read_text().splitlines(keepends=True)
    k = next(i for i, line in enumerate(lines) if line.startswith("time"))
    lines[k] = "\t".join(next((v + c[len(p):] for p, v in names.items() if c.startswith(p) and
                               len(c) == len(p) + 1), c) for c in lines[k].rstrip("\n").split("\t")) + "\n"
    mot.write_text("".join(lines))
    by_name = load_trial(load_trial_spec(trial_copy)).forces
    for foot in "rl":
        np.testing.assert_array_equal(by_name.feet[foot].force, via_xml.feet[foot].force)
        np.testing.assert_array_equal(by_name.feet[foot].point, via_xml.feet[foot].point)
        np.testing.assert_array_equal(by_name.feet[foot].torque, via_xml.feet[foot].torque)


def test_invalid_toml_and_table_type(trial_copy):
    trial_copy.write_text(trial_copy.read_text() + "\n[window\n")
    e = error_of(trial_copy)
    assert e.where == str(trial_copy) and e.what.startswith("not valid TOML")
    trial_copy.write_text('name = "x"\nmass_kg = 70\nmarkers = "walk.trc"\n')
    e = error_of(trial_copy)
    assert e.where.endswith(": markers") and e.what == "must be a table ([markers]), got a string ('walk.trc')"


@pytest.mark.filterwarnings("ignore:.*force plate")
def test_subject_from_plates_of_a_mot(trial_copy):
    """The shipped trial without its ExternalLoads file: its two wrenches, read as plates, go to the
    feet standing on them, and the prepared forces are the xml's to the bit."""
    from gaitfd.subject import check_inputs

    via_xml = check_inputs(load_trial(load_trial_spec(trial_copy))).forces
    checked = check_inputs(load_trial(load_trial_spec(edit(trial_copy, r"^external_loads = .*\n", ""))))
    assert [(c["plate"], c["foot"]) for c in checked.inputs["plates"]][:4] == [(0, "r"), (1, "l"), (0, "r"), (1, "l")]
    for foot in "rl":
        a, b = via_xml.feet[foot], checked.forces.feet[foot]
        np.testing.assert_array_equal(a[:, 1], b[:, 1])
        loaded = a[:, 1] > 20.0
        np.testing.assert_array_equal(a[loaded], b[loaded])


def test_mot_columns_that_say_no_foot(trial_copy):
    mot = trial_copy.parent / "subject01_walk_grf.mot"
    lines = mot.read_text().splitlines(keepends=True)
    k = next(i for i, line in enumerate(lines) if line.startswith("time"))
    lines[k] = lines[k].replace("_p", "_q")  # forces with no point of application
    mot.write_text("".join(lines))
    e = error_of(edit(trial_copy, r"^external_loads = .*\n", ""))
    assert e.where.endswith("subject01_walk_grf.mot") and "column names do not say" in e.what
