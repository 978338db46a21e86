"""Marker maps with alternatives, hip-centre regressions, the neck of lower-body sets, cluster gap
filling and the geometry checks of the model builder (synthetic marker data only)."""

from __future__ import annotations

import textwrap
from pathlib import Path

import numpy as np
import pytest

from gaitfd.errors import UserError
from gaitfd.io.data import MarkerData
from gaitfd.model.hip_centre import harrington_hip
from gaitfd.model.landmarks import fill_from_clusters, motion_landmarks, static_landmarks
from gaitfd.model.markers import choose_marker_map, load_marker_map, missing_segments, resolve_marker_map, shipped_maps
from gaitfd.model.scaling import build_subject_model


def md(points: dict[str, np.ndarray], name="trial.trc", rate=100.0) -> MarkerData:
    """MarkerData from name → (3,) (one frame) or (n, 3) trajectories, m."""
    arr = {k: np.atleast_2d(np.asarray(v, float)) for k, v in points.items()}
    n = max(a.shape[0] for a in arr.values())
    xyz = np.stack([np.broadcast_to(a, (n, 3)) for a in arr.values()], axis=1).copy()
    return MarkerData(np.arange(n) / rate, tuple(arr), xyz, rate, Path(name))


def write_map(tmp_path, text) -> Path:
    p = tmp_path / "map.toml"
    p.write_text(textwrap.dedent(text))
    return p


# a standing subject facing +x (y up, z right), static pose, PiG-like lower-body names
PELVIS = {"RASI": [0.10, 1.00, 0.12], "LASI": [0.10, 1.00, -0.12],
          "RPSI": [-0.06, 1.02, 0.05], "LPSI": [-0.06, 1.02, -0.05]}
LEGS = {f"{s}{k}": np.array(v) * [1, 1, sgn] for s, sgn in (("R", 1), ("L", -1)) for k, v in
        (("KNE", [0.05, 0.52, 0.14]), ("ANK", [0.03, 0.08, 0.11]), ("HEE", [-0.03, 0.04, 0.09]),
         ("TOE", [0.17, 0.03, 0.09]))}

HIP_ALTERNATIVES = """
    [[landmarks.{s}_hip]]
    static = {{mid = ["{S}HJC"]}}
    clusters = [["RASI", "LASI", "RPSI", "LPSI"]]
    [[landmarks.{s}_hip]]
    static = {{method = "harrington", side = "{s}", asis = ["RASI", "LASI"], psis = ["RPSI", "LPSI"]}}
    clusters = [["RASI", "LASI", "RPSI", "LPSI"]]
"""


def test_harrington_matches_the_hand_computed_centre_in_any_orientation():
    # PW = 240 mm, PD = 160 mm: x = -0.24*160 - 9.9 = -48.3, y = -0.30*240 - 10.9 = -82.9,
    # z = ±(0.33*240 + 7.3) = ±86.5 mm from the ASIS midpoint (0.10, 1.00, 0)
    ra, la = np.array([0.10, 1.00, 0.12]), np.array([0.10, 1.00, -0.12])
    back = np.array([-0.06, 1.00, 0.0])
    np.testing.assert_allclose(harrington_hip(ra, la, back, "r"), [0.0517, 0.9171, 0.0865], atol=1e-9)
    np.testing.assert_allclose(harrington_hip(ra, la, back, "l"), [0.0517, 0.9171, -0.0865], atol=1e-9)
    c, s = np.cos(0.7), np.sin(0.7)
    R = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]]) @ np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])
    t = np.array([1.0, -2.0, 0.5])
    got = harrington_hip(R @ ra + t, R @ la + t, R @ back + t, "r")
    np.testing.assert_allclose(got, R @ [0.0517, 0.9171, 0.0865] + t, atol=1e-9)


def test_alternatives_first_usable_wins(tmp_path):
    text = HIP_ALTERNATIVES.format(s="r", S="R") + HIP_ALTERNATIVES.format(s="l", S="L") + """
    [landmarks.r_knee]
    static = {mid = ["RKNE"]}
    clusters = [["RKNE"]]
    """
    mmap = load_marker_map(write_map(tmp_path, text))
    assert len(mmap.alternatives["r_hip"]) == 2 and mmap.landmarks["r_knee"].static == {"mid": ["RKNE"]}
    plain = md({**PELVIS, **LEGS})
    res, notes = resolve_marker_map(mmap, plain, plain)
    assert res.landmarks["r_hip"].static["method"] == "harrington" and notes == []
    assert all(len(v) == 1 for v in res.alternatives.values())
    virt = md({**PELVIS, **LEGS, "RHJC": [0.04, 0.92, 0.08], "LHJC": [0.04, 0.92, -0.08]})
    res, _ = resolve_marker_map(mmap, virt, plain)  # virtual centres in the static trial only
    assert res.landmarks["r_hip"].static == {"mid": ["RHJC"]}
    lm = static_landmarks(res, virt)
    np.testing.assert_allclose(lm["r_hip"], [0.04, 0.92, 0.08])
    # a virtual marker present but empty in every frame does not count
    empty = md({**PELVIS, **LEGS, "RHJC": [np.nan] * 3, "LHJC": [np.nan] * 3})
    res, _ = resolve_marker_map(mmap, empty, plain)
    assert res.landmarks["l_hip"].static["method"] == "harrington"


def test_dropped_landmark_leaves_its_segment_neutral_and_hips_are_required(tmp_path):
    text = HIP_ALTERNATIVES.format(s="r", S="R") + HIP_ALTERNATIVES.format(s="l", S="L") + """
    [landmarks.head_top]
    static = {mid = ["LFHD", "RFHD"]}
    clusters = [["LFHD", "RFHD"]]
    [markers]
    head = ["LFHD"]
    trunk = ["RASI", "SACR"]
    """
    mmap = load_marker_map(write_map(tmp_path, text))
    assert "head" not in missing_segments(mmap)
    data = md({**PELVIS, **LEGS})
    res, notes = resolve_marker_map(mmap, data, data)
    assert "head_top" not in res.landmarks and "head" in missing_segments(res)
    assert res.segment_markers == {"trunk": ("RASI",)}
    assert any("head_top" in n and "LFHD, RFHD absent from trial.trc" in n for n in notes)
    assert any("SACR (trunk)" in n and "LFHD (head)" in n for n in notes)
    no_psis = md({k: v for k, v in PELVIS.items() if k != "LPSI"} | LEGS, name="static.c3d")
    with pytest.raises(UserError) as e:
        resolve_marker_map(mmap, no_psis, data)
    assert e.value.where == "static.c3d" and "r_hip" in e.value.what
    assert "alternative 1: RHJC, LPSI absent from static.c3d | alternative 2: LPSI absent" in e.value.what


def test_neck_above_the_hips_moves_with_the_pelvis(tmp_path):
    text = HIP_ALTERNATIVES.format(s="r", S="R") + HIP_ALTERNATIVES.format(s="l", S="L") + """
    [landmarks.neck]
    static = {method = "above_hips"}
    clusters = [["RASI", "LASI", "RPSI", "LPSI"]]
    """
    static = md({**PELVIS, **LEGS})
    mmap, _ = resolve_marker_map(load_marker_map(write_map(tmp_path, text)), static, static)
    lm = static_landmarks(mmap, static, height_m=1.80)
    mid = 0.5 * (lm["r_hip"] + lm["l_hip"])
    np.testing.assert_allclose(lm["neck"], mid + [0.0, 0.288 * 1.80, 0.0], atol=1e-12)
    # the pelvis tilts forward by 10 degrees about the mid-hip point and walks 1 m forward
    a = np.deg2rad(-10.0)
    R = np.array([[np.cos(a), -np.sin(a), 0], [np.sin(a), np.cos(a), 0], [0, 0, 1]])
    moved = {k: R @ (np.array(v) - mid) + mid + [1.0, 0, 0] for k, v in PELVIS.items()}
    motion = md(moved)
    traj = motion_landmarks(mmap, static, motion, lm)
    np.testing.assert_allclose(traj["neck"][0], R @ (lm["neck"] - mid) + mid + [1.0, 0, 0], atol=1e-9)
    assert traj["neck"][0, 0] > mid[0] + 1.0 + 0.08  # leaning forward with the pelvis


def test_a_static_pose_from_the_walk_measures_the_stature_on_its_right_leg(tmp_path):
    """A static pose taken from the walk has its left ankle from another frame, a step away from
    its left knee: the neck placed by both legs' stature sat 37 % too high on c3d.org's
    Codamotion walk. With ``height_sides="r"`` the right leg alone gives the stature."""
    joints = "".join(f'[landmarks.{s}_{j}]\nstatic = {{mid = ["{s.upper()}{m}"]}}\nclusters = [["{s.upper()}{m}"]]\n'
                     for s in "rl" for j, m in (("knee", "KNE"), ("ankle", "ANK")))
    text = HIP_ALTERNATIVES.format(s="r", S="R") + HIP_ALTERNATIVES.format(s="l", S="L") + joints + """
    [landmarks.neck]
    static = {method = "above_hips"}
    clusters = [["RASI", "LASI", "RPSI", "LPSI"]]
    """
    legs = dict(LEGS)
    legs["LANK"] = np.array(legs["LANK"]) + [0.8, 0.0, 0.0]        # the left foot-flat frame, a step on
    static = md({**PELVIS, **legs})
    mmap, _ = resolve_marker_map(load_marker_map(write_map(tmp_path, text)), static, static)
    both, right = static_landmarks(mmap, static), static_landmarks(mmap, static, height_sides="r")
    leg = np.linalg.norm(right["r_hip"] - right["r_knee"]) + np.linalg.norm(right["r_knee"] - right["r_ankle"])
    mid = 0.5 * (right["r_hip"] + right["l_hip"])
    np.testing.assert_allclose(right["neck"], mid + [0.0, 0.288 * leg / 0.491, 0.0], atol=1e-12)
    assert both["neck"][1] - right["neck"][1] > 0.1                  # the stretched left leg


def test_toe_extended_forward_along_the_foot(tmp_path):
    text = """
    [landmarks.r_toe]
    static = {mid = ["RTOE"], extend_from = ["RHEE"], extend_m = 0.05}
    clusters = [["RHEE", "RTOE", "RANK"]]
    """
    mmap = load_marker_map(write_map(tmp_path, text))
    lm = static_landmarks(mmap, md(LEGS))
    d = np.array([0.20, 0.0, 0.0])  # RHEE → RTOE, horizontal
    np.testing.assert_allclose(lm["r_toe"], np.array(LEGS["RTOE"]) + 0.05 * d / np.linalg.norm(d), atol=1e-12)


def _rigid_cluster_motion(n=120, rate=100.0):
    """A 5-marker rigid cluster translating and rotating about all three axes."""
    local = np.array([[0.0, 0.0, 0.0], [0.10, 0.02, 0.0], [0.0, 0.12, 0.03], [0.03, 0.0, 0.09],
                      [0.06, 0.07, 0.05]])
    t = np.arange(n) / rate
    xyz = np.empty((n, 5, 3))
    for i, ti in enumerate(t):
        a, b, c = 0.8 * np.sin(3 * ti), 0.4 * ti, 0.3 * np.cos(2 * ti)
        Rz = np.array([[np.cos(a), -np.sin(a), 0], [np.sin(a), np.cos(a), 0], [0, 0, 1]])
        Ry = np.array([[np.cos(b), 0, np.sin(b)], [0, 1, 0], [-np.sin(b), 0, np.cos(b)]])
        Rx = np.array([[1, 0, 0], [0, np.cos(c), -np.sin(c)], [0, np.sin(c), np.cos(c)]])
        xyz[i] = local @ (Rz @ Ry @ Rx).T + [1.3 * ti, 0.9 + 0.05 * np.sin(6 * ti), 0.1]
    names = ("A", "B", "C", "D", "E")
    return MarkerData(t, names, xyz, rate, Path("walk.c3d"))


CLUSTER_MAP = """
[landmarks.r_knee]
static = {mid = ["E"]}
clusters = [["A", "B", "C", "D"]]
[landmarks.r_ankle]
static = {mid = ["E"]}
clusters = [["E"]]
[markers]
r_shank = ["F"]
"""


def test_cluster_gap_is_filled_from_rigid_mates(tmp_path):
    mmap = load_marker_map(write_map(tmp_path, CLUSTER_MAP))
    truth = _rigid_cluster_motion()
    holed = truth.xyz.copy()
    holed[30:75, 1] = np.nan   # B: 45 frames, inside the trial
    holed[:12, 3] = np.nan     # D: at the start (only an 'after' reference)
    motion = MarkerData(truth.time, truth.names, holed, truth.rate_hz, truth.source)
    filled, notes = fill_from_clusters(mmap, motion)
    err = np.linalg.norm(filled.xyz - truth.xyz, axis=-1)
    assert err.max() < 1e-3
    assert np.isnan(motion.xyz[30, 1, 0])  # the input is left as it was
    assert any("marker B missing 0.300–0.740 s" in n and "(A, C, D)" in n for n in notes)
    assert any("marker D missing 0.000–0.110 s" in n for n in notes)


def test_cluster_gap_without_enough_mates_is_a_user_error(tmp_path):
    mmap = load_marker_map(write_map(tmp_path, CLUSTER_MAP))
    truth = _rigid_cluster_motion()
    holed = truth.xyz.copy()
    holed[50:60, 4] = np.nan   # E: a single-marker cluster, no mates
    motion = MarkerData(truth.time, truth.names, holed, truth.rate_hz, truth.source)
    with pytest.raises(UserError) as e:
        fill_from_clusters(mmap, motion)
    assert e.value.where == "walk.c3d" and "'E'" in e.value.what and "0.500–0.590 s" in e.value.what
    # outside the window of interest it is left as it is, with a note
    out, notes = fill_from_clusters(mmap, motion, span_s=(0.7, 1.1))
    assert np.isnan(out.xyz[55, 4, 0]) and "outside the stretch used" in notes[0]
    holed[40:70, 1:4] = np.nan  # B, C, D gone together: A has too few visible mates
    holed[50:60, 4] = truth.xyz[50:60, 4]
    holed[45:50, 0] = np.nan
    with pytest.raises(UserError, match="'A' is missing 0.450–0.490 s"):
        fill_from_clusters(mmap, MarkerData(truth.time, truth.names, holed, truth.rate_hz, truth.source))
    # a marker only fitted by IK ([markers]) is left empty, with a note
    f = np.full((len(truth.time), 1, 3), 0.5)
    f[10:20] = np.nan
    extra = MarkerData(truth.time, truth.names + ("F",), np.concatenate([truth.xyz, f], axis=1),
                       truth.rate_hz, truth.source)
    out, notes = fill_from_clusters(mmap, extra)
    assert np.isnan(out.xyz[15, 5, 0]) and notes == ["walk.c3d: marker F missing 0.100–0.190 s, not fitted there"]


LOWER_MAP = HIP_ALTERNATIVES.format(s="r", S="R") + HIP_ALTERNATIVES.format(s="l", S="L") + "".join(f"""
[landmarks.{s}_{lm}]
static = {{mid = ["{S}{m}"]}}
clusters = [["{S}{m}"]]
""" for s, S in (("r", "R"), ("l", "L")) for lm, m in (("knee", "KNE"), ("ankle", "ANK"), ("heel", "HEE"),
                                                         ("toe", "TOE"))) + """
[landmarks.neck]
static = {method = "above_hips"}
clusters = [["RASI", "LASI", "RPSI", "LPSI"]]
"""


def test_plausible_lower_body_builds(tmp_path):
    static = md({**PELVIS, **LEGS})
    mmap, _ = resolve_marker_map(load_marker_map(write_map(tmp_path, LOWER_MAP)), static, static)
    model, geom = build_subject_model(mmap, static, 70.0, height_m=1.75)
    assert 0.35 < geom.thigh < 0.45 and 0.40 < geom.shank < 0.48 and geom.toe[0] - geom.heel[0] == pytest.approx(0.20)
    assert geom.neck[1] == pytest.approx(0.288 * 1.75)


@pytest.mark.parametrize("change, landmark, words", [
    # the static pose faces 90 degrees from the walk: heel and toe side by side along x
    (lambda p: {**p, "RHEE": [0.05, 0.04, 0.02], "RTOE": [0.06, 0.03, 0.20]}, "r_toe", "foot length"),
    # heel and toe swapped (static facing backwards)
    (lambda p: {**p, "LHEE": p["LTOE"], "LTOE": p["LHEE"]}, "l_heel", "not behind the toe"),
    (lambda p: {**p, "RANK": [0.25, 0.08, 0.11]}, "r_ankle", "not between the heel"),
    (None, "r_ankle", "above the ground"),  # the ground 0.25 m below the static pose's feet
    (lambda p: {**p, "RKNE": [0.05, 0.75, 0.14]}, "r_knee", "thigh"),
])
def test_implausible_geometry_names_the_landmark_and_file(tmp_path, change, landmark, words):
    static = md(change({**PELVIS, **LEGS}) if change else {**PELVIS, **LEGS}, name="static.c3d")
    mmap, _ = resolve_marker_map(load_marker_map(write_map(tmp_path, LOWER_MAP)), static, static)
    with pytest.raises(UserError) as e:
        build_subject_model(mmap, static, 70.0, height_m=1.75, ground_y=0.0 if change else -0.25)
    assert e.value.where == "static.c3d" and e.value.what.startswith(f"landmark {landmark}:")
    assert words in e.value.what


def test_shipped_maps_load_and_parse_errors(tmp_path):
    assert {"opensim-gait", "plug-in-gait", "isb-fullbody", "opensim-c3d", "rajagopal"} <= set(shipped_maps())
    for name in shipped_maps():
        m = load_marker_map(name)
        assert {"r_hip", "l_hip"} <= set(m.landmarks)
    with pytest.raises(UserError, match="unknown method 'harington'.*harrington"):
        load_marker_map(write_map(tmp_path, """
        [landmarks.r_hip]
        static = {method = "harington", side = "r", asis = ["A", "B"], sacral = ["C"]}
        clusters = [["A", "B", "C"]]
        """))
    with pytest.raises(UserError, match=r"r_hip\[2\].static.*psis"):
        load_marker_map(write_map(tmp_path, """
        [[landmarks.r_hip]]
        static = {mid = ["RHJC"]}
        clusters = [["RHJC"]]
        [[landmarks.r_hip]]
        static = {method = "harrington", side = "r", asis = ["A", "B"], psis = ["C"]}
        clusters = [["A", "B", "C"]]
        """))


# a standing 1.75 m subject facing +x: (x, y, |z|) of each marker, mirrored to the left side
PIG_SIDE = {"ASI": (0.10, 1.00, 0.12), "PSI": (-0.06, 1.02, 0.05), "THI": (0.02, 0.75, 0.15),
            "KNE": (0.05, 0.52, 0.14), "TIB": (0.05, 0.30, 0.13), "ANK": (0.03, 0.08, 0.11),
            "HEE": (-0.03, 0.04, 0.09), "TOE": (0.17, 0.03, 0.09), "SHO": (0.0, 1.45, 0.19),
            "ELB": (-0.02, 1.15, 0.22), "WRA": (0.0, 0.88, 0.21), "WRB": (-0.04, 0.88, 0.19),
            "FHD": (0.08, 1.65, 0.07), "BHD": (-0.10, 1.66, 0.07)}
PIG_MID = {"C7": (-0.08, 1.47, 0.0), "T10": (-0.12, 1.25, 0.0), "CLAV": (0.07, 1.43, 0.0),
           "STRN": (0.10, 1.30, 0.0)}
ISB_NAMES = {"ASI": "IAS", "PSI": "IPS", "KNE": "FLE", "ANK": "FAL", "HEE": "FCC", "SHO": "SAJ",
             "ELB": "HLE", "WRA": "RSP", "WRB": "UHE", "FHD": "HDF", "BHD": "HDB"}


def pig_markers(lower_only=False):
    out = {}
    for k, (x, y, z) in PIG_SIDE.items():
        if lower_only and k in ("SHO", "ELB", "WRA", "WRB", "FHD", "BHD"):
            continue
        out["R" + k], out["L" + k] = [x, y, z], [x, y, -z]
    if not lower_only:
        out.update({k: list(v) for k, v in PIG_MID.items()})
    return out


def isb_markers():
    out = {}
    for k, (x, y, z) in PIG_SIDE.items():
        if k in ISB_NAMES:
            out["R_" + ISB_NAMES[k]], out["L_" + ISB_NAMES[k]] = [x, y, z], [x, y, -z]
    for s, sgn in (("R", 1), ("L", -1)):  # metatarsal heads instead of PiG's TOE
        out[f"{s}_FM1"], out[f"{s}_FM5"] = [0.15, 0.03, sgn * 0.06], [0.13, 0.03, sgn * 0.12]
    out.update({"CV7": list(PIG_MID["C7"]), "SNJ": list(PIG_MID["CLAV"]), "SXS": list(PIG_MID["STRN"]),
                "TV8": list(PIG_MID["T10"])})
    return out


def isb_moissenet_markers():
    """Schreiber & Moissenet's ISB set: the jugular notch SJN, TV10, the acromion's extremity SAE
    (and its angle SAA), no head markers."""
    out = isb_markers()
    out["SJN"], out["TV10"] = out.pop("SNJ"), out.pop("TV8")
    for s in ("R", "L"):
        out[f"{s}_SAE"] = out.pop(f"{s}_SAJ")
        out[f"{s}_SAA"] = [out[f"{s}_SAE"][0] - 0.05, out[f"{s}_SAE"][1] - 0.01, out[f"{s}_SAE"][2]]
        for k in ("HDF", "HDB"):
            del out[f"{s}_{k}"]
    return out


def helen_hayes_markers():
    """Plug-in Gait's ancestor (Vicon Clinical Manager): one sacral marker VSAC, shank wands."""
    out = {k: v for k, v in pig_markers(lower_only=True).items() if k[1:] not in ("PSI", "TIB")}
    out.update({"VSAC": [-0.07, 1.03, 0.0], "RSHA": [0.05, 0.30, 0.13], "LSHA": [0.05, 0.30, -0.13]})
    return out


def opensim_c3d_markers():
    """OpenSim's C3D test walks: condyles, malleoli, CAL, MT1/MT2 (first and fifth metatarsal heads)."""
    names = {"ASI": "ASI", "PSI": "PSI", "KNE": "LFC", "ANK": "LMAL", "HEE": "CAL"}
    out = {}
    for k, (x, y, z) in PIG_SIDE.items():
        if k in names:
            out["R" + names[k]], out["L" + names[k]] = [x, y, z], [x, y, -z]
    for s, sgn in (("R", 1), ("L", -1)):
        out[f"{s}MFC"], out[f"{s}MMAL"] = [0.05, 0.52, sgn * 0.04], [0.03, 0.08, sgn * 0.03]
        out[f"{s}MT1"], out[f"{s}MT2"] = [0.15, 0.03, sgn * 0.06], [0.13, 0.03, sgn * 0.12]
    out.update({k: list(v) for k, v in PIG_MID.items()})
    return out


def rajagopal_markers():
    """Rajagopal et al. 2016's full-body data: R.ASIS … S2, thigh clusters, lateral knee and ankle,
    R.MT5 and R.Toe (the shoe's tip), clavicles and acromia, no head markers."""
    names = {"ASI": "ASIS", "PSI": "PSIS", "KNE": "Knee", "ANK": "Ankle", "HEE": "Heel", "SHO": "Shoulder",
             "ELB": "Elbow", "WRA": "Wrist"}
    out = {}
    for k, (x, y, z) in PIG_SIDE.items():
        if k in names:
            out["R." + names[k]], out["L." + names[k]] = [x, y, z], [x, y, -z]
    for s, sgn in (("R", 1), ("L", -1)):
        out[f"{s}.MT5"], out[f"{s}.Toe"] = [0.13, 0.03, sgn * 0.12], [0.22, 0.05, sgn * 0.08]
        out[f"{s}.Clavicle"] = [0.05, 1.44, sgn * 0.03]
        for i, h in enumerate((0.80, 0.72, 0.64)):
            out[f"{s}.TH{i + 1}"] = [0.03 + 0.02 * i, h, sgn * (0.15 - 0.01 * i)]
    out["S2"] = [-0.08, 1.02, 0.0]
    return out


@pytest.mark.parametrize("case", ["pig_full", "pig_lower", "cgm_virtual", "isb", "isb_moissenet", "helen_hayes",
                                  "opensim_c3d", "rajagopal"])
def test_shipped_maps_resolve_on_their_marker_sets(case):
    names = {"pig_full": pig_markers(), "pig_lower": pig_markers(lower_only=True), "isb": isb_markers(),
             "isb_moissenet": isb_moissenet_markers(),
             "helen_hayes": helen_hayes_markers(), "opensim_c3d": opensim_c3d_markers(),
             "rajagopal": rajagopal_markers(),
             "cgm_virtual": {**pig_markers(lower_only=True), "RKJC": [0.05, 0.52, 0.09], "LKJC": [0.05, 0.52, -0.09],
                             "RAJC": [0.03, 0.08, 0.08], "LAJC": [0.03, 0.08, -0.08]}}[case]
    data = md(names, name="walk.c3d")
    name = {"isb": "isb-fullbody", "isb_moissenet": "isb-fullbody", "opensim_c3d": "opensim-c3d",
            "rajagopal": "rajagopal"}.get(case, "plug-in-gait")
    mmap, notes = resolve_marker_map(load_marker_map(name), data, data)
    full = case in ("pig_full", "isb", "isb_moissenet", "rajagopal")
    headless = case in ("rajagopal", "isb_moissenet")
    assert len(mmap.landmarks) == (17 if headless else 18 if full else 11) and missing_segments(mmap) == (
        ["head"] if headless else [] if full else ["head", "r_upper_arm", "r_forearm", "l_upper_arm", "l_forearm"])
    if case == "isb_moissenet":
        assert mmap.landmarks["neck"].static["mid"] == ["CV7", "SJN"]
        assert mmap.landmarks["r_shoulder"].static["mid"] == ["R_SAE"]
    assert mmap.landmarks["r_hip"].static["method"] == "harrington"
    assert mmap.landmarks["r_hip"].static.get("sacral") == (["VSAC"] if case == "helen_hayes" else None)
    assert mmap.landmarks["neck"].static.get("method", "mid") == ("mid" if full or case == "opensim_c3d" else "above_hips")
    assert mmap.landmarks["r_knee"].static["mid"] == (["RKJC"] if case == "cgm_virtual" else
                                                      ["R_FLE"] if case.startswith("isb") else
                                                      ["R.Knee"] if case == "rajagopal" else
                                                      ["RLFC", "RMFC"] if case == "opensim_c3d" else ["RKNE"])
    model, geom = build_subject_model(mmap, data, 70.0, height_m=1.75)
    assert 0.40 < geom.thigh < 0.50 and 0.40 < geom.shank < 0.48
    assert 0.15 < geom.toe[0] - geom.heel[0] < 0.21   # heel to the metatarsal heads (the rigid foot ends there)
    assert 0.40 < geom.neck[1] < 0.55


@pytest.mark.parametrize("case,expected", [("pig_full", "plug-in-gait"), ("pig_lower", "plug-in-gait"),
                                           ("isb", "isb-fullbody"), ("opensim", "opensim-gait"),
                                           ("opensim_c3d", "opensim-c3d"), ("helen_hayes", "plug-in-gait"),
                                           ("rajagopal", "rajagopal")])
def test_auto_map_picks_the_shipped_map_of_the_marker_set(case, expected):
    if case == "opensim":
        from gaitfd.io.trc import read_trc
        from gaitfd.io.trial import default_trial_path
        data = read_trc(default_trial_path().parent / "subject01_static.trc")
    else:
        data = md({"pig_full": pig_markers(), "pig_lower": pig_markers(lower_only=True), "isb": isb_markers(),
                   "opensim_c3d": opensim_c3d_markers(), "helen_hayes": helen_hayes_markers(),
                   "rajagopal": rajagopal_markers()}[case], name="walk.c3d")
    mmap, note = choose_marker_map(data, data)
    assert mmap.name == expected and f"marker map: {expected}" in note


def test_auto_map_without_a_fitting_map_names_the_nearest():
    names = pig_markers(lower_only=True)
    del names["LASI"]
    data = md(names, name="walk.c3d")
    with pytest.raises(UserError) as e:
        choose_marker_map(data, data)
    assert e.value.where == "walk.c3d" and "nearest: plug-in-gait cannot place" in e.value.what
    assert "LASI" in e.value.what and "markers.map" in e.value.hint


def test_marker_labels_in_another_case_take_the_maps_spelling():
    """`rasi`/`Lasi` for RASI/LASI: renamed where the exact name is absent and one label matches."""
    names = pig_markers(lower_only=True)
    names["rasi"], names["Lasi"] = names.pop("RASI"), names.pop("LASI")
    data = md(names, name="walk.c3d")
    mmap, _ = choose_marker_map(data, data)
    assert mmap.name == "plug-in-gait"
    from gaitfd.model.markers import match_marker_case
    fixed = match_marker_case(mmap, data)
    assert "RASI" in fixed.names and "LASI" in fixed.names and "rasi" not in fixed.names
    np.testing.assert_array_equal(fixed.marker("RASI"), data.marker("rasi"))
    both = md({**names, "RASI": names["rasi"]}, name="walk.c3d")   # the exact name wins; rasi stays
    assert match_marker_case(mmap, both).names.count("RASI") == 1


def test_marker_labels_with_other_separators_take_the_maps_spelling():
    """ISB names written R.IAS / LIAS / l fcc (CAST and IOR files) for the map's R_IAS, L_IAS,
    L_FCC, and the Rajagopal set's R_ASIS / LASIS for R.ASIS / L.ASIS: the maps still fit."""
    names = {(k.replace("R_", "R.", 1) if k.startswith("R_") else k.replace("L_", "L", 1)): v
             for k, v in isb_markers().items()}
    names["l fcc"] = names.pop("LFCC")
    data = md(names, name="walk.c3d")
    mmap, _ = choose_marker_map(data, data)
    assert mmap.name == "isb-fullbody"
    from gaitfd.model.markers import match_marker_case
    fixed = match_marker_case(mmap, data)
    assert {"R_IAS", "L_IAS", "L_FCC"} <= set(fixed.names) and "l fcc" not in fixed.names
    raj = {(k.replace(".", "_") if k.startswith("R.") else k.replace(".", "")): v for k, v in rajagopal_markers().items()}
    data = md(raj, name="walk.c3d")
    assert choose_marker_map(data, data)[0].name == "rajagopal"


def davis_markers(heel=True, centres=True):
    """The Davis protocol as BTS systems label it: lower-case names with spaces, thigh and shank
    wands, the fifth metatarsal head, the heel in the static trial only, C7 and the acromia, and
    the joint centres the lab's software writes."""
    out = {"sacrum": [-0.08, 1.03, 0.0], "c7": list(PIG_MID["C7"])}
    for s, sgn in (("r", 1), ("l", -1)):
        pts = {"asis": (0.10, 1.00, 0.12), "thigh": (0.02, 0.75, 0.15), "bar 1": (0.02, 0.75, 0.20),
               "knee 1": (0.05, 0.52, 0.14), "bar 2": (0.05, 0.30, 0.18), "mall": (0.03, 0.08, 0.11),
               "met": (0.13, 0.03, 0.12), "should": (0.0, 1.45, 0.19)}
        if heel:
            pts["heel"] = (-0.03, 0.04, 0.09)
        if centres:
            pts.update({"hip": (0.05, 0.92, 0.085), "knee": (0.05, 0.52, 0.09), "ankle": (0.03, 0.08, 0.08)})
        out.update({f"{s} {k}": [x, y, sgn * z] for k, (x, y, z) in pts.items()})
    return out


@pytest.mark.parametrize("centres", [True, False])
def test_davis_map_builds_from_a_static_with_heels_and_a_walk_without(centres):
    """With the lab's joint centres the walk needs no heel marker; without them it does."""
    static = md(davis_markers(centres=centres), name="static.c3d")
    walk = md(davis_markers(heel=not centres, centres=centres), name="walk.c3d")
    mmap, note = choose_marker_map(static, walk)
    assert mmap.name == "davis" and "marker map: davis" in note
    mmap, _ = resolve_marker_map(mmap, static, walk)
    assert mmap.landmarks["r_hip"].static == ({"mid": ["r hip"]} if centres else
                                              {"method": "harrington", "side": "r", "asis": ["r asis", "l asis"],
                                               "sacral": ["sacrum"]})
    assert mmap.landmarks["r_knee"].static["mid"] == (["r knee"] if centres else ["r knee 1"])
    assert mmap.landmarks["l_heel"].clusters == ((("l mall", "l met", "l ankle"),) if centres else (("l heel",),))
    assert missing_segments(mmap) == ["head", "r_upper_arm", "r_forearm", "l_upper_arm", "l_forearm"]
    model, geom = build_subject_model(mmap, static, 70.0, height_m=1.75)
    assert 0.38 < geom.thigh < 0.50 and 0.40 < geom.shank < 0.48
    # the fifth metatarsal head moved 3 cm on along the heel → "r met" line
    assert geom.toe[0] - geom.heel[0] == pytest.approx(0.16 + 0.03 * 0.16 / np.hypot(0.16, 0.03), abs=1e-3)
    assert 0.40 < geom.neck[1] < 0.55


def test_davis_heel_rides_on_the_foot_markers_through_the_walk():
    """No heel marker in the walk: the static heel follows the malleolus, fifth metatarsal head and
    ankle centre as the foot plantarflexes about the ankle's flexion axis."""
    static = md(davis_markers(), name="static.c3d")
    base = davis_markers(heel=False)
    ankle = np.array(base["r ankle"])
    frames = []
    for a in np.linspace(0.0, 0.5, 6):          # rad, about the ankle's medio-lateral axis
        R = np.array([[np.cos(a), np.sin(a), 0], [-np.sin(a), np.cos(a), 0], [0, 0, 1]])
        f = dict(base)
        for k in ("r mall", "r met"):
            f[k] = list(ankle + R @ (np.array(base[k]) - ankle))
        frames.append(f)
    walk = md({k: np.array([f[k] for f in frames]) for k in base}, name="walk.c3d")
    mmap, _ = resolve_marker_map(load_marker_map("davis"), static, walk)
    lm = motion_landmarks(mmap, static, walk)
    heel0 = np.array(davis_markers()["r heel"])
    for i, a in enumerate(np.linspace(0.0, 0.5, 6)):
        R = np.array([[np.cos(a), np.sin(a), 0], [-np.sin(a), np.cos(a), 0], [0, 0, 1]])
        np.testing.assert_allclose(lm["r_heel"][i], ankle + R @ (heel0 - ankle), atol=1e-9)


def test_the_pelvis_above_the_feet_is_judged_frame_by_frame():
    """An 8 m walk (a C3D, y up as its reader turns it) whose pelvis markers are seen in its first half and its foot
    markers in its second (one-sided camera views, as Codamotion's): medians per marker group
    differ by 4 m along the walk; the frames that see both say the pelvis is 0.9 m above."""
    from gaitfd.model.marker_checks import upright

    n = 200
    x = np.linspace(0.0, 8.0, n)[:, None]
    walk = {m: np.column_stack([x[:, 0] + dx, np.full(n, dz), np.full(n, h)])
            for m, dx, dz, h in (("RASI", 0.05, 0.9, 0.12), ("LASI", 0.05, 0.9, -0.12), ("RPSI", -0.1, 0.9, 0.05),
                                 ("LPSI", -0.1, 0.9, -0.05), ("RHEE", -0.1, 0.05, 0.1), ("LHEE", -0.1, 0.05, -0.1),
                                 ("RTOE", 0.12, 0.03, 0.1), ("LTOE", 0.12, 0.03, -0.1))}
    data = md(walk, name="walk.c3d")
    xyz = data.xyz.copy()
    pelvis = [data.index(m) for m in ("RASI", "LASI", "RPSI", "LPSI")]
    feet = [data.index(m) for m in ("RHEE", "LHEE", "RTOE", "LTOE")]
    xyz[120:, pelvis] = np.nan                  # the pelvis seen in frames 0–119 only
    xyz[:80, feet] = np.nan                     # the feet in frames 80–199 only
    data = MarkerData(data.time, data.names, xyz, data.rate_hz, data.source)
    plain = md({**PELVIS, **LEGS})
    mmap, _ = resolve_marker_map(load_marker_map("plug-in-gait"), plain, plain)
    out, note = upright(mmap, data)
    assert out is data and note is None
    xyz[:, feet, 1] += 2.0                      # feet 2 m above the pelvis in the frames that see both
    with pytest.raises(UserError, match="1.1. m above the feet along -y"):
        upright(mmap, MarkerData(data.time, data.names, xyz, data.rate_hz, data.source))


EXTRA_MAPS = sorted((Path(__file__).resolve().parents[2] / "benchmarks" / "extra" / "maps").glob("*.toml"))


@pytest.mark.parametrize("path", EXTRA_MAPS, ids=[p.stem for p in EXTRA_MAPS])
def test_the_benchmark_maps_written_from_the_readme_load(path):
    mmap = load_marker_map(path)
    assert {"r_hip", "l_hip", "r_knee", "l_knee", "r_ankle", "l_ankle", "r_heel", "l_heel", "r_toe", "l_toe",
            "neck"} <= set(mmap.landmarks)


def test_a_plug_in_gait_set_without_heel_markers_gets_its_heels_behind_the_ankles():
    names = {k: v for k, v in pig_markers(lower_only=True).items() if k not in ("RHEE", "LHEE")}
    static = md(names, name="static.c3d")
    mmap, _ = resolve_marker_map(load_marker_map("plug-in-gait"), static, static)
    assert mmap.landmarks["r_heel"].static["method"] == "behind_ankle"
    assert mmap.landmarks["r_toe"].clusters == (("RTOE",),)
    slm = static_landmarks(mmap, static)
    # 0.40 of the ankle → toe run behind the ankle marker, at the toe marker's height
    np.testing.assert_allclose(slm["r_heel"], [0.03 - 0.4 * 0.14, 0.03, 0.11 + 0.4 * 0.02], atol=1e-12)
    # through the walk it turns with the ankle → toe line in the sagittal plane (here 25° toe-down)
    a = np.radians(-25.0)
    R = np.array([[np.cos(a), -np.sin(a), 0], [np.sin(a), np.cos(a), 0], [0, 0, 1]])
    ank, toe = np.array(names["RANK"]), np.array(names["RTOE"])
    shift = np.array([0.8, 0.02, 0.0])
    walk = md({**names, "RANK": ank + shift, "RTOE": ank + shift + R @ (toe - ank)})
    mlm = motion_landmarks(mmap, static, walk, slm)
    np.testing.assert_allclose(mlm["r_heel"][0], ank + shift + R @ (slm["r_heel"] - ank), atol=1e-12)
    model, geom = build_subject_model(mmap, static, 70.0, height_m=1.75)
    assert 0.15 < geom.toe[0] - geom.heel[0] < 0.21


def test_behind_ankle_heels_are_checked(tmp_path):
    base = """
    [landmarks.r_heel]
    static = {method = "behind_ankle", ankle = ["RANK"], toe = ["RTOE"]%s}
    clusters = [%s]
    """
    for extra, clusters, words in ((", fraction = 2.0", '["RANK", "RTOE"]', "0.1–1.0"),
                                   ("", '["RTOE", "RANK"]', "carried by its ankle and toe"),
                                   (", toe_m = 1", '["RANK", "RTOE"]', "unknown key")):
        with pytest.raises(UserError, match=words):
            load_marker_map(write_map(tmp_path, base % (extra, clusters)))
