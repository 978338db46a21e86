"""Marker maps: which markers define which landmark (joint centre, segment end) of the planar model,
and how landmarks are reconstructed in the static trial and carried through the motion."""

from __future__ import annotations

import difflib
import tomllib
import warnings
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

import numpy as np

from ..errors import UserError
from ..io.data import MarkerData
from .segments import HUMAN_SEGMENTS

LANDMARKS = (
    "r_hip", "l_hip", "r_knee", "l_knee", "r_ankle", "l_ankle", "r_heel", "l_heel", "r_toe",
    "l_toe", "neck", "r_shoulder", "l_shoulder", "head_top", "r_elbow", "l_elbow", "r_wrist",
    "l_wrist",
)
BELL = (0.19, 0.30, 0.36)  # posterior, inferior, lateral fractions of the inter-ASIS width (Bell 1990)

# landmarks each segment needs to be placed by IK (else its joint stays neutral)
SEGMENT_LANDMARKS = {
    "trunk": ("r_hip", "l_hip", "neck"), "r_thigh": ("r_knee",), "r_shank": ("r_ankle",),
    "r_foot": ("r_heel", "r_toe"), "l_thigh": ("l_knee",), "l_shank": ("l_ankle",),
    "l_foot": ("l_heel", "l_toe"), "head": ("head_top",), "r_upper_arm": ("r_elbow",),
    "r_forearm": ("r_wrist",), "l_upper_arm": ("l_elbow",), "l_forearm": ("l_wrist",),
}


@dataclass(frozen=True)
class Landmark:
    name: str
    static: dict
    clusters: tuple[tuple[str, ...], ...]


@dataclass(frozen=True)
class MarkerMap:
    """A parsed marker map: landmarks by name and the markers fixed to each segment."""

    name: str
    source: str
    landmarks: dict[str, Landmark]
    segment_markers: dict[str, tuple[str, ...]]

    def required_markers(self) -> set[str]:
        out = set()
        for lm in self.landmarks.values():
            for c in lm.clusters:
                out.update(c)
        return out

    def static_markers(self) -> set[str]:
        out = set()
        for lm in self.landmarks.values():
            s = lm.static
            out.update(s.get("mid", ()))
            out.update(s.get("asis", ()))
            out.update(s.get("sacral", ()))
        return out


def shipped_maps() -> list[str]:
    d = resources.files("gaitfd").joinpath("data", "maps")
    return sorted(p.name[:-5] for p in d.iterdir() if p.name.endswith(".toml"))


def _suggest(key, valid):
    m = difflib.get_close_matches(str(key), list(valid), n=1)
    return f"did you mean {m[0]!r}?" if m else f"valid: {', '.join(sorted(valid))}"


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
    landmarks = {}
    for lname, spec in data.get("landmarks", {}).items():
        where = f"{source}: landmarks.{lname}"
        if lname not in LANDMARKS:
            raise UserError(where, "unknown landmark", _suggest(lname, LANDMARKS))
        if not isinstance(spec, dict) or "static" not in spec or "clusters" not in spec:
            raise UserError(where, "needs 'static' and 'clusters'", "see the README's marker-map format")
        for key in spec:
            if key not in ("static", "clusters"):
                raise UserError(where, f"unknown key {key!r}", "use 'static' and 'clusters'")
        st = spec["static"]
        if not isinstance(st, dict):
            raise UserError(where + ".static", "must be a table", "e.g. {mid = [\"R.Knee.Lat\", \"R.Knee.Med\"]}")
        method = st.get("method", "mid")
        if method == "mid":
            if not st.get("mid") or not all(isinstance(m, str) for m in st["mid"]):
                raise UserError(where + ".static", "needs mid = [marker names]", "list at least one marker")
            off = st.get("offset_m", [0.0, 0.0, 0.0])
            if len(off) != 3 or not all(isinstance(v, (int, float)) for v in off):
                raise UserError(where + ".static.offset_m", "must be 3 numbers (m)", "e.g. [0, -0.05, 0]")
        elif method == "bell":
            if st.get("side") not in ("r", "l") or len(st.get("asis", ())) != 2 or not st.get("sacral"):
                raise UserError(where + ".static", "bell needs side = 'r'|'l', asis = [right, left], sacral = [...]",
                                "see the README's marker-map format")
            co = st.get("coefficients", BELL)
            if (not isinstance(co, (list, tuple)) or len(co) != 3
                    or not all(isinstance(v, (int, float)) and 0 <= v < 1 for v in co)):
                raise UserError(where + ".static.coefficients", "must be 3 fractions of the inter-ASIS width",
                                "[posterior, inferior, lateral], e.g. [0.19, 0.30, 0.36] (Bell 1990)")
        else:
            raise UserError(where + ".static.method", f"unknown method {method!r}", "use 'mid' or 'bell'")
        clusters = spec["clusters"]
        if (not isinstance(clusters, list) or not clusters
                or not all(isinstance(c, list) and c and all(isinstance(m, str) for m in c) for c in clusters)):
            raise UserError(where + ".clusters", "must be a list of marker lists", "e.g. [[\"R.Heel\"]]")
        for c in clusters:
            if len(c) == 2 and method == "mid" and sorted(c) != sorted(st["mid"]):
                raise UserError(where + ".clusters", "a 2-marker cluster must be the static 'mid' markers",
                                "use 1 marker, the same 2 as 'mid', or >= 3")
        landmarks[lname] = Landmark(lname, dict(st), tuple(tuple(c) for c in clusters))
    seg_markers = {}
    for seg, names in data.get("markers", {}).items():
        if seg not in HUMAN_SEGMENTS:
            raise UserError(f"{source}: markers.{seg}", "unknown segment", _suggest(seg, HUMAN_SEGMENTS))
        if not isinstance(names, list) or not all(isinstance(m, str) for m in names):
            raise UserError(f"{source}: markers.{seg}", "must be a list of marker names", "")
        seg_markers[seg] = tuple(names)
    return MarkerMap(s, source, landmarks, seg_markers)


def _mean_of(md: MarkerData, names, where) -> np.ndarray:
    idx = []
    for n in names:
        if n not in md.names:
            raise UserError(str(md.source or "markers"), f"marker {n!r} ({where}) is absent",
                            "check the marker map or the marker file")
        idx.append(md.names.index(n))
    return md.xyz[:, idx, :].mean(axis=1)


def static_landmarks(mmap: MarkerMap, static: MarkerData) -> dict[str, np.ndarray]:
    """Landmark positions (3,) m in the static trial (averaged over its frames)."""
    out = {}
    for name, lm in mmap.landmarks.items():
        st = lm.static
        if st.get("method", "mid") == "bell":
            ra = np.nanmean(_mean_of(static, [st["asis"][0]], name), axis=0)
            la = np.nanmean(_mean_of(static, [st["asis"][1]], name), axis=0)
            sac = np.nanmean(_mean_of(static, st["sacral"], name), axis=0)
            origin = 0.5 * (ra + la)
            ez = (ra - la) / np.linalg.norm(ra - la)          # to the subject's right
            ex = origin - sac
            ex -= ez * (ex @ ez)
            ex /= np.linalg.norm(ex)                           # forward
            ey = np.cross(ez, ex)                              # up
            w = np.linalg.norm(ra - la)
            post, inf, lat = st.get("coefficients", BELL)
            lateral = lat if st["side"] == "r" else -lat
            out[name] = origin + w * (-post * ex - inf * ey + lateral * ez)
        else:
            p = np.nanmean(_mean_of(static, st["mid"], name), axis=0)
            out[name] = p + np.asarray(st.get("offset_m", [0.0, 0.0, 0.0]), float)
        if not np.all(np.isfinite(out[name])):
            raise UserError(str(static.source or "static"), f"landmark {name!r} has no data",
                            "the static trial must contain its markers")
    return out


def _kabsch_carry(static_pts, motion_pts, static_target):
    """Carry static_target (3,) rigidly with a cluster: static_pts (k, 3), motion_pts (n, k, 3)."""
    cs = static_pts.mean(axis=0)
    cm = motion_pts.mean(axis=1)                              # (n, 3)
    A = static_pts - cs
    B = motion_pts - cm[:, None, :]
    H = np.einsum("ki,nkj->nij", A, B)
    U, _, Vt = np.linalg.svd(H)
    d = np.sign(np.linalg.det(np.einsum("nij,njk->nik", U, Vt).transpose(0, 2, 1)))
    D = np.zeros((len(d), 3, 3))
    D[:, 0, 0] = 1.0
    D[:, 1, 1] = 1.0
    D[:, 2, 2] = d
    R = np.einsum("nji,njk,nlk->nil", Vt, D, U)               # R = V D Uᵀ
    return cm + np.einsum("nij,j->ni", R, static_target - cs)


def motion_landmarks(mmap: MarkerMap, static: MarkerData, motion: MarkerData,
                     static_lm: dict[str, np.ndarray] | None = None) -> dict[str, np.ndarray]:
    """Landmark trajectories (n, 3) m during the motion, NaN where their markers are missing."""
    if static_lm is None:
        static_lm = static_landmarks(mmap, static)
    out = {}
    for name, lm in mmap.landmarks.items():
        estimates = []
        for cluster in lm.clusters:
            mot = np.stack([motion.marker(m) if m in motion.names else _absent(motion, m, name)
                            for m in cluster], axis=1)
            if len(cluster) == 1:
                offset = static_lm[name] - np.nanmean(static.marker(cluster[0]), axis=0)
                estimates.append(mot[:, 0, :] + offset)
            elif len(cluster) == 2:
                estimates.append(mot.mean(axis=1))
            else:
                st = np.stack([np.nanmean(static.marker(m), axis=0) for m in cluster])
                est = np.full((mot.shape[0], 3), np.nan)
                ok = np.all(np.isfinite(mot), axis=(1, 2))
                if ok.any():
                    est[ok] = _kabsch_carry(st, mot[ok], static_lm[name])
                estimates.append(est)
        out[name] = np.nanmean(np.stack(estimates), axis=0) if len(estimates) > 1 else estimates[0]
    return out


def _absent(motion: MarkerData, marker: str, landmark: str):
    raise UserError(str(motion.source or "markers"), f"marker {marker!r} (needed for {landmark}) is absent",
                    "check the marker map or the marker file")


def missing_segments(mmap: MarkerMap) -> list[str]:
    """Segments (other than those that must exist) whose landmarks the map does not define."""
    out = []
    for seg, lms in SEGMENT_LANDMARKS.items():
        if not all(l in mmap.landmarks for l in lms):
            out.append(seg)
    return out


def warn_missing(mmap: MarkerMap) -> list[str]:
    segs = missing_segments(mmap)
    for seg in segs:
        warnings.warn(f"{mmap.source}: segment {seg} has no landmarks; its joint stays at neutral")
    return segs
