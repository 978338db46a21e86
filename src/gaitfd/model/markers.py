"""Marker maps: which markers define which landmark (joint centre, segment end) of the planar model.
A map may give a landmark several alternatives; :func:`resolve_marker_map` picks, per landmark, the
first whose markers the data have; :func:`choose_marker_map` picks a shipped map for the data.
Where the landmarks are, in the static trial and the motion: :mod:`gaitfd.model.landmarks`."""

from __future__ import annotations

import difflib
import re
import tomllib
from dataclasses import dataclass, field, replace
from importlib import resources
from pathlib import Path

import numpy as np

from ..errors import UserError
from ..io.data import MarkerData
from .hip_centre import HIP_METHODS, check_hip_table
from .segments import HUMAN_SEGMENTS

LANDMARKS = (
    "r_hip", "l_hip", "r_knee", "l_knee", "r_ankle", "l_ankle", "r_heel", "l_heel", "r_toe",
    "l_toe", "neck", "r_shoulder", "l_shoulder", "head_top", "r_elbow", "l_elbow", "r_wrist",
    "l_wrist",
)
# the trunk and legs: a model without them is no model of the walk (head and arms may stay neutral)
REQUIRED = ("r_hip", "l_hip", "neck", "r_knee", "l_knee", "r_ankle", "l_ankle", "r_heel", "l_heel",
            "r_toe", "l_toe")
METHODS = ("mid", *HIP_METHODS, "above_hips", "behind_ankle")
HEEL_FRACTION = 0.40     # heel marker behind the ankle marker, fraction of ankle → toe (PiG sets, median)
TRUNK_OF_HEIGHT = 0.288  # hip joint → shoulder level, fraction of stature (Winter 2009, Fig. 4.1)
LEG_OF_HEIGHT = 0.491    # thigh + shank (hip → knee → ankle), fraction of stature (Winter 2009)

# landmarks each segment needs to be placed by IK (else its joint stays neutral)
SEGMENT_LANDMARKS = {
    "trunk": ("r_hip", "l_hip", "neck"), "r_thigh": ("r_knee",), "r_shank": ("r_ankle",),
    "r_foot": ("r_heel", "r_toe"), "l_thigh": ("l_knee",), "l_shank": ("l_ankle",),
    "l_foot": ("l_heel", "l_toe"), "head": ("head_top",), "r_upper_arm": ("r_elbow",),
    "r_forearm": ("r_wrist",), "l_upper_arm": ("l_elbow",), "l_forearm": ("l_wrist",),
}


@dataclass(frozen=True)
class Landmark:
    """One way to find a landmark: ``static`` (the method table of the map) in the static trial,
    ``clusters`` (marker lists) that carry it through the motion."""

    name: str
    static: dict
    clusters: tuple[tuple[str, ...], ...]

    def static_names(self) -> tuple[str, ...]:
        """Markers the static trial must have: the definition's and the clusters'."""
        s = self.static
        out = [*s.get("mid", ()), *s.get("asis", ()), *s.get("psis", ()), *s.get("sacral", ()),
               *s.get("extend_from", ()), *s.get("ankle", ()), *s.get("toe", ())]
        out += [m for c in self.clusters for m in c]
        return tuple(dict.fromkeys(out))

    def motion_names(self) -> tuple[str, ...]:
        return tuple(dict.fromkeys(m for c in self.clusters for m in c))


@dataclass(frozen=True)
class MarkerMap:
    """A parsed marker map: landmarks by name (the first alternative of each, or the one chosen by
    :func:`resolve_marker_map`), all alternatives by name, and the markers fixed to each segment."""

    name: str
    source: str
    landmarks: dict[str, Landmark]
    segment_markers: dict[str, tuple[str, ...]]
    alternatives: dict[str, tuple[Landmark, ...]] = field(default_factory=dict)

    def required_markers(self) -> set[str]:
        return {m for lm in self.landmarks.values() for m in lm.motion_names()}

    def static_markers(self) -> set[str]:
        return {m for lm in self.landmarks.values() for m in lm.static_names()}

    def options(self) -> dict[str, tuple[Landmark, ...]]:
        """Every landmark's alternatives (a map without them: its landmarks, one each)."""
        return self.alternatives or {k: (v,) for k, v in self.landmarks.items()}


def shipped_maps() -> list[str]:
    d = resources.files("gaitfd").joinpath("data", "maps")
    return sorted(p.name[:-5] for p in d.iterdir() if p.name.endswith(".toml"))


def _suggest(key, valid):
    m = difflib.get_close_matches(str(key), list(valid), n=1)
    return f"did you mean {m[0]!r}?" if m else f"valid: {', '.join(sorted(valid))}"


def _names(v) -> bool:
    return isinstance(v, list) and bool(v) and all(isinstance(m, str) for m in v)


def _number(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def _check_static(where: str, st) -> str:
    if not isinstance(st, dict):
        raise UserError(where, "must be a table", "e.g. {mid = [\"R.Knee.Lat\", \"R.Knee.Med\"]}")
    method = st.get("method", "mid")
    fmt = "see the README's marker-map format"
    if method == "mid":
        allowed = ("mid", "offset_m", "extend_from", "extend_m")
        if not _names(st.get("mid")):
            raise UserError(where, "needs mid = [marker names]", "list at least one marker")
        off = st.get("offset_m", [0.0, 0.0, 0.0])
        if not isinstance(off, list) or len(off) != 3 or not all(_number(v) for v in off):
            raise UserError(where + ".offset_m", "must be 3 numbers (m)", "e.g. [0, -0.05, 0]")
        if ("extend_from" in st) != ("extend_m" in st):
            raise UserError(where, "extend_from and extend_m go together", fmt)
        if "extend_from" in st and (not _names(st["extend_from"]) or not _number(st["extend_m"])):
            raise UserError(where, "extend_from must list markers and extend_m be a number (m)", fmt)
    elif method in HIP_METHODS:
        allowed = check_hip_table(where, st, method)
    elif method == "above_hips":
        allowed = ("fraction_of_height",)
        f = st.get("fraction_of_height", TRUNK_OF_HEIGHT)
        if not (_number(f) and 0.1 <= f <= 0.5):
            raise UserError(where + ".fraction_of_height", "must be a number in 0.1–0.5", f"e.g. {TRUNK_OF_HEIGHT}")
    elif method == "behind_ankle":
        allowed = ("ankle", "toe", "fraction")
        if not all(_names(st.get(k)) and len(st[k]) == 1 for k in ("ankle", "toe")):
            raise UserError(where, "'behind_ankle' needs ankle = [one marker] and toe = [one marker]", fmt)
        f = st.get("fraction", HEEL_FRACTION)
        if not (_number(f) and 0.1 <= f <= 1.0):
            raise UserError(where + ".fraction", "must be a number in 0.1–1.0", f"e.g. {HEEL_FRACTION}")
    else:
        raise UserError(where + ".method", f"unknown method {method!r}", _suggest(method, METHODS))
    for key in st:
        if key != "method" and key not in allowed:
            raise UserError(f"{where}.{key}", f"unknown key for method {method!r}", _suggest(key, allowed))
    return method


def _parse_landmark(where: str, lname: str, spec) -> Landmark:
    if not isinstance(spec, dict) or "static" not in spec or "clusters" not in spec:
        raise UserError(where, "needs 'static' and 'clusters'", "see the README's marker-map format")
    for key in spec:
        if key not in ("static", "clusters"):
            raise UserError(where, f"unknown key {key!r}", "use 'static' and 'clusters'")
    st = spec["static"]
    method = _check_static(where + ".static", st)
    clusters = spec["clusters"]
    if not isinstance(clusters, list) or not clusters or not all(_names(c) for c in clusters):
        raise UserError(where + ".clusters", "must be a list of marker lists", "e.g. [[\"R.Heel\"]]")
    for c in clusters:
        if method == "behind_ankle" and list(c) != [*st["ankle"], *st["toe"]]:
            raise UserError(where + ".clusters", "'behind_ankle' is carried by its ankle and toe markers",
                            f"clusters = [[\"{st['ankle'][0]}\", \"{st['toe'][0]}\"]]")
        if len(c) == 2 and method != "behind_ankle" and (method != "mid" or sorted(c) != sorted(st["mid"])):
            raise UserError(where + ".clusters", "a 2-marker cluster must be the static 'mid' markers",
                            "use 1 marker, the same 2 as 'mid', or >= 3")
    return Landmark(lname, dict(st), tuple(tuple(c) for c in clusters))


def load_marker_map(name_or_path: str | Path) -> MarkerMap:
    """Load a shipped map by name (e.g. "opensim-gait") or a map TOML file by path."""
    s = str(name_or_path)
    if s in shipped_maps():
        text = resources.files("gaitfd").joinpath("data", "maps", s + ".toml").read_text()
        source = f"marker map {s!r}"
    else:
        p = Path(s)
        if not p.is_file():
            raise UserError(f"marker map {s!r}", "is neither a shipped map nor a file",
                            f"shipped maps: {', '.join(shipped_maps())}")
        text = p.read_text()
        source = str(p)
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise UserError(source, f"not valid TOML: {e}", "fix the file") from None
    for key in data:
        if key not in ("description", "landmarks", "markers"):
            raise UserError(source, f"unknown key {key!r}", _suggest(key, ["description", "landmarks", "markers"]))
    alternatives = {}
    for lname, spec in data.get("landmarks", {}).items():
        where = f"{source}: landmarks.{lname}"
        if lname not in LANDMARKS:
            raise UserError(where, "unknown landmark", _suggest(lname, LANDMARKS))
        specs = spec if isinstance(spec, list) else [spec]
        if not specs:
            raise UserError(where, "lists no alternative", "give at least one [[landmarks.NAME]] table")
        alternatives[lname] = tuple(_parse_landmark(where if len(specs) == 1 else f"{where}[{k + 1}]", lname, sp)
                                    for k, sp in enumerate(specs))
    seg_markers = {}
    for seg, names in data.get("markers", {}).items():
        if seg not in HUMAN_SEGMENTS:
            raise UserError(f"{source}: markers.{seg}", "unknown segment", _suggest(seg, HUMAN_SEGMENTS))
        if not isinstance(names, list) or not all(isinstance(m, str) for m in names):
            raise UserError(f"{source}: markers.{seg}", "must be a list of marker names", "")
        seg_markers[seg] = tuple(names)
    return MarkerMap(s, source, {k: v[0] for k, v in alternatives.items()}, seg_markers, alternatives)


def _has_data(md: MarkerData, m: str) -> bool:
    return m in md.names and bool(np.isfinite(md.marker(m)).any())


def file_label(md: MarkerData) -> str:
    """The marker file's name, for messages."""
    return Path(md.source).name if md.source else "the marker data"


def _unusable(lm: Landmark, static: MarkerData, motion: MarkerData) -> str:
    """Why a landmark alternative cannot be used ('' when it can): the markers missing, per file."""
    files = {}
    for md, names in ((static, lm.static_names()), (motion, lm.motion_names())):
        for m in names:
            if not _has_data(md, m):
                w = f"{'absent from' if m not in md.names else 'empty in'} {file_label(md)}"
                if w not in files.setdefault(m, []):
                    files[m].append(w)
    groups = {}
    for m, ws in files.items():
        groups.setdefault(" and ".join(ws), []).append(m)
    return "; ".join(f"{', '.join(ms)} {w}" for w, ms in groups.items())


def resolve_marker_map(mmap: MarkerMap, static: MarkerData, motion: MarkerData) -> tuple[MarkerMap, list[str]]:
    """The map with one alternative per landmark: the first whose static markers have data in the
    static trial and whose cluster markers have data in both trials. A landmark with no usable
    alternative is dropped (its segment stays neutral), except the trunk's and legs' (``REQUIRED``:
    a ``UserError``, or with a single alternative left for the callers' marker checks); absent
    segment markers are dropped. Returns the resolved map and notes (one line each)."""
    notes, chosen, dropped_lm = [], {}, []
    alts = mmap.options()
    for name, options in alts.items():
        why = []
        for lm in options:
            missing = _unusable(lm, static, motion)
            if not missing:
                chosen[name] = lm
                break
            why.append(missing)
        else:
            detail = " | ".join(f"alternative {k + 1}: {w}" for k, w in enumerate(why)) if len(why) > 1 else why[0]
            if name in REQUIRED and len(options) == 1:
                chosen[name] = options[0]  # the callers' marker checks name the marker and the file
                continue
            if name in REQUIRED:
                raise UserError(str(static.source or motion.source or "markers"),
                                f"landmark {name} of {mmap.source} cannot be placed, markers missing: {detail}",
                                "the trunk and legs need their markers (the hip centres: both ASIS and "
                                "the PSIS or a sacral marker, or hip-centre markers); check the marker "
                                "map or the marker file")
            dropped_lm.append(f"{name} ({detail})")
    if dropped_lm:
        notes.append(f"{mmap.source}: landmarks dropped, their segments stay neutral: {'; '.join(dropped_lm)}")
    segs, dropped = {}, []
    for seg, names in mmap.segment_markers.items():
        keep = tuple(m for m in names if _has_data(static, m) and _has_data(motion, m))
        dropped += [f"{m} ({seg})" for m in names if m not in keep]
        if keep:
            segs[seg] = keep
    if dropped:
        notes.append(f"{mmap.source}: [markers] not in the data, not fitted: {', '.join(dropped)}")
    return MarkerMap(mmap.name, mmap.source, chosen, segs, {k: (v,) for k, v in chosen.items()}), notes


def _spelling(name: str) -> str:
    """A label without case and separators: ``R.ASIS``, ``R_ASIS``, ``r asis`` and ``RASIS`` alike."""
    return re.sub(r"[\s._\-]", "", name.lower())


def match_marker_case(mmap: MarkerMap, md: MarkerData | None) -> MarkerData | None:
    """The data with each marker the map names but the file spells otherwise (in another case or
    with other separators: ``lasi`` for ``LASI``, ``R_IAS`` or ``R.IAS`` for ``RIAS``) renamed to
    the map's spelling; only where the exact name is absent and one label matches."""
    if md is None:
        return None
    alts = mmap.options()
    wanted = ({m for lms in alts.values() for lm in lms for m in (*lm.static_names(), *lm.motion_names())}
              | {m for ms in mmap.segment_markers.values() for m in ms})
    names, rename = list(md.names), {}
    spelled = [(n, _spelling(n)) for n in names if n not in wanted]
    for w in wanted - set(names):
        hits = [n for n, sp in spelled if sp == _spelling(w)]
        if len(hits) == 1 and hits[0] not in rename:
            rename[hits[0]] = w
    if not rename:
        return md
    return replace(md, names=tuple(rename.get(n, n) for n in names),
                   filled=tuple((rename.get(n, n), msg) for n, msg in md.filled))


def _nearest_alternative(options, static: MarkerData, motion: MarkerData) -> str:
    """What the alternative the data come nearest to lacks (the most of its markers present)."""
    def present(lm):
        names = set(lm.static_names()) | set(lm.motion_names())
        return sum(_has_data(static, m) and _has_data(motion, m) for m in names) - 0.01 * len(names)
    return _unusable(max(options, key=present), static, motion)


def choose_marker_map(static0: MarkerData, motion0: MarkerData) -> tuple[MarkerMap, str]:
    """The shipped map that fits the data (``map = "auto"``): of those whose trunk and leg landmarks
    (``REQUIRED``) can all be placed, the one that places the most landmarks and segment markers
    (ties: the first by name). Returns (map, a note saying which); a ``UserError`` when none fits,
    naming what each map lacks."""
    best, lacks = None, []
    for name in shipped_maps():
        mmap = load_marker_map(name)
        static, motion = match_marker_case(mmap, static0), match_marker_case(mmap, motion0)
        alts = mmap.options()
        usable = {k for k, opts in alts.items() if any(not _unusable(lm, static, motion) for lm in opts)}
        missing = [k for k in REQUIRED if k in alts and k not in usable]
        if missing:
            more = " …" if len(missing) > 4 else ""
            why = _nearest_alternative(alts[missing[0]], static, motion)
            lacks.append((len(missing), f"{name} cannot place {', '.join(missing[:4])}{more} ({why})"))
            continue
        score = len(usable) + sum(_has_data(static, m) and _has_data(motion, m)
                                  for ms in mmap.segment_markers.values() for m in ms)
        if best is None or score > best[0]:
            best = (score, mmap)
    if best is None:
        lacks.sort(key=lambda x: x[0])
        raise UserError(file_label(motion0), f"no shipped marker map fits its markers; nearest: {lacks[0][1]}"
                        + "; also tried: " + ", ".join(text.split(" ", 1)[0] for _, text in lacks[1:]),
                        "write a marker map for this marker set (README: Marker maps) and give it "
                        "as markers.map in the trial file")
    return best[1], f"marker map: {best[1].name} (map = \"auto\": the shipped map that fits the markers)"


def missing_segments(mmap: MarkerMap) -> list[str]:
    """Segments (other than those that must exist) whose landmarks the map does not define."""
    return [seg for seg, lms in SEGMENT_LANDMARKS.items() if not all(lm in mmap.landmarks for lm in lms)]
