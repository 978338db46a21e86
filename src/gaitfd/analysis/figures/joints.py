"""Joint angles and joint moments: a grid of panels, right | left per joint."""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

from matplotlib.figure import Figure

from .style import (
    REF_COLOR, SIM_COLORS, base_name, coordinate_label, figure_legend, grid_names, new_figure, save,
    series, shade, time_limits,
)


def _joint_grid_figure(time, values: Mapping, reference: Mapping | None, window, quantity: str,
                       unit: str, label: str, ref_label: str, title: str) -> Figure:
    if not values:
        raise ValueError(f"no {quantity} to plot")
    data = {}
    for name, v in values.items():
        data[base_name(name)] = series(f"{quantity} '{name}'", time, v)
    ref = {}
    for name, tv in (reference or {}).items():
        tr, vr = tv
        ref[base_name(name)] = series(f"reference '{name}'", tr, vr)
    rows = grid_names(list(data))
    fig = new_figure(9.0, 1.0 + 2.1 * len(rows))
    axes = fig.subplots(len(rows), 2, sharex=True, squeeze=False)
    for r, row in enumerate(rows):
        for c, name in enumerate(row):
            ax = axes[r, c]
            if name is None:
                ax.set_visible(False)
                continue
            t, v = data[name]
            shade(ax, window, "analysis window")
            if name in ref:
                ax.plot(*ref[name], color=REF_COLOR, lw=1.3, label=ref_label)
            ax.plot(t, v, color=SIM_COLORS[0], lw=1.3, label=label)
            ax.set_title(coordinate_label(name, quantity), fontsize=10)
            ax.set_ylabel(f"{quantity} ({unit})")
            ax.grid(alpha=0.3)
            ax.axhline(0.0, color="0.8", lw=0.6, zorder=0)
            time_limits(ax, t, window=window)
    for c in range(2):
        visible = [axes[r, c] for r in range(len(rows)) if axes[r, c].get_visible()]
        if visible:
            visible[-1].set_xlabel("time (s)")
            visible[-1].xaxis.set_tick_params(labelbottom=True)
    if title:
        fig.suptitle(title)
    figure_legend(fig, axes)
    return fig


def plot_joint_angles(path, time, angles_deg: Mapping, reference: Mapping | None = None,
                      window=None, *, label: str = "gaitfd IK", ref_label: str = "OpenSim IK",
                      title: str = "Joint angles") -> Path:
    """Grid of joint angles (deg) vs time (s): paired joints as rows (right | left), then trunk,
    neck and any others. ``angles_deg`` {name: (n,)} on ``time`` (n,); ``reference`` {name:
    (t_ref, values_deg)} drawn in black; ``window`` (t0, t1) s shaded."""
    return save(_joint_grid_figure(time, angles_deg, reference, window, "angle", "deg", label,
                                    ref_label, title), path)


def plot_joint_moments(path, time, moments_Nm: Mapping, reference: Mapping | None = None,
                       window=None, *, label: str = "gaitfd ID", ref_label: str = "OpenSim ID",
                       title: str = "Joint moments") -> Path:
    """Like :func:`plot_joint_angles` for joint moments (N·m); names may carry ``_moment``."""
    return save(_joint_grid_figure(time, moments_Nm, reference, window, "moment", "N·m", label,
                                    ref_label, title), path)
