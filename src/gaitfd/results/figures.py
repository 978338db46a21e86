"""The figures and report.html of a results folder. The simulation figures and the report are
always rebuilt from the saved files (``gaitfd report DIR`` and ``gaitfd simulate`` share this code)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..contact.feet_toml import read_feet_toml
from ..inverse import InverseResult
from ..io.sto import read_sto
from ..model.io import read_model_toml
from ..model.kinematics import model_points_trajectory
from ..subject import Subject
from .files import GRF_NAMES, JOINTS
from .folder import read_json
from .summary import OPENSIM_NAMES


def inverse_figures(out: Path, subject: Subject, inv: InverseResult) -> list[Path]:
    from ..analysis.figures import plot_grf, plot_joint_angles, plot_joint_moments

    m, spec = subject.model, subject.trial.spec
    names = [n for n in ("trunk", *JOINTS) if n not in subject.fixed_coords]  # a joint kept neutral: a flat line
    angles = {n: np.rad2deg(subject.z[:, m.coord(n)]) for n in names}
    moments = {n: inv.tau_measured[:, m.coord(n)] for n in JOINTS}
    ref_a = ref_m = None
    if spec.reference_ik is not None:
        ref = read_sto(spec.reference_ik)
        ref_a = {o: (ref.time, ref.data[:, ref.names.index(t)]) for o, t in OPENSIM_NAMES.items() if t in ref.names}
    if spec.reference_id is not None:
        ref = read_sto(spec.reference_id)
        ref_m = {o: (ref.time, ref.data[:, ref.names.index(t + "_moment")]) for o, t in OPENSIM_NAMES.items()
                 if t + "_moment" in ref.names}
    return [
        plot_joint_angles(out / "joint_angles.png", subject.time, angles, ref_a, subject.window),
        plot_joint_moments(out / "joint_moments.png", inv.time, moments, ref_m, subject.window),
        plot_grf(out / "grf_measured_consistent.png", inv.time, inv.unknown_as_nan(inv.measured),
                 inv.unknown_as_nan(inv.consistent),
                 window=subject.window),
    ]


def feet_figure(path: Path, model, feet) -> Path:
    """The feet-boundary figure (the paper's Figure 3) of ``feet`` with the model's heel, toe and
    ankle marked."""
    from ..analysis.figures import plot_feet_boundaries

    pts = dict(zip(model.point_names, model.point_local))
    data, marks = {}, {}
    for f in ("r", "l"):
        shp = feet.shape(f)
        sole = shp.sole(200)
        marks[f] = {"heel": tuple(pts[f"{f}_heel"]), "toe": tuple(pts[f"{f}_toe"]), "ankle": (0.0, 0.0)}
        if shp.toe_m > 0:       # the toe plate, drawn in line with the sole (the foot dorsiflexed)
            hx, hy, beta = shp.hinge()[:3]
            tip = (hx + shp.toe_m * np.cos(beta), hy + shp.toe_m * np.sin(beta))
            sole = np.vstack([sole, tip])
            marks[f][f"toe tip (hinged, ratio {shp.toe_ratio:.2f})"] = tip
        data[f] = (shp.x, shp.y, sole[:, 0], sole[:, 1])
    return plot_feet_boundaries(path, data, marks)


def _z_from(table) -> np.ndarray:
    z = np.array(table.data, float)
    if table.in_degrees:
        z[:, 2:] = np.deg2rad(z[:, 2:])
    return z


def make_figures(out: Path) -> list[Path]:
    """Rebuild every simulation figure and the GIF from the files in ``out``."""
    from ..analysis.animation import stick_gif
    from ..analysis.figures import (
        LEFT_SEGMENTS, SEGMENTS, plot_base_coordinates, plot_coordinate,
        plot_grf, plot_normal_force, plot_stick_figures,
    )

    out = Path(out)
    model = read_model_toml(out / "model.toml")
    ref_t = read_sto(out / "reference_kinematics.sto")
    zr = _z_from(ref_t)
    y2r = read_sto(out / "reference_grf.sto")
    cases, grfs = {}, {}
    for k in (1, 2, 3):
        p = out / f"case{k}_kinematics.sto"
        if p.exists():
            t = read_sto(p)
            cases[k] = (t.time, _z_from(t))
            g = read_sto(out / f"case{k}_grf.sto")
            grfs[k] = (g.time, g.data)
    label = lambda k: f"case {k}"
    figs = [
        plot_base_coordinates(out / "base_coordinates.png", ref_t.time, zr[:, :3],
                              {label(k): (t, z[:, :3]) for k, (t, z) in cases.items()}),
        plot_coordinate(out / "r_hip_angle.png", "r_hip", "deg", ref_t.time, zr[:, model.coord("r_hip")],
                        {label(k): (t, z[:, model.coord("r_hip")]) for k, (t, z) in cases.items()},
                        scale=np.degrees(1.0)),
        plot_normal_force(out / "l_normal_force.png", "l", y2r.time, y2r.data[:, 3],
                          {label(k): (t, d[:, GRF_NAMES.index("l_fy")]) for k, (t, d) in grfs.items()}),
    ]
    if (out / "grf.sto").exists() and grfs:
        g = read_sto(out / "grf.sto")
        meas = {f: g.data[:, [g.names.index(f"{f}_{c}") for c in ("fx", "fy", "px", "mz")]] for f in ("r", "l")}
        cons = {f: g.data[:, [g.names.index(f"{f}_{c}_consistent") for c in ("fx", "fy", "px", "mz")]] for f in ("r", "l")}
        sim = {label(k): (t, {f: d[:, 4 * i:4 * i + 4] for i, f in enumerate(("r", "l"))}) for k, (t, d) in grfs.items()}
        figs.append(plot_grf(out / "grf.png", g.time, meas, cons, sim, window=(ref_t.time[0], ref_t.time[-1])))
    if (out / "feet.toml").exists():
        figs.append(feet_figure(out / "feet_boundaries.png", model, read_feet_toml(out / "feet.toml")))
    show = 2 if 2 in cases else (min(cases) if cases else None)
    ref_pts = model_points_trajectory(model, zr)
    if show is not None:
        t, z = cases[show]
        n = len(t)
        sim_pts = model_points_trajectory(model, z)
        step = max(1, int(round(0.1 / (t[1] - t[0]))))
        figs.append(plot_stick_figures(out / "stick_figures.png", SEGMENTS, ref_pts[:n], sim_pts, t, every=step,
                                       sim_label=f"case {show}", left_segments=LEFT_SEGMENTS,
                                       title=f"Case {show} (colour) vs reference (grey)", spread_m=0.4))
        figs.append(stick_gif(out / "walk.gif", SEGMENTS, ref_pts[:n], sim_pts, t, fps=25,
                              title=f"gaitfd case {show} vs reference", sim_label=f"case {show}",
                              left_segments=LEFT_SEGMENTS))
    return figs


def rebuild_report(out: Path, figures: bool = True) -> Path:
    """Figures (simulation ones when case files exist) and report.html from the saved files;
    ``figures=False``: the report alone, with the figures already in ``out`` (none made)."""
    from ..analysis.report import write_report

    out = Path(out)
    summary = read_json(out / "summary.json")
    if not figures:
        figs = [p for p in sorted(out.glob("*.png")) + sorted(out.glob("*.gif"))]
        return write_report(out / "report.html", f"gaitfd: {summary.get('trial', '')}", summary, figs,
                            summary.get("settings", {}))
    figs = []
    for name in ("joint_angles.png", "joint_moments.png", "grf_measured_consistent.png"):
        if (out / name).exists():
            figs.append(out / name)
    if (out / "reference_kinematics.sto").exists():
        figs = make_figures(out) + figs
    for name in ("convergence_weights.png", "convergence_weights_loop.png", "convergence_feet.png",
                 "convergence_feet_loop.png"):
        if (out / name).exists():
            figs.append(out / name)
    settings = summary.get("settings", {})
    return write_report(out / "report.html", f"gaitfd: {summary.get('trial', '')}", summary, figs, settings)
