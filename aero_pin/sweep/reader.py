"""Reading a sweep spec: a TOML document checked, key by key, into a :class:`SweepSpec`.

The document's layout and its dotted names are those of :mod:`aero_pin.sweep.spec`;
:func:`load_sweep` reads a shipped study (:func:`shipped_studies`) or a file,
:func:`parse_sweep` a parsed document. Every refusal is a one-line
:class:`~aero_pin.exceptions.ConfigError` naming the document.
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any, NoReturn

from aero_pin.control.allocation import check_allocation
from aero_pin.exceptions import ConfigError
from aero_pin.io import load_toml, read_text
from aero_pin.limits import MAX_SWEEP_POINTS
from aero_pin.robot.source import SHIPPED_ROBOTS, RobotSource, resolve_robot
from aero_pin.scenarios import Scenario, load_scenario, parse_scenario
from aero_pin.scenarios.loader import TABLE_KEYS as SCENARIO_TABLE_KEYS
from aero_pin.scenarios.loader import TOP_KEYS as SCENARIO_TOP_KEYS
from aero_pin.sim.spec import controller_spec, observer_spec
from aero_pin.sweep.spec import (
    FAULT_NAMES,
    KINDS,
    SWEEP_FORMAT,
    Axis,
    SweepSpec,
    check_names,
    parse_pair,
)

_TOP_KEYS = (
    "format",
    "name",
    "description",
    "kind",
    "seed",
    "base",
    "set",
    "study",
    "axes",
    "sampling",
)
_BASE_KEYS = ("scenario", "robot", "plants", "pairs", "log_every", "noise_seeds")


def _fail(source: str, message: str) -> NoReturn:
    raise ConfigError(f"{source}: {message}")


def _check_keys(source: str, table: Mapping, allowed: Sequence[str], where: str) -> None:
    for key in table:
        if key not in allowed:
            _fail(source, f"unknown key {key!r} in {where}; allowed keys: {', '.join(allowed)}")


def _base_robot(value: Any, folder: Path | None, source: str) -> RobotSource:
    if value is None or value == "default":
        return RobotSource.of(resolve_robot("default"))
    if isinstance(value, str) and value in SHIPPED_ROBOTS:
        return RobotSource.of(resolve_robot(value))
    if isinstance(value, str):
        path = Path(value)
        if folder is not None and not path.is_absolute():
            path = folder / path
        return RobotSource.of(resolve_robot(urdf=path))
    if isinstance(value, Mapping) and "urdf" in value:
        _check_keys(source, value, ("urdf", "rotors"), "[base.robot]")
        paths: list[Path | None] = []
        for key in ("urdf", "rotors"):
            if key in value:
                path = Path(value[key])
                paths.append(
                    folder / path if folder is not None and not path.is_absolute() else path
                )
            else:
                paths.append(None)
        return RobotSource.of(resolve_robot(urdf=paths[0], rotors=paths[1]))
    _fail(source, f"[base] robot = {value!r}: give default, borinot or a URDF path")


def _base_scenario(value: Any, folder: Path | None, source: str) -> Scenario:
    if isinstance(value, Mapping):
        return parse_scenario(dict(value), f"{source} [base.scenario]", "sweep-base")
    if not isinstance(value, str):
        _fail(source, f"[base] scenario = {value!r}: give a scenario name or a TOML path")
    path = Path(value)
    if folder is not None and path.suffix == ".toml" and not path.is_absolute():
        return load_scenario(folder / path)
    return load_scenario(value)


EACH_ROTOR = "each"
"""``values = "each"`` on the ``fault.rotors`` axis: every rotor of the base robot, 1 to n."""


def _axis(source: str, i: int, table: Any, sampling: str) -> Axis:
    where = f"[[axes]] entry {i + 1}"
    if not isinstance(table, Mapping):
        _fail(source, f"{where} must be a table")
    _check_keys(source, table, ("name", "values", "low", "high", "also"), where)
    name = table.get("name")
    if not isinstance(name, str) or not name:
        _fail(source, f"{where} needs a string 'name'")
    also = table.get("also", [])
    if not (isinstance(also, list) and all(isinstance(a, str) and a for a in also)):
        _fail(source, f"{where} ({name}): also must be a list of dotted names")
    if name in also or len(set(also)) != len(also):
        _fail(source, f"{where} ({name}): also = {also!r} repeats a name")
    tied = tuple(also)
    if tied and name in FAULT_NAMES + ("pair", "plant", "seed", "log_every"):
        _fail(source, f"{where} ({name}): also ties scenario, robot and option values only")
    values = table.get("values")
    low, high = table.get("low"), table.get("high")
    if name == "fault.rotors" and values == EACH_ROTOR:
        if low is not None or high is not None:
            _fail(source, f"{where} ({name}): give values or low/high, not both")
        return Axis(name, each_rotor=True)
    if values is not None:
        if low is not None or high is not None:
            _fail(source, f"{where} ({name}): give values or low/high, not both")
        if not isinstance(values, list) or not values:
            _fail(
                source,
                f"{where} ({name}): values must be a non-empty list (or {EACH_ROTOR!r} on "
                "fault.rotors)",
            )
        return Axis(name, tuple(values), also=tied)
    if sampling == "grid":
        _fail(source, f"{where} ({name}): a grid axis needs a list of values")
    if (
        not isinstance(low, int | float)
        or not isinstance(high, int | float)
        or isinstance(low, bool)
        or isinstance(high, bool)
        or not (math.isfinite(low) and math.isfinite(high) and low < high)
    ):
        _fail(source, f"{where} ({name}): random sampling needs numbers low < high")
    return Axis(name, (), float(low), float(high), also=tied)


def parse_sweep(
    doc: Mapping[str, Any],
    source: str = "<sweep spec>",
    folder: Path | None = None,
    text: str = "",
    max_points: int = MAX_SWEEP_POINTS,
) -> SweepSpec:
    """A :class:`SweepSpec` from a parsed document (paths relative to ``folder``).

    Args:
        max_points: the most points it may expand to (:data:`MAX_SWEEP_POINTS`).

    Raises:
        ConfigError: an unknown key, a wrong type or value, a value that is not finite
            (``nan``, ``inf``), naming ``source``; LimitExceeded: more than ``max_points``
            points.
    """
    _check_keys(source, doc, _TOP_KEYS, "the top-level table")
    _require_finite(doc, source)
    if doc.get("format", SWEEP_FORMAT) != SWEEP_FORMAT:
        _fail(source, f"format {doc.get('format')!r}; this version reads {SWEEP_FORMAT!r}")
    name = doc.get("name", Path(source).stem)
    kind = doc.get("kind", "runs")
    if kind not in KINDS:
        _fail(source, f"kind = {kind!r}; valid kinds: {', '.join(KINDS)}")
    seed = doc.get("seed", 0)
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        _fail(source, f"seed = {seed!r}: need an integer >= 0")
    base = doc.get("base", {})
    if not isinstance(base, Mapping):
        _fail(source, "[base] must be a table")
    _check_keys(source, base, _BASE_KEYS, "[base]")
    scenario = _base_scenario(base.get("scenario", "paper-exp1"), folder, source)
    robot = _base_robot(base.get("robot", "default"), folder, source)
    plants = base.get("plants", ["multibody"])
    if not (isinstance(plants, list) and plants and all(isinstance(p, str) for p in plants)):
        _fail(source, "[base] plants must be a non-empty list of plant names")
    if kind == "fault-envelope" and (len(plants) != 1 or plants[0] == "paper"):
        _fail(
            source,
            f"[base] plants = {plants!r}: a fault envelope flies one rotorcraft plant "
            '(default ["multibody"]; "vehicle" for the vehicle\'s effects)',
        )
    pairs = base.get("pairs", ["nftsmc + fto"])
    if not isinstance(pairs, list) or not pairs:
        _fail(source, '[base] pairs must be a non-empty list of "controller + observer"')
    pairs = tuple(parse_pair(p, f"{source} [base]") for p in pairs)
    log_every = base.get("log_every", 10)
    if isinstance(log_every, bool) or not isinstance(log_every, int) or log_every < 1:
        _fail(source, f"[base] log_every = {log_every!r}: need an integer >= 1")
    noise_seeds = base.get("noise_seeds", "scenario")
    if noise_seeds not in ("scenario", "derived"):
        _fail(source, f"[base] noise_seeds = {noise_seeds!r}: 'scenario' or 'derived'")
    fixed = doc.get("set", {})
    study = doc.get("study", {})
    if not isinstance(fixed, Mapping) or not isinstance(study, Mapping):
        _fail(source, "[set] and [study] must be tables")
    sampling_table = doc.get("sampling", {"kind": "grid"})
    if not isinstance(sampling_table, Mapping):
        _fail(source, "[sampling] must be a table")
    _check_keys(source, sampling_table, ("kind", "n"), "[sampling]")
    sampling = sampling_table.get("kind", "grid")
    if sampling not in ("grid", "random"):
        _fail(source, f"[sampling] kind = {sampling!r}: 'grid' or 'random'")
    n_random = sampling_table.get("n", 0)
    if sampling == "random" and (
        isinstance(n_random, bool) or not isinstance(n_random, int) or n_random < 1
    ):
        _fail(source, f"[sampling] n = {n_random!r}: random sampling needs an integer n >= 1")
    axes_doc = doc.get("axes", [])
    if not isinstance(axes_doc, list):
        _fail(source, "axes must be [[axes]] tables")
    axes = tuple(_axis(source, i, a, sampling) for i, a in enumerate(axes_doc))
    names = [a.name for a in axes]
    tied_names = [n for a in axes for n in a.also]
    if len(set(names + tied_names)) != len(names) + len(tied_names):
        _fail(source, f"an axis (or a name an axis ties with also) is given twice: {names}")
    if set(tied_names) & set(fixed):
        _fail(source, f"{sorted(set(tied_names) & set(fixed))} both in [set] and an axis's also")
    check_names({**fixed, **{n: None for n in names + tied_names}}, source)
    spec = SweepSpec(
        name=str(name),
        kind=kind,
        scenario=scenario,
        robot=robot,
        pairs=pairs,
        axes=axes,
        description=str(doc.get("description", "")),
        seed=seed,
        plants=tuple(plants),
        log_every=log_every,
        noise_seeds=noise_seeds,
        fixed=dict(fixed),
        study=dict(study),
        sampling=sampling,
        n_random=int(n_random),
        source=source,
        text=text,
        max_points=max_points,
    )
    _require_known_names(spec)
    spec.require_size()  # before any work
    return spec


def _require_known_names(sweep: SweepSpec) -> None:
    """Refuse, before any point is planned, a dotted name that names no value: a scenario
    key its format does not have, an option no pair's controller or observer has (each
    would make every point fail)."""
    names = [*sweep.fixed, *(n for a in sweep.axes for n in (a.name, *a.also))]
    where = f"{sweep.source}: pair"
    pairs = set(sweep.pairs)
    if "pair" in sweep.fixed:
        pairs.add(parse_pair(sweep.fixed["pair"], where))
    for axis in sweep.axes:
        if axis.name == "pair":
            pairs |= {parse_pair(v, where) for v in axis.values}
    allocations = [sweep.fixed["allocation"]] if "allocation" in sweep.fixed else []
    for axis in sweep.axes:
        if axis.name == "allocation":
            allocations += list(axis.values)
    for allocation in allocations:
        try:
            check_allocation(allocation)
        except ConfigError as exc:
            _fail(sweep.source, str(exc))
    for name in names:
        parts = name.split(".")
        if parts[0] == "scenario" and len(parts) > 1:
            top = parts[1]
            if top not in SCENARIO_TOP_KEYS:
                _fail(
                    sweep.source,
                    f"{name!r}: a scenario has no key {top!r}; its keys: "
                    f"{', '.join(SCENARIO_TOP_KEYS)}",
                )
            allowed = SCENARIO_TABLE_KEYS.get(top)
            if allowed is not None and len(parts) > 2 and parts[2] not in allowed:
                _fail(
                    sweep.source,
                    f"{name!r}: a scenario's [{top}] has no key {parts[2]!r}; its keys: "
                    f"{', '.join(allowed)}",
                )
        for prefix, make in (
            ("controller.options.", controller_spec),
            ("observer.options.", observer_spec),
        ):
            if not name.startswith(prefix):
                continue
            path = name[len(prefix) :].split(".")
            for pair in sorted(pairs):
                part = pair[0] if prefix.startswith("controller") else pair[1]
                options: Any = dict(make(part).options)
                for key in path:
                    if isinstance(options, list) and key.isdigit() and int(key) < len(options):
                        options = options[int(key)]
                    elif isinstance(options, Mapping) and key in options:
                        options = options[key]
                    else:
                        _fail(
                            sweep.source,
                            f"{name!r}: {prefix.split('.')[0]} {part!r} has no option "
                            f"{'.'.join(path)!r}",
                        )


def _require_finite(doc: Any, source: str) -> None:
    """Refuse a float that is not finite anywhere in the document (TOML has ``nan`` and
    ``inf``; no sweep value means either, and a digest of one cannot be written)."""
    todo: list[tuple[Any, str]] = [(doc, "")]
    while todo:
        value, where = todo.pop()
        if isinstance(value, float) and not math.isfinite(value):
            _fail(source, f"{where or 'a value'} = {value!r}: need a finite number")
        if isinstance(value, Mapping):
            todo += [(v, f"{where}.{k}" if where else str(k)) for k, v in value.items()]
        elif isinstance(value, list):
            todo += [(v, f"{where}[{i}]") for i, v in enumerate(value)]


def shipped_studies() -> list[str]:
    """Names of the sweep specs shipped in ``aero_pin/sweep/studies/``."""
    folder = Path(__file__).resolve().parent / "studies"
    return sorted(p.stem for p in folder.glob("*.toml"))


def load_sweep(
    name_or_path: str | os.PathLike[str], max_points: int = MAX_SWEEP_POINTS
) -> SweepSpec:
    """A shipped study by name (:func:`shipped_studies`) or a sweep spec file, refused when
    it expands to more than ``max_points`` points.

    Raises:
        ConfigError: malformed TOML, an unknown key or value; ModelFileNotFoundError: no such
            file.
    """
    from aero_pin.exceptions import ModelFileNotFoundError, UnknownNameError

    studies = Path(__file__).resolve().parent / "studies"
    raw = os.fspath(name_or_path)
    if isinstance(name_or_path, str) and raw in shipped_studies():
        path = studies / f"{raw}.toml"
        source, folder = f"{raw}.toml", None
    else:
        path = Path(name_or_path)
        if not path.is_file():
            if os.sep not in raw and path.suffix == "":
                raise UnknownNameError(
                    f"unknown sweep {raw!r}; shipped: {', '.join(shipped_studies())} (or give "
                    "the path of a sweep spec .toml)"
                )
            raise ModelFileNotFoundError(f"sweep spec not found: {path}")
        source, folder = str(path), path.resolve().parent
    text = read_text(path, "sweep spec")
    return parse_sweep(load_toml(text, source), source, folder, text, max_points)
