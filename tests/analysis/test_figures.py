"""Every figure writes a real PNG of a sensible size, shows what it claims, and rejects bad input."""

from __future__ import annotations

import numpy as np
import pytest
from matplotlib.collections import LineCollection
from PIL import Image

from gaitfd.analysis import figures as F
from gaitfd.model.human import POINT_NAMES
from gaitfd.model.segments import COORDINATES

C = {n: i for i, n in enumerate(COORDINATES)}
RED = np.array([214, 39, 40])        # tab:red, the stick-figure simulation colour
BLUE = np.array([31, 119, 180])      # tab:blue, the first simulation colour


def _png(path, min_wh=(500, 350), max_wh=(2600, 2600)) -> np.ndarray:
    assert path.is_file() and path.stat().st_size > 5000
    with Image.open(path) as im:
        assert im.format == "PNG"
        w, h = im.size
        assert min_wh[0] <= w <= max_wh[0] and min_wh[1] <= h <= max_wh[1], im.size
        rgb = np.asarray(im.convert("RGB")).astype(int)
    assert not list(path.parent.glob(".*tmp*")), "atomic write left a temporary file"
    return rgb


def _has_color(rgb, color, tol=25, min_pixels=50) -> bool:
    return int((np.abs(rgb - color).sum(axis=2) < tol).sum()) >= min_pixels


def _angles(walk):
    return {n: np.degrees(walk["Z"][:, C[n]]) for n in COORDINATES[2:]}


def test_joint_angles_png_and_layout(tmp_path, walk):
    t = walk["t"]
    ref = {n: (t[::2], np.degrees(walk["Zs"][::2, C[n]])) for n in ("r_hip", "l_knee", "trunk")}
    out = F.plot_joint_angles(tmp_path / "joint_angles.png", t, _angles(walk), ref,
                              window=(0.2, 1.0))
    assert out == tmp_path / "joint_angles.png"
    rgb = _png(out)
    assert rgb.shape[0] > rgb.shape[1]          # a tall grid (6 rows × 2 columns)
    assert _has_color(rgb, BLUE)
    fig = F.joints._joint_grid_figure(t, _angles(walk), ref, (0.2, 1.0), "angle", "deg", "gaitfd IK",
                               "OpenSim IK", "")
    titles = [ax.get_title() for ax in fig.axes if ax.get_visible()]
    assert len(titles) == 12
    assert titles[0].startswith("Right hip") and titles[1].startswith("Left hip")
    assert "Trunk angle (+ backward lean)" in titles
    labels = [t.get_text() for t in fig.legends[0].get_texts()]
    assert labels == ["analysis window", "OpenSim IK", "gaitfd IK"]
    hip = fig.axes[0]
    assert len(hip.lines) == 3                  # zero line, reference, gaitfd
    assert hip.get_xlim() == pytest.approx((t[0], t[-1]))


def test_grid_rows_pair_sides_and_leave_gaps():
    rows = F.style.grid_names(["l_knee", "r_hip", "neck", "trunk", "l_hip_moment"])
    assert rows == [["r_hip", "l_hip"], [None, "l_knee"], ["trunk", "neck"]]


def test_joint_moments_accept_moment_suffix(tmp_path, walk):
    t = walk["t"]
    mom = {f"{n}_moment": 40 * np.sin(6 * t + k) for k, n in enumerate(COORDINATES[3:9])}
    ref = {"r_hip": (t, 35 * np.sin(6 * t))}
    fig = F.joints._joint_grid_figure(t, mom, ref, None, "moment", "N·m", "gaitfd ID", "OpenSim ID", "")
    assert fig.axes[0].get_title() == "Right hip moment (+ flexion)"
    assert fig.axes[0].get_ylabel() == "moment (N·m)"
    assert len(fig.axes[0].lines) == 3          # the reference found the suffixed name
    _png(F.plot_joint_moments(tmp_path / "joint_moments.png", t, mom, ref, (0.2, 1.0)))


def test_joint_angles_reject_mismatched_lengths(tmp_path, walk):
    with pytest.raises(ValueError, match="r_knee"):
        F.plot_joint_angles(tmp_path / "x.png", walk["t"], {"r_knee": np.zeros(5)})
    assert not (tmp_path / "x.png").exists()


def test_grf_panels_and_cop_mask(tmp_path, grf):
    grf_series = grf
    tg = np.arange(0.0, 1.2, 1 / 600)
    t = np.arange(0.0, 1.2, 0.01)
    meas = {"r": grf_series(tg), "l": grf_series(tg, 0.5)}
    cons = (t, {"r": grf_series(t, 0, 0.97), "l": grf_series(t, 0.5, 0.97)})
    sim = {"case 2": (t, {"r": grf_series(t, 0.01, 1.05), "l": grf_series(t, 0.51, 1.05)})}
    rgb = _png(F.plot_grf(tmp_path / "grf.png", tg, meas, cons, sim, show_cop=True,
                          window=(0.2, 1.0)))
    assert _has_color(rgb, BLUE)
    fig = F.grf._grf_figure(tg, meas, cons, sim, True, None, 20.0)
    assert [ax.get_title() for ax in fig.axes[:3]] == ["Right foot", "Left foot", ""]
    assert len(fig.axes) == 10                  # 5 rows (fy, fx, CoP, fy error, fx error) × 2 feet
    e = sim["case 2"][1]["r"][:, 1] - np.interp(t, tg, meas["r"][:, 1])
    texts = [x.get_text() for x in fig.axes[6].texts]              # the right foot's vertical error row
    assert texts == [f"case 2: RMS {np.sqrt(np.mean(e ** 2)):.0f} N"]
    assert len(F.grf._grf_figure(tg, meas, cons, None, True, None, 20.0).axes) == 6   # no errors without a simulation
    w = grf_series(tg)
    px = F.grf._cop_masked(w, 20.0)
    assert np.all(np.isnan(px[w[:, 1] <= 20.0])) and np.all(np.isfinite(px[w[:, 1] > 20.0]))
    labels = [t.get_text() for t in fig.legends[0].get_texts()]
    assert labels == ["measured", "motion-consistent (ID)", "case 2"]
    with pytest.raises(ValueError, match=r"measured\['l'\]"):
        F.plot_grf(tmp_path / "bad.png", tg, {"l": np.zeros((len(tg), 3))})


def test_linear_trend_recovers_speed():
    t = np.linspace(0, 2, 50)
    a, b = F.linear_trend(t, 1.25 * t + 0.3 + 0.01 * np.sin(9 * t))
    assert a == pytest.approx(1.25, abs=0.01) and b == pytest.approx(0.3, abs=0.01)


def test_base_coordinates_detrended_and_in_degrees(tmp_path, walk):
    t, Z, Zs = walk["t"], walk["Z"], walk["Zs"]
    cases = {"case 1": (t, Zs[:, :3]), "case 2": (t[:60], Z[:60, :3])}
    _png(F.plot_base_coordinates(tmp_path / "base_coordinates.png", t, Z[:, :3], cases))
    fig = F.tracking._base_figure(t, Z[:, :3], cases, True)
    ax_x, ax_y, ax_a = fig.axes
    assert "linear trend" in ax_x.get_ylabel()
    xref = ax_x.lines[0].get_ydata()
    assert abs(np.polyfit(t, xref, 1)[0]) < 1e-9     # the reference's trend is gone
    assert ax_a.get_ylabel() == "trunk angle (deg)"
    assert np.allclose(ax_a.lines[0].get_ydata(), np.degrees(Z[:, 2]))
    fig = F.tracking._base_figure(t, Z[:, :3], cases, False)
    assert fig.axes[0].get_ylabel() == "x (m)"
    assert np.allclose(fig.axes[0].lines[0].get_ydata(), Z[:, 0])
    with pytest.raises(ValueError, match="case 1"):
        F.plot_base_coordinates(tmp_path / "b.png", t, Z[:, :3], {"case 1": (t, Zs[:, :2])})


def test_coordinate_and_normal_force(tmp_path, walk, grf):
    grf_series = grf
    t, Z, Zs = walk["t"], walk["Z"], walk["Zs"]
    out = F.plot_coordinate(tmp_path / "r_hip_angle.png", "r_hip", "deg", t, Z[:, 3],
                            {"case 1": (t, Zs[:, 3]), "case 2": (t, Z[:, 3] + 0.01)},
                            scale=np.degrees(1.0))
    assert _has_color(_png(out), BLUE)
    fig = F.tracking._one_coordinate_figure("x", "y", t, Z[:, 3], {"c": (t, Zs[:, 3])}, "ref", 2.0)
    assert np.allclose(fig.axes[0].lines[0].get_ydata(), 2.0 * Z[:, 3])
    fy = grf_series(t, 0.5)[:, 1]
    _png(F.plot_normal_force(tmp_path / "l_normal_force.png", "l", t, fy,
                             {"case 2": (t, fy * 1.1)}))


def test_feet_boundaries_equal_scaling(tmp_path):
    from scipy.interpolate import CubicSpline

    feet, marks = {}, {}
    for s in "rl":
        x = np.linspace(-0.06, 0.21, 10)
        y = -0.068 + 0.01 * ((x - 0.07) / 0.14) ** 4
        cx = np.linspace(x[0], x[-1], 100)
        feet[s] = (x, y, cx, CubicSpline(x, y, bc_type="natural")(cx))
        marks[s] = {"heel": (-0.06, -0.068), "toe": (0.21, -0.068), "ankle": (0.0, 0.0)}
    rgb = _png(F.plot_feet_boundaries(tmp_path / "feet_boundaries.png", feet, marks))
    assert rgb.shape[1] > rgb.shape[0]          # feet are long and flat
    fig = F.feet._feet_figure(feet, marks, None)
    for ax in fig.axes:
        assert ax.get_aspect() == 1.0
        assert ax.get_xlim()[0] < -0.06 and ax.get_xlim()[1] > 0.21
    texts = [t.get_text() for t in fig.axes[0].texts]
    assert [str(k) for k in range(1, 11)] == texts[:10] and "heel" in texts and "toe" in texts


def test_segments_constant_follows_point_names():
    names = [(POINT_NAMES[a], POINT_NAMES[b]) for a, b in F.SEGMENTS]
    assert ("hip", "neck") in names and ("neck", "head_top") in names
    for s in "rl":
        for pair in (("shoulder", f"{s}_elbow"), (f"{s}_elbow", f"{s}_wrist"),
                     ("hip", f"{s}_knee"), (f"{s}_knee", f"{s}_ankle"),
                     (f"{s}_ankle", f"{s}_heel"), (f"{s}_heel", f"{s}_toe"),
                     (f"{s}_toe", f"{s}_ankle")):
            assert pair in names
    used = {i for pair in F.SEGMENTS for i in pair}
    assert used == set(range(len(POINT_NAMES)))     # every model point is drawn
    for k, (a, b) in enumerate(names):
        assert (k in F.LEFT_SEGMENTS) == (a.startswith("l_") or b.startswith("l_"))


def test_stick_figures_colours_and_frames(tmp_path, walk):
    P, Ps, t = walk["P"], walk["Ps"], walk["t"]
    rgb = _png(F.plot_stick_figures(tmp_path / "stick_figures.png", F.SEGMENTS, P, Ps, t,
                                    every=20))
    assert _has_color(rgb, RED)
    rgb = _png(F.plot_stick_figures(tmp_path / "ref_only.png", F.SEGMENTS, P, None, t, every=20))
    assert not _has_color(rgb, RED, min_pixels=1)
    assert F.sticks._stick_frames(121, 20) == [0, 20, 40, 60, 80, 100, 120]
    assert F.sticks._stick_frames(115, 20) == [0, 20, 40, 60, 80, 100, 114]
    assert F.sticks._stick_frames(105, 20) == [0, 20, 40, 60, 80, 100]
    fig = F.sticks._sticks_figure(F.SEGMENTS, P, Ps, t, 40, "sim", None, "", 0.0)
    ax = fig.axes[0]
    cols = [c for c in ax.collections if isinstance(c, LineCollection)]
    assert len(cols) == 4 * 4                   # 4 frames × (ref, sim) × (left, right)
    assert ax.get_aspect() == 1.0
    assert ax.get_ylim()[0] < 0.0 < ax.get_ylim()[1]
    with pytest.raises(ValueError, match="sim_points"):
        F.plot_stick_figures(tmp_path / "bad.png", F.SEGMENTS, P, Ps[:10], t)
    with pytest.raises(ValueError, match="segments"):
        F.plot_stick_figures(tmp_path / "bad.png", [(0, 99)], P, None, t)


def test_convergence_log_scale_only_when_positive(tmp_path):
    g = np.arange(1, 31)
    best = 5 * np.exp(-g / 6) + 0.05
    hist = list(zip(g * 16, best, 1.7 * best))
    _png(F.plot_convergence(tmp_path / "convergence.png", hist, "cost (m)"))
    fig = F.convergence._convergence_figure(hist, "cost", "evaluations", "")
    ax = fig.axes[0]
    assert ax.get_yscale() == "log"
    envelope = ax.lines[2].get_ydata()
    assert np.all(np.diff(envelope) <= 0)
    fig = F.convergence._convergence_figure([(1, -1.0, 0.5), (2, -2.0, 0.1)], "cost", "generation", "")
    assert fig.axes[0].get_yscale() == "linear"
    with pytest.raises(ValueError, match="history"):
        F.plot_convergence(tmp_path / "c.png", [(1, 2)], "cost")


def test_a_long_record_is_drawn_around_its_window():
    """A 30 s treadmill record with a 1.2 s window: the axes show the window ± 0.6 s, not 30 s."""
    import matplotlib.pyplot as plt

    from gaitfd.analysis.figures.style import time_limits
    fig, ax = plt.subplots()
    t = np.linspace(0.0, 30.0, 3001)
    time_limits(ax, t, window=(10.0, 11.2))
    assert ax.get_xlim() == pytest.approx((9.4, 11.8))
    time_limits(ax, t, window=(0.1, 1.3))          # clipped to the data at its start
    assert ax.get_xlim() == pytest.approx((0.0, 1.9))
    time_limits(ax, t)
    assert ax.get_xlim() == pytest.approx((0.0, 30.0))
    plt.close(fig)


def test_the_joint_angle_figure_leaves_out_the_joints_kept_neutral(subject_inverse, tmp_path, monkeypatch):
    from dataclasses import replace

    import gaitfd.analysis.figures as F
    from gaitfd.results.figures import inverse_figures

    subject, inv = subject_inverse
    drawn = {}
    monkeypatch.setattr(F, "plot_joint_angles", lambda path, t, angles, *a, **k: drawn.update(angles) or path)
    inverse_figures(tmp_path, replace(subject, fixed_coords=("neck", "r_shoulder")), inv)
    assert "neck" not in drawn and "r_shoulder" not in drawn and {"trunk", "r_knee", "l_shoulder"} <= set(drawn)
