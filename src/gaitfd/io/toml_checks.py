"""Strict validation of a TOML document against its allowed keys: every problem is a
``UserError`` whose ``where`` is ``<file>: <dotted key>``, with the nearest valid key suggested."""

from __future__ import annotations

import difflib
import math
from pathlib import Path

from gaitfd.errors import UserError


def _all_keys(schema: dict, prefix: str = "") -> list[str]:
    out = []
    for key, sub in schema.items():
        out.append(prefix + key)
        if isinstance(sub, dict):
            out.extend(_all_keys(sub, prefix + key + "."))
    return out


class Checker:
    """Validation helpers for one TOML document with the allowed keys ``schema`` (a dict value is
    a sub-table); ``shown`` is the file path as the user gave it (for messages), ``path`` the
    resolved one (for resolving relative paths)."""

    def __init__(self, path: Path, schema: dict, shown: Path | None = None):
        self.path = path.resolve()
        self.schema = schema
        self.shown = shown if shown is not None else path

    def err(self, key: str, what: str, hint: str = "") -> UserError:
        return UserError(f"{self.shown}: {key}" if key else self.shown, what, hint)

    def unknown_keys(self, doc: dict, schema: dict, prefix: str = "") -> None:
        for key, value in doc.items():
            dotted = prefix + key
            if key not in schema:
                raise self.err(dotted, "unknown key", self._suggest(key, schema, prefix))
            sub = schema[key]
            if isinstance(sub, dict):
                if not isinstance(value, dict):
                    raise self.err(dotted, f"must be a table ([{dotted}]), got {kind(value)}")
                self.unknown_keys(value, sub, dotted + ".")

    def _suggest(self, key: str, schema: dict, prefix: str) -> str:
        near = difflib.get_close_matches(key, list(schema), n=1, cutoff=0.6)
        if near:
            return f"did you mean {prefix + near[0]!r}?"
        everywhere = _all_keys(self.schema)
        by_leaf = {k.rsplit(".", 1)[-1]: k for k in everywhere}
        near = difflib.get_close_matches(key, list(by_leaf), n=1, cutoff=0.75)
        if near:
            return f"did you mean {by_leaf[near[0]]!r}?"
        valid = ", ".join(k for k in schema)
        return f"valid keys here: {valid}"

    def number(self, table: dict, key: str, dotted: str, default=None, *, required=False):
        if key not in table:
            if required:
                raise self.err(dotted, "missing (required)")
            return default
        value = table[key]
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise self.err(dotted, f"must be a number, got {kind(value)}")
        if not math.isfinite(value):
            raise self.err(dotted, f"must be a finite number, got {value}")
        return float(value)

    def boolean(self, table: dict, key: str, dotted: str, default: bool) -> bool:
        if key not in table:
            return default
        value = table[key]
        if not isinstance(value, bool):
            raise self.err(dotted, f"must be true or false, got {kind(value)}")
        return value

    def string(self, table: dict, key: str, dotted: str, default=None, *, required=False):
        if key not in table:
            if required:
                raise self.err(dotted, "missing (required)")
            return default
        value = table[key]
        if not isinstance(value, str):
            raise self.err(dotted, f"must be a string, got {kind(value)}")
        if not value.strip():
            raise self.err(dotted, "must not be empty")
        return value.strip()

    def file(self, table: dict, key: str, dotted: str, *, required=False,
             suffixes: tuple[str, ...] | None = None) -> Path | None:
        text = self.string(table, key, dotted, required=required)
        if text is None:
            return None
        path = (self.path.parent / Path(text).expanduser()).resolve()
        if suffixes and path.suffix.lower() not in suffixes:
            raise self.err(dotted, f"{text!r} has an unsupported extension",
                           f"expected {' or '.join(suffixes)}")
        if not path.is_file():
            what = "is a folder, not a file" if path.is_dir() else "file not found"
            raise self.err(dotted, f"{what}: {path}", "paths are relative to the trial file's folder")
        return path

    def auto_or_number(self, table: dict, key: str, dotted: str, *, minimum: float = 0.0):
        if key not in table:
            return None
        value = table[key]
        if isinstance(value, str) and value.strip().lower() == "auto":
            return None
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
            raise self.err(dotted, f"must be \"auto\" or a number, got {value!r}")
        if value < minimum:
            raise self.err(dotted, f"must be ≥ {minimum:g}, got {value:g}")
        return float(value)


def kind(value) -> str:
    """A value's TOML kind, for messages."""
    names = {str: "a string", bool: "a boolean", int: "an integer", float: "a number",
             dict: "a table", list: "an array"}
    return names.get(type(value), type(value).__name__) + (f" ({value!r})" if not isinstance(value, (dict, list)) else "")


def table(doc: dict, key: str) -> dict:
    """A sub-table, empty when absent."""
    return doc.get(key, {})
