"""Segment inertial parameters from the shipped anthropometric tables (de Leva 1996; Dempster/Winter).

All fractions: mass of body mass; centre of mass along the segment from its first (proximal)
endpoint, as a fraction of the segment length; sagittal radius of gyration about the CoM as a
fraction of the segment length (I_cm = m (rg L)²).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from importlib import resources

from ..errors import UserError


@dataclass(frozen=True)
class SegmentFractions:
    """mass (of body mass), com (from the proximal endpoint, of length), rg (sagittal, of length)."""

    mass: float
    com: float
    rg: float
    endpoints: str


def _read_table(filename: str) -> list[list[str]]:
    text = resources.files("gaitfd").joinpath("data", "anthropometry", filename).read_text()
    return [line.split("\t") for line in text.splitlines() if line.strip()]


@lru_cache(maxsize=None)
def de_leva(sex: str = "male") -> dict[str, SegmentFractions]:
    """de Leva (1996) parameters by segment name ("Head", "Trunk", "Thigh", ...), for male/female."""
    files = {"male": "BSPmale_ZdeLeva.txt", "female": "BSPfemale_ZdeLeva.txt"}
    if sex not in files:
        raise UserError("sex", f"unknown sex {sex!r}", "use 'male' or 'female'")
    rows = _read_table(files[sex])
    out = {}
    for r in rows[1:]:
        out[r[0].strip()] = SegmentFractions(
            mass=float(r[2]), com=float(r[3]), rg=float(r[4]), endpoints=r[1].strip()
        )
    return out


@lru_cache(maxsize=None)
def dempster_winter() -> dict[str, SegmentFractions]:
    """Dempster's parameters as tabulated by Winter (Table 4.1); com from the proximal end."""
    rows = _read_table("BSP_DempsterWinter.txt")
    out = {}
    for r in rows[1:]:
        rg = float(r[5]) if r[5].strip().lower() != "nan" else float("nan")
        out[r[0].strip()] = SegmentFractions(
            mass=float(r[2]), com=float(r[3]), rg=rg, endpoints=r[1].strip()
        )
    return out
