"""Figures for gait researchers: joint angles and moments, GRF, the paper's Figures 3–7, convergence.

Every function takes plain arrays / dicts, writes one PNG atomically (``gaitfd.io.atomic``) and
returns its Path. Conventions: time in s, angles in degrees (convert before calling), forces in N,
moments in N·m, lengths in m; the reference in black/grey, simulations in colour. Coordinate names
are those of ``gaitfd.model.segments.COORDINATES``; sign conventions are the model's (hip flexion
+, knee extension +, ankle dorsiflexion +, trunk backward lean +, shoulder flexion +, elbow
extension +), repeated in the panel titles.

Only the object-oriented matplotlib API is used (``Figure`` + the Agg canvas, never pyplot), so
nothing needs a display and no global figure state leaks between calls.
"""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np
from matplotlib.collections import LineCollection
from matplotlib.figure import Figure

from gaitfd.io.atomic import atomic_path
from gaitfd.model.human import POINT_NAMES

DPI = 130
REF_COLOR = "black"
REF2_COLOR = "0.55"          # a second reference (e.g. motion-consistent GRF) / left side of a ref
WINDOW_COLOR = "#e8dcc0"     # analysis-window shading (pale sand: neither grey nor a case colour)
# simulation colours: the tab10 cycle without its grey
SIM_COLORS = ("tab:blue", "tab:orange", "tab:green", "tab:red", "tab:purple", "tab:brown",
              "tab:pink", "tab:olive", "tab:cyan")


def _stick_segments() -> tuple[tuple[tuple[int, int], ...], tuple[int, ...]]:
    p = {name: i for i, name in enumerate(POINT_NAMES)}
    pairs = [("hip", "neck"), ("neck", "head_top"), ("neck", "shoulder")]
    for s in "rl":
        pairs += [("shoulder", f"{s}_elbow"), (f"{s}_elbow", f"{s}_wrist"),
                  ("hip", f"{s}_knee"), (f"{s}_knee", f"{s}_ankle"),
                  (f"{s}_ankle", f"{s}_heel"), (f"{s}_heel", f"{s}_toe"), (f"{s}_toe", f"{s}_ankle")]
    segs = tuple((p[a], p[b]) for a, b in pairs)
    left = tuple(k for k, (a, b) in enumerate(pairs) if a.startswith("l_") or b.startswith("l_"))
    return segs, left


#: Stick-figure links as pairs of indices into ``gaitfd.model.human.POINT_NAMES``: hip–neck,
#: neck–head_top, neck–shoulder (zero length when they coincide), then per side (r, l)
#: shoulder–elbow, elbow–wrist, hip–knee, knee–ankle and the foot triangle ankle–heel–toe–ankle.
SEGMENTS, LEFT_SEGMENTS = _stick_segments()
#: LEFT_SEGMENTS: indices into SEGMENTS of the left-side links (drawn lighter, behind).

_SIDE = {"r": "Right", "l": "Left"}
_POSITIVE = {"hip": "flexion", "knee": "extension", "ankle": "dorsiflexion", "shoulder": "flexion",
             "elbow": "extension"}
_ANGLE_ORDER = ("hip", "knee", "ankle", "shoulder", "elbow")


# --------------------------------------------------------------------------------------------
# helpers
# --------------------------------------------------------------------------------------------

def _save(fig: Figure, path: str | os.PathLike) -> Path:
    path = Path(path)
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format=path.suffix.lstrip(".").lower() or "png", dpi=DPI,
                    facecolor="white")
    return path


def _new_figure(w_in: float, h_in: float) -> Figure:
    fig = Figure(figsize=(w_in, h_in), layout="constrained")
    fig.get_layout_engine().set(h_pad=0.05, w_pad=0.05)
    return fig


def _series(what: str, t, v, ncols: int | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Check one (time, values) pair; values (n,) or (n, ncols)."""
    t = np.asarray(t, dtype=float).ravel()
    v = np.asarray(v, dtype=float)
    if ncols is None:
        v = v.ravel()
        ok = v.shape == t.shape
    else:
        ok = v.ndim == 2 and v.shape == (t.size, ncols)
    if not ok:
        want = f"({t.size},)" if ncols is None else f"({t.size}, {ncols})"
        raise ValueError(f"{what}: shape {np.shape(v)}, expected {want} to match its time")
    return t, v


def _base_name(name: str) -> str:
    return name[: -len("_moment")] if name.endswith("_moment") else name


def coordinate_label(name: str, quantity: str = "") -> str:
    """A human label for a coordinate name, with its positive direction: 'Right hip (+ flexion)'."""
    name = _base_name(name)
    side, _, joint = name.partition("_")
    q = f" {quantity}" if quantity else ""
    if side in _SIDE and joint:
        plus = _POSITIVE.get(joint)
        return f"{_SIDE[side]} {joint}{q}" + (f" (+ {plus})" if plus else "")
    if name == "trunk":
        return f"Trunk{q} (+ backward lean)"
    if name == "neck":
        return f"Neck{q} (+ extension)"
    return f"{name}{q}"


def _grid_names(names: Sequence[str]) -> list[list[str | None]]:
    """Rows of two panels (right | left) for paired joints, then the unpaired ones two per row."""
    names = [_base_name(n) for n in names]
    rows: list[list[str | None]] = []
    used: set[str] = set()
    for joint in _ANGLE_ORDER:
        r, l = f"r_{joint}", f"l_{joint}"
        if r in names or l in names:
            rows.append([r if r in names else None, l if l in names else None])
            used.update((r, l))
    rest = [n for n in names if n not in used]
    first = ("trunk", "neck", "x", "y")
    rest.sort(key=lambda n: (first.index(n) if n in first else len(first), n))
    for k in range(0, len(rest), 2):
        pair = rest[k: k + 2]
        rows.append(pair + [None] * (2 - len(pair)))
    return rows


def _shade(ax, window, label=None):
    if window is not None:
        ax.axvspan(float(window[0]), float(window[1]), color=WINDOW_COLOR, alpha=0.6, lw=0,
                   zorder=0, label=label)


def _figure_legend(fig: Figure, axes) -> None:
    handles, labels, seen = [], [], set()
    for ax in np.ravel(axes):
        for h, lab in zip(*ax.get_legend_handles_labels()):
            if lab not in seen and not lab.startswith("_"):
                seen.add(lab)
                handles.append(h)
                labels.append(lab)
    if handles:
        fig.legend(handles, labels, loc="outside lower center", ncols=min(len(labels), 5),
                   frameon=False)


def _case_colors(labels) -> dict[str, str]:
    return {lab: SIM_COLORS[k % len(SIM_COLORS)] for k, lab in enumerate(labels)}


def _time_limits(ax, *ts):
    ts = [np.asarray(t, float) for t in ts if t is not None and np.size(t)]
    if ts:
        lo = min(float(t.min()) for t in ts)
        hi = max(float(t.max()) for t in ts)
        if hi > lo:
            ax.set_xlim(lo, hi)


# --------------------------------------------------------------------------------------------
# joint angles and moments
# --------------------------------------------------------------------------------------------

def _joint_grid_figure(time, values: Mapping, reference: Mapping | None, window, quantity: str,
                       unit: str, label: str, ref_label: str, title: str) -> Figure:
    if not values:
        raise ValueError(f"no {quantity} to plot")
    data = {}
    for name, v in values.items():
        data[_base_name(name)] = _series(f"{quantity} '{name}'", time, v)
    ref = {}
    for name, tv in (reference or {}).items():
        tr, vr = tv
        ref[_base_name(name)] = _series(f"reference '{name}'", tr, vr)
    rows = _grid_names(list(data))
    fig = _new_figure(9.0, 1.0 + 2.1 * len(rows))
    axes = fig.subplots(len(rows), 2, sharex=True, squeeze=False)
    for r, row in enumerate(rows):
        for c, name in enumerate(row):
            ax = axes[r, c]
            if name is None:
                ax.set_visible(False)
                continue
            t, v = data[name]
            _shade(ax, window, "analysis window")
            if name in ref:
                ax.plot(*ref[name], color=REF_COLOR, lw=1.3, label=ref_label)
            ax.plot(t, v, color=SIM_COLORS[0], lw=1.3, label=label)
            ax.set_title(coordinate_label(name, quantity), fontsize=10)
            ax.set_ylabel(f"{quantity} ({unit})")
            ax.grid(alpha=0.3)
            ax.axhline(0.0, color="0.8", lw=0.6, zorder=0)
            _time_limits(ax, t)
    for c in range(2):
        visible = [axes[r, c] for r in range(len(rows)) if axes[r, c].get_visible()]
        if visible:
            visible[-1].set_xlabel("time (s)")
            visible[-1].xaxis.set_tick_params(labelbottom=True)
    if title:
        fig.suptitle(title)
    _figure_legend(fig, axes)
    return fig


def plot_joint_angles(path, time, angles_deg: Mapping, reference: Mapping | None = None,
                      window=None, *, label: str = "gaitfd IK", ref_label: str = "OpenSim IK",
                      title: str = "Joint angles") -> Path:
    """Grid of joint angles (deg) vs time (s): paired joints as rows (right | left), then trunk,
    neck and any others. ``angles_deg`` {name: (n,)} on ``time`` (n,); ``reference`` {name:
    (t_ref, values_deg)} drawn in black; ``window`` (t0, t1) s shaded."""
    return _save(_joint_grid_figure(time, angles_deg, reference, window, "angle", "deg", label,
                                    ref_label, title), path)


def plot_joint_moments(path, time, moments_Nm: Mapping, reference: Mapping | None = None,
                       window=None, *, label: str = "gaitfd ID", ref_label: str = "OpenSim ID",
                       title: str = "Joint moments") -> Path:
    """Like :func:`plot_joint_angles` for joint moments (N·m); names may carry ``_moment``."""
    return _save(_joint_grid_figure(time, moments_Nm, reference, window, "moment", "N·m", label,
                                    ref_label, title), path)


# --------------------------------------------------------------------------------------------
# ground reaction forces
# --------------------------------------------------------------------------------------------

def _cop_masked(w: np.ndarray, min_fy: float) -> np.ndarray:
    px = w[:, 2].copy()
    px[~(w[:, 1] > min_fy)] = np.nan
    return px


def _grf_figure(time, measured, consistent, simulated, show_cop, window, min_fy_cop) -> Figure:
    feet = list(measured)
    if not feet:
        raise ValueError("measured: no feet")
    meas = {f: _series(f"measured['{f}']", time, w, 4) for f, w in measured.items()}
    cons = {}
    if consistent is not None:
        if isinstance(consistent, tuple):
            tc, consistent = consistent
        else:
            tc = time
        cons = {f: _series(f"consistent['{f}']", tc, w, 4) for f, w in consistent.items()}
    sims = {}
    for lab, (ts, d) in (simulated or {}).items():
        sims[lab] = {f: _series(f"simulated['{lab}']['{f}']", ts, w, 4) for f, w in d.items()}
    colors = _case_colors(sims)
    rows = [("fy", 1, "vertical force (N)"), ("fx", 0, "horizontal force (N)")]
    if show_cop:
        rows.append(("px", 2, "CoP x (m)"))
    fig = _new_figure(4.5 * len(feet), 1.0 + 2.3 * len(rows))
    axes = fig.subplots(len(rows), len(feet), sharex=True, squeeze=False)
    for c, foot in enumerate(feet):
        for r, (key, col, ylabel) in enumerate(rows):
            ax = axes[r, c]
            _shade(ax, window, "analysis window")

            def y(w, col=col):
                return _cop_masked(w, min_fy_cop) if col == 2 else w[:, col]

            t, w = meas[foot]
            ax.plot(t, y(w), color=REF_COLOR, lw=1.2, label="measured")
            if foot in cons:
                tc, wc = cons[foot]
                ax.plot(tc, y(wc), color=REF2_COLOR, lw=1.6, ls="--", label="motion-consistent (ID)")
            for lab, d in sims.items():
                if foot in d:
                    ts, ws = d[foot]
                    ax.plot(ts, y(ws), color=colors[lab], lw=1.2, label=lab)
            ax.set_ylabel(ylabel)
            ax.grid(alpha=0.3)
            if col != 2:
                ax.axhline(0.0, color="0.8", lw=0.6, zorder=0)
            if r == 0:
                ax.set_title(f"{_SIDE.get(foot, foot)} foot", fontsize=11)
            _time_limits(ax, t)
        axes[-1, c].set_xlabel("time (s)")
    if show_cop:
        axes[-1, 0].annotate(f"CoP shown where vertical force > {min_fy_cop:g} N",
                             (0.01, 0.02), xycoords="axes fraction", fontsize=7, color="0.4")
    fig.suptitle("Ground reaction forces")
    _figure_legend(fig, axes)
    return fig


def plot_grf(path, time, measured: Mapping, consistent=None, simulated: Mapping | None = None,
             *, show_cop: bool = False, window=None, min_fy_cop: float = 20.0) -> Path:
    """Vertical and horizontal GRF (N) per foot vs time (s), optionally the CoP x (m).

    ``measured`` {foot: (n, 4) [fx, fy, px, mz]} on ``time`` (n,); ``consistent`` the same on
    ``time`` or a ``(t, {foot: (m, 4)})`` tuple (drawn grey dashed); ``simulated`` {label: (t,
    {foot: (k, 4)})} in colour. Feet are columns in the order of ``measured`` ("r", "l" titled
    Right/Left)."""
    return _save(_grf_figure(time, measured, consistent, simulated, show_cop, window, min_fy_cop),
                 path)


# --------------------------------------------------------------------------------------------
# the paper's Figures 4, 5, 6
# --------------------------------------------------------------------------------------------

def linear_trend(t, x) -> tuple[float, float]:
    """(slope, intercept) of the least-squares line x ≈ slope·t + intercept."""
    t, x = _series("x", t, x)
    A = np.column_stack([t, np.ones_like(t)])
    (a, b), *_ = np.linalg.lstsq(A, x, rcond=None)
    return float(a), float(b)


def _cases(cases: Mapping | None, ncols: int | None) -> dict:
    out = {}
    for lab, (t, v) in (cases or {}).items():
        out[str(lab)] = _series(f"cases['{lab}']", t, v, ncols)
    return out


def _base_figure(time_ref, z_ref, cases, detrend_x) -> Figure:
    t_ref, z_ref = _series("z_ref", time_ref, z_ref, 3)
    cs = _cases(cases, 3)
    colors = _case_colors(cs)
    slope, icpt = linear_trend(t_ref, z_ref[:, 0]) if detrend_x else (0.0, 0.0)

    def conv(t, z):
        return np.column_stack([z[:, 0] - (slope * t + icpt), z[:, 1], np.degrees(z[:, 2])])

    xlab = ("x − linear trend of reference (m)" if detrend_x else "x (m)")
    ylabels = (xlab, "y (m)", "trunk angle (deg)")
    titles = ("Hip x (forward)" + (f"; trend {slope:.3f} m/s removed" if detrend_x else ""),
              "Hip y (up)", "Trunk angle from vertical (+ backward lean)")
    fig = _new_figure(7.5, 8.0)
    axes = fig.subplots(3, 1, sharex=True)
    ref = conv(t_ref, z_ref)
    for k, ax in enumerate(axes):
        ax.plot(t_ref, ref[:, k], color=REF_COLOR, lw=1.6, label="reference")
        for lab, (t, z) in cs.items():
            ax.plot(t, conv(t, z)[:, k], color=colors[lab], lw=1.2, label=lab)
        ax.set_ylabel(ylabels[k])
        ax.set_title(titles[k], fontsize=10)
        ax.grid(alpha=0.3)
    _time_limits(axes[-1], t_ref, *[t for t, _ in cs.values()])
    axes[-1].set_xlabel("time (s)")
    fig.suptitle("Base body coordinates")
    _figure_legend(fig, axes)
    return fig


def plot_base_coordinates(path, time_ref, z_ref, cases: Mapping | None = None, *,
                          detrend_x: bool = True) -> Path:
    """The paper's Figure 4: hip x, y (m) and trunk angle (deg) vs time (s), reference (black) vs
    cases. ``z_ref`` (n, 3) [x m, y m, trunk rad] on ``time_ref``; ``cases`` {label: (t, (m, 3))}
    in the same units. With ``detrend_x`` the reference's linear trend (mean walking speed) is
    removed from every x, as the axis label says."""
    return _save(_base_figure(time_ref, z_ref, cases, detrend_x), path)


def _one_coordinate_figure(title, ylabel, time_ref, ref, cases, ref_label, scale) -> Figure:
    t_ref, ref = _series("ref", time_ref, ref)
    cs = _cases(cases, None)
    colors = _case_colors(cs)
    fig = _new_figure(7.5, 4.0)
    ax = fig.add_subplot()
    ax.plot(t_ref, scale * ref, color=REF_COLOR, lw=2.2, label=ref_label)
    for lab, (t, v) in cs.items():
        ax.plot(t, scale * v, color=colors[lab], lw=1.2, label=lab)
    ax.set_xlabel("time (s)")
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.grid(alpha=0.3)
    _time_limits(ax, t_ref, *[t for t, _ in cs.values()])
    ax.legend(frameon=False, fontsize=9)
    return fig


def plot_coordinate(path, name: str, unit: str, time_ref, ref, cases: Mapping | None = None, *,
                    ref_label: str = "reference", scale: float = 1.0) -> Path:
    """One coordinate vs time (s), reference (black) vs cases {label: (t, values)} — the paper's
    Figure 5 is ``name="r_hip"``. Values are drawn times ``scale`` in ``unit`` (pass
    ``scale=np.degrees(1.0)``, ``unit="deg"`` for angles held in rad)."""
    quantity = {"deg": "angle", "rad": "angle", "N·m": "moment", "Nm": "moment"}.get(unit, "")
    ylabel = f"{quantity or _base_name(name)} ({unit})"
    return _save(_one_coordinate_figure(coordinate_label(name, quantity), ylabel, time_ref, ref,
                                        cases, ref_label, float(scale)), path)


def plot_normal_force(path, foot: str, time_ref, ref_fy, cases: Mapping | None = None, *,
                      ref_label: str = "reference (inverse dynamics)") -> Path:
    """The paper's Figure 6: the normal (vertical) ground reaction (N) of one foot vs time (s),
    reference (black) vs cases {label: (t, fy (m,))}."""
    return _save(_one_coordinate_figure(
        f"{_SIDE.get(foot, foot)} foot normal ground reaction force", "normal force (N)",
        time_ref, ref_fy, cases, ref_label, 1.0), path)


# --------------------------------------------------------------------------------------------
# the paper's Figure 3: feet boundaries
# --------------------------------------------------------------------------------------------

def _feet_figure(feet: Mapping, landmarks: Mapping | None, initial: Mapping | None) -> Figure:
    if not feet:
        raise ValueError("feet: nothing to plot")
    data = {}
    for f, (x, y, cx, cy) in feet.items():
        x, y = _series(f"feet['{f}'] control points", x, y)
        cx, cy = _series(f"feet['{f}'] curve", cx, cy)
        data[f] = (x, y, cx, cy)
    xs = np.concatenate([np.r_[d[0], d[2]] for d in data.values()])
    ys = np.concatenate([np.r_[d[1], d[3], 0.0] for d in data.values()])
    for pts in (landmarks or {}).values():
        for p in pts.values():
            xs = np.r_[xs, p[0]]
            ys = np.r_[ys, p[1]]
    pad = 0.015
    xlim = (xs.min() - pad, xs.max() + pad)
    ylim = (ys.min() - pad - 0.01, max(ys.max(), 0.0) + 0.02)
    width_in = 8.0
    panel_h = (width_in - 1.0) * (ylim[1] - ylim[0]) / (xlim[1] - xlim[0])
    fig = _new_figure(width_in, 1.0 + len(data) * (panel_h + 0.45))
    axes = fig.subplots(len(data), 1, sharex=True, squeeze=False)[:, 0]
    for ax, (f, (x, y, cx, cy)) in zip(axes, data.items()):
        top = max(0.0, float(np.max(cy)) + 0.01) if np.max(cy) > 0 else 0.0
        ax.fill_between(cx, cy, top, color="tab:blue", alpha=0.12, lw=0, label="foot region")
        if initial and f in initial:
            ix, iy = initial[f]
            ax.plot(ix, iy, color=REF2_COLOR, ls="--", lw=1.2, label="initial sole")
        ax.plot(cx, cy, color="tab:blue", lw=1.8, label="sole spline")
        ax.plot(x, y, "o", color="tab:red", ms=5, label=f"control points ({len(x)})", zorder=3)
        for k, (xi, yi) in enumerate(zip(x, y), start=1):
            ax.annotate(str(k), (xi, yi), xytext=(0, 5), textcoords="offset points",
                        ha="center", va="bottom", fontsize=7, color="tab:red")
        ax.axhline(0.0, color="0.6", lw=0.8, ls=":", zorder=0)
        ax.axvline(0.0, color="0.6", lw=0.8, ls=":", zorder=0)
        ax.plot([0.0], [0.0], "+", color="black", ms=10, mew=1.5, label="ankle (origin)")
        for name, p in (landmarks or {}).get(f, {}).items():
            if name == "ankle":
                continue
            ax.plot([p[0]], [p[1]], "s", color="black", mfc="white", ms=5, zorder=4)
            ax.annotate(name, (p[0], p[1]), xytext=(0, -6), textcoords="offset points",
                        ha="center", va="top", fontsize=8)
        ax.set_xlim(*xlim)
        ax.set_ylim(*ylim)
        ax.set_aspect("equal", adjustable="box")
        ax.set_ylabel("ȳ up (m)")
        ax.set_title(f"{_SIDE.get(f, f)} foot", fontsize=10)
        ax.grid(alpha=0.3)
    axes[-1].set_xlabel("x̄ forward (m), foot frame")
    fig.suptitle("Feet boundaries (foot frame: origin at the ankle, x̄ forward, ȳ up)", fontsize=11)
    _figure_legend(fig, axes)
    return fig


def plot_feet_boundaries(path, feet: Mapping, heel_toe_ankle: Mapping | None = None, *,
                         initial: Mapping | None = None) -> Path:
    """The paper's Figure 3: each foot's sole spline and its control ordinates in the foot frame
    (m, equal axis scaling). ``feet`` {foot: (x (k,), y (k,), curve_x (m,), curve_y (m,))};
    ``heel_toe_ankle`` {foot: {"heel": (x̄, ȳ), "toe": (x̄, ȳ), ...}} landmarks marked and named;
    ``initial`` {foot: (curve_x, curve_y)} an earlier sole drawn grey dashed."""
    return _save(_feet_figure(feet, heel_toe_ankle, initial), path)


# --------------------------------------------------------------------------------------------
# the paper's Figure 7: stick figures
# --------------------------------------------------------------------------------------------

def _check_points(what, pts, n=None) -> np.ndarray:
    pts = np.asarray(pts, dtype=float)
    if pts.ndim != 3 or pts.shape[2] != 2 or (n is not None and pts.shape[0] != n):
        want = f"({n if n is not None else 'n'}, npts, 2)"
        raise ValueError(f"{what}: shape {pts.shape}, expected {want}")
    return pts


def _check_segments(segments, npts) -> np.ndarray:
    seg = np.asarray(segments, dtype=np.int64).reshape(-1, 2)
    if seg.size and (seg.min() < 0 or seg.max() >= npts):
        raise ValueError(f"segments: point index out of range 0..{npts - 1}")
    return seg


def _left_default(segments, left_segments):
    if left_segments is not None:
        return set(int(k) for k in left_segments)
    same = [tuple(map(int, s)) for s in np.asarray(segments).reshape(-1, 2)] == list(SEGMENTS)
    return set(LEFT_SEGMENTS) if same else set()


def stick_lines(segments, pts: np.ndarray) -> np.ndarray:
    """(nseg, 2, 2) line segments of one frame's points (npts, 2)."""
    seg = np.asarray(segments, dtype=np.int64).reshape(-1, 2)
    return np.stack([pts[seg[:, 0]], pts[seg[:, 1]]], axis=1)


def _draw_sticks(ax, segments, pts, color, left_color, left, lw, alpha=1.0, zorder=2):
    lines = stick_lines(segments, pts)
    idx = np.arange(len(lines))
    is_left = np.isin(idx, sorted(left))
    for mask, c, z in ((is_left, left_color, zorder), (~is_left, color, zorder + 0.5)):
        if mask.any():
            ax.add_collection(LineCollection(lines[mask], colors=c, linewidths=lw, alpha=alpha,
                                             capstyle="round", zorder=z))


def _stick_frames(n: int, every: int) -> list[int]:
    every = max(1, int(every))
    idx = list(range(0, n, every))
    if n - 1 - idx[-1] >= max(1, every // 2):
        idx.append(n - 1)
    return idx


def _sticks_figure(segments, ref_points, sim_points, times, every, sim_label, left_segments,
                   title, spread_m) -> Figure:
    ref = _check_points("ref_points", ref_points)
    n, npts, _ = ref.shape
    sim = None if sim_points is None else _check_points("sim_points", sim_points, n)
    if sim is not None and sim.shape[1] != npts:
        raise ValueError(f"sim_points: {sim.shape[1]} points, ref_points has {npts}")
    times = np.asarray(times, dtype=float).ravel()
    if times.shape != (n,):
        raise ValueError(f"times: shape {times.shape}, expected ({n},)")
    seg = _check_segments(segments, npts)
    left = _left_default(seg, left_segments)
    frames = _stick_frames(n, every)
    if spread_m:
        shift = np.zeros((n, 1, 2))
        shift[frames, 0, 0] = spread_m * np.arange(len(frames))
        ref = ref + shift
        sim = None if sim is None else sim + shift
    allp = ref[frames] if sim is None else np.concatenate([ref[frames], sim[frames]])
    xmin, xmax = np.nanmin(allp[..., 0]) - 0.15, np.nanmax(allp[..., 0]) + 0.15
    ymin, ymax = min(np.nanmin(allp[..., 1]), 0.0) - 0.08, np.nanmax(allp[..., 1]) + 0.3
    h_in = 5.0
    w_in = float(np.clip(h_in * (xmax - xmin) / (ymax - ymin) + 0.8, 5.0, 16.0))
    fig = _new_figure(w_in, h_in + 0.9)
    ax = fig.add_subplot()
    ax.axhspan(ymin, 0.0, color="0.93", lw=0, zorder=0)
    ax.axhline(0.0, color="black", lw=1.0, zorder=1)
    for k in frames:
        _draw_sticks(ax, seg, ref[k], "0.3", "0.7", left, 1.5)
        if sim is not None:
            _draw_sticks(ax, seg, sim[k], "tab:red", "#f4a6a6", left, 1.1, zorder=3)
        top = np.nanmax(ref[k, :, 1]) if sim is None else max(np.nanmax(ref[k, :, 1]),
                                                               np.nanmax(sim[k, :, 1]))
        xc = ref[k, 0, 0]
        ax.annotate(f"{times[k]:.2f} s", (xc, top), xytext=(0, 4), textcoords="offset points",
                    rotation=60, fontsize=7, color="0.3", ha="left", va="bottom")
    ax.plot([], [], color="0.3", lw=1.5, label="reference (right side; left lighter)")
    if sim is not None:
        ax.plot([], [], color="tab:red", lw=1.2, label=f"{sim_label} (right side; left lighter)")
    ax.set_xlim(xmin, xmax)
    ax.set_ylim(ymin, ymax)
    ax.set_aspect("equal", adjustable="box")
    ax.set_xlabel("x forward (m)" + (f", each figure shifted {spread_m:g} m from the previous"
                                      if spread_m else ""))
    ax.set_ylabel("y up (m)")
    dt = np.median(np.diff(times[frames])) if len(frames) > 1 else 0.0
    ax.set_title(title or f"Stick figures every {dt:.2f} s", fontsize=10)
    _figure_legend(fig, [ax])
    return fig


def plot_stick_figures(path, segments, ref_points, sim_points=None, times=None, every: int = 10,
                       *, sim_label: str = "simulation", left_segments=None, title: str = "",
                       spread_m: float = 0.0) -> Path:
    """The paper's Figure 7: stick figures of the reference (grey) and the simulation (colour)
    every ``every`` frames along the walk, at their true positions, over the ground line (y = 0),
    equal aspect. ``segments`` pairs of point indices (:data:`SEGMENTS` for the human model);
    ``ref_points``/``sim_points`` (n, npts, 2) m; ``times`` (n,) s. Left-side links
    (``left_segments``, default :data:`LEFT_SEGMENTS` when ``segments`` is :data:`SEGMENTS`)
    are drawn lighter. ``spread_m`` > 0 shifts the k-th drawn figure by k·spread_m forward (both
    reference and simulation alike, so their difference is kept) to untangle dense strobes."""
    ref = _check_points("ref_points", ref_points)
    if times is None:
        times = np.arange(ref.shape[0], dtype=float)
    return _save(_sticks_figure(segments, ref, sim_points, times, every, sim_label, left_segments,
                                title, float(spread_m)), path)


# --------------------------------------------------------------------------------------------
# optimiser convergence
# --------------------------------------------------------------------------------------------

def _convergence_figure(history, ylabel, xlabel, title) -> Figure:
    h = np.asarray(history, dtype=float)
    if h.ndim != 2 or h.shape[1] != 3 or h.shape[0] == 0:
        raise ValueError(f"history: shape {h.shape}, expected (n, 3) rows (x, best, median)")
    x, best, med = h.T
    fig = _new_figure(7.0, 4.2)
    ax = fig.add_subplot()
    ax.plot(x, med, color="tab:blue", alpha=0.45, lw=1.2, marker=".", ms=3, label="median")
    ax.plot(x, best, color="tab:blue", lw=1.5, marker=".", ms=4, label="best of generation")
    ax.step(x, np.minimum.accumulate(best), where="post", color="black", lw=1.2, ls="--",
            label="best so far")
    finite = np.r_[best, med][np.isfinite(np.r_[best, med])]
    if finite.size and finite.min() > 0:
        ax.set_yscale("log")
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel + ("" if ax.get_yscale() == "log" else " (linear scale)"))
    ax.set_title(title or f"Convergence (final best {np.nanmin(best):.4g})", fontsize=10)
    ax.grid(alpha=0.3, which="both")
    ax.legend(frameon=False)
    return fig


def plot_convergence(path, history, ylabel: str, *, xlabel: str = "function evaluations",
                     title: str = "") -> Path:
    """Optimiser convergence: ``history`` rows (evaluations or generation, best, median) with
    the best-so-far envelope; log y when every value is positive."""
    return _save(_convergence_figure(history, ylabel, xlabel, title), path)
