"""The report's sections after the headline: each figure family with the numbers it explains
(tracking, joint angles, ground reactions, torques; the inverse stage vs OpenSim; calibration;
settings). ``pair(figs, section, numbers_html)`` puts a section's figures beside its numbers."""

from __future__ import annotations

from collections.abc import Mapping

from .metrics import worst_landing
from .report_format import case_sort_key, coordinate_qty, e, get, label, number, qty, table

_BASE = ("x", "y", "trunk")
_FEET = ("r", "l")


def _case_columns(cases: Mapping, field: str) -> tuple[list[str], list[str]]:
    keys = [k for k in sorted(cases, key=case_sort_key) if isinstance(cases[k].get(field), Mapping)]
    names: list[str] = []
    for k in keys:
        names += [n for n in cases[k][field] if n not in names]
    return keys, names


def tracking_sections(figs: dict, cases: Mapping, pair, captured_slip=None) -> str:
    """Base, joint-angle, ground-reaction and torque sections; ``captured_slip`` {foot: m}: the
    captured motion's own stance slip, beside the simulated ones."""
    parts = []
    keys, names = _case_columns(cases, "coordinate_rmse")
    head = [""] + [f"case {k}" for k in keys]
    if keys:
        rows = [[label(n)] + [coordinate_qty(n, cases[k]["coordinate_rmse"].get(n)) for k in keys]
                for n in names if n in _BASE]
        parts.append("<h2>Base body (the free, unactuated coordinates)</h2>")
        parts.append(pair(figs, "base", table(head, rows, caption="RMSE vs the reference")))
    keys, names = _case_columns(cases, "joint_angle_rmse_deg")
    if keys:
        rows = [[label(n)] + [qty(cases[k]["joint_angle_rmse_deg"].get(n), "deg", 2) for k in keys]
                for n in names if n != "trunk"]
        mk = [[nm] + [qty(get(cases[k], "marker_rmse", "per_marker_m", nm), "cm", 2, 100)
                                       for k in keys]
              for nm in (get(cases[keys[0]], "marker_rmse", "per_marker_m") or {})]
        mean = [["Marker RMSE, all markers"] + [qty(get(cases[k], "marker_rmse", "mean_m"), "cm", 3, 100)
                                                 for k in keys]]
        parts.append("<h2>Joint angles and markers</h2>")
        per = table(head, mk)
        parts.append(pair(figs, "angles", table(head, rows, caption="Joint-angle RMSE vs the reference")
                          + table(head, mean, caption="Simulated motion vs the captured markers")
                          + (f"<details><summary>per marker</summary>{per}</details>" if mk else "")))
    parts.append(_grf_section(figs, cases, pair, captured_slip))
    keys, names = _case_columns(cases, "joint_torque_rmse_Nm")
    if keys:
        rows = [[label(n)] + [qty(cases[k]["joint_torque_rmse_Nm"].get(n), "N·m") for k in keys] for n in names]
        parts.append("<h2>Joint torques</h2>")
        parts.append(table(head, rows, caption="Joint torque RMSE vs inverse dynamics with the "
                                               "motion-consistent ground reactions"))
    return "".join(parts)


def _grf_section(figs: dict, cases: Mapping, pair, captured_slip=None) -> str:
    keys = [k for k in sorted(cases, key=case_sort_key) if isinstance(cases[k].get("grf_percent_bw"), Mapping)]
    if not keys:
        return ""
    head = [""] + [f"case {k}" for k in keys]
    tables = []
    for against, caption in (("measured", "GRF RMSE vs the measured forces (% body weight)"),
                             ("consistent", "GRF RMSE vs the motion-consistent forces (% body weight)")):
        rows = []
        for comp, word in (("vertical", "Vertical"), ("horizontal", "Horizontal")):
            for f in (*_FEET, "both"):
                where = "both feet" if f == "both" else label(f).lower()
                rows.append([f"{word}, {where}"] + [qty(get(cases[k], "grf_percent_bw", against, comp, f), "% BW")
                                                    for k in keys])
        for f in _FEET:
            rows.append([f"Centre of pressure, {label(f).lower()}"]
                        + [qty(get(cases[k], "grf_percent_bw", against, "cop_rmse_m", f), "cm", 3, 100)
                           for k in keys])
        tables.append(table(head, rows, caption=caption))
    peaks = [[f"Peak vertical force, {label(f).lower()}"]
             + [qty(get(cases[k], "peak_vertical_force_N", f), "N") for k in keys] for f in _FEET]
    for field, word in (("peak_vertical_force_ratio", "Peak vertical force ÷ measured"),
                        ("start_peak_vertical_force_ratio", "First 50 ms: peak ÷ measured")):
        peaks += [[f"{word}, {label(f).lower()}"] + [qty(get(cases[k], field, f), "×") for k in keys] for f in _FEET]
    peaks += [[f"Later landings: worst first 50 ms ÷ measured, {label(f).lower()}"]
              + [_worst_landing(get(cases[k], "landing_peak_vertical_force_ratio", f)) for k in keys] for f in _FEET]
    peaks += [[f"Stance slip (largest), {label(f).lower()}"]
              + [qty(get(cases[k], "stance_slip_m", f), "mm", 2, 1000) for k in keys] for f in _FEET]
    peaks.append(["Contact timing, worst heel strike or toe-off"]
                 + [qty(get(cases[k], "contact_timing", "max_abs_error_s"), "ms", 2, 1000) for k in keys])
    peaks += [[f"In contact while the plate reads zero, {label(f).lower()}"]
              + [qty(get(cases[k], "contact_timing", f, "contact_while_unloaded_s"), "ms", 2, 1000) for k in keys]
              for f in _FEET]
    peaks.append(["Feet on the ground when the plates say"]
                 + [{True: "yes", False: "no"}.get(get(cases[k], "contact_timing", "holds"), "—") for k in keys])
    slip = ("Stance slip: the sliding path of the foot's material point under the centre of pressure "
            "per stance loaded above 10 % of body weight")
    if isinstance(captured_slip, Mapping):
        slip += (" (the captured motion itself on these soles: "
                 + ", ".join(f"{label(f).lower()} {qty(captured_slip.get(f), 'mm', 2, 1000)}" for f in _FEET) + ")")
    tables.append(table(head, peaks, caption="Peaks, the start's and the landings' peaks, stance slip, contact timing",
                        note="Centre of pressure: RMS distance where both the simulated and the reference "
                             "vertical force exceed 10 % of body weight. " + slip + ". Contact timing: the "
                             "simulated feet against the plates (normal force above 2 % of body weight), "
                             "every heel strike and toe-off within ±20 ms and no contact the plates do not "
                             "have for a yes."))
    return "<h2>Ground reactions</h2>" + pair(figs, "grf", "".join(tables))


def _worst_landing(landings) -> str:
    """"1.9 × at 1.25 s" for the worst of a foot's landings ([{"time_s", "ratio"}]), "—" for none."""
    worst = worst_landing(landings)
    return "—" if worst is None else f"{qty(worst['ratio'], '×')} at {worst['time_s']:.2f} s"


def inverse_sections(figs: dict, summary: Mapping, pair) -> str:
    parts = []
    ik = summary.get("ik") or {}
    ref = summary.get("reference") or {}
    if ik or ref.get("ik_vs_reference"):
        rows = [["Markers, mean RMSE", qty(ik.get("mean_marker_rmse_m"), "cm", 3, 100)],
                ["Landmarks (joint centres), mean RMSE", qty(ik.get("mean_landmark_rmse_m"), "cm", 3, 100)]]
        numbers = table(["inverse kinematics", ""], rows)
        ikr = ref.get("ik_vs_reference") or {}
        if ikr:
            numbers += table(["joint", "correlation r", "RMS difference", "mean offset"],
                             [[label(j), number(v.get("r")), qty(v.get("rms_diff_deg"), "deg", 2),
                               qty(v.get("mean_offset_deg"), "deg", 2)] for j, v in ikr.items()],
                             caption="vs OpenSim IK (the hip offset is the models' different pelvis)")
        parts.append("<h2>Inverse stage: kinematics</h2>" + pair(figs, "ik", numbers))
    idr = ref.get("id_vs_reference_window") or {}
    peaks = get(summary, "inverse_dynamics", "joint_moment_peak_Nm") or {}
    if idr or peaks:
        numbers = ""
        if idr:
            numbers += table(["joint", "correlation r", "RMS difference", "of the peak"],
                             [[label(j), number(v.get("r")), qty(v.get("rms_diff_Nm"), "N·m"),
                               qty(None if v.get("rms_diff_of_peak") is None else 100 * v["rms_diff_of_peak"], "%")]
                              for j, v in idr.items()], caption="vs OpenSim ID, in the analysis window")
        if peaks:
            numbers += table(["joint", "peak moment"], [[label(j), qty(v, "N·m")] for j, v in peaks.items()])
        parts.append("<h2>Inverse stage: joint moments</h2>" + pair(figs, "id", numbers))
    inv = summary.get("inverse_dynamics") or {}
    if inv.get("residual_rms"):
        comp = (("x_force_N", "Horizontal force", "N"), ("y_force_N", "Vertical force", "N"),
                ("trunk_moment_Nm", "Trunk moment", "N·m"))
        rows = [[w, qty(get(inv, "residual_rms", k), u), qty(get(inv, "residual_max_abs", k), u),
                 qty(get(inv, "residual_after_correction_max_abs", k), u, 2)] for k, w, u in comp]
        numbers = table(["base residual", "RMS", "max", "max after correction"], rows,
                        caption="Inverse-dynamics residuals with the measured forces, and after the "
                                "minimal correction of the ground reactions")
        corr = inv.get("grf_correction_rms") or {}
        if corr:
            numbers += table(["correction (RMS)", "horizontal", "vertical", "moment"],
                             [[label(f), qty(v.get("fx_N"), "N"), qty(v.get("fy_N"), "N"), qty(v.get("mz_Nm"), "N·m")]
                              for f, v in corr.items()])
        parts.append("<h2>Inverse stage: residuals and consistent ground reactions</h2>"
                     + pair(figs, "residuals", numbers))
    return "".join(parts)


def _feet_loop_table(fl) -> str:
    """The in-loop feet calibration's costs (start, CMA-ES, after the law's polish) and its law."""
    if not (isinstance(fl, Mapping) and fl):
        return ""
    polish = fl.get("polish") if isinstance(fl.get("polish"), Mapping) else {}
    law = fl.get("contact_params") or {}
    rows = [["Start (the GA's soles)", number(fl.get("start_objective"))]]
    if polish:
        rows += [["CMA-ES", number(polish.get("from"))],
                 [f"Contact law polished ({polish.get('evaluations')} simulations)", number(polish.get("to"))]]
    else:
        rows += [["Calibrated", number(fl.get("objective"))]]
    rows += [["k_h", qty(law.get("k_h"), "N/m^(3h)")], ["a_h", qty(law.get("a_h"), "N·s/m⁴")],
             ["μ", number(law.get("mu_f"))], ["Simulations", fl.get("evaluations")],
             ["Wall time", qty(fl.get("wall_s"), "s")]]
    return table(["calibrated in the loop (the in-loop cost, simulated case 2)", ""], rows)


def calibration_sections(figs: dict, summary: Mapping, pair) -> str:
    parts = []
    feet = summary.get("feet")
    if isinstance(feet, Mapping) and feet:
        rows = [[label(f), qty(v.get("normal_N"), "N"), qty(v.get("normal_pct_bw"), "% BW"),
                 qty(v.get("tangential_N"), "N"), qty(v.get("moment_Nm"), "N·m")]
                for f, v in (feet.get("per_foot") or {}).items()]
        numbers = table(["foot", "normal RMSE", "normal (% BW)", "tangential RMSE", "moment RMSE"], rows,
                        caption="Contact model along the captured motion vs the motion-consistent reactions")
        extra = [[k, v] for k, v in (("Evaluations", feet.get("evaluations")), ("Wall time", qty(feet.get("wall_s"), "s")),
                                     ("Seed", feet.get("seed"))) if v not in (None, "—")]
        if extra:
            numbers += table(["feet calibration", ""], extra)
        numbers += _feet_loop_table(summary.get("feet_loop"))
        parts.append("<h2>Feet</h2>" + pair(figs, "feet", numbers))
    w = summary.get("weights")
    if isinstance(w, Mapping) and w:
        wl = summary.get("weights_loop")
        wl = wl if isinstance(wl, Mapping) and wl else None
        refined = (wl or {}).get("weights") or {}
        rows = [[label(n), number(v)] + ([number(refined.get(n))] if wl else [])
                for n, v in (w.get("weights") or {}).items()]
        numbers = table(["output", "tuned" if wl else "weight"] + (["refined in the loop (used)"] if wl else []), rows,
                        caption="Case-2 weights (CMA-ES)")
        numbers += table(["objective", ""], [["Tuned", qty(w.get("objective_m"), "cm", 3, 100)],
                                             ["Uniform weights", qty(w.get("uniform_objective_m"), "cm", 3, 100)],
                                             ["Simulations", w.get("evaluations")],
                                             ["Wall time", qty(w.get("wall_s"), "s")]])
        if wl:
            numbers += table(["refined in the loop (the in-loop cost, the feet fixed)", ""],
                             [["Start (tuned weights)", number(wl.get("start_objective"))],
                              ["Refined", number(wl.get("objective"))],
                              ["Simulations", wl.get("evaluations")], ["Wall time", qty(wl.get("wall_s"), "s")]])
        parts.append("<h2>Case-2 weights</h2>" + pair(figs, "weights", numbers))
    return "".join(parts)


_SETTINGS = {"cases": "Cases", "step_ms": "Integration step (ms)", "feet": "Feet", "weights": "Case-2 weights",
             "case3_grf_weights": "Case-3 reaction-row weights (normal, tangential, moment)",
             "gains": "Controller gains", "seed": "Seed", "workers": "Worker processes",
             "scheduler": "Dask scheduler", "trial_file": "Trial file",
             "budget": "Calibration budget (× the default generations)"}


def _setting(key: str, v) -> str:
    if key == "gains" and isinstance(v, Mapping):
        return (f"Cp = {number(v.get('cp'))} s⁻², Cv = {number(v.get('cv'))} s⁻¹, "
                f"Kp = {number(v.get('kp'))} s⁻¹")
    if isinstance(v, Mapping):
        return "; ".join(f"{label(k)} {_setting(k, x)}" for k, x in v.items())
    if isinstance(v, (list, tuple)):
        return ", ".join(number(x) if isinstance(x, (int, float)) else str(x) for x in v)
    if v is None:
        return "—"
    return number(v) if isinstance(v, (int, float)) else str(v)


def settings_section(settings: Mapping) -> str:
    if not settings:
        return ""
    rows = [[_SETTINGS.get(k, label(k)), _setting(k, v)] for k, v in settings.items()]
    return "<h2>Settings</h2>" + table(["setting", "value"], rows).replace(
        "<td class=\"num\">", "<td>")  # settings read as text


__all__ = ["calibration_sections", "e", "inverse_sections", "settings_section", "tracking_sections"]
