"""The inertials of a URDF as written, and the loader's physical check of them.

urdfdom (under Pinocchio) reads a ``<mass value="nan"/>``, ``"inf"`` or ``"abc"`` as 0 with a
warning, and accepts negative masses and inertias no body can have. :func:`require_physical`
reads the text of every ``<inertial>`` itself, before Pinocchio sees it, and refuses:

* a mass or inertia entry that is not a finite number (``nan``, ``inf``, ``abc``);
* a negative mass;
* an inertia that is not positive semidefinite (a principal moment below
  ``-PSD_TOLERANCE`` times the sum of |moments|), or whose principal moments break the
  triangle inequality (the largest above the sum of the other two by more than
  ``PSD_TOLERANCE`` times the sum: no distribution of mass has it);

and, once Pinocchio has merged the links joined by fixed joints, an airframe whose mass is not
finite and positive or whose inertia is not positive definite (a point or a rod cannot be
flown in attitude). ``aero-pin validate`` loads a model without this check
(``load_robot(..., check_physical=False)``) so that it can report every such fault as a failed
check instead.

:func:`require_well_formed` refuses what urdfdom would read silently in one of several ways,
always (validate too): a link with two ``<inertial>``, an ``<inertial>`` with two ``<mass>``,
``<inertia>`` or ``<origin>``, or missing its ``<mass>`` or ``<inertia>``, a ``<mass>``
without ``value`` and an ``<inertia>`` missing any of its six attributes (urdfdom reads a
missing one as 0).
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field

import numpy as np

from aero_pin.exceptions import NonPhysicalModelError, RobotModelError

PSD_TOLERANCE = 1e-12
"""Relative tolerance on the smallest principal moment of an inertia (over the sum of
|moments|): below ``-PSD_TOLERANCE`` it is not positive semidefinite."""

INERTIA_KEYS = ("ixx", "iyy", "izz", "ixy", "ixz", "iyz")


@dataclass(frozen=True)
class LinkInertial:
    """One ``<inertial>`` as written in the URDF (principal moments do not depend on rpy).

    Attributes:
        where: ``"link 'name'"``.
        mass_kg: the mass (NaN when the text is not a number).
        inertia_kg_m2: the symmetric inertia matrix (3, 3) (NaN entries likewise).
        texts: the attribute texts as written, ``{"mass": ..., "ixx": ..., ...}``.
    """

    where: str
    mass_kg: float
    inertia_kg_m2: np.ndarray
    texts: dict = field(default_factory=dict)


def _number(element: ET.Element | None, attribute: str) -> tuple[float, str]:
    if element is None:
        return 0.0, "0"
    text = element.get(attribute, "0")
    try:
        return float(text), text
    except ValueError:
        return math.nan, text


def urdf_inertials(urdf_xml: str) -> list[LinkInertial]:
    """Every link's inertial in ``urdf_xml`` (links without one have none and are skipped)."""
    root = ET.fromstring(urdf_xml)
    out = []
    for link in root.iter("link"):
        inertial = link.find("inertial")
        if inertial is None:
            continue
        mass, mass_text = _number(inertial.find("mass"), "value")
        inertia = inertial.find("inertia")
        values = {key: _number(inertia, key) for key in INERTIA_KEYS}
        ixx, iyy, izz, ixy, ixz, iyz = (values[key][0] for key in INERTIA_KEYS)
        matrix = np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]])
        texts = {"mass": mass_text, **{key: values[key][1] for key in INERTIA_KEYS}}
        out.append(LinkInertial(f"link {link.get('name')!r}", mass, matrix, texts))
    return out


def require_well_formed(urdf_xml: str, where: str) -> None:
    """Refuse an ``<inertial>`` urdfdom would read silently (see the module docstring).

    Raises:
        RobotModelError: naming the link and the element.
    """
    root = ET.fromstring(urdf_xml)
    for link in root.iter("link"):
        name = f"link {link.get('name')!r}"
        inertials = link.findall("inertial")
        if len(inertials) > 1:
            raise RobotModelError(
                f"{where}: {name} has {len(inertials)} <inertial> elements; give one (urdfdom "
                "would read the first and ignore the others)"
            )
        if not inertials:
            continue
        for tag in ("mass", "inertia", "origin"):
            count = len(inertials[0].findall(tag))
            if count > 1:
                raise RobotModelError(
                    f"{where}: {name} has {count} <{tag}> elements in its <inertial>; give one "
                    "(urdfdom would read the first and ignore the others)"
                )
        mass, inertia = inertials[0].find("mass"), inertials[0].find("inertia")
        if mass is None or inertia is None:
            lacking = "<mass>" if mass is None else "<inertia>"
            raise RobotModelError(
                f"{where}: {name} has an <inertial> without {lacking}; give <mass value=.../> "
                "and <inertia ixx=... ixy=... ixz=... iyy=... iyz=... izz=.../>"
            )
        if mass.get("value") is None:
            raise RobotModelError(f"{where}: {name} has a <mass> without its value attribute")
        missing = [key for key in INERTIA_KEYS if inertia.get(key) is None]
        if missing:
            raise RobotModelError(
                f"{where}: {name} has an <inertia> without {', '.join(missing)}; give all six "
                f"of {', '.join(INERTIA_KEYS)} (urdfdom would read a missing one as 0)"
            )


def _not_finite(text: str) -> str:
    try:
        float(text)
    except ValueError:
        return "is not a number"
    return "is not finite"


def require_physical(urdf_xml: str, where: str) -> None:
    """Refuse inertials no rigid body can have, from the URDF text (see the module docstring).

    Raises:
        NonPhysicalModelError: naming the link, the value and what is allowed.
    """
    for item in urdf_inertials(urdf_xml):
        if not math.isfinite(item.mass_kg):
            text = item.texts["mass"]
            raise NonPhysicalModelError(
                f"{where}: {item.where} has <mass value={text!r}/>, which {_not_finite(text)}; "
                "a mass must be a finite number >= 0 (urdfdom would silently read it as 0)"
            )
        if item.mass_kg < 0:
            raise NonPhysicalModelError(
                f"{where}: {item.where} has mass {item.mass_kg:g} kg; a mass must be >= 0"
            )
        for key in INERTIA_KEYS:
            text = item.texts[key]
            try:
                finite = math.isfinite(float(text))
            except ValueError:
                finite = False
            if not finite:
                raise NonPhysicalModelError(
                    f"{where}: {item.where} has <inertia {key}={text!r}>, which "
                    f"{_not_finite(text)}; inertia entries must be finite numbers"
                )
        moments = np.linalg.eigvalsh(item.inertia_kg_m2)
        scale = float(np.sum(np.abs(moments)))
        pretty = ", ".join(f"{m:.4g}" for m in moments)
        if scale > 0 and moments[0] < -PSD_TOLERANCE * scale:
            raise NonPhysicalModelError(
                f"{where}: {item.where} has an inertia with principal moments {pretty} kg m^2; "
                "an inertia must be positive semidefinite (no negative moment)"
            )
        if scale > 0 and moments[2] - moments[0] - moments[1] > PSD_TOLERANCE * scale:
            raise NonPhysicalModelError(
                f"{where}: {item.where} has an inertia with principal moments {pretty} kg m^2, "
                f"which break the triangle inequality ({moments[2]:.4g} > {moments[0]:.4g} + "
                f"{moments[1]:.4g}); no rigid body has this inertia"
            )


def require_airframe_inertia(inertia_kg_m2: np.ndarray, base_link: str, where: str) -> None:
    """The airframe's inertia about its CoM (its link with those fixed to it) must be
    positive definite: every principal moment above ``PSD_TOLERANCE`` times their sum.

    Raises:
        NonPhysicalModelError: it is not (a zero inertia, a rod).
    """
    moments = np.linalg.eigvalsh(np.asarray(inertia_kg_m2, dtype=float))
    scale = float(np.sum(np.abs(moments)))
    if not (np.all(np.isfinite(moments)) and moments[0] > PSD_TOLERANCE * scale):
        pretty = ", ".join(f"{m:.4g}" for m in moments)
        raise NonPhysicalModelError(
            f"{where}: the airframe {base_link!r} (with the links fixed to it) has principal "
            f"moments of inertia {pretty} kg m^2; each must be > 0"
        )


def require_airframe_mass(mass_kg: float, base_link: str, where: str) -> None:
    """The airframe (its link with those fixed to it) must have a finite, positive mass.

    Raises:
        NonPhysicalModelError: it does not.
    """
    if not (math.isfinite(mass_kg) and mass_kg > 0):
        raise NonPhysicalModelError(
            f"{where}: the airframe {base_link!r} (with the links fixed to it) has mass "
            f"{mass_kg:g} kg; it must be finite and > 0"
        )
