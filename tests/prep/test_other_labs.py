"""Trials from other labs: walking direction, plates to feet, the automatic window, the static pose
from the walk (synthetic data with known answers)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from gaitfd.errors import UserError
from gaitfd.io.data import FootWrench, ForceData, MarkerData, turned_markers
from gaitfd.prep.heading import find_heading
from gaitfd.prep.plates import assign_plates
from gaitfd.prep.static_pose import facing_forward, foot_flat_frame
from gaitfd.prep.window import choose_window, foot_down

RATE = 100.0


def _pelvis_walk(angle_deg: float, speed: float = 1.2, n: int = 200, lateral_sway: float = 0.0):
    """Markers RASI/LASI/RHEE/RTOE of a subject walking at ``angle_deg`` from +x (towards −z)."""
    t = np.arange(n) / RATE
    a = np.radians(angle_deg)
    fwd = np.array([np.cos(a), 0.0, -np.sin(a)])
    right = np.cross(fwd, [0.0, 1.0, 0.0])
    centre = np.outer(speed * t, fwd) + [0.3, 0.95, -0.2]
    yaw = np.radians(8.0) * np.sin(2 * np.pi * t)  # the pelvis turns with each step
    names = ("RASI", "LASI", "RHEE", "RTOE")
    xyz = np.empty((n, 4, 3))
    for i in range(n):
        c, s = np.cos(yaw[i]), np.sin(yaw[i])
        r = c * right + s * fwd
        xyz[i, 0] = centre[i] + 0.12 * r
        xyz[i, 1] = centre[i] - 0.12 * r
        xyz[i, 2] = centre[i] + 0.1 * right - 0.05 * fwd + [0, -0.9, 0]
        xyz[i, 3] = centre[i] + 0.1 * right + 0.15 * fwd + [0, -0.9, 0]
    return MarkerData(time=t, names=names, xyz=xyz, rate_hz=RATE)


@pytest.mark.parametrize("angle", [0.0, 90.0, -90.0, 180.0, 33.0])
def test_any_horizontal_walking_direction_becomes_plus_x(angle):
    md = _pelvis_walk(angle)
    h = find_heading(md, ["RASI"], ["LASI"], feet=[("RHEE", "RTOE")])
    assert h.source == "travel"
    assert (h.angle_deg - angle + 180) % 360 - 180 == pytest.approx(0.0, abs=1e-6)
    out = turned_markers(md, h.R)
    pelvis = out.xyz[:, :2].mean(axis=1)
    travel = pelvis[-1] - pelvis[0]
    assert travel[0] > 2.0 and abs(travel[2]) < 1e-9 and abs(travel[1]) < 1e-9  # along +x, level
    assert np.all(out.marker("RASI")[:, 2] > out.marker("LASI")[:, 2])  # right side at +z


def test_static_pose_gets_its_own_heading_from_the_pelvis():
    """A static pose facing 90° from the walk: no travel, the pelvis (snapped to the lab axis)."""
    md = _pelvis_walk(90.0, speed=0.0)
    h = find_heading(md, ["RASI"], ["LASI"], feet=[("RHEE", "RTOE")])
    assert h.source.startswith("pelvis") and h.angle_deg == pytest.approx(90.0, abs=1e-9)
    out = turned_markers(md, h.R)
    foot = out.marker("RTOE") - out.marker("RHEE")
    assert np.all(foot[:, 0] > 0.19) and np.allclose(foot[:, 2], 0.0, atol=1e-12)  # toe ahead of heel


def test_virtual_hip_centres_of_the_static_only_side_the_walks_pelvis_markers():
    """Vicon Nexus writes RHJC / LHJC into its static trial, not into the walks: the walk's
    heading then comes from the hip clusters' markers, sided by the static's hip centres."""
    from gaitfd.model.markers import load_marker_map, resolve_marker_map
    from gaitfd.model.map_roles import pelvis_sides

    PELVIS = {"RASI": [0.10, 1.00, 0.12], "LASI": [0.10, 1.00, -0.12],
              "RPSI": [-0.06, 1.02, 0.05], "LPSI": [-0.06, 1.02, -0.05]}
    LEGS = {f"{s}{k}": np.array(v) * [1, 1, sgn] for s, sgn in (("R", 1), ("L", -1)) for k, v in
            (("KNE", [0.05, 0.52, 0.14]), ("ANK", [0.03, 0.08, 0.11]), ("HEE", [-0.03, 0.04, 0.09]),
             ("TOE", [0.17, 0.03, 0.09]))}
    points = {**PELVIS, **LEGS, "RHJC": [0.04, 0.92, 0.08], "LHJC": [0.04, 0.92, -0.08]}
    static = MarkerData(np.zeros(1), tuple(points), np.array([list(points.values())], float), RATE)
    walk = _pelvis_walk(90.0)
    legs = np.broadcast_to(np.array(list(LEGS.values())), (walk.time.size, len(LEGS), 3))
    xyz = np.concatenate([walk.xyz[:, :2] + [[0.0, 0.02, 0.0]], walk.xyz[:, :2], legs], axis=1)
    walk = MarkerData(walk.time, ("RPSI", "LPSI", "RASI", "LASI", *LEGS), xyz, RATE)
    mmap, _ = resolve_marker_map(load_marker_map("plug-in-gait"), static, walk)
    assert mmap.landmarks["r_hip"].static == {"mid": ["RHJC"]}
    assert pelvis_sides(mmap, static) == (["RHJC"], ["LHJC"])
    right, left = pelvis_sides(mmap, walk, static)
    assert (right, left) == (["RASI", "RPSI"], ["LASI", "LPSI"])
    assert find_heading(walk, right, left).angle_deg == pytest.approx(90.0, abs=1e-6)
    empty = np.full((walk.time.size, 2, 3), np.nan)       # the labels written, never captured
    walk = MarkerData(walk.time, (*walk.names, "RHJC", "LHJC"), np.concatenate([walk.xyz, empty], axis=1), RATE)
    assert pelvis_sides(mmap, walk, static) == (right, left)


def test_hip_cluster_markers_pair_across_the_pelvis():
    """Hamner & Delp's running set: a PSIS placed 3 cm off the hip centres' mid-plane and 4.4 cm
    off its partner's mirror image; an ASIS against an ASIS and a PSIS had turned the treadmill
    walk's heading by 18°. Only mirrored pairs side the heading."""
    from gaitfd.model.map_roles import _sided_by_hips

    points = {"RASI": [0.12, 1.00, 0.12], "LASI": [0.12, 1.00, -0.12], "RPSI": [-0.06, 1.02, 0.035],
              "LPSI": [-0.06, 1.02, -0.078], "RHJC": [0.04, 0.92, 0.08], "LHJC": [0.04, 0.92, -0.08]}
    static = MarkerData(np.zeros(1), tuple(points), np.array([list(points.values())], float), RATE)
    names = {"RASI", "LASI", "RPSI", "LPSI"}
    assert _sided_by_hips(static, [["RHJC"], ["LHJC"]], names) == (["RASI"], ["LASI"])
    points["RPSI"] = [-0.06, 1.02, 0.05]                       # now the mirror of LPSI within 3 cm
    static = MarkerData(np.zeros(1), tuple(points), np.array([list(points.values())], float), RATE)
    assert _sided_by_hips(static, [["RHJC"], ["LHJC"]], names) == (["RASI", "RPSI"], ["LASI", "LPSI"])
    # the walk, 60° from +x: the paired markers give its heading, the unpaired ones do not
    a = np.radians(60.0)
    R = np.array([[np.cos(a), 0, np.sin(a)], [0, 1, 0], [-np.sin(a), 0, np.cos(a)]])
    xyz = np.array([[points[m] for m in ("RASI", "LASI", "RPSI", "LPSI")]]) @ R.T
    walk = MarkerData(np.zeros(1), ("RASI", "LASI", "RPSI", "LPSI"), xyz, RATE)
    assert find_heading(walk, ["RASI", "RPSI"], ["LASI", "LPSI"], snap_deg=0).angle_deg == pytest.approx(60.0, abs=1.0)
    assert abs(find_heading(walk, ["RASI"], ["LASI", "LPSI"], snap_deg=0).angle_deg - 60.0) > 10.0


def test_swapped_sides_are_reported():
    md = _pelvis_walk(0.0, speed=0.0)
    with pytest.raises(UserError, match="point against the pelvis"):
        find_heading(md, ["LASI"], ["RASI"], feet=[("RHEE", "RTOE")])


def _plate(t, stance, peak, cop_x, cop_z):
    fy = np.where((t >= stance[0]) & (t <= stance[1]),
                  peak * np.sin(np.pi * np.clip((t - stance[0]) / (stance[1] - stance[0]), 0, 1)), 0.0)
    force = np.c_[np.zeros_like(t), fy, np.zeros_like(t)]
    point = np.c_[np.full_like(t, cop_x), np.zeros_like(t), np.full_like(t, cop_z)]
    point[fy < 10] = 346.0  # OpenSim-style garbage on an unloaded plate
    return FootWrench(force=force, point=point, torque=np.zeros_like(force))


def _corners(x0, x1, z0, z1):
    return np.array([[x0, 0, z0], [x1, 0, z0], [x1, 0, z1], [x0, 0, z1]], float)


def test_plate_contacts_go_to_the_nearest_foot_on_any_number_of_plates():
    ta = np.arange(0, 2.0, 0.001)
    tm = np.arange(0, 2.0, 0.01)
    # right foot stands at x = 0.3 (0.1–0.7 s) then x = 1.7 (1.2–1.8 s); left at x = 1.0 (0.6–1.3 s)
    def foot(z, stances):
        p = np.full((tm.size, 3), np.nan)
        x = np.interp(tm, [s for st in stances for s in st[:2]], [st[2] for st in stances for _ in range(2)])
        p[:, 0], p[:, 2] = x, z
        p[:, 1] = 0.05 + 0.1 * ~np.any([(tm >= a) & (tm <= b) for a, b, _ in stances], axis=0)
        return p
    r = foot(0.1, [(0.1, 0.7, 0.3), (1.2, 1.8, 1.7)])
    l = foot(-0.1, [(0.6, 1.3, 1.0)])
    plates = (_plate(ta, (0.1, 0.7), 800, 0.32, 0.1), _plate(ta, (0.6, 1.3), 780, 1.02, -0.1),
              _plate(ta, (1.2, 1.8), 790, 1.68, 0.1))
    corners = (_corners(0, 0.6, -0.25, 0.25), _corners(0.7, 1.3, -0.25, 0.25), _corners(1.4, 2.0, -0.25, 0.25))
    fd = ForceData(time=ta, plates=plates, plate_corners=corners, rate_hz=1000.0)
    pts = {"r": {"heel": r, "toe": r + [0.15, 0, 0]}, "l": {"heel": l, "toe": l + [0.15, 0, 0]}}
    out, contacts = assign_plates(fd, tm, pts)
    assert [(c.plate, c.foot) for c in contacts] == [(0, "r"), (1, "l"), (2, "r")]
    assert all(c.shared_from_s is None for c in contacts)
    np.testing.assert_allclose(out.feet["r"].force[:, 1], plates[0].force[:, 1] + plates[2].force[:, 1], atol=1e-9)
    np.testing.assert_allclose(out.feet["l"].force[:, 1], plates[1].force[:, 1], atol=1e-9)
    loaded = out.feet["l"].force[:, 1] > 20
    np.testing.assert_allclose(out.feet["l"].point[loaded, 0], 1.02)  # no garbage CoP where loaded


def test_a_plate_loaded_with_no_foot_over_it_is_left_out():
    ta = np.arange(0, 1.0, 0.001)
    tm = np.arange(0, 1.0, 0.01)
    r = np.c_[np.full(tm.size, 0.3), np.full(tm.size, 0.05), np.full(tm.size, 0.1)]
    l = np.c_[np.full(tm.size, -0.4), np.full(tm.size, 0.05), np.full(tm.size, -0.1)]
    # the right foot on plate 0; plate 1, 0.7–1.3 m ahead, drifts up to 150 N with no one on it
    plates = (_plate(ta, (0.05, 0.95), 800, 0.32, 0.1), _plate(ta, (0.3, 0.8), 150, 1.0, 0.0))
    corners = (_corners(0, 0.6, -0.25, 0.25), _corners(0.7, 1.3, -0.25, 0.25))
    fd = ForceData(time=ta, plates=plates, plate_corners=corners)
    out, contacts = assign_plates(fd, tm, {"r": {"heel": r, "toe": r}, "l": {"heel": l, "toe": l}})
    assert [(c.plate, c.foot) for c in contacts] == [(0, "r"), (1, "none")]
    assert contacts[1].distance_m == pytest.approx(0.7, abs=0.01)
    np.testing.assert_allclose(out.feet["r"].force[:, 1], plates[0].force[:, 1], atol=1e-9)
    assert not out.feet["l"].force.any()


def test_a_plate_under_both_feet_makes_the_forces_unknown_from_then():
    ta = np.arange(0, 1.0, 0.001)
    tm = np.arange(0, 1.0, 0.01)
    r = np.c_[np.full(tm.size, 0.3), np.full(tm.size, 0.05), np.full(tm.size, 0.1)]
    l = np.c_[np.where(tm < 0.5, -1.0, 0.45), np.where(tm < 0.5, 0.2, 0.05), np.full(tm.size, -0.1)]
    plate = _plate(ta, (0.05, 0.95), 800, 0.32, 0.1)
    fd = ForceData(time=ta, plates=(plate,), plate_corners=(_corners(0, 0.6, -0.25, 0.25),))
    out, contacts = assign_plates(fd, tm, {"r": {"heel": r, "toe": r}, "l": {"heel": l, "toe": l}})
    assert contacts[0].foot == "r" and contacts[0].shared_from_s == pytest.approx(0.5, abs=0.011)
    during = (ta > 0.52) & (ta < 0.95)  # to the contact's end
    assert np.isnan(out.feet["r"].force[during]).all() and np.isnan(out.feet["l"].force[during]).all()
    assert np.isfinite(out.feet["r"].force[ta < 0.48]).all()


def test_a_plate_two_feet_step_onto_in_turn_goes_to_the_first():
    # a child's short steps: the left lands at x = 0.25 (0.1 s), the right beside it at x = 0.5
    # (0.3 s, before the left leaves at 0.45); the CoP follows the load from one to the other
    ta = np.arange(0, 1.2, 0.001)
    tm = np.arange(0, 1.2, 0.01)
    l = np.c_[np.where(tm < 0.1, -0.3, 0.25), np.where((tm >= 0.1) & (tm <= 0.45), 0.05, 0.2), np.full(tm.size, -0.08)]
    r = np.c_[np.where(tm < 0.3, -0.5, 0.5), np.where((tm >= 0.3) & (tm <= 1.0), 0.05, 0.2), np.full(tm.size, 0.08)]
    fy = np.where((ta >= 0.1) & (ta <= 1.0), 600.0, 0.0)
    x = np.interp(ta, [0.1, 0.3, 0.45, 1.0], [0.25, 0.25, 0.5, 0.5])
    z = np.interp(ta, [0.1, 0.3, 0.45, 1.0], [-0.08, -0.08, 0.08, 0.08])
    plate = FootWrench(force=np.c_[np.zeros_like(ta), fy, np.zeros_like(ta)], point=np.c_[x, np.zeros_like(ta), z],
                       torque=np.zeros((ta.size, 3)))
    fd = ForceData(time=ta, plates=(plate,), plate_corners=(_corners(0, 0.6, -0.25, 0.25),))
    # over the whole contact the CoP sits nearer the right foot (mean x 0.43); it landed second
    out, contacts = assign_plates(fd, tm, {"r": {"heel": r, "toe": r}, "l": {"heel": l, "toe": l}})
    assert contacts[0].foot == "l" and contacts[0].shared_from_s == pytest.approx(0.3, abs=0.011)
    during = (ta > 0.32) & (ta < 1.0)  # to the contact's end
    assert np.isfinite(out.feet["l"].force[ta < 0.28]).all() and np.isnan(out.feet["l"].force[during]).all()


def _gait(t, hs, stance=0.62, period=1.1):
    """Kinematic contact masks from heel-strike lists per foot."""
    return {f: np.any([(t >= h) & (t <= h + stance) for h in hs[f]], axis=0) for f in hs}


def test_window_is_the_first_fully_measured_cycle_of_either_foot():
    t = np.arange(0, 3.0, 0.01)
    hs = {"r": [0.1, 1.2, 2.3], "l": [0.65, 1.75]}
    down = _gait(t, hs)
    # the plates measure the left stance 0.65–1.27, the right 1.2–1.82, the left 1.75–2.37
    loaded = {"r": (t >= 1.2) & (t <= 1.82), "l": ((t >= 0.65) & (t <= 1.27)) | ((t >= 1.75) & (t <= 2.37))}
    known = np.ones(t.size, bool)
    w = choose_window(t, down, loaded, known, {"r": (1.2,), "l": (0.65, 1.75)}, 0.0, 2.99)
    # the right cycle 0.1–1.2 has the right stance 0.1–0.72 unmeasured; the left 0.65–1.75 too
    # (its right stance 0.1–0.72 overlaps); right 1.2 → 2.3 is measured throughout
    assert (w.start_s, w.end_s) == pytest.approx((1.2, 2.3)) and "right" in w.reason and not w.warning


def test_window_does_not_start_while_the_trailing_foot_pushes_off_the_plates():
    t = np.arange(0, 3.0, 0.01)
    # the left foot's kinematic stance 0.54–1.07 is on no plate; the right lands on one at 1.09.
    # A kinematic contact ends up to 35 ms before the foot leaves the ground, so the left foot may
    # still push (unmeasured) then
    down = {"r": ((t >= 1.04) & (t <= 1.65)) | (t >= 2.05), "l": ((t >= 0.54) & (t <= 1.07)) | ((t >= 1.56) & (t <= 2.18))}
    loaded = {"r": (t >= 1.09) & (t <= 1.68), "l": (t >= 1.59) & (t <= 2.18)}
    hs = {"r": (1.09,), "l": (1.59,)}
    w = choose_window(t, down, loaded, np.ones(t.size, bool), hs, 0.0, 2.99)
    assert (w.start_s, w.end_s) == pytest.approx((1.59, 2.05)) and "no complete gait cycle" in w.warning
    # the same left stance on a plate (loaded to 1.10, past its kinematic end): the left cycle
    # 0.54–1.59 is measured, and so is the right one from 1.09
    loaded["l"] |= (t >= 0.57) & (t <= 1.10)
    w = choose_window(t, down, loaded, np.ones(t.size, bool), hs, 0.0, 2.99)
    assert (w.start_s, w.end_s) == pytest.approx((0.54, 1.59)) and not w.warning
    w = choose_window(t, down, loaded, np.ones(t.size, bool), hs, 0.6, 2.99)
    assert (w.start_s, w.end_s) == pytest.approx((1.09, 2.05)) and not w.warning


def test_a_kinematic_contact_ending_a_frame_after_its_plates_toe_off_is_measured():
    t = np.arange(0, 4.0, 1 / 60)
    # 60 Hz markers, two plates and one step (the Padova walks of MOtoNMS): the right foot on
    # plate 0 2.432-3.117 s with its kinematic contact to 3.133 s, a frame past the plate's
    # toe-off; the left on plate 1 from 3.017 s; the right lands again off the plates at 3.583 s
    down = {"r": ((t >= 2.417) & (t <= 3.134)) | (t >= 3.583), "l": (t <= 2.55) | ((t >= 2.983) & (t <= 3.734))}
    loaded = {"r": (t >= 2.432) & (t <= 3.117), "l": (t >= 3.033) & (t <= 3.717)}
    hs = {"r": (2.432,), "l": (3.017,)}
    w = choose_window(t, down, loaded, np.ones(t.size, bool), hs, 2.13, 3.9)
    assert (w.start_s, w.end_s) == pytest.approx((3.017, 3.583), abs=0.01)
    # the same right stance whose plate stops reading 50 ms before its kinematic end stepped off
    # the plate: its push-off is unmeasured, and only the left single stance is left
    loaded["r"] = (t >= 2.432) & (t <= 3.083)
    w = choose_window(t, down, loaded, np.ones(t.size, bool), hs, 2.13, 3.9)
    assert "not from heel strike to heel strike" in w.warning and w.start_s > 3.134


def test_a_heel_marker_down_early_does_not_unmeasure_its_plates_stance():
    t = np.arange(0, 3.0, 0.01)
    hs = {"r": [0.1, 1.2, 2.3], "l": [0.65, 1.75]}
    down = _gait(t, hs)
    # the left foot's kinematic contacts start 80 ms before its plate loads (0.73, 1.83)
    loaded = {"r": (t >= 1.2) & (t <= 1.82), "l": ((t >= 0.73) & (t <= 1.27)) | ((t >= 1.83) & (t <= 2.37))}
    w = choose_window(t, down, loaded, np.ones(t.size, bool), {"r": (1.2,), "l": (0.73, 1.83)}, 0.0, 2.99)
    assert (w.start_s, w.end_s) == pytest.approx((1.2, 2.3)) and not w.warning
    # a left stance whose plate loads only 150 ms in was partly off the plates: no complete cycle
    loaded["l"] = ((t >= 0.73) & (t <= 1.27)) | ((t >= 1.90) & (t <= 2.37))
    w = choose_window(t, down, loaded, np.ones(t.size, bool), {"r": (1.2,), "l": (0.73, 1.90)}, 0.0, 2.99)
    assert "no complete gait cycle" in w.warning


def test_a_stance_cut_by_the_records_start_counts_however_short():
    t = np.arange(0, 1.0, 0.004)
    heel = np.c_[np.where(t < 0.06, 0.0, 0.3 + 2 * (t - 0.06)), np.where(t < 0.06, 0.05, 0.2)]
    assert foot_down(t, [heel])[:10].all()           # 60 ms of stance at the start: kept
    mid = np.c_[np.where(np.abs(t - 0.5) < 0.03, 1.0, 0.3 + 2 * t), np.where(np.abs(t - 0.5) < 0.03, 0.05, 0.2)]
    assert not foot_down(t, [np.r_[heel[:10], mid[10:]]])[100:150].any()  # 60 ms inside: dropped


def test_window_falls_back_to_the_longest_measured_stretch_with_a_warning():
    t = np.arange(0, 1.7, 0.005)
    hs = {"r": [-0.4, 0.534], "l": [0.05, 1.019]}  # the right foot stands off the plates at first
    down = _gait(t, hs, stance=0.6)
    loaded = {"r": (t >= 0.534) & (t <= 1.134), "l": (t >= 0.05) & (t <= 0.65)}
    w = choose_window(t, down, loaded, np.ones(t.size, bool), {"r": (0.534,), "l": (0.05,)}, 0.0, 1.69)
    assert (w.start_s, w.end_s) == pytest.approx((0.534, 1.019), abs=0.006)
    assert "no complete gait cycle" in w.warning
    # one plate (the left foot never measured): the right single stance between the left's
    # contacts (left down 0.05–0.65 and from 1.019), with a warning
    one = {"r": loaded["r"], "l": np.zeros(t.size, bool)}
    w = choose_window(t, down, one, np.ones(t.size, bool), {"r": (0.534,)}, 0.0, 1.69)
    assert (w.start_s, w.end_s) == pytest.approx((0.655, 1.015), abs=1e-9)
    assert "not from heel strike to heel strike" in w.warning and w.longest is None
    with pytest.raises(UserError, match="no stretch.*no measured stance lasts 0.3 s"):
        choose_window(t, down, one, np.ones(t.size, bool), {"r": (0.534,)}, 0.0, 0.9)


def test_two_heel_strikes_a_millisecond_apart_are_no_step():
    # both feet strike at the record's end, one on a plate (2.5589 s), the other just past the
    # span and so capped at its end (2.56 s): 1 ms, which once made a 1 ms window and a mass
    # weighed over it
    t = np.arange(0, 2.6, 0.005)
    hs = {"r": [0.7, 1.25, 1.8, 2.56], "l": [0.45, 1.0, 1.55, 2.5589]}
    down = _gait(t, hs, stance=0.4)
    loaded = {"r": np.zeros(t.size, bool), "l": (t >= 2.5589)}
    w = choose_window(t, down, loaded, np.ones(t.size, bool), {"l": (2.5589,)}, 0.0, 2.56)
    assert w.longest is None and w.end_s - w.start_s > 0.3   # the fallback, not a 1 ms "step"


def test_foot_down_needs_low_and_slow():
    t = np.arange(0, 2, 0.01)
    x = np.where(t < 1, 0.0, 3.0 * (t - 1))  # stands, then swings fast
    y = np.where(t < 1, 0.04, 0.055)  # a swing toe 1.5 cm above its stance height
    d = foot_down(t, [np.c_[x, y]])
    assert d[5:95].all() and not d[105:].any()


def test_foot_flat_frame_is_where_heel_and_toe_are_lowest_together():
    t = np.arange(100) / 100.0
    heel = 0.05 + np.where((t > 0.1) & (t < 0.6), 0.05, 0.0)  # heel up in 0.1–0.6 s
    toe = 0.04 + np.where((t > 0.3) & (t < 0.7), 0.05, 0.0) + 0.001 * np.abs(t - 0.8)
    xyz = np.zeros((100, 2, 3))
    xyz[:, 0, 1], xyz[:, 1, 1] = heel, toe
    md = MarkerData(time=t, names=("HEE", "TOE"), xyz=xyz, rate_hz=100.0)
    assert foot_flat_frame(md, ["HEE"], ["TOE"]) == 80  # both at rest, toe lowest at 0.8 s


def test_foot_flat_frame_stands_on_the_plates_ground_not_on_a_lower_floor():
    """c3d.org's Vicon zerowire walk starts on a floor 3–4 cm below its plate: the lowest
    foot-flat frame put the ankle under the model's ground. Frames with a heel or toe marker
    below the plates' surface are not a foot on that ground; without a frame above it, all count."""
    t = np.arange(100) / 100.0
    low = t < 0.3                                        # the first stance, on the lower floor
    heel = np.where(low, -0.02, np.where((t > 0.4) & (t < 0.6), 0.10, 0.03))
    toe = np.where(low, -0.03, 0.025 + 0.001 * np.abs(t - 0.8))
    xyz = np.zeros((100, 2, 3))
    xyz[:, 0, 1], xyz[:, 1, 1] = heel, toe
    md = MarkerData(time=t, names=("HEE", "TOE"), xyz=xyz, rate_hz=100.0)
    assert foot_flat_frame(md, ["HEE"], ["TOE"]) < 30
    assert foot_flat_frame(md, ["HEE"], ["TOE"], ground_y=0.0) == 80
    assert foot_flat_frame(md, ["HEE"], ["TOE"], ground_y=0.2) < 30   # every frame below: all count


def test_a_walk_around_a_circuit_takes_its_static_pose_where_the_pelvis_faces_forward():
    """Around a circuit (Camargo et al.'s walks) the feet are lowest on the way back, facing −x:
    a static pose taken there put the heel ahead of the toe. Only frames whose pelvis faces +x
    within 45° are used; a straight walk keeps every frame."""
    n = 100
    t = np.arange(n) / 100.0
    back = t >= 0.5                                     # turned round from 0.5 s
    sign = np.where(back, -1.0, 1.0)
    xyz = np.zeros((n, 4, 3))
    xyz[:, 0, 2], xyz[:, 1, 2] = 0.12 * sign, -0.12 * sign          # RASI right (z > 0) going forward
    xyz[:, 2, 1] = 0.05 + 0.02 * np.abs(t - 0.3) - 0.01 * back      # heel and toe lowest on the way back …
    xyz[:, 3, 1] = 0.04 + 0.02 * np.abs(t - 0.3) - 0.01 * back      # … and, facing forward, at 0.3 s
    md = MarkerData(time=t, names=("RASI", "LASI", "HEE", "TOE"), xyz=xyz, rate_hz=100.0)
    ok = facing_forward(md, ["RASI"], ["LASI"])
    assert ok[:50].all() and not ok[50:].any()
    assert foot_flat_frame(md, ["HEE"], ["TOE"]) >= 50
    assert foot_flat_frame(md, ["HEE"], ["TOE"], ok) == 30
    straight = MarkerData(time=t, names=md.names, xyz=np.where(back[:, None, None], xyz * [1, 1, -1], xyz),
                          rate_hz=100.0)
    assert facing_forward(straight, ["RASI"], ["LASI"]).all()


def test_mass_check_warns_and_takes_the_plates_mass(synthetic):
    from types import SimpleNamespace

    from gaitfd.prep import prepare_forces
    from gaitfd.prep.mass import mass_check

    pf = prepare_forces(synthetic.forces, None, speed=0.0)
    sel = (pf.time >= 0.9) & (pf.time <= 2.2)
    weight = np.mean(pf.column("r", "fy")[sel] + pf.column("l", "fy")[sel]) / 9.81
    notes = []
    spec = SimpleNamespace(mass_kg=weight * 1.02, path=Path("t.toml"))
    out = mass_check(spec, pf, (0.9, 2.2), notes, whole_steps=(0.9, 2.2))
    assert out["plates_kg"] == pytest.approx(weight, abs=0.01) and out["model_kg"] == spec.mass_kg and not notes
    spec = SimpleNamespace(mass_kg=weight / 1.13, path=Path("t.toml"))
    # a window inside the whole steps (say, given in the trial file) is weighed over the steps
    out = mass_check(spec, pf, (1.3, 1.7), notes, whole_steps=(0.9, 2.2))
    assert out["model_kg"] == pytest.approx(weight, abs=0.01) and "+13 %" in notes[0]
    assert out["span_s"] == [0.9, 2.2]
    # no whole step measured (one plate): the window's mean is reported, the stated mass kept
    out = mass_check(spec, pf, (0.9, 2.2), notes[:0])
    assert out["model_kg"] == spec.mass_kg and "mass_kg kept" in out["note"]
    assert out["plates_kg"] == pytest.approx(weight, abs=0.01)
    # no mass stated: the plates' weighing is the model's, over whole steps only
    spec = SimpleNamespace(mass_kg=None, path=Path("t.toml"))
    notes = []
    out = mass_check(spec, pf, (1.3, 1.7), notes, whole_steps=(0.9, 2.2))
    assert out["model_kg"] == pytest.approx(weight, abs=0.01) and out["stated_kg"] is None
    assert "no body mass given: the plates weigh the subject" in notes[0]
    # no whole step either: no model mass yet (the subject's dynamics will weigh it)
    out = mass_check(spec, pf, (0.9, 2.2), [])
    assert out["model_kg"] is None and out["note"] == "no whole step is fully measured"


def test_newtons_law_weighs_a_body_whose_mass_centre_moves():
    from gaitfd.prep.mass import weigh_by_dynamics

    # 1 kHz plates, 100 Hz markers; the centre of mass bobs ±25 mm twice a stride
    tf = np.arange(0.0, 2.0, 1e-3)
    t = tf[::10]
    w = 2 * np.pi * 1.8
    com = 0.95 + 0.025 * np.sin(w * t)
    m = 63.4
    fy = m * (9.81 - 0.025 * w ** 2 * np.sin(w * tf)) + np.random.default_rng(0).normal(0, 15, tf.size)
    kg, resid = weigh_by_dynamics(t, com, tf, fy, (0.5, 0.8), cutoff_hz=6.0)
    assert kg == pytest.approx(m, rel=0.005) and resid < 1.0
    # the plates' mean over the same half step is off by more than the 5 % the mass check allows
    sel = (tf >= 0.5) & (tf <= 0.8)
    assert abs(fy[sel].mean() / 9.81 / m - 1) > 0.05


def test_a_gap_too_long_to_fill_leaves_the_longer_side(tmp_path):
    from gaitfd.model.markers import load_marker_map
    from gaitfd.prep.marker_span import used_span

    p = tmp_path / "map.toml"
    p.write_text('[landmarks.r_knee]\nstatic = {mid = ["A"]}\nclusters = [["A"]]\n'
                 '[landmarks.l_knee]\nstatic = {mid = ["B"]}\nclusters = [["B"]]\n')
    mmap = load_marker_map(p)
    t = np.arange(300) / 100.0
    xyz = np.ones((300, 2, 3))
    xyz[:10, 1] = np.nan        # B missing at the start
    xyz[100:130, 0] = np.nan    # A missing for 0.3 s inside
    md = MarkerData(time=t, names=("A", "B"), xyz=xyz, rate_hz=100.0, source=Path("walk.c3d"))
    notes = []
    out, span = used_span(mmap, md, notes)
    assert span == pytest.approx((1.30, 2.99)) and out.xyz.shape[0] == 170
    # (B's gap at the record's start is no gap inside it)
    assert notes == ["walk.c3d: markers the map uses have gaps too long to fill: A (30 frames in 1.000–1.290 s); "
                     "using the longest stretch with all of them, t = 1.300–2.990 s"]


def test_a_subject_who_travels_walks_overground():
    """The pelvis's travel over a second, per second: a treadmill walker's sways about a point
    (≈ 0), an overground walker's and a sprinter's is their speed; `gaitfd` then takes the walk as
    overground without estimating a belt from the stance feet (a sprint's read −0.6 m/s)."""
    from gaitfd.prep.prepare import TRAVEL_MPS
    from gaitfd.prep.treadmill import travel_speed

    names = ("RASI", "LASI", "RPSI", "LPSI")
    t = np.arange(300) / 100.0
    sway = np.column_stack([0.02 * np.sin(4 * np.pi * t), 0 * t, 0.03 * np.sin(2 * np.pi * t)])
    for forward, want in ((0.0, 0.0), (1.2, 1.2), (8.0, 8.0)):
        centre = sway + np.column_stack([forward * t, 0.95 + 0 * t, 0 * t])
        xyz = np.stack([centre + [dx, 0, dz] for dx, dz in ((0.1, 0.12), (0.1, -0.12), (-0.1, 0.05), (-0.1, -0.05))], 1)
        md = MarkerData(time=t, names=names, xyz=xyz, rate_hz=100.0)
        assert travel_speed(t, md.mean(names)) == pytest.approx(want, abs=0.06)
    still = MarkerData(time=t, names=names, xyz=np.stack([sway + [0, 0.95, 0]] * 4, 1), rate_hz=100.0)
    assert travel_speed(t, still.mean(names)) < TRAVEL_MPS


def test_without_whole_steps_the_dynamics_settle_the_models_mass():
    from types import SimpleNamespace

    from gaitfd.prep.mass import dynamics_check

    spec = SimpleNamespace(path=Path("t.toml"))
    one_stance = {"stated_kg": 75.0, "plates_kg": 70.5, "model_kg": 75.0, "whole_steps": False}
    notes = []
    # within 10 %: the stated mass stays (the plates' mean over one stance is not the weight)
    out = dynamics_check(one_stance, 72.8, 2.6, spec, (0.18, 0.58), notes)
    assert out["model_kg"] == 75.0 and out["dynamics_kg"] == 72.8 and not notes
    # a mass stated in pounds: the dynamics' is the model's, with a warning
    out = dynamics_check({**one_stance, "stated_kg": 165.0, "model_kg": 165.0}, 74.9, 2.6, spec, (0.18, 0.58), notes)
    assert out["model_kg"] == 74.9 and "mass_kg = 165 kg but" in notes[0] and "-55 %" in notes[0]
    assert "replaces mass_kg" in out["note"]   # not the plates' "mass_kg kept"
    # none stated: the dynamics' mass; implausible, an error naming mass_kg
    out = dynamics_check({**one_stance, "stated_kg": None, "model_kg": None}, 74.9, 2.6, spec, (0.18, 0.58), [])
    assert out["model_kg"] == 74.9
    with pytest.raises(UserError, match="mass_kg"):
        dynamics_check({**one_stance, "stated_kg": None, "model_kg": None}, 4.0, 60.0, spec, (0.18, 0.58), [])
    # whole steps measured: the plates decided; the dynamics' weighing is reported only
    out = dynamics_check({**one_stance, "whole_steps": True}, 90.0, 2.6, spec, (0.18, 0.58), notes[:0])
    assert out["model_kg"] == 75.0 and out["dynamics_kg"] == 90.0


def test_a_placeholder_height_in_a_c3d_gives_way_to_the_legs():
    from gaitfd.model.scaling import stated_height_off

    # legs of a 1.78 m adult: thigh 0.43 m, shank 0.444 m (0.491 of the stature together)
    slm = {f"{s}_{k}": np.array(p) for s in "rl" for k, p in
           (("hip", [0.0, 0.93, 0.0]), ("knee", [0.0, 0.50, 0.0]), ("ankle", [0.0, 0.056, 0.0]))}
    info = ("height 1 m from walk.c3d (PROCESSING:Height)",)
    notes = []
    assert stated_height_off(1.0, info, slm, notes)
    assert "walk.c3d states a height of 1.00 m" in notes[0] and "stature of 1.78 m" in notes[0]
    # a height within a third of the legs' stays; so does one the trial file gives, however far off
    assert not stated_height_off(1.60, info, slm, [])
    assert not stated_height_off(1.0, (), slm, [])
