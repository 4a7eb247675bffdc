"""All checks on one robot: ``run_checks``, ``validate`` and the report they make.

``validate`` first compares the sidecar with the URDF (``sidecar_matches_urdf``) on the
files themselves; when that fails the model cannot be loaded and the other checks are listed
as not run. Numbers the sidecar's comments call estimates are listed with the checks that
rest on them.
"""

from __future__ import annotations

import dataclasses
import math
import re
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from aero_pin import __version__
from aero_pin.exceptions import AeroPinError, ConfigError, NonFiniteError
from aero_pin.robot.allocation import allocation_matrix
from aero_pin.robot.loader import AerialRobot, load_robot
from aero_pin.robot.sidecar import read_sidecar
from aero_pin.testing.coupling import (
    check_aba_vs_crba,
    check_airframe_newton_euler,
    check_centroidal_balance,
    check_mdot_2c_skew,
    check_momentum_conservation,
    check_reaction_newton_euler,
)
from aero_pin.testing.inertial import check_link_inertias, check_link_masses
from aero_pin.testing.model_files import check_sidecar_matches_urdf, resolve_sidecar_path
from aero_pin.testing.result import CheckResult, fmt, json_number
from aero_pin.testing.rotors import (
    check_allocation_matches_rotor_frames,
    check_allocation_rank,
    check_hover_within_limits,
    check_single_rotor_loss,
    check_thrust_axes_up,
    check_yaw_balance,
    check_yaw_signs,
)

REPORT_FORMAT = "aero_pin.validation/1"

_ROTOR_GEOMETRY = ("xyz_m", "rpy_rad", "parent_link")
SIDECAR_INPUTS: dict[str, tuple[str, ...]] = {
    "sidecar_matches_urdf": ("base_link", "arm_joints", "frame", "parent_link"),
    "link_masses": ("base_link",),
    "link_inertias": (),
    "thrust_axes_up": _ROTOR_GEOMETRY,
    "yaw_balance": ("spin", "yaw_moment_coeff_m", *_ROTOR_GEOMETRY),
    "yaw_signs": ("spin", "yaw_moment_coeff_m", *_ROTOR_GEOMETRY),
    "allocation_rank": ("spin", "yaw_moment_coeff_m", *_ROTOR_GEOMETRY),
    "allocation_matches_rotor_frames": ("spin", "yaw_moment_coeff_m", *_ROTOR_GEOMETRY),
    "hover_within_limits": (
        "thrust_min_n",
        "thrust_max_n",
        "spin",
        "yaw_moment_coeff_m",
        "gravity_m_s2",
        *_ROTOR_GEOMETRY,
    ),
    "single_rotor_loss": (
        "thrust_min_n",
        "thrust_max_n",
        "spin",
        "yaw_moment_coeff_m",
        "gravity_m_s2",
        *_ROTOR_GEOMETRY,
    ),
    "reaction_newton_euler": ("gravity_m_s2",),
    "airframe_newton_euler": ("gravity_m_s2",),
    "centroidal_balance": ("gravity_m_s2",),
    "aba_vs_crba": (),
    "mdot_2c_skew": (),
    "momentum_conservation": (),
}
"""The sidecar keys each check's verdict rests on (to flag checks that rest on estimates)."""

CHECK_NAMES = tuple(SIDECAR_INPUTS)
"""Every check ``run_checks`` runs, in report order."""

_MARKER = re.compile(r"\bestimat|\bnot measured\b|\bassum|\bguess", re.IGNORECASE)


@dataclass(frozen=True)
class Estimate:
    """A sidecar number its own comments call an estimate.

    Attributes:
        key: the sidecar key (``yaw_moment_coeff_m``).
        value: its value as read.
        note: the comment that says so.
        checks: the checks that use it.
        sensitivity: what happens to those checks' verdicts when the number is halved and
            doubled (empty until ``validate`` has measured it).
    """

    key: str
    value: str
    note: str
    checks: tuple[str, ...]
    sensitivity: str = ""

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict."""
        return {
            "key": self.key,
            "value": self.value,
            "note": self.note,
            "checks": list(self.checks),
            "sensitivity": self.sensitivity,
        }


def _comment_items(text: str) -> list[tuple[str, str | None]]:
    """(comment text, key of the line it trails or None) for each comment item of a TOML file.

    Whole-line comments are grouped into items: a ``- `` bullet with its indented
    continuation lines, or a paragraph between blank comment lines."""
    items: list[tuple[str, str | None]] = []
    current: list[str] = []

    def flush() -> None:
        if current:
            items.append((" ".join(current), None))
            current.clear()

    for raw in text.splitlines():
        line = raw.strip()
        if line.startswith("#"):
            body = line[1:].strip()
            if not body:
                flush()
            elif body.startswith("- "):
                flush()
                current.append(body[2:])
            else:
                current.append(body)
            continue
        flush()
        if "#" in line and "=" in line.split("#", 1)[0]:
            key = line.split("=", 1)[0].strip()
            items.append((line.split("#", 1)[1].strip(), key))
    flush()
    return items


def sidecar_estimates(path: str | Path) -> tuple[Estimate, ...]:
    """Numbers in the sidecar at ``path`` that its comments call estimates.

    A comment marks a key as an estimate when it names the key (or trails the key's line)
    and says "estimate", "not measured", "assumed" or "guess".
    """
    path = Path(path)
    sidecar = read_sidecar(path)
    keys = (
        "yaw_moment_coeff_m",
        "gravity_m_s2",
        "thrust_min_n",
        "thrust_max_n",
        "spin",
        "xyz_m",
        "rpy_rad",
    )
    found: dict[str, str] = {}
    for note, key in _comment_items(path.read_text(encoding="utf-8")):
        if not _MARKER.search(note):
            continue
        named = [key] if key in keys else [k for k in keys if re.search(rf"\b{k}\b", note)]
        for k in named:
            found.setdefault(k, note)
    out = []
    for key, note in found.items():
        if hasattr(sidecar, key):
            value = repr(getattr(sidecar, key))
        else:
            values = list(dict.fromkeys(repr(getattr(r, key)) for r in sidecar.rotors))
            value = values[0] if len(values) == 1 else "[" + ", ".join(values) + "]"
        checks = tuple(name for name, inputs in SIDECAR_INPUTS.items() if key in inputs)
        out.append(Estimate(key, value, note, checks))
    return tuple(out)


def run_checks(
    robot: AerialRobot,
    *,
    seed: int = 0,
    hover_margin: float = 0.0,
    max_fatal_rotor_losses: int | None = None,
) -> tuple[CheckResult, ...]:
    """Run every check on ``robot`` (order: ``CHECK_NAMES``).

    Args:
        robot: the loaded robot.
        seed: seed of the random states of the coupling checks.
        hover_margin: thrust-range fraction hover must leave on every rotor.
        max_fatal_rotor_losses: single-rotor losses allowed to lose attitude control
            (None: report them without failing).
    """
    runs: dict[str, Callable[[], CheckResult]] = {
        "sidecar_matches_urdf": lambda: check_sidecar_matches_urdf(robot),
        "link_masses": lambda: check_link_masses(robot),
        "link_inertias": lambda: check_link_inertias(robot),
        "thrust_axes_up": lambda: check_thrust_axes_up(robot),
        "yaw_balance": lambda: check_yaw_balance(robot),
        "yaw_signs": lambda: check_yaw_signs(robot),
        "allocation_rank": lambda: check_allocation_rank(robot),
        "allocation_matches_rotor_frames": lambda: check_allocation_matches_rotor_frames(
            robot, seed
        ),
        "hover_within_limits": lambda: check_hover_within_limits(robot, min_margin=hover_margin),
        "single_rotor_loss": lambda: check_single_rotor_loss(
            robot, max_fatal_losses=max_fatal_rotor_losses
        ),
        "reaction_newton_euler": lambda: check_reaction_newton_euler(robot, seed),
        "airframe_newton_euler": lambda: check_airframe_newton_euler(robot, seed),
        "centroidal_balance": lambda: check_centroidal_balance(robot, seed),
        "aba_vs_crba": lambda: check_aba_vs_crba(robot, seed),
        "mdot_2c_skew": lambda: check_mdot_2c_skew(robot, seed),
        "momentum_conservation": lambda: check_momentum_conservation(robot),
    }
    results = tuple(_guarded(name, runs[name]) for name in CHECK_NAMES)
    return _blame_inertials(results)


_DYNAMICS_CHECKS = (
    "reaction_newton_euler",
    "airframe_newton_euler",
    "centroidal_balance",
    "aba_vs_crba",
    "mdot_2c_skew",
    "momentum_conservation",
)


def _blame_inertials(results: tuple[CheckResult, ...]) -> tuple[CheckResult, ...]:
    """On a model with non-physical inertials, failed dynamics checks name those links."""
    bad = [r for r in results if r.name in ("link_masses", "link_inertias") and not r.passed]
    if not bad:
        return results
    culprits = tuple(dict.fromkeys(c for r in bad for c in r.culprits))
    note = (
        f"; the model's inertials are not physical ({', '.join(culprits)}: see "
        f"{', '.join(r.name for r in bad)}), so its dynamics are not meaningful"
    )
    return tuple(
        dataclasses.replace(
            r, message=r.message + note, culprits=tuple(dict.fromkeys(culprits + r.culprits))
        )
        if r.name in _DYNAMICS_CHECKS and not r.passed
        else r
        for r in results
    )


def _guarded(name: str, run: Callable[[], CheckResult]) -> CheckResult:
    """``run()``; a check that cannot compute on this model fails, saying why."""
    try:
        return run()
    except (ArithmeticError, ValueError, RuntimeError, np.linalg.LinAlgError) as exc:
        if isinstance(exc, AeroPinError) and not isinstance(exc, NonFiniteError):
            raise  # NaN from a non-physical model is the check failing, not bad input
        message = (
            f"{name} could not be computed on this model ({type(exc).__name__}: {exc}); "
            "a non-physical inertial (see link_masses, link_inertias) is the usual cause"
        )
        return CheckResult(name, "the check ran", math.inf, 0.0, "", False, message)


SENSITIVITY_FACTORS = (0.5, 2.0)
"""Factors an estimated sidecar number is scaled by to see whether a verdict rests on it."""


def _varied(robot: AerialRobot, key: str, factor: float) -> AerialRobot | None:
    """``robot`` with the sidecar number ``key`` scaled by ``factor`` (None: not variable)."""
    sidecar = robot.sidecar
    if key == "yaw_moment_coeff_m":
        sidecar = dataclasses.replace(
            sidecar, yaw_moment_coeff_m=sidecar.yaw_moment_coeff_m * factor
        )
    elif key in ("thrust_max_n", "thrust_min_n"):
        rotors = []
        for r in sidecar.rotors:
            value = getattr(r, key) * factor
            lo, hi = (r.thrust_min_n, value) if key == "thrust_max_n" else (value, r.thrust_max_n)
            if value == getattr(r, key) or not 0 <= lo < hi:
                return None
            rotors.append(dataclasses.replace(r, **{key: value}))
        sidecar = dataclasses.replace(sidecar, rotors=tuple(rotors))
    else:
        return None
    allocation = allocation_matrix(
        robot.rotor_positions_m,
        robot.rotor_axes,
        [r.spin for r in sidecar.rotors],
        sidecar.yaw_moment_coeff_m,
        about_point_m=robot.airframe_com_m,
    )
    return dataclasses.replace(robot, sidecar=sidecar, allocation=allocation)


def _verdict(result: CheckResult) -> tuple:
    return result.passed, result.culprits, tuple(result.details.get("fatal", ()))


def estimate_sensitivity(
    robot: AerialRobot, estimate: Estimate, results: tuple[CheckResult, ...], **settings: Any
) -> str:
    """Whether the verdicts of the checks that use ``estimate`` change when it is halved or
    doubled (the coupling checks do not depend on sidecar numbers and are not rerun)."""
    names = [n for n in estimate.checks if n not in _DYNAMICS_CHECKS]
    base = {r.name: _verdict(r) for r in results}
    changed: dict[str, list[str]] = {}
    tried = []
    for factor in SENSITIVITY_FACTORS:
        other = _varied(robot, estimate.key, factor)
        if other is None:
            continue
        tried.append(f"x {fmt(factor)}")
        rerun = {r.name: r for r in run_checks(other, **settings) if r.name in names}
        for name, result in rerun.items():
            if _verdict(result) != base.get(name):
                changed.setdefault(name, []).append(
                    f"x {fmt(factor)}: {'pass' if result.passed else 'FAIL'}"
                    + (
                        f", fatal {', '.join(result.details['fatal'])}"
                        if "fatal" in result.details
                        else ""
                    )
                )
    if not tried:
        return "not varied"
    if not changed:
        return f"no verdict changes with {estimate.key} {' or '.join(tried)}"
    parts = [f"{name} ({'; '.join(v)})" for name, v in changed.items()]
    return f"verdicts change with {estimate.key} {' or '.join(tried)}: " + ", ".join(parts)


@dataclass(frozen=True)
class ValidationReport:
    """Every check's result on one robot.

    Attributes:
        robot: the robot's name.
        urdf: the URDF path (None: the default robot, generated).
        rotors: the sidecar path (None: the default robot's, generated).
        results: the checks that ran.
        not_run: checks that could not run (the model does not load).
        estimates: sidecar numbers its comments call estimates.
        seed: seed of the random states.
    """

    robot: str
    urdf: str | None
    rotors: str | None
    results: tuple[CheckResult, ...]
    not_run: tuple[str, ...] = ()
    estimates: tuple[Estimate, ...] = ()
    seed: int = 0
    settings: dict[str, Any] = field(default_factory=dict)

    @property
    def failed(self) -> tuple[CheckResult, ...]:
        """The checks that failed."""
        return tuple(r for r in self.results if not r.passed)

    @property
    def passed(self) -> bool:
        """True when every check ran and passed."""
        return not self.failed and not self.not_run

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict (``validation.json``)."""
        import pinocchio as pin

        return {
            "format": REPORT_FORMAT,
            "robot": self.robot,
            "urdf": self.urdf,
            "rotors": self.rotors,
            "passed": self.passed,
            "n_checks": len(self.results) + len(self.not_run),
            "n_failed": len(self.failed),
            "failed": [r.name for r in self.failed],
            "not_run": list(self.not_run),
            "checks": [
                {**r.to_dict(), "rests_on_estimates": self._estimated(r.name)} for r in self.results
            ],
            "estimates": [e.to_dict() for e in self.estimates],
            "settings": {"seed": self.seed, **self.settings},
            "versions": {"aero_pin": __version__, "pinocchio": pin.__version__},
        }

    def _estimated(self, name: str) -> list[str]:
        return [e.key for e in self.estimates if name in e.checks]

    def to_markdown(self) -> str:
        """The short table of ``validation.md``."""
        total = len(self.results) + len(self.not_run)
        if self.passed:
            verdict = f"**All {total} checks pass.**"
        else:
            verdict = f"**{len(self.failed)} of {total} checks fail.**"
            if self.not_run:
                verdict += f" {len(self.not_run)} could not run: the model does not load."
        lines = [
            f"# Validation of `{self.robot}`",
            "",
            f"URDF: `{self.urdf or 'default robot (generated)'}`; "
            f"sidecar: `{self.rotors or 'default robot (generated)'}`; seed {self.seed}.",
            "",
            verdict,
            "",
            "| check | result | residual | tolerance | unit | finding |",
            "|---|---|---|---|---|---|",
        ]
        for r in self.results:
            mark = " (uses an estimate)" if self._estimated(r.name) else ""
            residual = fmt(r.residual) if json_number(r.residual) is not None else "none"
            lines.append(
                f"| {r.name}{mark} | {'pass' if r.passed else '**FAIL**'} | {residual} | "
                f"{fmt(r.tolerance)} | {r.unit} | {r.message.replace('|', chr(92) + '|')} |"
            )
        for name in self.not_run:
            lines.append(f"| {name} | not run | | | | the model does not load |")
        if self.estimates:
            lines += ["", "Sidecar numbers its comments call estimates:", ""]
            for e in self.estimates:
                sens = f"; {e.sensitivity}" if e.sensitivity else ""
                lines.append(
                    f'* `{e.key}` = {e.value} ("{e.note}"), used by {", ".join(e.checks)}{sens}.'
                )
        return "\n".join(lines) + "\n"


def _with_sensitivity(robot, estimates, results, seed, settings) -> tuple[Estimate, ...]:
    return tuple(
        dataclasses.replace(
            e, sensitivity=estimate_sensitivity(robot, e, results, seed=seed, **settings)
        )
        for e in estimates
    )


def _require_settings(seed: object, hover_margin: object, losses: object) -> None:
    """Refuse settings a report cannot mean (before any check runs)."""
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise ConfigError(f"seed = {seed!r}: need an integer >= 0")
    if not (
        isinstance(hover_margin, int | float)
        and not isinstance(hover_margin, bool)
        and math.isfinite(hover_margin)
        and 0.0 <= hover_margin < 1.0
    ):
        raise ConfigError(
            f"hover margin = {hover_margin!r}: need a fraction of the thrust range in [0, 1)"
        )
    if losses is not None and (
        isinstance(losses, bool) or not isinstance(losses, int) or losses < 0
    ):
        raise ConfigError(f"max_fatal_rotor_losses = {losses!r}: need None or an integer >= 0")


def validate(
    urdf: str | Path | None = None,
    rotors: str | Path | None = None,
    *,
    robot: AerialRobot | None = None,
    seed: int = 0,
    hover_margin: float = 0.0,
    max_fatal_rotor_losses: int | None = None,
) -> ValidationReport:
    """Validate a robot given by its files (or an already loaded ``robot``).

    Raises:
        ModelFileNotFoundError, RobotModelError: a file is missing or malformed.
        ConfigError: a seed that is not an integer >= 0, a hover margin outside [0, 1), a
            negative rotor-loss count.
    """
    _require_settings(seed, hover_margin, max_fatal_rotor_losses)
    settings = {"hover_margin": hover_margin, "max_fatal_rotor_losses": max_fatal_rotor_losses}
    if robot is not None:
        sidecar_path = Path(rotors) if rotors is not None else None
        results = run_checks(
            robot,
            seed=seed,
            hover_margin=hover_margin,
            max_fatal_rotor_losses=max_fatal_rotor_losses,
        )
        estimates = sidecar_estimates(sidecar_path) if sidecar_path else ()
        estimates = _with_sensitivity(robot, estimates, results, seed, settings)
        return ValidationReport(
            robot.name,
            str(urdf) if urdf else None,
            str(sidecar_path) if sidecar_path else None,
            results,
            (),
            estimates,
            seed,
            settings,
        )
    sidecar_path = resolve_sidecar_path(urdf, rotors)
    estimates = sidecar_estimates(sidecar_path) if sidecar_path else ()
    first = check_sidecar_matches_urdf(urdf, sidecar_path)
    urdf_text = str(urdf) if urdf is not None else None
    rotors_text = str(sidecar_path) if sidecar_path is not None else None
    if not first.passed:
        return ValidationReport(
            first.details.get("urdf_robot") or "?",
            urdf_text,
            rotors_text,
            (first,),
            CHECK_NAMES[1:],
            estimates,
            seed,
            settings,
        )
    loaded = load_robot(urdf, sidecar_path, check_physical=False)  # reported, not refused
    results = run_checks(
        loaded,
        seed=seed,
        hover_margin=hover_margin,
        max_fatal_rotor_losses=max_fatal_rotor_losses,
    )
    estimates = _with_sensitivity(loaded, estimates, results, seed, settings)
    return ValidationReport(
        loaded.name, urdf_text, rotors_text, results, (), estimates, seed, settings
    )
