"""The paper's Table 3 beside ours (summary.json ``table3``): point RMSE of each case and variant."""

from __future__ import annotations

PAPER_TABLE3_M = {"1": 0.1070, "2": 0.0382, "3": 0.4818}
MEASURE = "RMS over time and all model points of reference vs simulated positions (m)"
# the variants set beside the paper's numbers: its case 1 (joint outputs), its case 2 (tuned
# weights) and its case 3 (reaction weights meant to balance the rows: ours derived, or its literal)
PAPER_VARIANTS = {("1", "joint outputs"), ("2", "tuned weights"), ("3", "derived weights"),
                  ("3", "literal paper weights")}
ORDER = [("1", "joint outputs"), ("1", "pivot outputs"), ("2", "tuned weights"), ("2", "uniform weights"),
         ("3", "derived weights"), ("3", "tuned weights"), ("3", "literal paper weights"),
         ("3", "given weights")]
def note(summary: dict) -> str:
    """What the two columns compare, for this trial (name, treadmill or overground, window)."""
    v = summary.get("belt_speed_mps") or 0.0
    walk = f"treadmill walk (belt speed {v:.2f} m/s added to x)" if v > 0 else "overground walk"
    w = summary.get("window") or {}
    window = (f"the analysis window {w['start_s']:.3f}–{w['end_s']:.3f} s" if "start_s" in w
              else "the analysis window")
    return ("The paper's numbers are its own subject, capture and 14-DOF model (one gait cycle); ours "
            f"are this trial's ({summary.get('trial', 'this trial')}, {walk}): the model scaled from its "
            "markers with de Leva (1996) inertias, feet and case-2 weights calibrated on this trial, "
            f"{window}. Case 3's paper value used its literal reaction weights; ours are derived from "
            "the rows' magnitudes on this trial (or tuned): on the shipped trial the literal ones lose "
            "the motion within the first 10 ms.")


def table3(summary: dict) -> dict:
    """Rows for every case and variant run (summary ``cases`` and ``case_variants``), in the
    paper's order; rmse_m is None when that run failed."""
    runs = []
    for key in ("cases", "case_variants"):
        for k, c in (summary.get(key) or {}).items():
            runs.append((str(k), c.get("variant") or "", c))
    rank = {cv: i for i, cv in enumerate(ORDER)}
    runs.sort(key=lambda r: (int(r[0]), rank.get((r[0], r[1]), len(ORDER))))
    rows = [{"case": k, "variant": v,
             "rmse_m": float(c["rmse_m"]) if c.get("completed") and c.get("rmse_m") is not None else None,
             "paper_m": PAPER_TABLE3_M[k] if (k, v) in PAPER_VARIANTS else None} for k, v, c in runs]
    return {"measure": MEASURE, "rows": rows, "note": note(summary)}
