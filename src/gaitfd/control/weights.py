"""The case-2 output weights as a file (weights.toml): one positive weight per coordinate."""

from __future__ import annotations

import difflib
import tomllib
from pathlib import Path

import numpy as np

from ..errors import UserError
from ..io.atomic import atomic_write_text
from ..model.segments import COORDINATES


def read_weights_toml(path, names=COORDINATES) -> np.ndarray:
    """Weights (len(names),) from ``[weights] <coordinate> = value``; every coordinate required."""
    path = Path(path)
    try:
        d = tomllib.loads(path.read_text())
    except FileNotFoundError:
        raise UserError(str(path), "weights file not found", "give an existing weights.toml") from None
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as e:
        raise UserError(str(path), f"not valid TOML ({e})", "fix the file") from None
    for key in d:
        if key not in ("weights", "meta"):
            raise UserError(f"{path}: {key}", "unknown key", "use [weights] and optionally [meta]")
    w = d.get("weights")
    if not isinstance(w, dict):
        raise UserError(str(path), "has no [weights] table", "add [weights] with one entry per coordinate")
    for key in w:
        if key not in names:
            m = difflib.get_close_matches(key, names, n=1)
            raise UserError(f"{path}: weights.{key}", "unknown coordinate",
                            f"did you mean {m[0]!r}?" if m else f"valid: {', '.join(names)}")
    out = np.empty(len(names))
    for i, n in enumerate(names):
        if n not in w:
            raise UserError(f"{path}: weights.{n}", "missing", "give a weight for every coordinate")
        v = w[n]
        if not isinstance(v, (int, float)) or isinstance(v, bool) or not np.isfinite(v) or v <= 0:
            raise UserError(f"{path}: weights.{n}", f"must be a positive number, got {v!r}", "")
        out[i] = float(v)
    return out


def format_weights_toml(weights, names=COORDINATES, comments=()) -> str:
    lines = ["# gaitfd case-2 output weights (dimensionless; W = diag of these), one per coordinate"]
    lines += [f"# {c}" for c in comments]
    lines += ["[weights]"] + [f"{n} = {float(v)!r}" for n, v in zip(names, weights)]
    return "\n".join(lines) + "\n"


def write_weights_toml(path, weights, names=COORDINATES, comments=()) -> Path:
    return atomic_write_text(path, format_weights_toml(weights, names, comments))
