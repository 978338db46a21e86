"""Shared look of every figure: colours, sizes, labels, checks and the atomic PNG writer.

Only the object-oriented matplotlib API is used (``Figure`` + the Agg canvas, never pyplot), so
nothing needs a display and no global figure state leaks between calls.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from gaitfd.io.atomic import atomic_path

DPI = 130
REF_COLOR = "black"
REF2_COLOR = "0.55"          # a second reference (e.g. motion-consistent GRF) / left side of a ref
WINDOW_COLOR = "#e8dcc0"     # analysis-window shading (pale sand: neither grey nor a case colour)
# simulation colours: the tab10 cycle without its grey
SIM_COLORS = ("tab:blue", "tab:orange", "tab:green", "tab:red", "tab:purple", "tab:brown",
              "tab:pink", "tab:olive", "tab:cyan")


SIDE = {"r": "Right", "l": "Left"}
POSITIVE = {"hip": "flexion", "knee": "extension", "ankle": "dorsiflexion", "shoulder": "flexion",
            "elbow": "extension"}
ANGLE_ORDER = ("hip", "knee", "ankle", "shoulder", "elbow")


def save(fig: Figure, path: str | os.PathLike) -> Path:
    path = Path(path)
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format=path.suffix.lstrip(".").lower() or "png", dpi=DPI,
                    facecolor="white")
    return path


def new_figure(w_in: float, h_in: float) -> Figure:
    fig = Figure(figsize=(w_in, h_in), layout="constrained")
    fig.get_layout_engine().set(h_pad=0.05, w_pad=0.05)
    return fig


def series(what: str, t, v, ncols: int | None = None) -> tuple[np.ndarray, np.ndarray]:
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


def base_name(name: str) -> str:
    return name[: -len("_moment")] if name.endswith("_moment") else name


def coordinate_label(name: str, quantity: str = "") -> str:
    """A human label for a coordinate name, with its positive direction: 'Right hip (+ flexion)'."""
    name = base_name(name)
    side, _, joint = name.partition("_")
    q = f" {quantity}" if quantity else ""
    if side in SIDE and joint:
        plus = POSITIVE.get(joint)
        return f"{SIDE[side]} {joint}{q}" + (f" (+ {plus})" if plus else "")
    if name == "trunk":
        return f"Trunk{q} (+ backward lean)"
    if name == "neck":
        return f"Neck{q} (+ extension)"
    return f"{name}{q}"


def grid_names(names: Sequence[str]) -> list[list[str | None]]:
    """Rows of two panels (right | left) for paired joints, then the unpaired ones two per row."""
    names = [base_name(n) for n in names]
    rows: list[list[str | None]] = []
    used: set[str] = set()
    for joint in ANGLE_ORDER:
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


def shade(ax, window, label=None):
    if window is not None:
        ax.axvspan(float(window[0]), float(window[1]), color=WINDOW_COLOR, alpha=0.6, lw=0,
                   zorder=0, label=label)


def figure_legend(fig: Figure, axes) -> None:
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


def case_colors(labels) -> dict[str, str]:
    return {lab: SIM_COLORS[k % len(SIM_COLORS)] for k, lab in enumerate(labels)}


def time_limits(ax, *ts, window=None):
    """The x axis over the data's times (s); with ``window`` (t0, t1) s, at most the window and
    max(0.5 s, half its length) either side (a long record would make the window a sliver)."""
    ts = [np.asarray(t, float) for t in ts if t is not None and np.size(t)]
    if ts:
        lo = min(float(t.min()) for t in ts)
        hi = max(float(t.max()) for t in ts)
        if window is not None:
            margin = max(0.5, 0.5 * (window[1] - window[0]))
            lo, hi = max(lo, window[0] - margin), min(hi, window[1] + margin)
        if hi > lo:
            ax.set_xlim(lo, hi)

