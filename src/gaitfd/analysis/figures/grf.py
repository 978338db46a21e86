"""Ground reaction forces per foot: measured, motion-consistent and simulated."""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from .style import (
    REF2_COLOR, REF_COLOR, SIDE, case_colors, figure_legend, new_figure, save, series, shade,
    time_limits,
)


def _cop_masked(w: np.ndarray, min_fy: float) -> np.ndarray:
    px = w[:, 2].copy()
    px[~(w[:, 1] > min_fy)] = np.nan
    return px


def _unknown_spans(t: np.ndarray, fy: np.ndarray) -> list[tuple[float, float]]:
    """(start, end) s of the runs where the measured force is NaN (not known)."""
    edges = np.flatnonzero(np.diff(np.r_[0, np.isnan(fy).astype(np.int8), 0]))
    return [(float(t[a]), float(t[b - 1])) for a, b in zip(edges[::2], edges[1::2])]


def _grf_figure(time, measured, consistent, simulated, show_cop, window, min_fy_cop) -> Figure:
    feet = list(measured)
    if not feet:
        raise ValueError("measured: no feet")
    meas = {f: series(f"measured['{f}']", time, w, 4) for f, w in measured.items()}
    cons = {}
    if consistent is not None:
        if isinstance(consistent, tuple):
            tc, consistent = consistent
        else:
            tc = time
        cons = {f: series(f"consistent['{f}']", tc, w, 4) for f, w in consistent.items()}
    sims = {}
    for lab, (ts, d) in (simulated or {}).items():
        sims[lab] = {f: series(f"simulated['{lab}']['{f}']", ts, w, 4) for f, w in d.items()}
    colors = case_colors(sims)
    rows = [("fy", 1, "vertical force (N)"), ("fx", 0, "horizontal force (N)")]
    if show_cop:
        rows.append(("px", 2, "CoP x (m)"))
    if sims:  # error bands: simulated − measured, per case, with its RMS
        rows += [("dfy", 1, "vertical error (N)\nsimulated − measured"),
                 ("dfx", 0, "horizontal error (N)\nsimulated − measured")]
    fig = new_figure(4.5 * len(feet), 1.0 + 2.3 * len(rows))
    axes = fig.subplots(len(rows), len(feet), sharex=True, squeeze=False)
    for c, foot in enumerate(feet):
        for r, (key, col, ylabel) in enumerate(rows):
            ax = axes[r, c]
            shade(ax, window, "analysis window")
            for a, b in _unknown_spans(meas[foot][0], meas[foot][1][:, 1]):
                ax.axvspan(a, b, facecolor="none", edgecolor="0.6", hatch="//", lw=0, zorder=0,
                           label="plates' force not known")

            def y(w, col=col):
                return _cop_masked(w, min_fy_cop) if col == 2 else w[:, col]

            t, w = meas[foot]
            if key.startswith("d"):
                for lab, d in sims.items():
                    if foot in d:
                        ts, ws = d[foot]
                        e = ws[:, col] - np.interp(ts, t, w[:, col])
                        known = np.isfinite(e)   # a measured force not known (NaN) is left out
                        rms = float(np.sqrt(np.mean(e[known] ** 2))) if known.any() else float("nan")
                        ax.fill_between(ts, 0.0, e, color=colors[lab], alpha=0.35, lw=0)
                        ax.plot(ts, e, color=colors[lab], lw=0.6)
                        ax.text(0.99, 0.97 - 0.11 * list(sims).index(lab), f"{lab}: RMS {rms:.0f} N",
                                transform=ax.transAxes, ha="right", va="top", fontsize=7, color=colors[lab])
                ax.axhline(0.0, color="0.5", lw=0.6)
                ax.set_ylabel(ylabel)
                ax.grid(alpha=0.3)
                time_limits(ax, t, window=window)
                continue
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
                ax.set_title(f"{SIDE.get(foot, foot)} foot", fontsize=11)
            time_limits(ax, t, window=window)
        axes[-1, c].set_xlabel("time (s)")
    if show_cop:
        axes[-1, 0].annotate(f"CoP shown where vertical force > {min_fy_cop:g} N",
                             (0.01, 0.02), xycoords="axes fraction", fontsize=7, color="0.4")
    fig.suptitle("Ground reaction forces")
    figure_legend(fig, axes)
    return fig


def plot_grf(path, time, measured: Mapping, consistent=None, simulated: Mapping | None = None,
             *, show_cop: bool = False, window=None, min_fy_cop: float = 20.0) -> Path:
    """Vertical and horizontal GRF (N) per foot vs time (s), optionally the CoP x (m).

    ``measured`` {foot: (n, 4) [fx, fy, px, mz]} on ``time`` (n,); ``consistent`` the same on
    ``time`` or a ``(t, {foot: (m, 4)})`` tuple (drawn grey dashed); ``simulated`` {label: (t,
    {foot: (k, 4)})} in colour. NaN (a force not known) is drawn as a gap, hatched. Feet are
    columns in the order of ``measured`` ("r", "l" titled Right/Left)."""
    return save(_grf_figure(time, measured, consistent, simulated, show_cop, window, min_fy_cop),
                 path)
