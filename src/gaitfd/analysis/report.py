"""One self-contained HTML report of a run, read as a paper's results section: the headline per
case first (beside the paper's Table 3 and OpenSim CMC where known), warnings and the analysis
window at the top, then each figure next to the numbers it explains.

The file has no external resource at all (images and the GIF are base64 ``data:`` URIs, the CSS
is inline, there are no links), so it can be mailed or archived alone. Every piece of text that
comes from the run goes through ``html.escape``.
"""

from __future__ import annotations

import datetime as _dt
import math
import os
from collections.abc import Mapping, Sequence
from pathlib import Path

from gaitfd import __version__
from gaitfd.io.atomic import atomic_write_text

from .contact_timing import timing_problems
from .metrics import GRF_WARN_PCT_BW, PEAK_WARN_RATIO, grf_problems
from .report_format import case_sort_key, coordinate_qty, e, get, image, label, number, qty, table

#: The paper's Table 3 (Mouzo et al. 2015): point RMSE of each case (m).
PAPER_TABLE3_M = {"1": 0.1070, "2": 0.0382, "3": 0.4818}
CASE_TEXT = {"1": "the 11 joint angles, exactly (eq. 8)",
             "2": "all 14 coordinates, weighted (eq. 9)",
             "3": "the 14 coordinates and 6 ground reactions (eq. 9)"}

#: Captions for the figure files the pipeline writes (by file stem); others get their stem.
CAPTIONS = {
    "walk": "Animated stick figure: simulation (colour) vs the captured motion (grey).",
    "base_coordinates": "Base body: hip x, y and trunk angle of each case vs the reference "
                        "(paper's Figure 4).",
    "r_hip_angle": "Right hip angle of each case vs the reference (paper's Figure 5).",
    "stick_figures": "Stick figures of the simulation (colour) vs the reference (grey) along "
                     "the walk (paper's Figure 7).",
    "grf": "Ground reaction forces per foot: measured, motion-consistent (inverse dynamics) "
           "and simulated.",
    "l_normal_force": "Left foot normal ground reaction force of each case vs the reference "
                      "(paper's Figure 6).",
    "joint_angles": "Joint angles from gaitfd's planar inverse kinematics (black: OpenSim IK, where "
                    "the trial file gives it); the analysis window is shaded.",
    "joint_moments": "Joint moments from gaitfd's inverse dynamics (black: OpenSim ID, where the "
                     "trial file gives it).",
    "grf_measured_consistent": "Measured vs motion-consistent ground reactions (the correction "
                               "that removes the base residuals).",
    "feet_boundaries": "Sole splines and their control ordinates in the foot frames (paper's "
                       "Figure 3).",
    "convergence_feet": "Feet calibration (GA): best and mean cost per generation, best so far.",
    "convergence_feet_loop": "Feet calibrated in the loop (CMA-ES on simulated case-2 runs): best and "
                             "mean cost per generation, best so far.",
    "convergence_weights": "Case-2 weights (CMA-ES): best and mean objective per generation, best so far.",
    "convergence_weights_loop": "Case-2 weights refined in the loop (CMA-ES on the in-loop cost, the "
                                "calibrated feet fixed): best and mean cost per generation, best so far.",
}
_SECTION_FIGURES = {"headline": ("walk",), "base": ("base_coordinates",),
                    "angles": ("r_hip_angle", "stick_figures"), "grf": ("grf", "l_normal_force"),
                    "ik": ("joint_angles",), "id": ("joint_moments",),
                    "residuals": ("grf_measured_consistent",), "feet": ("feet_boundaries", "convergence_feet", "convergence_feet_loop"),
                    "weights": ("convergence_weights", "convergence_weights_loop")}

_CSS = """
body { font-family: -apple-system, "Segoe UI", Helvetica, Arial, sans-serif; margin: 1.5em auto;
       max-width: 1400px; color: #222; line-height: 1.4; padding: 0 1.2em; }
h1 { font-size: 1.6em; margin-bottom: 0.1em; }
h2 { font-size: 1.25em; border-bottom: 1px solid #ccc; padding-bottom: 0.2em; margin-top: 1.6em; }
h3 { font-size: 1.02em; margin: 0.8em 0 0.3em; }
.meta { color: #555; margin-top: 0.2em; }
.window { background: #f4f7fb; border-left: 4px solid #4a78b5; padding: 0.5em 0.9em; margin: 0.8em 0; }
.warnings { background: #fff6e0; border-left: 4px solid #e0a000; padding: 0.5em 0.9em; margin: 0.8em 0; }
.warnings ul { margin: 0.2em 0; padding-left: 1.2em; }
.pair { display: grid; grid-template-columns: minmax(0, 3fr) minmax(0, 2fr); gap: 1.4em;
        align-items: start; margin: 0.6em 0 1.2em; }
@media (max-width: 900px) { .pair { grid-template-columns: 1fr; } }
table { border-collapse: collapse; margin: 0.3em 0 0.8em; font-size: 0.92em; }
caption { text-align: left; font-weight: 600; padding-bottom: 0.3em; }
th, td { border: 1px solid #d6d6d6; padding: 0.25em 0.6em; vertical-align: top; }
th { background: #f2f2f2; text-align: left; }
td.num { text-align: right; font-variant-numeric: tabular-nums; white-space: nowrap; }
tr.fail td { background: #fdecea; }
tr.peer td { background: #f7f7f7; color: #444; }
table.headline { font-size: 1.0em; }
figure { margin: 0 0 1em; }
figure img { max-width: 100%; border: 1px solid #e5e5e5; }
figcaption { color: #444; font-size: 0.9em; margin-top: 0.3em; }
.file, .note { color: #777; font-size: 0.88em; }
"""


def _figs(figures: Sequence) -> dict[str, tuple[Path, str]]:
    out = {}
    for f in figures:
        p, cap = (Path(f[0]), str(f[1])) if isinstance(f, (tuple, list)) else (Path(f), None)
        out[p.stem] = (p, cap or CAPTIONS.get(p.stem) or p.stem.replace("_", " ").capitalize())
    return out


def _pair(figs: dict, section: str, numbers: str) -> str:
    imgs = "".join(image(*figs.pop(s)) for s in _SECTION_FIGURES.get(section, ()) if s in figs)
    if not imgs:
        return numbers
    return f'<div class="pair"><div>{imgs}</div><div>{numbers}</div></div>'


def _mean(values) -> float | None:
    v = [x for x in values if isinstance(x, (int, float))]
    return sum(v) / len(v) if v else None


def _worst(d: Mapping):
    items = [(k, v) for k, v in (d or {}).items() if isinstance(v, (int, float))]
    return max(items, key=lambda kv: kv[1]) if items else (None, None)


def _status(c: Mapping) -> str:
    if c.get("completed", True):
        return "completed"
    f = c.get("failure") or {}
    word = "lost" if c.get("lost") else "failed"
    return (f"{word} at {number(f.get('time_s'))} s: {f.get('reason', '')}" if f
            else f"{word}: {c.get('message', '')}")


def _residual(c: Mapping) -> str:
    r = c.get("max_base_residual")
    return "none" if r is None else f"none (max {number(r, 2)})"


def _headline(summary: Mapping, cases: Mapping) -> str:
    keys = sorted(cases, key=case_sort_key)
    header = ["case: what it tracks", "status", "tracking RMSE", "paper's Table 3",
              "marker RMSE", "joint-angle RMSE (mean · worst)", "vertical GRF RMSE",
              "residual forces", "speed"]
    rows, classes = [], []
    for k in keys:
        c = cases[k]
        worst, wv = _worst(c.get("joint_angle_rmse_deg"))
        ang = (f"{qty(_mean(c['joint_angle_rmse_deg'].values()), 'deg', 2)} · {qty(wv, 'deg', 2)} "
               f"({label(worst).lower()})" if worst else "—")
        vert = get(c, "grf_percent_bw", "measured", "vertical", "both",
                   default=_mean((c.get("vertical_force_rmse_percent_bw") or {}).values()))
        rf = c.get("realtime_factor")
        rows.append([f"Case {k}: {CASE_TEXT.get(str(k), '')}", _status(c), qty(c.get("rmse_m"), "cm", scale=100),
                     qty(PAPER_TABLE3_M.get(str(k)), "cm", scale=100),
                     qty(get(c, "marker_rmse", "mean_m"), "cm", scale=100), ang, qty(vert, "% BW"),
                     _residual(c), f"{number(rf)}× real time" if rf else "—"])
        classes.append("" if c.get("completed", True) else "fail")
    cmc = summary.get("opensim_cmc")
    if isinstance(cmc, Mapping):
        res = cmc.get("residual_rms") or {}
        rows.append([f"OpenSim CMC, same cycle ({cmc.get('model', 'gait10dof18musc')})",
                     "completed" if cmc.get("completed", True) else "failed",
                     qty(cmc.get("joint_centre_rmse_m"), "cm", scale=100), "—", "—",
                     qty(cmc.get("joint_angle_rmse_mean_deg"), "deg", 2), "— (applies the measured forces)",
                     f"pelvis residuals {qty(res.get('fx_N'), 'N', 2)}, {qty(res.get('fy_N'), 'N', 2)}, "
                     f"{qty(res.get('mz_Nm'), 'N·m', 2)} RMS",
                     f"{number(cmc.get('realtime_factor'), 2)}× real time"])
        classes.append("peer")
    notes = ("Tracking RMSE: RMS over time of the x and y of every model point (joint centres and "
             "segment ends) against the captured motion. Marker RMSE: the model's markers on the "
             "simulated motion vs the captured markers. Vertical GRF: contact-model force vs the "
             "measured one, both feet, in % of body weight. Residual forces: gaitfd applies no force "
             "to the free base; the number is the largest residual of its equations of motion (N or "
             "N·m), the Newton tolerance. Speed: simulated time / wall time.")
    if isinstance(cmc, Mapping):
        notes += f" OpenSim CMC row: {cmc.get('note', '')}"
    return table(header, rows, row_classes=classes, note=notes).replace("<table>", '<table class="headline">', 1)


def _table3(summary: Mapping, cases: Mapping) -> str:
    t3 = summary.get("table3")
    if isinstance(t3, Mapping) and t3.get("rows"):
        rows = [[f"Case {r.get('case', '')}", str(r.get("variant", "")), qty(r.get("rmse_m"), "cm", scale=100),
                 qty(r.get("paper_m"), "cm", scale=100)] for r in t3["rows"]]
        measure, note = str(t3.get("measure", "")), str(t3.get("note", ""))
    else:
        rows = [[f"Case {k}", CASE_TEXT.get(str(k), ""), qty(cases[k].get("rmse_m"), "cm", scale=100),
                 qty(PAPER_TABLE3_M.get(str(k)), "cm", scale=100)] for k in sorted(cases, key=case_sort_key)]
        measure = "RMS over time of the x, y coordinates of all model points vs the captured motion"
        note = "The paper's values are for its own subject and capture."
    return ("<h3>The paper's Table 3</h3>" + table(["case", "variant", "gaitfd", "paper"], rows, caption=measure,
                                                  note=note))


def _warnings(summary: Mapping, cases: Mapping) -> str:
    items = [str(n) for n in summary.get("notes") or []]
    for k in sorted(cases, key=case_sort_key):
        if not cases[k].get("completed", True):
            items.append(f"Case {k} {_status(cases[k])}; its numbers cover the simulated part only.")
    s = summary.get("settings") or {}
    if s.get("feet") == "default":
        items.append("No calibrated feet: the default soles were used (run gaitfd calibrate-feet).")
    if s.get("weights") == "uniform":
        items.append("No case-2 weights: uniform weights were used (run gaitfd tune-weights).")
    if (s.get("budget") or 1.0) < 1.0:
        items.append(f"Calibrated on {s['budget']:g} × the default budget (gaitfd run --budget): "
                     "quicker and less converged than a full run.")
    ct = summary.get("contact_timing") or {}
    if ct and not ct.get("holds", True):
        items.append("Along the captured motion the model's feet do not meet the ground when the plates say: "
                     + "; ".join(timing_problems(ct)) + f" (target ±{number(1000 * ct.get('tolerance_s', 0.02), 0)} "
                     "ms, no contact the plates do not have; contact_timing in summary.json).")
    for k in sorted(cases, key=case_sort_key):
        problems = timing_problems(cases[k].get("contact_timing") or {})
        if problems:
            items.append(f"Case {k}: the simulated feet do not meet the ground when the plates say: "
                         + "; ".join(problems) + " (the case's contact_timing in summary.json).")
        problems = grf_problems(cases[k])
        if problems:
            items.append(f"Case {k}: the simulated ground reactions do not match the plates: " + "; ".join(problems)
                         + f" (warned beyond {GRF_WARN_PCT_BW:.0f} % BW RMS or {PEAK_WARN_RATIO:g} × the measured peak).")
    fixed = get(summary, "ik", "fixed_coordinates") or []
    if fixed:
        items.append("Kept at neutral (no landmarks): " + ", ".join(label(c) for c in fixed) + ".")
    if not items:
        return ""
    return '<div class="warnings"><b>Warnings</b><ul>' + "".join(f"<li>{e(i)}</li>" for i in items) + "</ul></div>"


def _window(summary: Mapping) -> str:
    w = summary.get("window") or {}
    if "start_s" not in w:
        return ""
    t0, t1 = w["start_s"], w["end_s"]
    parts = [f"<b>Analysis window</b> {t0:.3f}–{t1:.3f} s ({t1 - t0:.3f} s)"]
    for f, side in (("r", "right"), ("l", "left")):
        if any(abs(h - t0) < 0.02 for h in get(summary, "events_s", f, "heel_strikes") or []):
            parts.append(f"from a {side} heel strike to the next")
            break
    v = summary.get("belt_speed_mps")
    if v:
        parts.append(f"belt speed {qty(v, 'm/s')} (treadmill motion made overground)")
    elif v is not None:
        parts.append("overground")
    if summary.get("body_mass_kg") is not None:
        parts.append(f"body mass {qty(summary['body_mass_kg'], 'kg')}")
    hold = get(summary, "inputs", "stance_hold")
    if hold:
        mx, slide = hold["max_abs"], hold["loaded_slide_m"]
        angle = max((v for k, v in mx.items() if k not in ("x", "y")), default=0.0)
        mm = {w: " / ".join(f"{1000 * slide[w][f]:.0f}" for f in ("r", "l")) for w in ("before", "after")}
        parts.append(f"stance feet held: the motion moved by at most {1000 * mx['x']:.1f} mm (x), "
                     f"{1000 * mx['y']:.1f} mm (y), {math.degrees(angle):.1f}°; the loaded feet slide "
                     f"{mm['before']} → {mm['after']} mm (r / l)")
    return '<div class="window">' + " · ".join([parts[0]] + [e(p) for p in parts[1:]]) + "</div>"


def render_report(title: str, summary: Mapping, figures: Sequence = (),
                  settings: Mapping | None = None, tables: Sequence = (), date: str | None = None) -> str:
    """The report's HTML text (see :func:`write_report`)."""
    from . import report_sections as S

    summary = summary or {}
    figs = _figs(figures)
    date = date or _dt.datetime.now().astimezone().strftime("%Y-%m-%d %H:%M %Z").strip()
    meta = [f"trial <b>{e(summary.get('trial', '—'))}</b>", f"{e(date)}", f"gaitfd {e(__version__)}"]
    parts = ["<!DOCTYPE html>", '<html lang="en"><head><meta charset="utf-8">',
             '<meta name="viewport" content="width=device-width, initial-scale=1">',
             f"<title>{e(title)}</title><style>{_CSS}</style></head><body>",
             f"<h1>{e(title)}</h1>", f'<p class="meta">{" · ".join(meta)}</p>']
    cases = summary.get("cases") if isinstance(summary.get("cases"), Mapping) else {}
    parts.append(_warnings(summary, cases))
    parts.append(_window(summary))
    if cases:
        parts.append("<h2>Forward dynamic analysis: headline</h2>")
        parts.append(_headline(summary, cases))
        parts.append(_pair(figs, "headline", _table3(summary, cases)))
        parts.append(S.tracking_sections(figs, cases, _pair, get(summary, "contact_timing", "captured_stance_slip_m")))
    else:
        parts.append('<p class="note">No forward dynamic analysis in this run yet (inverse analysis only).</p>')
    parts.append(S.inverse_sections(figs, summary, _pair))
    parts.append(S.calibration_sections(figs, summary, _pair))
    for caption, header, rows in tables:
        parts.append(table(header, rows, caption=caption))
    if figs:
        parts.append("<h2>Other figures</h2>" + "".join(image(*v) for v in figs.values()))
    parts.append(S.settings_section(settings or summary.get("settings") or {}))
    parts.append("</body></html>\n")
    return "\n".join(p for p in parts if p)


def write_report(path: str | os.PathLike, title: str, summary: Mapping, figures: Sequence = (),
                 settings: Mapping | None = None, tables: Sequence = ()) -> Path:
    """Write ONE self-contained HTML report and return its Path.

    ``summary`` is the content of ``summary.json`` (``cases`` optional: an inverse-only run is
    fine); ``figures`` image paths (PNG/GIF/…, inlined as base64; a ``(path, caption)`` pair sets
    the caption, otherwise :data:`CAPTIONS` or the file name gives it), placed beside the numbers
    they explain by file stem; ``settings`` the run's settings; ``tables`` extra ``(caption,
    header, rows)`` tables.
    """
    return atomic_write_text(path, render_report(title, summary, figures, settings, tables))


__all__ = ["CAPTIONS", "PAPER_TABLE3_M", "coordinate_qty", "render_report", "write_report"]
