"""Functional hip centres: a synthetic pelvis and thigh rotating about a known centre (with marker
noise) must give that centre back; a walk that tells too little falls back to Harrington's."""

from __future__ import annotations

import textwrap
from pathlib import Path

import numpy as np
import pytest

from gaitfd.errors import UserError
from gaitfd.io.data import MarkerData
from gaitfd.model.hip_centre import functional_centre, harrington_hip, hip_landmark, pelvis_frame
from gaitfd.model.landmarks import static_landmarks
from gaitfd.model.markers import load_marker_map

# pelvis markers in the pelvis frame (x forward, y up, z right), m: PW 240 mm, PD 160 mm
ASIS_R, ASIS_L = np.array([0.0, 0.0, 0.12]), np.array([0.0, 0.0, -0.12])
PSIS_R, PSIS_L = np.array([-0.16, 0.0, 0.05]), np.array([-0.16, 0.0, -0.05])
# Harrington for these: (-48.3, -82.9, ±86.5) mm; the true centre is put 18 mm away from it
TRUE_R = np.array([-0.0633, -0.0729, 0.0865])
# thigh markers relative to the hip centre with the thigh hanging straight down, m
THIGH = np.array([[0.03, -0.12, 0.04], [0.06, -0.25, 0.03], [-0.04, -0.22, 0.05], [0.01, -0.40, 0.05]])


def rot(axis: int, a: np.ndarray) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    R = np.zeros((len(a), 3, 3))
    i, j = [(1, 2), (2, 0), (0, 1)][axis]
    R[:, axis, axis] = 1.0
    R[:, i, i], R[:, i, j], R[:, j, i], R[:, j, j] = c, -s, s, c
    return R


def walk(flexion_amp_deg: float, noise_m: float, n: int = 240, seed: int = 0):
    """Lab trajectories (n, 3) m of a pelvis walking along +x (tilting and rotating a little) and a
    right thigh flexing about TRUE_R by ± flexion_amp_deg (with some ab-/adduction and rotation)."""
    rng = np.random.default_rng(seed)
    t = np.arange(n) / 100.0
    ph = 2 * np.pi * t
    Rp = rot(2, np.deg2rad(8 + 3 * np.sin(2 * ph))) @ rot(1, np.deg2rad(4 * np.sin(ph)))
    op = np.column_stack([1.2 * t, 0.95 + 0.02 * np.sin(2 * ph), 0.01 * np.sin(ph)])
    Rt = rot(2, np.deg2rad(10 + flexion_amp_deg * np.sin(ph))) @ rot(0, np.deg2rad(3 * np.cos(ph)))
    Rt = Rt @ rot(1, np.deg2rad(5 * np.sin(ph)))

    def lab(p_local):  # pelvis-frame points (n, 3) → lab, plus noise
        return op + np.einsum("nij,nj->ni", Rp, p_local) + rng.normal(0, noise_m, (n, 3))

    pts = {k: lab(np.broadcast_to(v, (n, 3))) for k, v in
           (("RASI", ASIS_R), ("LASI", ASIS_L), ("RPSI", PSIS_R), ("LPSI", PSIS_L))}
    for k, m in enumerate(THIGH):
        pts[f"RTH{k}"] = lab(TRUE_R + np.einsum("nij,j->ni", Rt, m))
    return MarkerData(t, tuple(pts), np.stack(list(pts.values()), axis=1), 100.0, Path("walk.trc"))


def local(md: MarkerData, names) -> np.ndarray:
    o = 0.5 * (md.marker("RASI") + md.marker("LASI"))
    back = 0.5 * (md.marker("RPSI") + md.marker("LPSI"))
    out = []
    for f in range(len(md.time)):
        o_, ex, ey, ez = pelvis_frame(md.marker("RASI")[f], md.marker("LASI")[f], back[f])
        out.append([np.array([ex, ey, ez]) @ (md.marker(m)[f] - o[f]) for m in names])
    return np.array(out)


def test_harrington_of_the_synthetic_pelvis_is_18_mm_from_the_true_centre():
    h = harrington_hip(ASIS_R, ASIS_L, 0.5 * (PSIS_R + PSIS_L), "r")
    np.testing.assert_allclose(h, [-0.0483, -0.0829, 0.0865], atol=1e-9)
    assert np.linalg.norm(h - TRUE_R) == pytest.approx(0.0180, abs=2e-4)


@pytest.mark.parametrize("markers, tol_m", [((0, 1, 2, 3), 0.003), ((0, 1, 2), 0.004), ((1, 3), 0.004)])
def test_centre_of_a_flexing_thigh_is_recovered_with_noise(markers, tol_m):
    md = walk(flexion_amp_deg=20.0, noise_m=0.001)
    P = local(md, [f"RTH{k}" for k in markers])
    c, res, rom = functional_centre(P, TRUE_R[2])
    assert np.linalg.norm(c[:2] - TRUE_R[:2]) < tol_m, c
    assert c[2] == TRUE_R[2]
    assert res < 0.004 and 35.0 < rom < 42.0   # 5–95 % of a ±20° sine: 2 · 20 · sin(72°) = 38°


def test_a_map_with_the_functional_method_places_the_hip_from_the_walk(tmp_path):
    motion = walk(flexion_amp_deg=20.0, noise_m=0.001)
    static = MarkerData(motion.time[:5], motion.names, motion.xyz[:5], 100.0, Path("static.trc"))
    p = tmp_path / "map.toml"
    p.write_text(textwrap.dedent("""
        [landmarks.r_hip]
        static = {method = "functional", side = "r", asis = ["RASI", "LASI"], psis = ["RPSI", "LPSI"], thigh = ["RTH0", "RTH1", "RTH2", "RTH3"]}
        clusters = [["RASI", "LASI", "RPSI", "LPSI"]]
    """))
    mmap = load_marker_map(p)
    notes: list[str] = []
    lm = static_landmarks(mmap, static, motion=motion, notes=notes)
    # the static pose's hip, back in the pelvis frame of the static pose
    back = 0.5 * (np.mean(static.marker("RPSI"), 0) + np.mean(static.marker("LPSI"), 0))
    o, ex, ey, ez = pelvis_frame(np.mean(static.marker("RASI"), 0), np.mean(static.marker("LASI"), 0), back)
    got = np.array([ex, ey, ez]) @ (lm["r_hip"] - o)
    assert np.linalg.norm(got[:2] - TRUE_R[:2]) < 0.004, got
    assert len(notes) == 1 and notes[0].startswith("r_hip functional centre used (flexion range")
    # without the walk (e.g. scaling alone), Harrington's centre with a note
    notes.clear()
    lm = static_landmarks(mmap, static, notes=notes)
    h = hip_landmark({"method": "harrington", "side": "r", "asis": ["RASI", "LASI"], "psis": ["RPSI", "LPSI"]},
                     lambda names: np.mean([np.mean(static.marker(m), 0) for m in names], axis=0))[0]
    np.testing.assert_allclose(lm["r_hip"], h, atol=1e-12)
    assert "Harrington's used" in notes[0]


def test_small_flexion_range_falls_back_to_harrington():
    motion = walk(flexion_amp_deg=5.0, noise_m=0.001)
    st = {"method": "functional", "side": "r", "asis": ["RASI", "LASI"], "psis": ["RPSI", "LPSI"],
          "thigh": ["RTH0", "RTH1", "RTH2"]}
    mean = lambda names: np.mean([np.mean(motion.marker(m)[:5], 0) for m in names], axis=0)  # noqa: E731
    got, note = hip_landmark(st, mean, motion)
    harrington = hip_landmark({**st, "method": "harrington"}, mean)[0]
    np.testing.assert_allclose(got, harrington, atol=1e-12)
    assert "flexion range too small" in note and "Harrington's used" in note
    # the same small range is accepted when the map allows it, and is then the true centre
    got, note = hip_landmark({**st, "min_flexion_deg": 5.0}, mean, motion)
    assert "used (" in note and np.linalg.norm(got - harrington) > 0.01


def test_soft_tissue_artefact_rejected_as_too_far_from_the_regression():
    motion = walk(flexion_amp_deg=20.0, noise_m=0.001)
    # the thigh markers slide 4 cm forward with flexion (skin over the quadriceps): the fitted
    # centre moves far from where any regression puts it
    xyz = motion.xyz.copy()
    flex = np.sin(2 * np.pi * motion.time)
    for k in range(4):
        xyz[:, motion.names.index(f"RTH{k}"), 0] += 0.04 * flex
    bad = MarkerData(motion.time, motion.names, xyz, 100.0, motion.source)
    st = {"method": "functional", "side": "r", "asis": ["RASI", "LASI"], "psis": ["RPSI", "LPSI"],
          "thigh": ["RTH0", "RTH1", "RTH2", "RTH3"]}
    mean = lambda names: np.mean([np.mean(bad.marker(m)[:5], 0) for m in names], axis=0)  # noqa: E731
    got, note = hip_landmark(st, mean, bad)
    assert "rejected" in note and "Harrington's used" in note
    np.testing.assert_allclose(got, hip_landmark({**st, "method": "harrington"}, mean)[0], atol=1e-12)


def test_functional_tables_are_checked(tmp_path):
    p = tmp_path / "map.toml"
    p.write_text('[landmarks.r_hip]\nstatic = {method = "functional", side = "r", asis = ["A", "B"], '
                 'sacral = ["S"]}\nclusters = [["A", "B", "S"]]\n')
    with pytest.raises(UserError, match="thigh"):
        load_marker_map(p)
    p.write_text('[landmarks.r_hip]\nstatic = {method = "functional", side = "r", asis = ["A", "B"], '
                 'sacral = ["S"], thigh = ["T"], min_flexion_deg = 1}\nclusters = [["A", "B", "S"]]\n')
    with pytest.raises(UserError, match="min_flexion_deg"):
        load_marker_map(p)


@pytest.mark.parametrize("dz_m", [-0.015, 0.015])
def test_a_wrong_lateral_coordinate_moves_the_sagittal_centre_little(dz_m):
    # the medio-lateral coordinate comes from the regression, which may be 1–2 cm off
    P = local(walk(flexion_amp_deg=20.0, noise_m=0.001), ["RTH0", "RTH1", "RTH2", "RTH3"])
    c, _, _ = functional_centre(P, TRUE_R[2] + dz_m)
    assert np.linalg.norm(c[:2] - TRUE_R[:2]) < 0.005, c


def test_shipped_walk_thigh_artefact_puts_the_functional_centre_in_front_and_is_caught():
    # the shipped subject's walk (real markers): the thigh clusters' centre of rotation lies 2.5 and
    # 4 cm in front of Harrington's (soft-tissue artefact; OpenSim's model puts it 3.8 cm behind);
    # the default checks keep the right (within 3 cm) and reject the left
    from gaitfd.io.trc import read_trc
    from gaitfd.io.trial import default_trial_path
    d = default_trial_path().parent
    walk_md, static = read_trc(d / "subject01_walk.trc"), read_trc(d / "subject01_static.trc")
    mean = lambda names: np.mean([np.nanmean(static.marker(m), 0) for m in names], axis=0)  # noqa: E731
    ra, la, back = mean(["R.ASIS"]), mean(["L.ASIS"]), mean(["V.Sacral"])
    o, ex, ey, ez = pelvis_frame(ra, la, back)
    to_pelvis = lambda p: np.array([ex, ey, ez]) @ (p - o)  # noqa: E731
    shift = {}
    for s, S in (("r", "R"), ("l", "L")):
        st = {"method": "functional", "side": s, "asis": ["R.ASIS", "L.ASIS"], "sacral": ["V.Sacral"],
              "thigh": [f"{S}.Thigh.Upper", f"{S}.Thigh.Front", f"{S}.Thigh.Rear"]}
        h = to_pelvis(harrington_hip(ra, la, back, s))
        got, note = hip_landmark({**st, "max_shift_m": 0.2}, mean, walk_md)
        shift[s] = to_pelvis(got) - h
        assert "used (flexion range" in note
        _, note = hip_landmark(st, mean, walk_md)
        assert ("rejected" in note) == (s == "l"), note
    assert 0.020 < shift["r"][0] < 0.030 and 0.035 < shift["l"][0] < 0.045, shift
