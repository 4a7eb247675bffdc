"""The margins study: how far each controller variant keeps the vehicle in its flight envelope.

For each controller variant (:data:`VARIANTS`: a label and the run-spec options it flies
with) and each factor (:mod:`aero_pin.sweep.factors`), the largest value survived is found by
bisection (:func:`aero_pin.sweep.bisection.bisection`) on the factor's range: each step
evaluates one value as a group of seeded runs on the ``vehicle`` plant (every seed, and for
``rotor_loss`` every rotor), survived when every run of the group stays in the fault
envelope's survival envelope (:class:`~aero_pin.metrics.SurvivalEnvelope`, judged from the
factor's onset). Every bisection advances in step with the others, so that a step's runs of
every variant and factor go to the Dask workers together (:func:`aero_pin.sweep.batch.
decide_groups`); each run is a point of the sweep engine, stored under ``DIR/points/`` by
the hash of its run spec, so a stopped study resumes and a rerun computes nothing.

The scenario (:func:`margins_scenario`): hover at paper-exp1's set-point with the paper's
arm swing from :data:`ARM_START_S` for :data:`ARM_DURATION_S`, paper-exp1's bounded noise
(seeded: the seeds of a step are its noise seeds), no lumped term and no fault of its own,
:data:`DURATION_S` long.
"""

from __future__ import annotations

import dataclasses
import inspect
import json
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from aero_pin.control import make_controller
from aero_pin.control.sizing import GainSizing
from aero_pin.control.vehicle_model import VehicleModel, margin_report, vehicle_margin
from aero_pin.disturbances import NoFault
from aero_pin.exceptions import AeroPinError, ConfigError, UnknownNameError
from aero_pin.metrics import SurvivalEnvelope
from aero_pin.robot.loader import AerialRobot
from aero_pin.robot.source import RobotSource
from aero_pin.scenarios import Scenario, load_scenario
from aero_pin.scenarios.document import scenario_document
from aero_pin.sim.spec import RunSpec, run_spec
from aero_pin.sweep.batch import BatchCounts, decide_groups, study_client
from aero_pin.sweep.bisection import MAX_STEPS, Bracket, bisection
from aero_pin.sweep.factors import FACTORS, Case, Factor, factor
from aero_pin.sweep.point_specs import spec_identity
from aero_pin.sweep.points import POINT_VERSION, PointTask, RunEntry, toolkit_versions
from aero_pin.sweep.quiet import kept_warnings
from aero_pin.sweep.spec import digest
from aero_pin.sweep.store import PointStore

MARGINS_FORMAT = "aero_pin.margins/1"
TASK_VERSION = 2
"""Bumped when what a margins run is or measures changes (hashed into every key)."""
PLANT = "vehicle"
"""The plant every run flies."""
KIND = "fault-envelope"
"""The sweep-point kind of every run: one plant under the case, judged by the envelope."""
DURATION_S = 5.0
ARM_START_S = 1.5
ARM_DURATION_S = 2.0
LOG_EVERY = 10
"""Keep every 10th sample (100 Hz at 1 kHz): peaks at 10 ms resolution, as the sweeps."""
SEEDS = (0, 1, 2, 3)
"""The noise seeds of every step."""
STUDIES = {"margins": 6, "margins-coarse": 2}
"""The shipped margins studies and their bisection steps (after the two ends)."""


@dataclass(frozen=True)
class Variant:
    """A controller variant: a label and what it flies.

    Attributes:
        label: its name in the JSON and the report.
        controller, observer: names.
        options: further keyword options of :func:`aero_pin.sim.spec.run_spec`.
    """

    label: str
    controller: str
    observer: str
    options: Mapping[str, Any] = field(default_factory=dict)

    def unavailable(self) -> str | None:
        """None when this toolkit's ``run_spec`` takes every option, else why not."""
        known = inspect.signature(run_spec).parameters
        missing = [k for k in self.options if k not in known]
        if missing:
            return f"this toolkit's run spec has no option {', '.join(map(repr, missing))}"
        return None

    def describe(self) -> dict:
        """The variant as JSON."""
        return {"controller": self.controller, "observer": self.observer, **self.options}


VARIANTS: dict[str, Variant] = {
    v.label: v
    for v in (
        Variant("nftsmc + fto", "nftsmc", "fto"),
        Variant("smc + none", "smc", "none"),
        Variant("nftsmc + fto + fault-aware", "nftsmc", "fto", {"allocation": "fault-aware"}),
    )
}
"""The controller variants by label: the shipped NFTSMC + FTO, the SMC as the fault envelope
flies it (no observer), and the NFTSMC + FTO with the fault-aware allocation."""


def margins_scenario() -> Scenario:
    """The study's scenario (module docstring)."""
    exp1 = load_scenario("paper-exp1")
    return dataclasses.replace(
        exp1,
        name="margins",
        description="hover at the set-point, one arm swing, paper-exp1's noise; the factor "
        "under test",
        duration_s=DURATION_S,
        x0=exp1.xd,
        v0=(0.0,) * 6,
        fault_schedule=NoFault(),
        arm_term=None,
        arm_motion=dataclasses.replace(
            exp1.arm_motion, start_s=ARM_START_S, duration_s=ARM_DURATION_S
        ),
    )


@dataclass(frozen=True)
class MarginsSpec:
    """One margins study.

    Attributes:
        name: its name (the folder's marker names it).
        robot: the robot flown.
        variants: the labels of :data:`VARIANTS` flown, in order.
        factors: the names of :data:`~aero_pin.sweep.factors.FACTORS`, in order.
        steps: halvings after the two ends of every range.
        seeds: the noise seeds of every step.
        scenario: the base scenario.
        envelope: the survival envelope (the fault envelope's).
    """

    name: str
    robot: AerialRobot
    variants: tuple[str, ...]
    factors: tuple[str, ...]
    steps: int
    seeds: tuple[int, ...] = SEEDS
    scenario: Scenario = field(default_factory=margins_scenario)
    envelope: SurvivalEnvelope = field(default_factory=SurvivalEnvelope)

    def __post_init__(self) -> None:
        for label in self.variants:
            if label not in VARIANTS:
                raise UnknownNameError(
                    f"unknown controller {label!r}; known: {', '.join(map(repr, VARIANTS))}"
                )
        for name in self.factors:
            factor(name)
        for what, names in (("controller", self.variants), ("factor", self.factors)):
            if not names or len(set(names)) != len(names):
                raise ConfigError(f"{what}s {list(names)!r}: need one or more, none twice")
        if isinstance(self.steps, bool) or not (
            isinstance(self.steps, int) and 0 <= self.steps <= MAX_STEPS
        ):
            raise ConfigError(f"steps = {self.steps!r}: need an integer in 0..{MAX_STEPS}")
        if not self.seeds or len(set(self.seeds)) != len(self.seeds):
            raise ConfigError(f"seeds = {list(self.seeds)!r}: need distinct seeds")
        if any(isinstance(s, bool) or not isinstance(s, int) or s < 0 for s in self.seeds):
            raise ConfigError(f"seeds = {list(self.seeds)!r}: need integers >= 0")

    @property
    def source(self) -> RobotSource:
        """The robot's record."""
        return RobotSource.of(self.robot)

    def flown_variants(self) -> dict[str, str | None]:
        """Each variant's label -> None when it can fly here, else why not."""
        return {label: VARIANTS[label].unavailable() for label in self.variants}

    def flown_factors(self) -> dict[str, str | None]:
        """Each factor's name -> None when it applies to the robot, else why not."""
        return {name: FACTORS[name].available(self.robot) for name in self.factors}

    def identity(self) -> dict:
        """What decides the study's numbers (the folder's digest)."""
        return {
            "format": MARGINS_FORMAT,
            "task_version": TASK_VERSION,
            "point_version": POINT_VERSION,
            "name": self.name,
            "robot": {"name": self.source.name, "sha256": self.source.sha256},
            "variants": {v: VARIANTS[v].describe() for v in self.variants},
            "flown": [v for v, why in self.flown_variants().items() if why is None],
            "factors": {f: FACTORS[f].describe() for f in self.factors},
            "steps": self.steps,
            "seeds": list(self.seeds),
            "scenario": scenario_document(self.scenario),
            "envelope": dataclasses.asdict(self.envelope),
        }


def margins_spec(
    name: str = "margins",
    robot: AerialRobot | None = None,
    controllers: Sequence[str] | None = None,
    factors: Sequence[str] | None = None,
    steps: int | None = None,
    seeds: Sequence[int] | None = None,
) -> MarginsSpec:
    """A shipped margins study (:data:`STUDIES`), on ``robot`` (default: the toolkit's
    hexarotor), optionally narrowed to some controllers and factors or given other steps and
    seeds.

    Raises:
        UnknownNameError: an unknown study, controller label or factor.
        ConfigError: bad steps or seeds.
    """
    if name not in STUDIES:
        raise UnknownNameError(f"unknown margins study {name!r}; known: {', '.join(STUDIES)}")
    if robot is None:
        from aero_pin.robot import load_robot

        robot = load_robot()
    return MarginsSpec(
        name=name,
        robot=robot,
        variants=tuple(controllers) if controllers is not None else tuple(VARIANTS),
        factors=tuple(factors) if factors is not None else tuple(FACTORS),
        steps=STUDIES[name] if steps is None else steps,
        seeds=tuple(seeds) if seeds is not None else SEEDS,
    )


def case_spec(spec: MarginsSpec, variant: Variant, case: Case, seed: int) -> RunSpec:
    """The run spec of one case, seed and variant: the controller sized by ``run_spec`` for
    the case's scenario and robot (:mod:`aero_pin.sweep.factors`)."""
    return run_spec(
        case.scenario,
        PLANT,
        variant.controller,
        variant.observer,
        robot=case.robot if case.robot is not None else spec.robot,
        seeds=(seed,),
        log_every=LOG_EVERY,
        **dict(variant.options),
    )


def case_task(spec: MarginsSpec, variant: Variant, case: Case, seed: int) -> PointTask:
    """The sweep point of one run: a fault-envelope point on the vehicle plant, judged from
    the case's onset; its key hashes the run spec, so equal runs share a record."""
    run = case_spec(spec, variant, case, seed)
    study = dataclasses.asdict(spec.envelope)
    key = digest(
        {
            "margins_task_version": TASK_VERSION,
            "point_version": POINT_VERSION,
            "kind": KIND,
            "study": study,
            "judged_from_s": case.judged_from_s,
            "run": spec_identity(run),
        }
    )[:32]
    values = {"controller": variant.label, "seed": seed}
    entry = RunEntry(variant.label, PLANT, run.to_toml())
    return PointTask(key, 0, KIND, study, values, (entry,), False, case.judged_from_s)


class MarginsPointError(AeroPinError, RuntimeError):
    """A run of the study failed with an error (not a verdict: the study cannot go on)."""


def survived(record: Mapping[str, Any]) -> bool:
    """A margins point's verdict, from its record.

    Raises:
        MarginsPointError: the point failed with an error (its reason named).
    """
    if record["status"] != "ok":
        raise MarginsPointError(f"a margins run failed: {record['reason']}")
    flags = [v for k, v in record["metrics"].items() if k.endswith(".survived")]
    if len(flags) != 1:
        raise MarginsPointError(f"a margins record has {len(flags)} verdicts; need one")
    return bool(flags[0])


@dataclass
class MarginsOutcome:
    """What a margins run found and did.

    Attributes:
        brackets: ``{label: {factor: {"survived": a, "failed": b}}}`` of what was flown.
        unavailable_variants, unavailable_factors: ``{name: why}`` of what was not.
        notes: ``{label: {factor: [(value, warning)]}}``: the smallest value flown whose run
            specs warned (the vehicle rule's shortfall) and the warning; empty when none.
        evaluations: ``{label: {factor: [[value, survived], ...]}}`` in bisection order.
        counts: the points reused, computed, cancelled and missing.
        wall_time_s: time spent.
    """

    brackets: dict[str, dict[str, Bracket]] = field(default_factory=dict)
    unavailable_variants: dict[str, str] = field(default_factory=dict)
    unavailable_factors: dict[str, str] = field(default_factory=dict)
    notes: dict[str, dict[str, list[tuple[float, str]]]] = field(default_factory=dict)
    evaluations: dict[str, dict[str, list[list]]] = field(default_factory=dict)
    counts: BatchCounts = field(default_factory=BatchCounts)
    wall_time_s: float = 0.0

    @property
    def complete(self) -> bool:
        """Every bisection finished (no point lost with a worker)."""
        return not self.counts.missing


def _planned(
    spec: MarginsSpec, label: str, f: Factor, value: float, notes: list[tuple[float, str]]
) -> list[PointTask]:
    """The group of one value: every case and seed. ``notes`` keeps the smallest value at
    which the cascade's vehicle rule cannot keep its phase margin, and the rule's report (the
    warning ``run_spec`` raises there, said once in the JSON instead of once per run)."""
    variant = VARIANTS[label]
    cases = f.apply(spec.scenario, spec.robot, value)
    with kept_warnings():
        tasks = [case_task(spec, variant, case, seed) for case in cases for seed in spec.seeds]
    case = cases[0]
    shortfall = rule_shortfall(variant, case.robot or spec.robot, case.scenario)
    if shortfall is not None and (not notes or value < notes[0][0]):
        notes[:] = [(value, shortfall)]
    return tasks


def rule_shortfall(variant: Variant, robot: AerialRobot, scenario: Scenario) -> str | None:
    """The cascade's vehicle rule's report when it cannot keep its phase margin for the
    variant's shipped gains (sized for ``robot``) on the scenario's vehicle, else None: what
    ``run_spec`` warns there (:func:`aero_pin.control.sizing.vehicle_sized`)."""
    vehicle = VehicleModel.of(scenario)
    if vehicle is None or vehicle.is_ideal:
        return None
    gains = GainSizing.of(robot).sized(make_controller(variant.controller).gains)
    margin = vehicle_margin(gains, vehicle, scenario.timing.dt_s, resize=True)
    return None if margin is None or margin.holds else margin_report(margin, vehicle)


def run_margins(
    spec: MarginsSpec,
    out_dir: str | Path,
    workers: int | None = None,
    scheduler: str | None = None,
    client: Any = None,
    log: Callable[[str], None] | None = None,
) -> MarginsOutcome:
    """Run (or resume) ``spec`` into ``out_dir`` (``points/`` and ``margins-spec.json``).

    Args:
        workers: local worker processes (default one per core; 0: in this process).
        scheduler: an existing Dask scheduler's address.
        client: an existing ``distributed.Client`` (left open).
        log: one-line progress messages.

    Raises:
        ConfigError: the folder holds another study or sweep; both workers and scheduler.
        OutputFolderBusy: another study runs on the folder.
        MarginsPointError: a run failed with an error.
    """
    say = log or (lambda message: None)
    outcome = MarginsOutcome()
    started = time.perf_counter()
    for label, why in spec.flown_variants().items():
        if why is not None:
            outcome.unavailable_variants[label] = why
    for name, why in spec.flown_factors().items():
        if why is not None:
            outcome.unavailable_factors[name] = why
    labels = [v for v in spec.variants if v not in outcome.unavailable_variants]
    names = [f for f in spec.factors if f not in outcome.unavailable_factors]
    store = PointStore(out_dir)
    identity = spec.identity()
    with store.locked():
        store.claim(
            spec.name,
            digest(identity),
            len(labels) * len(names),
            json.dumps(identity, indent=1) + "\n",
            spec_file="margins-spec.json",
        )
        with study_client(workers, scheduler, client) as dask:
            _bisect_all(spec, labels, names, store, dask, outcome, say)
    outcome.wall_time_s = time.perf_counter() - started
    return outcome


def _bisect_all(spec, labels, names, store, dask, outcome: MarginsOutcome, say) -> None:
    """Every (variant, factor) bisection, advanced in step (module docstring)."""
    searches = {}
    pending: dict[tuple[str, str], list[float]] = {}
    for label in labels:
        outcome.notes[label] = {}
        outcome.evaluations[label] = {}
        outcome.brackets[label] = {}
        for name in names:
            f = FACTORS[name]
            search = bisection(f.low, f.high, spec.steps, grid=f.grid(spec.scenario))
            searches[(label, name)] = search
            pending[(label, name)] = next(search)
            outcome.notes[label][name] = []
            outcome.evaluations[label][name] = []
    round_no = 0
    while pending:
        round_no += 1
        groups, owners = [], []
        for (label, name), values in pending.items():
            for value in values:
                notes = outcome.notes[label][name]
                groups.append(_planned(spec, label, FACTORS[name], value, notes))
                owners.append((label, name, value))
        before = outcome.counts.computed
        verdicts = decide_groups(groups, store, survived, dask, outcome.counts)
        say(
            f"step {round_no}: {len(groups)} values, {outcome.counts.computed - before} runs "
            f"computed ({outcome.counts.cancelled} cancelled so far)"
        )
        if any(v is None for v in verdicts):
            return  # a point was lost with a worker: rerun to finish
        answers: dict[tuple[str, str], list[bool]] = {}
        for (label, name, value), verdict in zip(owners, verdicts, strict=True):
            answers.setdefault((label, name), []).append(bool(verdict))
            outcome.evaluations[label][name].append([value, bool(verdict)])
        following = {}
        for chain, search in searches.items():
            if chain not in pending:
                continue
            try:
                following[chain] = search.send(answers[chain])
            except StopIteration as done:
                label, name = chain
                outcome.brackets[label][name] = done.value
        pending = following


def _worst_rotor(limit: Any) -> dict:
    """The worst single rotor of a :class:`~aero_pin.robot.hover_limit.HoverLimit`: its name,
    the interior-hover and least-norm losses and whether the total loss keeps a hover."""
    worst = limit.worst_single()
    return {
        "rotor": limit.rotor_names[worst.rotors[0]],
        "interior_hover": worst.largest_loss,
        "least_norm": worst.least_norm_loss,
        "survives_total_loss": worst.survives_total_loss,
    }


SWING_POSES = 21
"""Arm poses along the swing at which the physical payload limit is computed (evenly in time,
both ends included)."""


def swing_poses(scenario: Scenario, robot: AerialRobot, n: int = SWING_POSES) -> np.ndarray:
    """(n, n_arm) the arm's angles [rad] at ``n`` instants of the scenario's swing, from its
    start to its end (the motion resolved for ``robot``'s arm)."""
    motion = scenario.for_arm(robot.n_arm, robot.name).arm_motion
    q, _, _ = motion(np.linspace(motion.start_s, motion.start_s + motion.duration_s, n))
    return q


def physical_payload(spec: MarginsSpec) -> dict | None:
    """The vehicle's own payload limit over the study's swing
    (:func:`aero_pin.robot.payload_limit.payload_limit`), or None for a robot with no arm tip."""
    from aero_pin.robot.payload import payload_unavailable
    from aero_pin.robot.payload_limit import payload_limit

    if payload_unavailable(spec.robot) is not None:
        return None
    return payload_limit(spec.robot, list(swing_poses(spec.scenario, spec.robot))).to_json()


def margins_document(spec: MarginsSpec, outcome: MarginsOutcome) -> dict:
    """``margins.json``: per controller and factor the bracket, the vehicle's physical
    rotor-loss limit (:func:`aero_pin.robot.hover_limit.hover_limit`: at a level hover, and
    on a vehicle whose rotors push sideways also tilted to cancel that force, ``lateral =
    "free"``) and payload limit (:func:`physical_payload`), the criteria, the
    ranges, the seeds, the steps and the versions."""
    from aero_pin.robot.hover_limit import hover_limit, tilted_hover_limit

    limit = hover_limit(spec.robot)
    tilted = tilted_hover_limit(spec.robot)
    physical = {
        "rotor_loss": _worst_rotor(limit),
        "rotor_loss_tilted": None if tilted is None else _worst_rotor(tilted),
        "hover_limit": limit.to_json(),
        "payload_mass_kg": physical_payload(spec),
    }
    return {
        "format": MARGINS_FORMAT,
        "name": spec.name,
        "robot": {
            "name": spec.robot.name,
            "origin": spec.robot.source,
            "sha256": spec.source.sha256,
            "rotors": spec.robot.n_rotors,
        },
        "plant": PLANT,
        "controllers": outcome.brackets,
        "physical": physical,
        "variants": {label: VARIANTS[label].describe() for label in spec.variants},
        "factors": {name: FACTORS[name].describe() for name in spec.factors},
        "unavailable": {
            "controllers": outcome.unavailable_variants,
            "factors": outcome.unavailable_factors,
        },
        "criteria": {
            **dataclasses.asdict(spec.envelope),
            "over": "every seed, and for rotor_loss every rotor",
            "judged_from": "the start of the run; rotor_loss from its onset",
        },
        "steps": spec.steps,
        "seeds": list(spec.seeds),
        "scenario": scenario_document(spec.scenario),
        "evaluations": outcome.evaluations,
        "notes": {
            label: {name: [list(n) for n in notes] for name, notes in by.items() if notes}
            for label, by in outcome.notes.items()
        },
        "runs": {
            "reused": outcome.counts.reused,
            "computed": outcome.counts.computed,
            "cancelled": outcome.counts.cancelled,
        },
        "wall_time_s": outcome.wall_time_s,
        "versions": toolkit_versions(),
    }
