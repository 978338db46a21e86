"""One self-contained HTML report of a run: summary tables, settings and every figure inlined.

The file has no external resource at all (images and the GIF are base64 ``data:`` URIs, the CSS
is inline, there are no links), so it can be mailed or archived alone. Every piece of text that
comes from the run (trial name, settings, captions, table cells) goes through ``html.escape``.
"""

from __future__ import annotations

import base64
import datetime as _dt
import html
import json
import math
import os
from collections.abc import Mapping, Sequence
from pathlib import Path

from gaitfd import __version__
from gaitfd.io.atomic import atomic_write_text

_MIME = {".png": "image/png", ".gif": "image/gif", ".jpg": "image/jpeg", ".jpeg": "image/jpeg",
         ".svg": "image/svg+xml", ".webp": "image/webp"}

#: Captions for the figure files the pipeline writes (by file stem); others get their stem.
CAPTIONS = {
    "joint_angles": "Joint angles (deg) from gaitfd's planar inverse kinematics vs OpenSim IK; "
                    "the analysis window is shaded.",
    "joint_moments": "Joint moments (N·m) from gaitfd's inverse dynamics vs OpenSim ID.",
    "grf": "Ground reaction forces per foot (N): measured, motion-consistent (inverse dynamics) "
           "and simulated.",
    "base_coordinates": "Base body coordinates (hip x, y in m; trunk angle in deg) of each case "
                        "vs the reference (paper's Figure 4).",
    "r_hip_angle": "Right hip angle (deg) of each case vs the reference (paper's Figure 5).",
    "l_normal_force": "Left foot normal ground reaction force (N) of each case vs the reference "
                      "(paper's Figure 6).",
    "feet_boundaries": "Calibrated sole splines and their control ordinates in the foot frames "
                       "(paper's Figure 3).",
    "stick_figures": "Stick figures of the simulation (colour) vs the reference (grey) along "
                     "the walk (paper's Figure 7).",
    "walk": "Animated stick figure: simulation (colour) vs reference (grey).",
    "convergence": "Optimiser convergence: best and median cost per generation, and the best "
                   "so far.",
}

_CSS = """
body { font-family: -apple-system, "Segoe UI", Helvetica, Arial, sans-serif; margin: 2em auto;
       max-width: 1100px; color: #222; line-height: 1.4; padding: 0 1em; }
h1 { font-size: 1.6em; margin-bottom: 0.2em; }
h2 { font-size: 1.25em; border-bottom: 1px solid #ccc; padding-bottom: 0.2em; margin-top: 1.8em; }
.meta { color: #555; margin-top: 0; }
table { border-collapse: collapse; margin: 0.6em 0 1.2em; font-size: 0.92em; }
caption { text-align: left; font-weight: 600; padding-bottom: 0.3em; }
th, td { border: 1px solid #d0d0d0; padding: 0.25em 0.6em; }
th { background: #f2f2f2; text-align: left; }
td.num { text-align: right; font-variant-numeric: tabular-nums; }
tr.fail td { background: #fdecea; }
figure { margin: 1.2em 0; }
figure img { max-width: 100%; border: 1px solid #e5e5e5; }
figcaption { color: #444; font-size: 0.92em; margin-top: 0.3em; }
pre { background: #f7f7f7; padding: 0.8em; overflow-x: auto; font-size: 0.85em; }
.note { color: #666; font-style: italic; }
"""


# --------------------------------------------------------------------------------------------
# formatting
# --------------------------------------------------------------------------------------------

def fmt(v) -> str:
    """A table cell's text: numbers to 4 significant digits, booleans as yes/no, None as —."""
    if v is None:
        return "—"
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if math.isnan(v):
            return "nan"
        if math.isinf(v):
            return "inf" if v > 0 else "−inf"
        if v == 0.0:
            return "0"
        return f"{v:.4g}"
    if isinstance(v, (list, tuple)):
        return ", ".join(fmt(x) for x in v)
    return str(v)


def _is_number(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def _table(caption: str, header: Sequence, rows: Sequence[Sequence], row_classes=None) -> str:
    e = html.escape
    out = ["<table>", f"<caption>{e(str(caption))}</caption>" if caption else "", "<tr>"]
    out += [f"<th>{e(str(h))}</th>" for h in header]
    out.append("</tr>")
    for k, row in enumerate(rows):
        cls = row_classes[k] if row_classes else ""
        out.append(f'<tr class="{e(cls)}">' if cls else "<tr>")
        for v in row:
            num = ' class="num"' if _is_number(v) else ""
            out.append(f"<td{num}>{e(fmt(v))}</td>")
        out.append("</tr>")
    out.append("</table>")
    return "".join(out)


def _flatten(d: Mapping, prefix: str = "") -> list[tuple[str, object]]:
    items = []
    for k, v in d.items():
        key = f"{prefix}{k}"
        if isinstance(v, Mapping) and v:
            items += _flatten(v, key + ".")
        else:
            items.append((key, v))
    return items


def _case_sort_key(k: str):
    return (0, int(k), "") if str(k).isdigit() else (1, 0, str(k))


# --------------------------------------------------------------------------------------------
# sections
# --------------------------------------------------------------------------------------------

def _cases_section(cases: Mapping) -> str:
    keys = sorted(cases, key=_case_sort_key)
    notes = any(any(n in cases[k] for n in ("message", "failure", "reason")) for k in keys)
    header = ["case", "completed", "simulated (s)", "rmse_m (m)", "realtime factor (×)",
              "max base residual"] + (["note"] if notes else [])
    rows, classes = [], []
    for k in keys:
        c = cases[k]
        row = [f"case {k}" if str(k).isdigit() else k, c.get("completed"), c.get("simulated_s"),
               c.get("rmse_m"), c.get("realtime_factor"), c.get("max_base_residual")]
        if notes:
            row.append(c.get("message", c.get("failure", c.get("reason", ""))))
        rows.append(row)
        classes.append("" if c.get("completed", True) else "fail")
    parts = ["<h2>Forward dynamic analysis</h2>",
             _table("Point RMSE of each case (the paper's Table 3: RMS over time and over all "
                    "model points, both coordinates); realtime factor = simulated time / wall "
                    "time", header, rows, classes)]
    # per-coordinate errors: one column per case
    for field, caption in (("coordinate_rmse", "RMSE per coordinate (x, y in cm; angles in deg)"),
                           ("grf_rmse_N", "GRF RMSE vs the measured forces (N, both feet pooled)"),
                           ("grf_rmse_vs_consistent_N", "GRF RMSE vs the motion-consistent forces (N)"),
                           ("vertical_force_rmse_percent_bw", "Vertical GRF RMSE vs measured (% body weight)"),
                           ("joint_torque_rmse_Nm", "Joint torque RMSE vs inverse dynamics with the "
                                                    "consistent forces (N·m)")):
        with_field = [k for k in keys if isinstance(cases[k].get(field), Mapping)
                      and cases[k][field]]
        if not with_field:
            continue
        names: list[str] = []
        for k in with_field:
            names += [n for n in cases[k][field] if n not in names]
        rows = [[n] + [cases[k][field].get(n) for k in with_field] for n in names]
        parts.append(_table(caption, [""] + [f"case {k}" for k in with_field], rows))
    return "".join(parts)


def _inverse_section(summary: Mapping) -> str:
    parts = []
    inv = summary.get("inverse_dynamics")
    if isinstance(inv, Mapping) and inv:
        parts.append("<h2>Inverse dynamics</h2>")
        scalars = [(k, v) for k, v in inv.items() if not isinstance(v, Mapping)]
        if scalars:
            parts.append(_table("", ["quantity", "value"], scalars))
        for k, v in inv.items():
            if isinstance(v, Mapping) and v:
                parts.append(_table(k, ["name", "value"], list(v.items())))
    feet = summary.get("feet")
    if isinstance(feet, Mapping) and feet:
        parts.append("<h2>Feet calibration</h2>")
        parts.append(_table("Contact model vs the motion-consistent ground reactions",
                            ["quantity", "value"], _flatten(feet)))
    return "".join(parts)


def _figure_html(fig) -> str:
    if isinstance(fig, (tuple, list)):
        p, caption = Path(fig[0]), str(fig[1])
    else:
        p = Path(fig)
        caption = CAPTIONS.get(p.stem) or next(
            (c for k, c in CAPTIONS.items() if k in p.stem), p.stem.replace("_", " ").capitalize())
    mime = _MIME.get(p.suffix.lower())
    if mime is None:
        raise ValueError(f"figures: {p}: not an image format the report can inline")
    data = base64.b64encode(p.read_bytes()).decode("ascii")
    e = html.escape
    return (f'<figure><img alt="{e(caption)}" src="data:{mime};base64,{data}">'
            f"<figcaption>{e(caption)} <span class=\"note\">({e(p.name)})</span></figcaption>"
            "</figure>")


# --------------------------------------------------------------------------------------------
# the report
# --------------------------------------------------------------------------------------------

def render_report(title: str, summary: Mapping, figures: Sequence = (),
                  settings: Mapping | None = None, tables: Sequence = (),
                  date: str | None = None) -> str:
    """The report's HTML text (see :func:`write_report`)."""
    e = html.escape
    summary = summary or {}
    date = date or _dt.datetime.now().astimezone().strftime("%Y-%m-%d %H:%M %Z").strip()
    trial = summary.get("trial", "—")
    meta = [f"trial <b>{e(str(trial))}</b>", f"date {e(date)}", f"gaitfd {e(__version__)}"]
    win = summary.get("window")
    if isinstance(win, Mapping) and "start_s" in win and "end_s" in win:
        meta.append(f"analysis window {e(fmt(win['start_s']))}–{e(fmt(win['end_s']))} s")
    parts = ["<!DOCTYPE html>", '<html lang="en"><head><meta charset="utf-8">',
             '<meta name="viewport" content="width=device-width, initial-scale=1">',
             f"<title>{e(str(title))}</title><style>{_CSS}</style></head><body>",
             f"<h1>{e(str(title))}</h1>", f'<p class="meta">{" · ".join(meta)}</p>']
    cases = summary.get("cases")
    if isinstance(cases, Mapping) and cases:
        parts.append(_cases_section(cases))
    else:
        parts.append('<p class="note">No forward dynamic analysis in this run yet '
                     "(inverse analysis only).</p>")
    parts.append(_inverse_section(summary))
    if tables:
        parts.append("<h2>Tables</h2>")
        for caption, header, rows in tables:
            parts.append(_table(caption, header, rows))
    if figures:
        parts.append("<h2>Figures</h2>")
        parts += [_figure_html(f) for f in figures]
    if settings:
        parts.append("<h2>Settings</h2>")
        parts.append(_table("", ["setting", "value"], _flatten(settings)))
    parts.append("<h2>summary.json</h2>")
    parts.append(f"<details><summary>show</summary><pre>"
                 f"{e(json.dumps(summary, indent=2, default=str))}</pre></details>")
    parts.append("</body></html>\n")
    return "\n".join(p for p in parts if p)


def write_report(path: str | os.PathLike, title: str, summary: Mapping, figures: Sequence = (),
                 settings: Mapping | None = None, tables: Sequence = ()) -> Path:
    """Write ONE self-contained HTML report and return its Path.

    ``summary`` is the content of ``summary.json`` (``cases`` optional: an inverse-only run is
    fine); ``figures`` image paths (PNG/GIF/…, inlined as base64; a ``(path, caption)`` pair sets
    the caption, otherwise :data:`CAPTIONS` or the file name gives it); ``settings`` the run's
    settings (nested dicts are flattened to dotted keys); ``tables`` extra ``(caption, header,
    rows)`` tables.
    """
    return atomic_write_text(path, render_report(title, summary, figures, settings, tables))
