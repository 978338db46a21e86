"""C3D: a synthetic file written with ezc3d (markers + three type-2 force platforms) read back."""

from __future__ import annotations

import numpy as np
import pytest

from gaitfd.errors import UserError
from gaitfd.io.c3d import AXIS_MAPS, read_c3d
from gaitfd.io.trial import load_trial, load_trial_spec
from gaitfd.prep.sagittal import check_level_ground

ezc3d = pytest.importorskip("ezc3d")

N_FRAMES, RATE, RATIO = 50, 100.0, 10
N_AN = N_FRAMES * RATIO
ORIGIN = np.array([0.0, 0.0, -40.0])  # mm, transducer origin → surface centre, plate frame
R_UP = np.eye(3)  # plate frame = lab (z up)
R_DOWN = np.diag([1.0, -1.0, -1.0])  # plate z down (AMTI style)


SURFACE_Z = -7.5  # mm, the plates' surface height in the lab


def plate_corners(x0, down):
    """(4, 3) corners in mm of a 1000 x 600 mm plate starting at x0, ordered so that ezc3d's
    plate frame (x = c0 - c1, y = c0 - c3) is R_UP or R_DOWN."""
    z = SURFACE_Z
    if down:
        return np.array([[x0 + 1000, -300, z], [x0, -300, z], [x0, 300, z], [x0 + 1000, 300, z]], float)
    return np.array([[x0 + 1000, 300, z], [x0, 300, z], [x0, -300, z], [x0 + 1000, -300, z]], float)


# plate: (x0, plate frame, reports the force ON THE PLATE?, loaded analog samples)
PLATES = [(0.0, R_UP, True, (50, 250)), (1000.0, R_DOWN, False, (150, 400)), (2000.0, R_UP, True, (200, 480))]


def true_wrench(k):
    """Lab-frame (z up) wrench ON THE FOOT of plate k: force N, CoP mm, free torque N·mm, (N_AN, 3)."""
    x0, _, _, (a, b) = PLATES[k]
    i = np.arange(N_AN)
    s = np.where((i >= a) & (i < b), np.sin(np.pi * (i - a) / (b - a)), 0.0)
    force = np.column_stack([60 * s * (1 - 2 * (i > (a + b) / 2)), 25 * s, 700 * s])
    centre = np.array([x0 + 500, 0.0, SURFACE_Z])
    cop = centre + np.column_stack([50 + 100 * (i - a) / (b - a), -20 + 0 * i, 0 * i])
    torque = np.column_stack([0 * i, 0 * i, 4000 * s])
    return force, cop, torque, centre


def raw_channels(k, origin=ORIGIN):
    """(6, N_AN) Fx Fy Fz Mx My Mz in the plate frame as a type-2 plate records them, its
    transducer at ``origin`` (mm, transducer → surface centre, plate frame)."""
    _, rot, on_plate, _ = PLATES[k]
    force, cop, torque, centre = true_wrench(k)
    sign = -1.0 if on_plate else 1.0
    f_lab, t_lab = sign * force, sign * torque
    m_centre = np.cross(cop - centre, f_lab) + t_lab
    f_p, m_p = f_lab @ rot, m_centre @ rot  # lab → plate: R^T v
    m_raw = m_p - np.cross(f_p, origin)  # ezc3d adds f × origin
    return np.vstack([f_p.T, m_raw.T])


KISTLER_AB = (210.0, 120.0)  # mm, a and b: the piezo sensors' x and y offsets from the plate centre


def kistler_channels(k):
    """(8, N_AN) fx12 fx34 fy14 fy23 fz1 fz2 fz3 fz4 of plate k recorded by a Kistler (type-3)
    plate with ORIGIN (a, b, ORIGIN z): the same wrench as ``raw_channels``."""
    a, b = KISTLER_AB
    fx, fy, fz, mx, my, mz = raw_channels(k)
    mix = np.array([[1, 1, 1, 1], [b, b, -b, -b], [-a, a, a, -a], [1, -1, 1, -1]], float)
    fz4 = np.linalg.solve(mix, np.vstack([fz, mx, my, 0 * fz]))   # Mx = b(fz1+fz2-fz3-fz4), …
    return np.vstack([(fx - mz / b) / 2, (fx + mz / b) / 2, fy / 2, fy / 2, fz4])


def int_param(c3d, group, name, value):
    c3d.add_parameter(group, name, np.asarray(value, dtype=float))
    prm = c3d["parameters"][group][name]
    prm["type"] = ezc3d.ezc3d.INT
    prm["value"] = np.asarray(value).astype(int)


def marker_truth():
    """Lab (z up) marker trajectories in mm, (N_FRAMES, 2, 3): RHEE on the right (y < 0)."""
    t = np.arange(N_FRAMES) / RATE
    rhee = np.column_stack([100 + 1000 * t, -150 + 0 * t, 50 + 20 * np.sin(2 * np.pi * t)])
    lhee = np.column_stack([300 + 900 * t, 150 + 0 * t, 60 + 20 * np.cos(2 * np.pi * t)])
    return np.stack([rhee, lhee], axis=1)


def write_c3d(path, labels=("RHEE", "LHEE", "LAnkleAngles"), turn=np.eye(3), offsets=None, processing=None,
              kistler=False, negated=(), reversed_origins=None, raised=None):
    """The synthetic C3D, its lab turned by ``turn`` (points and plate corners); ``offsets`` (18,)
    added to the analog channels (plates not zeroed); ``processing`` {name: value} PROCESSING
    parameters (as Vicon writes Bodymass, Height); ``kistler``: plate 1 recorded as a Kistler
    plate (type 3, eight channels) instead of type 2; ``negated``: plates whose channels have the
    opposite sign (before the offsets); ``reversed_origins`` {plate: origin (3,) mm}: that plate's
    transducer sits at ``origin`` and the file states its x, y offsets the other way round;
    ``raised`` {plate: mm}: that plate's corners stand higher (a step)."""
    c = ezc3d.c3d()
    c["parameters"]["POINT"]["RATE"]["value"] = np.array([RATE])
    c["parameters"]["POINT"]["LABELS"]["value"] = list(labels)
    pts = np.zeros((4, 3, N_FRAMES))
    pts[3] = 1.0
    pts[:3, :2, :] = (marker_truth() @ turn.T).transpose(2, 1, 0)
    pts[:3, 1, 20:22] = np.nan  # a 3-frame gap in LHEE, its last frame written as (0, 0, 0)
    pts[:3, 1, 22] = 0.0
    pts[:3, 2, :] = 7.0  # a model output, not a marker
    c["data"]["points"] = pts
    c.add_parameter("POINT", "UNITS", ["mm"])
    c.add_parameter("POINT", "ANGLES", [labels[2]])
    c["parameters"]["ANALOG"]["RATE"]["value"] = np.array([RATE * RATIO])
    names = [("Fx", "Fy", "Fz", "Mx", "My", "Mz")] * 3
    reversed_origins = reversed_origins or {}
    channels = [raw_channels(k, np.asarray(reversed_origins.get(k, ORIGIN), float)) for k in range(3)]
    channels = [-ch if k in negated else ch for k, ch in enumerate(channels)]
    if offsets is not None:
        channels = [ch + np.asarray(offsets, float)[6 * k:6 * k + 6, None] for k, ch in enumerate(channels)]
    if kistler:
        names[1] = ("Fx12", "Fx34", "Fy14", "Fy23", "Fz1", "Fz2", "Fz3", "Fz4")
        channels[1] = kistler_channels(1)
    c["parameters"]["ANALOG"]["LABELS"]["value"] = [f"{q}.{k + 1}" if kistler else f"{q}{k + 1}"
                                                    for k in range(3) for q in names[k]]
    c["data"]["analogs"] = np.vstack(channels)[None]
    int_param(c, "FORCE_PLATFORM", "USED", [3])
    int_param(c, "FORCE_PLATFORM", "TYPE", [2, 3 if kistler else 2, 2])
    int_param(c, "FORCE_PLATFORM", "ZERO", [1, 0])
    corners = np.stack([turn @ (plate_corners(x0, rot is R_DOWN) + [0, 0, (raised or {}).get(k, 0.0)]).T
                        for k, (x0, rot, _, _) in enumerate(PLATES)], axis=2)
    c.add_parameter("FORCE_PLATFORM", "CORNERS", corners)  # (3, 4, n_plates)
    origin = np.tile(ORIGIN[:, None], (1, 3))
    first = np.cumsum([0] + [len(n) for n in names])
    channel = np.zeros((max(len(n) for n in names), 3), int)   # 1-based analog channels per plate
    for k in range(3):
        channel[:len(names[k]), k] = np.arange(first[k], first[k + 1]) + 1
    if kistler:
        origin[:2, 1] = KISTLER_AB
    for k, o in reversed_origins.items():
        origin[:, k] = np.asarray(o, float) * [-1.0, -1.0, 1.0]
    c.add_parameter("FORCE_PLATFORM", "ORIGIN", origin)
    int_param(c, "FORCE_PLATFORM", "CHANNEL", channel)
    c.add_parameter("FORCE_PLATFORM", "CAL_MATRIX", np.zeros((6, 6, 3)))
    for name, value in (processing or {}).items():
        c.add_parameter("PROCESSING", name, np.array([float(value)]))
    c.write(str(path))
    return path


@pytest.fixture
def c3d_file(tmp_path):
    return write_c3d(tmp_path / "walk.c3d")


def to_opensim_si(v, scale):
    return (v @ AXIS_MAPS["z"].T) * scale


def test_markers_round_trip(c3d_file):
    markers, _ = read_c3d(c3d_file, plate_feet={"r": [0, 2], "l": 1})
    assert [n for n, _ in markers.filled] == ["LHEE"] and "frames 21–23" in markers.filled[0][1]
    assert markers.names == ("RHEE", "LHEE")  # the POINT:ANGLES output is not a marker
    assert markers.rate_hz == RATE and markers.xyz.shape == (N_FRAMES, 2, 3)
    np.testing.assert_allclose(markers.time, np.arange(N_FRAMES) / RATE)
    truth = to_opensim_si(marker_truth(), 1e-3)
    ok = np.ones(N_FRAMES, bool)
    ok[20:23] = False
    np.testing.assert_allclose(markers.xyz[ok], truth[ok], atol=1e-6)  # stored as float32
    np.testing.assert_allclose(markers.xyz[~ok], truth[~ok], atol=2e-4)  # spline-filled
    # the right heel is on the subject's right: +z in OpenSim's frame; y is up
    assert np.all(markers.marker("RHEE")[:, 2] == pytest.approx(0.15, abs=1e-6))
    assert markers.marker("RHEE")[0, 1] == pytest.approx(0.050, abs=1e-6)


@pytest.mark.filterwarnings("ignore:.*LHEE")
def test_subject_prefix_is_dropped(tmp_path):
    """Vicon Nexus labels carry the subject's name (``Bob:RHEE``); an unlabelled ``*7`` keeps its name."""
    path = write_c3d(tmp_path / "nexus.c3d", ("Bob:RHEE", "*7", "Bob:LAnkleAngles"))
    markers, _ = read_c3d(path, plate_feet={"r": [0, 2], "l": 1})
    assert markers.names == ("RHEE", "*7")
    assert markers.marker("RHEE")[0, 1] == pytest.approx(0.050, abs=1e-6)
    two = write_c3d(tmp_path / "two.c3d", ("Bob:RHEE", "Ann:LHEE", "Bob:LAnkleAngles"))
    with pytest.raises(UserError, match=r"two\.c3d.*2 subject prefixes \(Ann:, Bob:\)"):
        read_c3d(two, plate_feet={"r": [0, 2], "l": 1})
    # a label twice (once the prefix is dropped): the point captured in more frames is kept, and
    # the reader says which (the second point has a 3-frame gap)
    clash = write_c3d(tmp_path / "clash.c3d", ("RHEE", "Bob:RHEE", "Bob:LAnkleAngles"))
    markers, _ = read_c3d(clash, plate_feet={"r": [0, 2], "l": 1})
    assert markers.names == ("RHEE",)
    np.testing.assert_allclose(markers.marker("RHEE"), read_c3d(path, plate_feet={"r": [0, 2], "l": 1})[0].marker("RHEE"))
    (name, note), = markers.filled
    assert name == "RHEE" and "2 points are labelled 'RHEE'; using point 1, 50 frames, not point 2, 47 frames" in note


@pytest.mark.filterwarnings("ignore:.*LHEE")
def test_force_platforms_in_opensim_frame_on_the_foot(c3d_file):
    _, forces = read_c3d(c3d_file, plate_feet={"r": [0, 2], "l": 1})
    assert forces.rate_hz == RATE * RATIO and forces.time.shape == (N_AN,)
    # the left foot is plate 1 alone (z-down plate frame, force reported on the foot)
    force, cop, torque, centre = true_wrench(1)
    left = forces.feet["l"]
    loaded = force[:, 2] >= 10.0
    np.testing.assert_allclose(left.force, to_opensim_si(force, 1.0), atol=1e-3)
    np.testing.assert_allclose(left.point[loaded], to_opensim_si(cop, 1e-3)[loaded], atol=1e-6)
    np.testing.assert_allclose(left.torque[loaded], to_opensim_si(torque, 1e-3)[loaded], atol=1e-5)
    assert left.force[:, 1].max() == pytest.approx(700.0, rel=1e-6)  # vertical is +y, upwards
    # unloaded samples: point at the plate centre, no free torque
    np.testing.assert_allclose(left.point[~loaded], np.tile(to_opensim_si(centre, 1e-3), ((~loaded).sum(), 1)))
    assert np.all(left.torque[~loaded] == 0.0)
    # the right foot adds plates 0 (reported on the plate: negated) and 2
    f0, c0, t0, _ = true_wrench(0)
    f2, c2, t2, _ = true_wrench(2)
    right = forces.feet["r"]
    np.testing.assert_allclose(right.force, to_opensim_si(f0 + f2, 1.0), atol=1e-3)
    only0 = (f0[:, 2] >= 10) & (f2[:, 2] == 0)
    np.testing.assert_allclose(right.point[only0], to_opensim_si(c0, 1e-3)[only0], atol=1e-6)
    # while both plates carry load the combined wrench has the same moment about the origin
    both = (f0[:, 2] >= 10) & (f2[:, 2] >= 10)
    assert both.sum() > 20
    m_parts = sum(np.cross(to_opensim_si(c, 1e-3), to_opensim_si(f, 1.0)) + to_opensim_si(t, 1e-3)
                  for f, c, t in ((f0, c0, t0), (f2, c2, t2)))
    m_comb = np.cross(right.point, right.force) + right.torque
    np.testing.assert_allclose(m_comb[both], m_parts[both], atol=1e-3)
    np.testing.assert_allclose(right.torque[both][:, [0, 2]], 0.0, atol=1e-9)  # free torque is vertical


@pytest.mark.filterwarnings("ignore:.*LHEE")
def test_plate_mapping_errors(c3d_file):
    _, forces = read_c3d(c3d_file)  # no assignment: the plates come unassigned, in the same frame
    assert forces.feet == {} and len(forces.plates) == 3 and len(forces.plate_corners) == 3
    f1, *_ = true_wrench(1)
    np.testing.assert_allclose(forces.plates[1].force, to_opensim_si(f1, 1.0), atol=1e-3)
    with pytest.raises(UserError) as e:
        read_c3d(c3d_file, plate_feet={"r": 0, "l": 3})
    assert "plate 3 for foot 'l' does not exist" in e.value.what
    with pytest.raises(UserError) as e:
        read_c3d(c3d_file, plate_feet={"r": [0, 1], "l": 1})
    assert "assigned twice" in e.value.what


@pytest.mark.filterwarnings("ignore:.*LHEE")
def test_wrong_vertical_axis_is_caught(c3d_file):
    with pytest.raises(UserError) as e:
        read_c3d(c3d_file, plate_feet={"r": [0, 2], "l": 1}, vertical_axis="y")
    assert "force platform 0 is not horizontal" in e.value.what and "vertical_axis" in e.value.hint
    with pytest.raises(UserError, match="unknown vertical axis 'x'"):
        read_c3d(c3d_file, vertical_axis="x")


@pytest.mark.filterwarnings("ignore:.*LHEE")
def test_vertical_axis_from_the_plates(c3d_file, tmp_path):
    """A y-up lab (the z-up file turned so that its z is y) reads as the z-up one with "auto"."""
    y_up = write_c3d(tmp_path / "y_up.c3d", turn=AXIS_MAPS["z"])
    feet = {"r": [0, 2], "l": 1}
    m_z, f_z = read_c3d(c3d_file, plate_feet=feet)
    m_y, f_y = read_c3d(y_up, plate_feet=feet)
    assert (f_z.vertical_axis, f_y.vertical_axis) == ("z", "y")
    np.testing.assert_allclose(m_y.xyz, m_z.xyz, atol=1e-6)
    for foot in "rl":
        np.testing.assert_allclose(f_y.feet[foot].force, f_z.feet[foot].force, atol=1e-3)
        np.testing.assert_allclose(f_y.feet[foot].point, f_z.feet[foot].point, atol=1e-6)
    assert f_y.feet["l"].force[:, 1].max() == pytest.approx(700.0, rel=1e-6)  # up, on the foot
    tilted = write_c3d(tmp_path / "tilted.c3d", turn=np.array([[0.0, 0, 1], [0, 1, 0], [-1, 0, 0]]))
    with pytest.raises(UserError, match="do not face one lab axis"):  # plates facing x
        read_c3d(tilted)


@pytest.mark.filterwarnings("ignore:.*LHEE")
def test_plates_not_zeroed_lose_their_unloaded_wrench(c3d_file, tmp_path):
    """Plate 1 reads 40 N and 3 N·m while unloaded (and 6 N forward): the reader subtracts it."""
    offsets = np.zeros(18)
    offsets[6:12] = [6.0, 0.0, -40.0, 3000.0, -2000.0, 500.0]  # plate 1 (z-down frame), N and N·mm
    drift = write_c3d(tmp_path / "drift.c3d", offsets=offsets)
    feet = {"r": [0, 2], "l": 1}
    _, clean = read_c3d(c3d_file, plate_feet=feet)
    _, fixed = read_c3d(drift, plate_feet=feet)
    assert fixed.notes == ("drift.c3d: force platform 1 reads 40 N while unloaded (not zeroed): "
                           "its unloaded wrench is subtracted",) and clean.notes == ()
    left, ref = fixed.feet["l"], clean.feet["l"]
    np.testing.assert_allclose(left.force, ref.force, atol=1e-3)
    loaded = ref.force[:, 1] > 50.0
    np.testing.assert_allclose(left.point[loaded], ref.point[loaded], atol=1e-5)
    np.testing.assert_allclose(left.torque[loaded], ref.torque[loaded], atol=1e-5)
    np.testing.assert_array_equal(fixed.feet["r"].force, clean.feet["r"].force)  # zeroed: untouched


@pytest.mark.filterwarnings("ignore:.*LHEE")
def test_a_plate_far_off_zero_that_reads_past_zero_loses_its_unloaded_wrench(c3d_file, tmp_path):
    """c3d.org's TYPE-3.c3d: two plates read ≈ 200 N unloaded and their loads the other way, past
    zero. A level beyond 150 N counts as unloaded only so (a foot's reaction does not change sign);
    one that the readings never cross is a load (someone standing), left as it is."""
    offsets = np.zeros(18)
    offsets[6:12] = [0.0, 0.0, -250.0, 0.0, 0.0, 0.0]
    feet = {"r": [0, 2], "l": 1}
    _, ref = read_c3d(c3d_file, plate_feet=feet)
    _, got = read_c3d(write_c3d(tmp_path / "offset.c3d", offsets=offsets, negated=(1,)), plate_feet=feet)
    assert got.notes == ("offset.c3d: force platform 1 reads 250 N while unloaded (not zeroed): "
                         "its unloaded wrench is subtracted",)
    np.testing.assert_allclose(got.feet["l"].force, ref.feet["l"].force, atol=1e-3)
    loaded = ref.feet["l"].force[:, 1] > 50.0
    np.testing.assert_allclose(got.feet["l"].point[loaded], ref.feet["l"].point[loaded], atol=1e-5)
    _, same_sign = read_c3d(write_c3d(tmp_path / "standing.c3d", offsets=offsets), plate_feet=feet)
    assert same_sign.notes == ()    # 250 N more, never crossing zero: a load, not an offset


@pytest.mark.filterwarnings("ignore:.*LHEE")
def test_a_plate_stating_its_origin_the_other_way_round_is_read_so(c3d_file, tmp_path):
    """rtosim's split-belt treadmill C3D states each belt's ORIGIN (transducer near a corner, 0.8 m
    from the surface centre) the other way round: ezc3d's centres of pressure fell 1.6 m from the
    feet, off the plates. A plate whose centre of pressure lies off it, and on it with ORIGIN
    reversed, is read so; a plate whose stated ORIGIN keeps it on the plate is left alone."""
    feet = {"r": [0, 2], "l": 1}
    _, ref = read_c3d(c3d_file, plate_feet=feet)
    far = write_c3d(tmp_path / "treadmill.c3d", reversed_origins={1: [-400.0, 250.0, -40.0]})
    _, got = read_c3d(far, plate_feet=feet)
    assert len(got.notes) == 1 and "force platform 1's centre of pressure lies off the plate in 100 %" in got.notes[0]
    left, truth = got.feet["l"], ref.feet["l"]
    np.testing.assert_allclose(left.force, truth.force, atol=1e-3)
    loaded = truth.force[:, 1] > 50.0
    np.testing.assert_allclose(left.point[loaded], truth.point[loaded], atol=1e-5)
    np.testing.assert_allclose(left.torque[loaded], truth.torque[loaded], atol=1e-4)
    near = write_c3d(tmp_path / "near.c3d", reversed_origins={1: [-20.0, 10.0, -40.0]})
    _, kept = read_c3d(near, plate_feet=feet)   # 2 × 22 mm off: still on the plate, as stated
    assert kept.notes == ()


@pytest.mark.filterwarnings("ignore:.*LHEE")
def test_kistler_plate_reads_as_the_same_wrench(c3d_file, tmp_path):
    """A Kistler plate (type 3: four 3-axis sensors at (±a, ±b), eight channels) recording the
    same wrench as plate 1's type-2 channels gives the same forces, points and torques."""
    kistler = write_c3d(tmp_path / "kistler.c3d", kistler=True)
    feet = {"r": [0, 2], "l": 1}
    _, ref = read_c3d(c3d_file, plate_feet=feet)
    _, got = read_c3d(kistler, plate_feet=feet)
    np.testing.assert_allclose(got.feet["l"].force, ref.feet["l"].force, atol=1e-3)
    np.testing.assert_allclose(got.feet["l"].point, ref.feet["l"].point, atol=1e-6)
    np.testing.assert_allclose(got.feet["l"].torque, ref.feet["l"].torque, atol=1e-5)
    np.testing.assert_array_equal(got.feet["r"].force, ref.feet["r"].force)
    force, cop, _, _ = true_wrench(1)
    loaded = force[:, 2] >= 10.0
    np.testing.assert_allclose(got.feet["l"].point[loaded], to_opensim_si(cop, 1e-3)[loaded], atol=1e-6)


def test_kistler_plate_stating_its_surface_depth_positive_reads_the_same(c3d_file, tmp_path):
    """c3d.org's Qualisys samples state a Kistler plate's ORIGIN z (the surface depth az0) positive.
    ezc3d then negates a and b as well, which point-mirrors the centre of pressure about the plate's
    centre; gaitfd reads the wrench the plate recorded all the same, and says so."""
    c = ezc3d.c3d(str(write_c3d(tmp_path / "kistler.c3d", kistler=True)))
    origin = np.array(c["parameters"]["FORCE_PLATFORM"]["ORIGIN"]["value"], dtype=float)
    origin[2, 1] = -origin[2, 1]                        # +40 mm: ezc3d flips it back, and a, b with it
    c["parameters"]["FORCE_PLATFORM"]["ORIGIN"]["value"] = origin
    c.write(str(tmp_path / "positive.c3d"))
    feet = {"r": [0, 2], "l": 1}
    _, ref = read_c3d(c3d_file, plate_feet=feet)
    _, got = read_c3d(tmp_path / "positive.c3d", plate_feet=feet)
    force, cop, _, _ = true_wrench(1)
    loaded = force[:, 2] >= 10.0
    np.testing.assert_allclose(got.feet["l"].force, ref.feet["l"].force, atol=1e-3)
    np.testing.assert_allclose(got.feet["l"].point[loaded], to_opensim_si(cop, 1e-3)[loaded], atol=1e-6)
    np.testing.assert_allclose(got.feet["l"].torque, ref.feet["l"].torque, atol=1e-5)
    assert any("force platform 1 (Kistler, type 3)" in n for n in got.notes)
    # ezc3d's own centre of pressure is mirrored: 5 cm or more off where the plate is loaded
    raw = ezc3d.c3d(str(tmp_path / "positive.c3d"), extract_forceplat_data=True)["data"]["platform"][1]
    off = np.linalg.norm(raw["center_of_pressure"].T[loaded, :2] - cop[loaded, :2], axis=1)
    assert off.min() > 50.0


@pytest.mark.filterwarnings("ignore:.*LHEE")
def test_plates_at_different_heights_are_refused(tmp_path):
    """Stairs (pyCGM's Movement_trial.c3d: plates 195 mm apart) are no level ground: a clear error,
    with the plates assigned in the trial file or not; plates 10 mm apart are one level."""
    step = write_c3d(tmp_path / "step.c3d", raised={2: 150.0})
    with pytest.raises(UserError) as e:
        read_c3d(step, plate_feet={"r": [0, 2], "l": 1})
    assert "force platform 1 at 0 mm, force platform 2 at 150 mm above the lowest" in e.value.what
    _, forces = read_c3d(step)
    with pytest.raises(UserError) as e:
        check_level_ground(forces)
    assert "force platform 2 at 150 mm above the lowest" in e.value.what and e.value.where == str(step)
    read_c3d(step, plate_feet={"r": 0, "l": 1})  # the plates used stand level
    check_level_ground(read_c3d(write_c3d(tmp_path / "shim.c3d", raised={1: 10.0}))[1])


def test_unsupported_plate_type_is_a_clear_error(c3d_file, tmp_path):
    c = ezc3d.c3d(str(c3d_file))
    c["parameters"]["FORCE_PLATFORM"]["TYPE"]["value"] = np.array([2, 6, 2])
    c.write(str(tmp_path / "type6.c3d"))
    with pytest.raises(UserError) as e:
        read_c3d(tmp_path / "type6.c3d")
    assert e.value.what.startswith("cannot read the force platforms: Type 6 is not supported")
    assert ".mot" in e.value.hint


def test_not_a_c3d(tmp_path):
    path = tmp_path / "fake.c3d"
    path.write_text("this is not a c3d file\n" * 20)
    with pytest.raises(UserError) as e:
        read_c3d(path)
    assert "fake.c3d" in e.value.where and "cannot read" in e.value.what
    with pytest.raises(UserError, match="file not found"):
        read_c3d(tmp_path / "missing.c3d")


@pytest.mark.filterwarnings("ignore:.*LHEE")
def test_c3d_trial_takes_markers_and_forces_from_the_c3d(c3d_file):
    trial_file = c3d_file.parent / "trial.toml"
    trial_file.write_text('name = "synthetic"\nmass_kg = 71.4\n[markers]\nfile = "walk.c3d"\n'
                          '[forces]\nplates = {r = [0, 2], l = 1}\n[filter]\nlowpass_hz = 8\n')
    spec = load_trial_spec(trial_file)
    assert spec.forces_file is None and spec.plate_feet == {"r": (0, 2), "l": (1,)}
    assert spec.vertical_axis == "auto"
    trial = load_trial(spec)
    assert trial.forces.vertical_axis == "z"
    assert trial.markers.names == ("RHEE", "LHEE") and trial.static is None
    assert trial.forces.feet["l"].force[:, 1].max() == pytest.approx(700.0, rel=1e-6)
    trial_file.write_text('name = "synthetic"\nmass_kg = 71.4\n[markers]\nfile = "walk.c3d"\n'
                          '[forces]\nexternal_loads = "x.xml"\n')
    with pytest.raises(UserError) as e:
        load_trial_spec(trial_file)
    assert e.value.where.endswith(": forces.external_loads") and "only applies to .mot/.sto" in e.value.what


@pytest.mark.filterwarnings("ignore:.*LHEE")
def test_mass_and_height_from_the_c3d(tmp_path):
    """A trial file without mass_kg / height_m takes Vicon's PROCESSING:Bodymass (kg) and Height (mm)."""
    write_c3d(tmp_path / "walk.c3d", processing={"Bodymass": 64.5, "Height": 1712.0})
    trial_file = tmp_path / "trial.toml"
    trial_file.write_text('name = "synthetic"\n[markers]\nfile = "walk.c3d"\n'
                          '[forces]\nplates = {r = [0, 2], l = 1}\n')
    spec = load_trial_spec(trial_file)
    assert spec.mass_kg is None and spec.height_m is None
    trial = load_trial(spec)
    assert (trial.spec.mass_kg, trial.spec.height_m) == (pytest.approx(64.5), pytest.approx(1.712))
    assert trial.info == ("body mass 64.5 kg from walk.c3d (PROCESSING:Bodymass)",
                          "height 1.712 m from walk.c3d (PROCESSING:Height)")
    trial_file.write_text('name = "synthetic"\nmass_kg = 70\nheight_m = 1.8\n[markers]\nfile = "walk.c3d"\n'
                          '[forces]\nplates = {r = [0, 2], l = 1}\n')
    trial = load_trial(load_trial_spec(trial_file))  # the trial file wins
    assert (trial.spec.mass_kg, trial.spec.height_m, trial.info) == (70.0, 1.8, ())
    write_c3d(tmp_path / "walk.c3d")  # no PROCESSING group
    trial_file.write_text('name = "synthetic"\n[markers]\nfile = "walk.c3d"\n'
                          '[forces]\nplates = {r = [0, 2], l = 1}\n')
    trial = load_trial(load_trial_spec(trial_file))  # no mass anywhere: the plates will weigh the subject
    assert trial.spec.mass_kg is None and trial.info == ()
    write_c3d(tmp_path / "walk.c3d", processing={"BodyMass": 71.0})  # as some exporters spell it
    trial = load_trial(load_trial_spec(trial_file))
    assert trial.spec.mass_kg == pytest.approx(71.0) and "PROCESSING:Bodymass" in trial.info[0]


def test_duplicate_labels_keep_the_point_captured_longest():
    """Old Vicon files label medial markers like lateral ones (told apart by DESCRIPTIONS only)."""
    from gaitfd.io.data import drop_duplicate_markers

    xyz = np.ones((10, 3, 3))
    xyz[:4, 0] = np.nan  # the first RKNE is missing in 4 frames
    xyz[:, 2] = 2.0
    names, out, notes = drop_duplicate_markers(["RKNE", "LKNE", "RKNE"], xyz, "g.c3d", ["R.Knee", "L.Knee", "R.Knee.Medial"])
    assert names == ["RKNE", "LKNE"] and (out[:, 0] == 2.0).all()
    assert notes == [("RKNE", "g.c3d: 2 points are labelled 'RKNE'; using point 3 ('R.Knee.Medial'), 10 frames, "
                              "not point 1 ('R.Knee'), 6 frames")]


def _read_edited(monkeypatch, path, edit, **kw):
    """read_c3d on the file as ezc3d opens it, after ``edit(c3d)`` (what ezc3d will not write)."""
    import gaitfd.io.c3d as reader

    opened = reader._open(path)
    edit(opened)
    monkeypatch.setattr(reader, "_open", lambda p: opened)
    return read_c3d(path, **kw)


def test_labels_past_point_used_name_no_point(c3d_file, monkeypatch):
    """POINT:USED counts the points; a LABELS list longer than it (c3d.org's Eb015pr.c3d: 48 labels,
    26 points) names nothing past it."""
    def edit(c):
        c["parameters"]["POINT"]["LABELS"]["value"] = ["RHEE", "LHEE", "LAnkleAngles", "RA", "LA"]
    markers, _ = _read_edited(monkeypatch, c3d_file, edit, plate_feet={"r": [0, 2], "l": 1})
    assert markers.names == ("RHEE", "LHEE")


@pytest.mark.filterwarnings("ignore:.*LHEE")
@pytest.mark.parametrize("units, scale", [("mete", 1.0), ("millim", 1e-3), ("centimetres", 1e-2)])
def test_point_units_cut_short_are_read(c3d_file, monkeypatch, units, scale):
    """Fixed-width C3D strings cut a unit short (c3d.org's FP1.C3D: 'mete')."""
    def edit(c):
        c["parameters"]["POINT"]["UNITS"]["value"] = [units]
    markers, _ = _read_edited(monkeypatch, c3d_file, edit, plate_feet={"r": [0, 2], "l": 1})
    assert markers.marker("RHEE")[0, 1] == pytest.approx(50.0 * scale, rel=1e-6)


@pytest.mark.filterwarnings("ignore:.*LHEE")
def test_missing_point_units_are_told_by_the_markers_spread(c3d_file, monkeypatch):
    def edit(c):
        c["parameters"]["POINT"]["UNITS"]["value"] = []
    with pytest.warns(UserWarning, match=r"POINT:UNITS is missing; the markers spread over 7\d\d units, read as mm"):
        markers, _ = _read_edited(monkeypatch, c3d_file, edit, plate_feet={"r": [0, 2], "l": 1})
    assert markers.marker("RHEE")[0, 1] == pytest.approx(0.050, rel=1e-6)

    def shrink(c):  # a spread of 74 units: cm? dm? not guessed
        edit(c)
        c["data"]["points"][:3] /= 10.0
    with pytest.raises(UserError, match="does not tell mm from m"):
        _read_edited(monkeypatch, c3d_file, shrink, plate_feet={"r": [0, 2], "l": 1})


def test_plates_without_analog_signals(c3d_file, monkeypatch):
    """c3d.org's dynamic.C3D declares a plate but stores no analog channel."""
    def edit(c):
        c["header"]["analogs"]["size"] = 0
        c["header"]["analogs"]["frame_rate"] = 0.0
    with pytest.raises(UserError, match=r"3 force platform\(s\) but no analog signals \(ANALOG:USED = 0\)"):
        _read_edited(monkeypatch, c3d_file, edit, plate_feet={"r": [0, 2], "l": 1})
