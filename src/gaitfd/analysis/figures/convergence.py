"""Optimiser convergence: best and mean per generation, best so far."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from .style import new_figure, save


def _convergence_figure(history, ylabel, xlabel, title) -> Figure:
    h = np.asarray(history, dtype=float)
    if h.ndim != 2 or h.shape[1] != 3 or h.shape[0] == 0:
        raise ValueError(f"history: shape {h.shape}, expected (n, 3) rows (x, best, mean)")
    x, best, med = h.T
    fig = new_figure(7.0, 4.2)
    ax = fig.add_subplot()
    ax.plot(x, med, color="tab:blue", alpha=0.45, lw=1.2, marker=".", ms=3, label="mean of generation")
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
    """Optimiser convergence: ``history`` rows (evaluations or generation, that generation's best,
    its mean) with the best-so-far envelope; log y when every value is positive."""
    return save(_convergence_figure(history, ylabel, xlabel, title), path)


def history_rows(history: dict) -> np.ndarray:
    """``plot_convergence`` rows from an optimiser history (``gaitfd.calibrate.optimize``)."""
    return np.c_[history["evaluations"], history["gen_best"], history["gen_mean"]]
