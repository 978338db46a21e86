"""`make handover`: the corpus trials as a user might hand them over, through `gaitfd run`.

    python benchmarks/handover.py [--out out/handover] [--seed N]

Variants of the development corpus (../shared/data), written into OUT/trials:
- each corpus trial with its window given in the trial file, starting in single support instead
  of at a heel strike (the windows below were read off each trial's heel strikes and plates);
- the qualisys C3D turned 180° about the vertical, shifted, and written in a y-up lab frame
  (markers and plate corners): it must give the corpus run's numbers;
- the qualisys C3D with its first plate emptied (one plate): the window's last fallback, a single
  stance, with the stated mass kept;
- the qualisys C3D with its first plate not zeroed (a constant offset on its vertical channel,
  ≈ 40 N): the reader subtracts the unloaded wrench;
- the btk C3Ds (walk and static) with Vicon Nexus subject prefixes on the labels ("Subject01:LASI"),
  and a trial file without mass and height (the C3D states them): the same numbers as the corpus
  run.
The corpus trial files name no marker map: every variant also exercises `map = "auto"`.
Prints the table (Markdown, the `make corpus` layout) and writes OUT/handover.md.
"""

from __future__ import annotations

import argparse
import sys
import tomllib
from pathlib import Path

import numpy as np

from corpus import HERE, REPO, _data_present, _table, run_trial

WINDOWS_S = {"btk_plugingait_3plates_74kg": (0.75, 2.19), "kineticstoolkit_cgm21_4plates": (0.40, 1.78),
             "qualisys_fullbody_2plates": (0.25, 1.005)}
QUALISYS = "qualisys_fullbody_2plates"
BTK = "btk_plugingait_3plates_74kg"


def _trial_text(corpus_toml: Path, marker_file: Path | None = None, window=None,
                static_file: Path | None = None, body_from_c3d: bool = False) -> str:
    """The corpus trial file with absolute data paths, other marker files, a [window]; with
    ``body_from_c3d`` without mass and height (the C3D states them)."""
    doc = tomllib.loads(corpus_toml.read_text())
    lines = [f'name = "{doc["name"]}"']
    if not body_from_c3d:
        lines.append(f'mass_kg = {doc["mass_kg"]}')
        if "height_m" in doc:
            lines.append(f'height_m = {doc["height_m"]}')
    m = doc["markers"]
    lines += ["[markers]", f'file = "{marker_file or (corpus_toml.parent / m["file"]).resolve()}"']
    if "static" in m:
        lines.append(f'static = "{static_file or (corpus_toml.parent / m["static"]).resolve()}"')
    if "map" in m:
        lines.append(f'map = "{m["map"]}"')
    if window:
        lines += ["[window]", f"start_s = {window[0]}", f"end_s = {window[1]}"]
    return "\n".join(lines) + "\n"


def _turned_c3d(src: Path, dst: Path, deg: float, shift_mm=(1234.0, -567.0, 0.0)) -> None:
    """The C3D turned by ``deg`` about z and shifted, then written y up (the lab's (x, y, z) as
    (x, z, -y)): points and force-plate corners (mm)."""
    import ezc3d

    c = ezc3d.c3d(str(src))
    a = np.radians(deg)
    R = np.array([[np.cos(a), -np.sin(a), 0.0], [np.sin(a), np.cos(a), 0.0], [0.0, 0.0, 1.0]])
    y_up = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, -1.0, 0.0]])
    shift = (y_up @ np.asarray(shift_mm))[:, None, None]
    R = y_up @ R
    pts = c["data"]["points"]
    pts[:3] = np.einsum("ij,jkl->ikl", R, pts[:3]) + shift
    c["data"]["points"] = pts
    corners = np.asarray(c["parameters"]["FORCE_PLATFORM"]["CORNERS"]["value"])
    c["parameters"]["FORCE_PLATFORM"]["CORNERS"]["value"] = np.einsum("ij,jkl->ikl", R, corners) + shift
    c.write(str(dst))


def _plate_channels_c3d(src: Path, dst: Path, plate: int, edit, rows=slice(None)) -> None:
    """The C3D with force plate ``plate``'s analog channels (its FORCE_PLATFORM:CHANNEL ``rows``;
    row 2 is Fz) replaced by ``edit(values)`` (channels, samples)."""
    import ezc3d

    c = ezc3d.c3d(str(src))
    channels = np.atleast_1d(np.asarray(c["parameters"]["FORCE_PLATFORM"]["CHANNEL"]["value"])[rows, plate]) - 1
    analogs = c["data"]["analogs"]
    analogs[0, channels, :] = edit(analogs[0, channels, :])
    c["data"]["analogs"] = analogs
    c.write(str(dst))


def _one_plate_c3d(src: Path, dst: Path, emptied: int = 0) -> None:
    """The C3D with force plate ``emptied``'s analog channels set to zero."""
    _plate_channels_c3d(src, dst, emptied, np.zeros_like)


def _prefixed_c3d(src: Path, dst: Path, prefix: str = "Subject01:") -> None:
    """The C3D with its point labels prefixed by a subject name, as Vicon Nexus writes them."""
    import ezc3d

    c = ezc3d.c3d(str(src))
    labels = c["parameters"]["POINT"]["LABELS"]["value"]
    c["parameters"]["POINT"]["LABELS"]["value"] = [prefix + str(v).strip() for v in labels]
    c.write(str(dst))


def _not_zeroed_c3d(src: Path, dst: Path, plate: int = 0, fraction: float = 0.05) -> None:
    """The C3D with a constant offset on force plate ``plate``'s vertical-force channel (``fraction``
    of its largest reading): a plate not zeroed before the capture."""
    _plate_channels_c3d(src, dst, plate, lambda v: v + fraction * np.abs(v).max(), rows=[2])


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=str(REPO / "out" / "handover"))
    ap.add_argument("--seed", type=int, default=0, help="passed to `gaitfd run`")
    args = ap.parse_args(argv)
    args.cases, args.friction = "1,2,3", None
    out_root = Path(args.out)
    trials_dir = out_root / "trials"
    trials_dir.mkdir(parents=True, exist_ok=True)
    variants = []
    for stem, window in WINDOWS_S.items():
        src = HERE / "corpus" / f"{stem}.toml"
        if _data_present(src):
            variants.append((f"{stem} from {window[0]} s", src, dict(window=window)))
    qual = HERE / "corpus" / f"{QUALISYS}.toml"
    if _data_present(qual):
        c3d = (qual.parent / tomllib.loads(qual.read_text())["markers"]["file"]).resolve()
        _turned_c3d(c3d, trials_dir / "qualisys_turned180.c3d", 180.0)
        _one_plate_c3d(c3d, trials_dir / "qualisys_one_plate.c3d")
        _not_zeroed_c3d(c3d, trials_dir / "qualisys_not_zeroed.c3d")
        variants += [(f"{QUALISYS} turned 180°, y up", qual, dict(marker_file=trials_dir / "qualisys_turned180.c3d")),
                     (f"{QUALISYS} one plate", qual, dict(marker_file=trials_dir / "qualisys_one_plate.c3d")),
                     (f"{QUALISYS} plate 0 not zeroed", qual,
                      dict(marker_file=trials_dir / "qualisys_not_zeroed.c3d"))]
    btk = HERE / "corpus" / f"{BTK}.toml"
    if _data_present(btk):
        m = tomllib.loads(btk.read_text())["markers"]
        for key in ("file", "static"):
            _prefixed_c3d((btk.parent / m[key]).resolve(), trials_dir / f"btk_prefixed_{key}.c3d")
        variants.append((f"{BTK} with subject prefixes, no mass", btk,
                         dict(marker_file=trials_dir / "btk_prefixed_file.c3d",
                              static_file=trials_dir / "btk_prefixed_static.c3d", body_from_c3d=True)))
    if not variants:
        print("no corpus data (../shared/data beside the repo): nothing to run", file=sys.stderr)
        return 0
    rows = []
    for name, src, kw in variants:
        key = name.replace(" ", "_").replace("°", "").replace(",", "")
        trial = trials_dir / f"{key}.toml"
        trial.write_text(_trial_text(src, **kw))
        rows.append(run_trial(name, trial, out_root, args, key=key))
    table = _table(rows)
    (out_root / "handover.md").write_text(table + "\n")
    print(table)
    return 0 if all(r["exit"] == 0 for r in rows) else 1


if __name__ == "__main__":
    sys.exit(main())
