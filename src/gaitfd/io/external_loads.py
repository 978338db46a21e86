"""OpenSim ExternalLoads XML: which force columns belong to which foot (``read_external_loads``),
and the column-name prefixes of one foot's wrench (``ForceColumns``). The force table itself is
read by :mod:`gaitfd.io.force_table`.

Only ground-expressed forces and points are accepted (``force_expressed_in_body`` and
``point_expressed_in_body`` = ground, OpenSim's default), as in every OpenSim GRF file.
"""

from __future__ import annotations

import os
import re
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

from gaitfd.errors import UserError
from gaitfd.io.sto import read_text_file

FEET = ("r", "l")


@dataclass(frozen=True)
class ForceColumns:
    """Column-name prefixes of one foot's wrench: the columns are prefix + "x", "y", "z".

    force_identifier: force (N); point_identifier: point of application (m, ground);
    torque_identifier: free torque about that point (N·m), or None when the file has none (zero);
    body: the OpenSim body it is applied to (informative).
    """

    force_identifier: str
    point_identifier: str
    torque_identifier: str | None = None
    body: str = ""

    def columns(self) -> list[str]:
        """All the column names this foot needs."""
        out = [p + a for p in (self.force_identifier, self.point_identifier) for a in "xyz"]
        if self.torque_identifier:
            out += [self.torque_identifier + a for a in "xyz"]
        return out


_SUFFIX = re.compile(r"(?:^|[_\-.\s])(r|l|right|left)$", re.IGNORECASE)
_PREFIX = re.compile(r"^(r|l|right|left)[_\-.\s]", re.IGNORECASE)
_FOOT_WORD = re.compile(r"^(?:calcn|calcaneus|foot|toes?|talus|heel)[_\-.\s]?(r|l|right|left)$",
                        re.IGNORECASE)


def foot_of_body(body: str) -> str | None:
    """"r" or "l" for a foot body name (``calcn_r``, ``foot_l``, ``toes_r``, ``r_foot``,
    ``calcnR`` ...), None when the name says no side."""
    name = body.strip()
    for pattern in (_FOOT_WORD, _SUFFIX, _PREFIX):
        m = pattern.search(name)
        if m:
            return m.group(1)[0].lower()
    return None


def _text(elem: ET.Element, tag: str) -> str | None:
    child = elem.find(tag)
    if child is None or child.text is None:
        return None
    return child.text.strip() or None


def read_external_loads(xml_path: str | os.PathLike) -> dict[str, ForceColumns] | list[ForceColumns]:
    """Read an OpenSim ExternalLoads file: {"r": ForceColumns, "l": ForceColumns}, one force per
    foot; or, when it applies several forces to one foot (OpenSim adds them: one ExternalForce per
    plate of a walkway; AddBiomechanics writes every plate on ``talus_r``), every enabled force as a
    force plate (a list, in the file's order), which ``gaitfd.io.force_table.load_forces`` hands to the feet standing on
    them. Disabled forces (``isDisabled`` true) are skipped; each foot needs at least one force.
    """
    path = Path(xml_path)
    text = read_text_file(path, "OpenSim ExternalLoads XML file")
    if re.search(r"<!\s*(DOCTYPE|ENTITY)", text, re.IGNORECASE):
        raise UserError(path, "XML with a DOCTYPE or ENTITY declaration is refused",
                        "an OpenSim ExternalLoads file needs neither")
    try:
        root = ET.fromstring(text)
    except ET.ParseError as exc:
        raise UserError(path, f"malformed XML: {exc}") from None

    forces = list(root.iter("ExternalForce"))
    if not forces:
        raise UserError(path, "no <ExternalForce> element",
                        "expected an OpenSim ExternalLoads file with one ExternalForce per foot")
    found: dict[str, list[ForceColumns]] = {}
    ordered: list[ForceColumns] = []
    for elem in forces:
        label = elem.get("name") or "(unnamed)"
        if (_text(elem, "isDisabled") or "false").lower() in ("true", "1", "yes"):
            continue
        body = _text(elem, "applied_to_body")
        if body is None:
            raise UserError(path, f"ExternalForce {label!r} has no applied_to_body")
        foot = foot_of_body(body)
        if foot is None:
            raise UserError(path, f"ExternalForce {label!r}: cannot tell the foot of body {body!r}",
                            "use a body name ending in _r or _l, e.g. calcn_r")
        for tag in ("force_expressed_in_body", "point_expressed_in_body"):
            frame = _text(elem, tag) or "ground"
            if frame.lower() != "ground":
                raise UserError(path, f"ExternalForce {label!r}: {tag} is {frame!r}",
                                "gaitfd needs ground reactions expressed in ground")
        force_id = _text(elem, "force_identifier")
        point_id = _text(elem, "point_identifier")
        if force_id is None:
            raise UserError(path, f"ExternalForce {label!r} has no force_identifier")
        if point_id is None:
            raise UserError(path, f"ExternalForce {label!r} has no point_identifier",
                            "gaitfd needs the point of application (centre of pressure)")
        cols = ForceColumns(force_id, point_id, _text(elem, "torque_identifier"), body)
        found.setdefault(foot, []).append(cols)
        ordered.append(cols)
    if any(len(v) > 1 for v in found.values()):
        return ordered
    for foot in FEET:
        if foot not in found:
            raise UserError(path, f"no enabled ExternalForce on the {'right' if foot == 'r' else 'left'} foot",
                            "gaitfd needs one force per foot (bodies ending in _r and _l)")
    return {foot: found[foot][0] for foot in FEET}
