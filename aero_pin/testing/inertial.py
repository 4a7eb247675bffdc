"""Physical inertials: masses finite and non-negative, inertias a rigid body can have.

Both checks read every ``<link><inertial>`` of the URDF the robot was loaded from (Pinocchio
merges links joined by fixed joints, so a bad link could hide inside a merged body), and
also the merged bodies Pinocchio built, named by the joint that carries them.
"""

from __future__ import annotations

import math

import numpy as np

from aero_pin.robot.inertials import LinkInertial, urdf_inertials
from aero_pin.robot.loader import BASE_JOINT_ID, AerialRobot
from aero_pin.testing.result import CheckResult, asserting, fmt

INERTIA_TOLERANCE = 1e-12
"""Relative tolerance of the inertia conditions (violation over the sum of |moments|)."""


def _model_inertials(robot: AerialRobot) -> list[LinkInertial]:
    model = robot.model
    out = []
    for j in range(1, model.njoints):
        inertia = model.inertias[j]
        out.append(
            LinkInertial(
                f"the body on joint {model.names[j]!r} (links merged by Pinocchio)",
                float(inertia.mass),
                np.array(inertia.inertia, dtype=float),
            )
        )
    return out


def _culprit(where: str) -> str:
    """``"link 'x'"`` -> ``"x"``; the body of a joint -> the joint's name."""
    return where.split("'")[1] if "'" in where else where


def check_link_masses(robot: AerialRobot) -> CheckResult:
    """Every link's mass is finite and non-negative, and the airframe's is positive."""
    links = urdf_inertials(robot.urdf_xml)
    base = robot.sidecar.base_link
    problems: list[tuple[float, str, str]] = []  # (violation kg, culprit, sentence)
    for item in links:
        m = item.mass_kg
        if not math.isfinite(m):
            problems.append(
                (math.inf, item.where, f"{item.where} has mass {m!r}; it must be finite")
            )
        elif m < 0:
            problems.append(
                (-m, item.where, f"{item.where} has mass {fmt(m)} kg; a mass must be >= 0")
            )
    base_mass = next((i.mass_kg for i in links if i.where == f"link {base!r}"), 0.0)
    if math.isfinite(base_mass) and base_mass <= 0:
        problems.append(
            (
                max(-base_mass, 0.0),
                f"link {base!r}",
                f"the airframe link {base!r} has mass {fmt(base_mass)} kg; it must be positive",
            )
        )
    if not problems:  # a merged body can only go wrong through its links; checked anyway
        for item in _model_inertials(robot):
            if not (math.isfinite(item.mass_kg) and item.mass_kg >= 0):
                problems.append(
                    (math.inf, item.where, f"{item.where} has mass {item.mass_kg!r} kg")
                )
    checked = "every link's mass is finite and >= 0, the airframe's > 0"
    if problems:
        worst = max(p[0] for p in problems)
        culprits = tuple(dict.fromkeys(_culprit(p[1]) for p in problems))
        message = "; ".join(dict.fromkeys(p[2] for p in problems))
        return CheckResult(
            "link_masses",
            checked,
            worst,
            0.0,
            "kg",
            False,
            message,
            culprits,
            {"masses_kg": {i.where: i.mass_kg for i in links}},
        )
    message = (
        f"all {len(links)} links with an inertial have finite, non-negative masses "
        f"(airframe {base!r} {fmt(base_mass)} kg, robot {fmt(robot.total_mass_kg)} kg)"
    )
    return CheckResult(
        "link_masses",
        checked,
        0.0,
        0.0,
        "kg",
        True,
        message,
        (),
        {"masses_kg": {i.where: i.mass_kg for i in links}},
    )


def _inertia_violation(matrix: np.ndarray) -> tuple[float, str]:
    """(relative violation, what is wrong) of one inertia matrix about its CoM."""
    if not np.all(np.isfinite(matrix)):
        return math.inf, "has non-finite entries"
    asym = float(np.max(np.abs(matrix - matrix.T)))
    moments = np.linalg.eigvalsh(0.5 * (matrix + matrix.T))
    scale = float(np.sum(np.abs(moments)))
    if scale == 0.0:
        return (0.0, "") if asym == 0.0 else (math.inf, "is not symmetric")
    pretty = ", ".join(fmt(x, 4) for x in moments)
    worst, why = 0.0, ""
    if asym / scale > worst:
        worst, why = asym / scale, f"is not symmetric (|I - I^T| up to {fmt(asym)} kg m^2)"
    if -moments[0] / scale > worst:
        worst = -moments[0] / scale
        why = f"has principal moments {pretty} kg m^2, one negative (it must be PSD)"
    big, others = moments[2], moments[0] + moments[1]
    if (big - others) / scale > worst:
        worst = (big - others) / scale
        why = (
            f"has principal moments {pretty} kg m^2, which violate the triangle inequality "
            f"({fmt(big, 4)} > {fmt(moments[0], 4)} + {fmt(moments[1], 4)}); "
            "no rigid body has this inertia"
        )
    return worst, why


def _airframe_degeneracy(robot: AerialRobot, tol: float) -> tuple[float, str]:
    """(1 - smallest principal moment / mean moment, what is wrong) of the airframe's merged
    inertia: a zero or rod-like airframe inertia cannot be flown in attitude."""
    moments = np.linalg.eigvalsh(np.asarray(robot.model.inertias[BASE_JOINT_ID].inertia))
    scale = float(np.sum(np.abs(moments)))
    if scale > 0 and moments[0] > tol * scale:
        return 0.0, ""
    residual = 1.0 if scale == 0 else 1.0 - 3.0 * float(moments[0]) / scale
    pretty = ", ".join(fmt(x, 4) for x in moments)
    base = robot.sidecar.base_link
    return residual, (
        f"the airframe {base!r} (with the links fixed to it) has principal moments {pretty} "
        "kg m^2; each must be > 0 to be flown in attitude"
    )


def check_link_inertias(robot: AerialRobot) -> CheckResult:
    """Every inertia is symmetric, positive semidefinite and obeys the triangle inequality,
    and the airframe's (merged) inertia is positive definite.

    The residual is the largest violation relative to the sum of that inertia's |principal
    moments| (0 for a physical inertia; point masses with zero inertia pass).
    """
    tol = INERTIA_TOLERANCE
    checked = (
        "every link's inertia is symmetric, positive semidefinite and its principal moments "
        "satisfy the triangle inequality"
    )
    worst, n_items = 0.0, 0
    bad: list[tuple[str, str]] = []  # (where, what is wrong)
    for items in (urdf_inertials(robot.urdf_xml), _model_inertials(robot)):
        if bad:  # merged bodies repeat a bad link's fault; name the link only
            break
        n_items += len(items)
        for item in items:
            violation, why = _inertia_violation(item.inertia_kg_m2)
            worst = max(worst, violation)
            if violation > tol:
                bad.append((item.where, f"{item.where} {why}"))
    if not bad:
        violation, why = _airframe_degeneracy(robot, tol)
        worst = max(worst, violation)
        if why:
            bad.append((f"link {robot.sidecar.base_link!r}", why))
    if bad:
        culprits = tuple(dict.fromkeys(_culprit(w) for w, _ in bad))
        message = "; ".join(s for _, s in bad)
        return CheckResult(
            "link_inertias", checked, worst, tol, "relative", False, message, culprits
        )
    message = (
        f"all {n_items} inertias (URDF links and Pinocchio's merged bodies) are symmetric, "
        "positive semidefinite and obey the triangle inequality"
    )
    return CheckResult("link_inertias", checked, worst, tol, "relative", True, message)


assert_link_masses = asserting(check_link_masses)
assert_link_inertias = asserting(check_link_inertias)
