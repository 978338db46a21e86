"""Every mistake a user can make with a trial gets one clear line, exit code 2, and nothing written.

Each case copies the shipped trial (src/gaitfd/data/subject01_walk) into its own folder, breaks one
thing (the trial file, a marker file, the force file, the ExternalLoads XML, a marker map, the
output folder) and runs the real CLI, ``python -m gaitfd.cli inverse TRIAL --out D``, in a
subprocess. It must exit with 2, print at most three short lines on stderr (progress lines, then
one ``gaitfd: error: <file or key>: <what> (<hint>)`` line), no traceback, name the offending file
or key, and leave D without any new file.

The subprocesses are started together from one module fixture (a few at a time) so that the whole
file stays well under a minute; each case is still its own test.
"""

from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
import sys
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path

import pytest

from gaitfd.io.sto import read_sto
from gaitfd.io.trial import default_trial_path, maps_folder

SHIPPED = default_trial_path().parent
TIMEOUT_S = 120
MAX_LINE = 400  # "short": one line of message, even with a long temporary path in it
WORKERS = max(2, min(4, (os.cpu_count() or 2) + 1))


# --------------------------------------------------------------------------- helpers to break files


def copy_trial(folder: Path) -> Path:
    """A writable copy of the shipped trial in ``folder``; returns its trial.toml."""
    dst = folder / SHIPPED.name
    shutil.copytree(SHIPPED, dst)
    for f in dst.rglob("*"):
        f.chmod(0o644 if f.is_file() else 0o755)
    return dst / "trial.toml"


def replace(path: Path, old: str, new: str, count: int = 1) -> None:
    """Replace ``old`` by ``new`` in a text file (``old`` must be there: the case must bite)."""
    text = path.read_text()
    assert old in text, f"{old!r} not in {path}"
    path.write_text(text.replace(old, new, count))


def cut(path: Path, fraction: float) -> None:
    """Truncate a file to ``fraction`` of its bytes, in the middle of a line (a killed writer)."""
    raw = path.read_bytes()
    n = int(len(raw) * fraction)
    while raw[n - 1:n] in (b"\n", b"\t"):
        n -= 1
    path.write_bytes(raw[:n])


def _trc(path: Path) -> tuple[list[str], list[int]]:
    """The lines of a TRC file and the indices of its data rows."""
    lines = path.read_text().split("\n")
    rows = [i for i in range(4, len(lines)) if lines[i].split("\t")[0].strip().isdigit()]
    return lines, rows


def trc_blank(path: Path, marker: str, frames: slice = slice(None)) -> None:
    """Empty a marker's X, Y, Z cells in the given frames (as a capture system writes a lost marker)."""
    lines, rows = _trc(path)
    col = lines[3].split("\t").index(marker)
    for i in rows[frames]:
        cells = lines[i].split("\t")
        cells[col:col + 3] = ["", "", ""]
        lines[i] = "\t".join(cells)
    path.write_text("\n".join(lines))


def trc_blank_all(path: Path) -> None:
    """Empty every marker cell of every frame (a file exported with its points unlabelled)."""
    lines, rows = _trc(path)
    for i in rows:
        cells = lines[i].split("\t")
        lines[i] = "\t".join(cells[:2] + [""] * (len(cells) - 2))
    path.write_text("\n".join(lines))


def trc_rename(path: Path, marker: str, new: str) -> None:
    """Rename a marker in the TRC's name row (so the marker the map needs is absent)."""
    lines, _ = _trc(path)
    cells = lines[3].split("\t")
    cells[cells.index(marker)] = new
    lines[3] = "\t".join(cells)
    path.write_text("\n".join(lines))


def trc_z_up(path: Path) -> None:
    """Write every marker's (x, y, z) as (x, -z, y): the file in a z-up lab frame."""
    lines, rows = _trc(path)
    for i in rows:
        cells = lines[i].split("\t")
        for c in range(2, len(cells) - 2, 3):
            if cells[c + 1] and cells[c + 2]:
                cells[c + 1], cells[c + 2] = str(-float(cells[c + 2])), cells[c + 1]
        lines[i] = "\t".join(cells)
    path.write_text("\n".join(lines))


def trc_cell(path: Path, frame: int, column: int, value: str) -> None:
    lines, rows = _trc(path)
    cells = lines[rows[frame]].split("\t")
    cells[column] = value
    lines[rows[frame]] = "\t".join(cells)
    path.write_text("\n".join(lines))


def _mot(path: Path) -> tuple[list[str], int]:
    """The lines of a .mot file and the index of its column-label line."""
    lines = path.read_text().split("\n")
    return lines, lines.index(next(ln for ln in lines if ln.strip() == "endheader")) + 1


def mot_rows(path: Path, keep: Callable[[float], bool], shift_s: float = 0.0) -> None:
    """Keep the force rows whose time passes ``keep`` (times shifted by ``shift_s``); nRows fixed."""
    lines, lab = _mot(path)
    head, body = lines[:lab + 1], []
    for ln in lines[lab + 1:]:
        if not ln.strip():
            continue
        cells = ln.split("\t")
        t = float(cells[0])
        if keep(t):
            cells[0] = f"{t + shift_s:.6f}"
            body.append("\t".join(cells))
    head = [re.sub(r"^nRows=\d+", f"nRows={len(body)}", h) for h in head]
    path.write_text("\n".join(head + body) + "\n")


def custom_map(trial: Path, old: str = "", new: str = "") -> Path:
    """Copy the shipped marker map next to the trial, optionally edited, and point the trial at it."""
    dst = trial.parent / "my_map.toml"
    shutil.copy(maps_folder() / "opensim-gait.toml", dst)
    if old:
        replace(dst, old, new)
    replace(trial, 'map = "opensim-gait"', 'map = "my_map.toml"')
    return dst


def window(trial: Path, start, end) -> None:
    replace(trial, 'start_s = "auto"', f"start_s = {start}")
    replace(trial, 'end_s = "auto"', f"end_s = {end}")


# --------------------------------------------------------------------------- the cases


@dataclass(frozen=True)
class Case:
    """One broken variant: ``build(trial, out)`` breaks the copy and returns the CLI arguments
    (trial path first); ``mentions`` must appear in the error line (the file or key to fix)."""

    id: str
    build: Callable[[Path, Path], list[str]]
    mentions: str

    def __repr__(self):  # shown by pytest
        return self.id


def T(fn):
    """A case that edits the trial's files in place and runs the trial."""
    def build(trial, out):
        fn(trial)
        return [str(trial)]
    return build


def toml(old, new):
    return T(lambda t: replace(t, old, new))


def f(name):
    """Path of a file of the trial copy."""
    return lambda t: t.parent / name


WALK, STATIC, MOT, XML = "subject01_walk.trc", "subject01_static.trc", "subject01_walk_grf.mot", "subject01_walk_grf.xml"
BINARY = bytes(range(256)) * 8


def _out_is_file(trial, out):
    out.write_text("my precious notes\n")
    return [str(trial)]


def _out_has_files(trial, out):
    out.mkdir()
    (out / "ik.sto").write_text("an older result that must survive\n")
    (out / "notes.txt").write_text("keep me\n")
    return [str(trial)]


def _out_no_parent(trial, out):
    return [str(trial), "--out", str(out / "deeper" / "still")]


CASES = [
    # ---- the trial file
    Case("trial_missing", lambda t, o: [str(t.parent / "no_such_trial.toml")], "no_such_trial.toml"),
    Case("trial_empty", T(lambda t: t.write_text("")), "trial.toml"),
    Case("trial_not_toml", T(lambda t: t.write_text('name = "walk\nmass_kg = [72.6\n')), "trial.toml"),
    Case("key_typo", toml("mass_kg = 72.6", "mass_kgs = 72.6"), "mass_kgs"),
    Case("key_typo_in_table", toml('start_s = "auto"', 'strat_s = "auto"'), "window.strat_s"),
    Case("mass_wrong_type", toml("mass_kg = 72.6", 'mass_kg = "72.6 kg"'), "mass_kg"),
    Case("mass_zero", toml("mass_kg = 72.6", "mass_kg = 0"), "mass_kg"),
    Case("height_zero", toml("mass_kg = 72.6", "mass_kg = 72.6\nheight_m = 0"), "height_m"),
    Case("map_name_typo", toml('map = "opensim-gait"', 'map = "opensim-giat"'), "markers.map"),
    Case("window_reversed", T(lambda t: window(t, 1.5, 1.0)), "window"),
    Case("window_outside_markers", T(lambda t: window(t, 3.0, 4.0)), "window.start_s"),
    Case("treadmill_word", toml('speed_mps = "auto"', 'speed_mps = "fast"'), "treadmill.speed_mps"),
    Case("forces_file_missing", toml(f'file = "{MOT}"', 'file = "grf_typo.mot"'), "forces.file"),
    # ---- the marker files
    Case("trc_missing", T(lambda t: f(WALK)(t).unlink()), "markers.file"),
    Case("trc_empty", T(lambda t: f(WALK)(t).write_text("")), WALK),
    Case("trc_binary", T(lambda t: f(WALK)(t).write_bytes(BINARY)), WALK),
    Case("trc_not_trc", T(lambda t: f(WALK)(t).write_text("time,x,y\n0,1,2\n")), WALK),
    Case("trc_truncated", T(lambda t: cut(f(WALK)(t), 0.6)), WALK),
    Case("trc_unknown_units", T(lambda t: replace(f(WALK)(t), "\tmm\t", "\tfurlongs\t")), WALK),
    Case("trc_time_not_increasing", T(lambda t: trc_cell(f(WALK)(t), 50, 1, "0.800000")), WALK),
    Case("trc_marker_absent", T(lambda t: trc_rename(f(WALK)(t), "R.Thigh.Front", "R.Thigh.Frnt")), WALK),
    Case("trc_marker_no_data", T(lambda t: trc_blank(f(WALK)(t), "L.Toe.Tip")), WALK),
    Case("trc_marker_long_gap",  # the auto window would move past the gap; one given across it cannot
         T(lambda t: (trc_blank(f(WALK)(t), "Sternum", slice(40, 80)), window(t, 0.618, 1.852))), "window"),
    Case("trc_z_up_said_y_up",   # without vertical_axis the walk would be turned y up (and run)
         T(lambda t: (trc_z_up(f(WALK)(t)), replace(t, "[markers]", '[markers]\nvertical_axis = "y"'))), WALK),
    Case("map_auto_none_fits",
         T(lambda t: (replace(t, 'map = "opensim-gait"', ""), trc_rename(f(WALK)(t), "R.ASIS", "R.Pelvis.Front"))), WALK),
    Case("static_no_marker_data", T(lambda t: trc_blank_all(f(STATIC)(t))), STATIC),
    Case("static_cluster_marker_absent",
         T(lambda t: trc_rename(f(STATIC)(t), "R.Thigh.Rear", "R.Thigh.Back")), STATIC),
    # ---- the force file
    Case("mot_no_endheader", T(lambda t: replace(f(MOT)(t), "endheader", "")), MOT),
    Case("mot_column_renamed", T(lambda t: replace(f(MOT)(t), "\tground_force_vy\t", "\tground_force_Vy\t")), MOT),
    Case("mot_truncated", T(lambda t: cut(f(MOT)(t), 0.6)), MOT),
    Case("forces_other_clock", T(lambda t: mot_rows(f(MOT)(t), lambda s: True, shift_s=100.0)), MOT),
    Case("forces_shorter_than_window",
         T(lambda t: (mot_rows(f(MOT)(t), lambda s: s <= 1.2), window(t, 0.7, 1.8))), "window"),
    Case("window_before_forces",
         T(lambda t: (mot_rows(f(MOT)(t), lambda s: s >= 1.0), window(t, 0.3, 0.9))), "window"),
    # forces to 0.9 s hold a 0.9 s measured stretch (the window's last fallback); to 0.25 s, none
    Case("forces_too_short_for_auto_window", T(lambda t: mot_rows(f(MOT)(t), lambda s: s <= 0.25)), "window"),
    # ---- the ExternalLoads XML
    Case("xml_malformed", T(lambda t: cut(f(XML)(t), 0.5)), XML),
    Case("xml_names_absent_column",
         T(lambda t: replace(f(XML)(t), "<force_identifier>ground_force_v<", "<force_identifier>ground_force_w<")),
         MOT),
    Case("xml_entity",
         T(lambda t: replace(f(XML)(t), "<OpenSimDocument", '<!DOCTYPE x [<!ENTITY a "aaaa">]>\n<OpenSimDocument')),
         XML),
    # ---- a custom marker map
    Case("map_unknown_landmark", T(lambda t: custom_map(t, "[landmarks.r_toe]", "[landmarks.r_toes]")), "r_toes"),
    Case("map_not_toml", T(lambda t: custom_map(t).write_text("[landmarks.r_hip\n")), "my_map.toml"),
    Case("map_marker_absent", T(lambda t: custom_map(t, '{mid = ["R.Knee.Lat"]}', '{mid = ["R.Knee.Lateral"]}')),
         "R.Knee.Lateral"),
    # ---- the reference results named by the trial
    Case("reference_ik_broken", T(lambda t: replace(f("ik_reference.mot")(t), "endheader", "")), "ik_reference.mot"),
    # ---- the output folder
    Case("out_is_a_file", _out_is_file, "--out"),
    Case("out_has_files", _out_has_files, "--out"),
    Case("out_parent_missing", _out_no_parent, "--out"),
]


# --------------------------------------------------------------------------- running them


def gaitfd(*args: str, timeout: float = TIMEOUT_S) -> subprocess.CompletedProcess:
    """The real command line, in a fresh interpreter (no terminal: plain progress lines)."""
    env = {**os.environ, "PYTHONUNBUFFERED": "1", "COLUMNS": "200"}
    return subprocess.run([sys.executable, "-m", "gaitfd.cli", *args], capture_output=True, text=True,
                          timeout=timeout, env=env, stdin=subprocess.DEVNULL)


def snapshot(out: Path) -> dict[str, bytes] | bytes | None:
    """The content of --out: None (absent), the bytes of a file, or {relative path: bytes}."""
    if out.is_file():
        return out.read_bytes()
    if out.is_dir():
        return {str(p.relative_to(out)): p.read_bytes() for p in sorted(out.rglob("*")) if p.is_file()}
    return None


@dataclass
class Run:
    case: Case
    out: Path
    before: object
    after: object
    proc: subprocess.CompletedProcess


def _run(case: Case, folder: Path) -> Run:
    trial = copy_trial(folder)
    out = folder / "results"
    args = case.build(trial, out)
    if "--out" not in args:
        args += ["--out", str(out)]
    before = snapshot(out)
    proc = gaitfd("inverse", *args)
    return Run(case, out, before, snapshot(out), proc)


class Runs(dict):
    """Case id → Run; a case not run yet (a test selected alone) is run on first use."""

    def __init__(self, factory):
        super().__init__()
        self.factory = factory

    def __missing__(self, case_id: str) -> Run:
        case = next(c for c in CASES if c.id == case_id)
        self[case_id] = run = _run(case, self.factory.mktemp(case.id))
        return run


@pytest.fixture(scope="module")
def runs(request, tmp_path_factory) -> Runs:
    """Run the selected cases concurrently, once per module."""
    wanted = [item.callspec.params["case"] for item in request.session.items
              if getattr(item, "originalname", "") == "test_broken_input" and hasattr(item, "callspec")]
    done = Runs(tmp_path_factory)
    folders = [tmp_path_factory.mktemp(c.id) for c in wanted]  # here: mktemp is not thread-safe
    with ThreadPoolExecutor(WORKERS) as pool:
        for r in pool.map(_run, wanted, folders):
            done[r.case.id] = r
    return done


def test_enough_cases():
    assert len(CASES) >= 30
    assert len({c.id for c in CASES}) == len(CASES)


@pytest.mark.parametrize("case", CASES, ids=[c.id for c in CASES])
def test_broken_input(case: Case, runs):
    r = runs[case.id]
    err = r.proc.stderr
    lines = err.strip().splitlines()
    assert r.proc.returncode == 2, f"exit {r.proc.returncode}, stderr:\n{err}"
    assert "Traceback" not in err, err
    assert 1 <= len(lines) <= 3, f"{len(lines)} lines on stderr:\n{err}"
    assert all(len(ln) <= MAX_LINE for ln in lines), err
    errors = [ln for ln in lines if ln.startswith("gaitfd: error:")]
    assert len(errors) == 1 and lines[-1] == errors[0], f"the last line must be the one error:\n{err}"
    assert case.mentions in errors[0], f"the error does not name {case.mentions!r}:\n{errors[0]}"
    # nothing written: --out is exactly as before (absent, the same file, the same files)
    assert r.after == r.before, f"--out changed: {r.before!r} -> {r.after!r}"
    if r.out.is_dir():
        assert not [p for p in r.out.rglob("*") if p.suffix in (".sto", ".json", ".tmp")
                    and str(p.relative_to(r.out)) not in (r.before or {})]


def test_error_line_is_parseable(runs):
    """The documented shape: ``gaitfd: error: <where>: <what> (<hint>)`` with a hint."""
    r = runs["mass_zero"]
    line = r.proc.stderr.strip().splitlines()[-1]
    assert re.fullmatch(r"gaitfd: error: .*trial\.toml: mass_kg: must be > 0, got 0", line), line
    r = runs["key_typo"]
    line = r.proc.stderr.strip().splitlines()[-1]
    assert re.fullmatch(r"gaitfd: error: .*trial\.toml: mass_kgs: unknown key \(did you mean 'mass_kg'\?\)", line), line


def test_quiet_error_is_the_only_line(tmp_path):
    trial = copy_trial(tmp_path)
    replace(trial, "mass_kg = 72.6", "mass_kg = -1")
    proc = gaitfd("inverse", str(trial), "--out", str(tmp_path / "r"), "--quiet")
    assert proc.returncode == 2
    assert proc.stderr.startswith("gaitfd: error:") and proc.stderr.count("\n") == 1, proc.stderr
    assert proc.stdout == ""


def test_debug_shows_the_traceback(tmp_path):
    trial = copy_trial(tmp_path)
    trc_blank(trial.parent / WALK, "L.Toe.Tip")
    proc = gaitfd("inverse", str(trial), "--out", str(tmp_path / "r"), "--debug")
    assert proc.returncode != 0
    assert "Traceback" in proc.stderr and "UserError" in proc.stderr, proc.stderr
    assert not (tmp_path / "r").exists()


def test_usage_error_exits_2(tmp_path):
    proc = gaitfd("inverse", "--no-such-option", "--out", str(tmp_path / "r"))
    assert proc.returncode == 2
    assert proc.stderr.startswith("gaitfd: error:") and "Traceback" not in proc.stderr


def test_unbroken_copy_succeeds(trial_copy, tmp_path):
    out = tmp_path / "results"
    proc = gaitfd("inverse", str(trial_copy), "--out", str(out))
    assert proc.returncode == 0, proc.stderr
    assert "error" not in proc.stderr.lower(), proc.stderr
    for name in ("ik.sto", "id.sto", "grf.sto"):
        table = read_sto(out / name)
        assert table.time.size > 10 and table.data.shape[1] > 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["trial"] == "subject01_walk"
    assert not [p for p in out.iterdir() if p.name.startswith(".")], "temporary files left behind"


def test_forces_that_do_not_carry_the_motion_are_warned(trial_copy, tmp_path):
    """One plate reading 1.6 × its load (a wrong calibration): the run goes on, and says so."""
    lines, lab = _mot(trial_copy.parent / MOT)
    j = lines[lab].split("\t").index("ground_force_vy")
    for i in range(lab + 1, len(lines)):
        cells = lines[i].split("\t")
        if len(cells) > j and cells[j].strip():
            cells[j] = f"{1.6 * float(cells[j]):.6f}"
            lines[i] = "\t".join(cells)
    (trial_copy.parent / MOT).write_text("\n".join(lines))
    out = tmp_path / "results"
    proc = gaitfd("inverse", str(trial_copy), "--out", str(out))
    assert proc.returncode == 0, proc.stderr
    assert "the measured forces do not carry the motion" in proc.stderr
    notes = json.loads((out / "summary.json").read_text())["notes"]
    assert any("base residual of 2" in n and "% BW RMS" in n for n in notes), notes
