"""The main job's coarse sweeps: :data:`COARSE_SWEEPS` and the coarse margins study computed,
and their report section."""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Mapping
from contextlib import ExitStack
from pathlib import Path
from typing import NamedTuple

from aero_pin.analysis.margins import coarse_margins, write_margins_outputs
from aero_pin.analysis.margins_report import margins_section
from aero_pin.analysis.sweep_report import write_study_outputs
from aero_pin.robot import AerialRobot
from aero_pin.robot.source import RobotSource, resolve_robot
from aero_pin.sweep import SweepSpec, load_sweep, run_sweep
from aero_pin.sweep.margins import MarginsOutcome, MarginsSpec
from aero_pin.sweep.runner import SweepOutcome, local_client

COARSE_SWEEPS = ("validity-map-coarse", "fault-envelope-coarse")
"""The coarse sweeps of the main job, in the report's order."""

COMPARED_ROBOT = "octorotor"
"""The robot whose coarse fault envelope the report sets beside the robot's own (the default
hexarotor's when the robot is this one): the same airframe and arm with eight rotors."""


def compared_robot(robot: AerialRobot | None) -> AerialRobot:
    """The robot the fault envelope is compared with (:data:`COMPARED_ROBOT`, or the default
    hexarotor when ``robot`` is it)."""
    own = "default" if robot is None else robot.source
    return resolve_robot("default" if own == COMPARED_ROBOT else COMPARED_ROBOT)


def _studies(robot: AerialRobot | None) -> list[SweepSpec]:
    """The validity map, the fault envelope on ``robot`` and the one on the compared robot
    (each recording the robot it flies in its folder's ``sweep.toml``)."""
    validity, envelope = (load_sweep(name) for name in COARSE_SWEEPS)
    if robot is not None:
        envelope = envelope.flying(RobotSource.of(robot))
    other = compared_robot(robot)
    compared = dataclasses.replace(
        envelope.flying(RobotSource.of(other)), name=f"{envelope.name}-{other.source}"
    )
    return [validity, envelope, compared]


class CoarseStudies(NamedTuple):
    """What :func:`run_coarse_sweeps` computed: ``(sweep, outcome)`` per sweep, and the
    coarse margins study's ``(spec, outcome)`` (None: left to :func:`coarse_sweeps_section`)."""

    sweeps: list[tuple[SweepSpec, SweepOutcome]]
    margins: tuple[MarginsSpec, MarginsOutcome] | None = None


def run_coarse_sweeps(
    out_dir: str | Path,
    robot: AerialRobot | None = None,
    workers: int | None = None,
    client=None,
) -> CoarseStudies:
    """Compute :data:`COARSE_SWEEPS` and the compared robot's fault envelope into
    ``out_dir/sweeps/<name>/`` (points and tables, no figures); raises RuntimeError if a
    point is missing. The coarse margins study is left to :func:`coarse_sweeps_section`, in
    the thread that writes the report: its run specs warn where the cascade's vehicle rule
    runs short, and only the main thread can keep those to say them once
    (:mod:`aero_pin.sweep.quiet`).

    The validity map generates the toolkit's arm for every point, so it always maps the
    default hexarotor; the fault envelope flies ``robot`` (default: the toolkit's hexarotor)
    and :func:`compared_robot`.
    ``workers``: local worker processes (default one per core; 0: in this process);
    ``client``: an existing ``distributed.Client`` to run on instead (left open). Nothing
    here draws, so it may run in a thread beside the figures of other studies.
    """
    studies = _studies(robot)
    done = []
    with ExitStack() as stack:
        if client is None:  # a local cluster of its own (None again for workers = 0)
            client = stack.enter_context(local_client(workers))
        for sweep in studies:
            outcome = run_sweep(
                sweep,
                Path(out_dir) / "sweeps" / sweep.name,
                workers=0 if client is None else None,
                client=client,
                progress=False,
            )
            if not outcome.complete:
                raise RuntimeError(f"sweep {sweep.name}: points missing: {outcome.missing}")
            done.append((sweep, outcome))
    return CoarseStudies(done)


def coarse_sweeps_section(
    out_dir: str | Path,
    robot: AerialRobot | None = None,
    progress: Callable[[str], None] = print,
    workers: int | None = None,
    client=None,
    computed: CoarseStudies | None = None,
) -> tuple[str, dict]:
    """The coarse sweeps' figures, report section (Markdown; figure paths relative to
    ``out_dir``) and summary, from :func:`run_coarse_sweeps` (its arguments), or from what
    it returned (``computed``)."""
    out_dir = Path(out_dir)
    if computed is None:
        progress(f"sweeps {', '.join(COARSE_SWEEPS)} ...")
        computed = run_coarse_sweeps(out_dir, robot, workers, client)
    parts, summary = [], {}
    for sweep, outcome in computed.sweeps:
        folder = out_dir / "sweeps" / sweep.name
        headline, numbers, figures = write_study_outputs(sweep, outcome, folder)
        summary[sweep.name] = numbers | {"wall_time_s": outcome.wall_time_s}
        rel = folder.relative_to(out_dir)
        images = "\n".join(f"![{n}]({rel.as_posix()}/{n})" for n in figures)
        parts.append((sweep, outcome, headline, images, rel))
        progress(
            f"sweep {sweep.name}: {outcome.n_points} points, done "
            f"{outcome.wall_time_s:.1f} s after it started"
        )
    (vm, vm_out, vm_text, vm_images, vm_rel), (fe, fe_out, fe_text, fe_images, fe_rel) = parts[:2]
    (cmp, cmp_out, cmp_text, cmp_images, cmp_rel) = parts[2]
    own = "the default hexarotor" if robot is None else robot.name
    other = cmp.robot  # the compared robot's record, as the sweep flew it
    comparison = envelope_comparison(
        summary[fe.name], summary[cmp.name], own, f"the {other.origin} ({other.name})"
    )
    robot_note = (
        ""
        if robot is None or robot.source == "default"
        else (
            f" The validity map generates the toolkit's arm at every point, so it maps the default "
            f"hexarotor; the fault envelope flies {robot.name}."
        )
    )
    text = f"""## 5. Sweeps: where the lumped model holds, how much rotor loss is survived

Coarse versions of the two shipped sweeps (`aero-pin sweep validity-map-coarse` and
`fault-envelope-coarse`; the full maps are `aero-pin sweep validity-map --out DIR` and
`aero-pin sweep fault-envelope --out DIR`), run on a local Dask cluster.{robot_note}

**Validity map** ({vm_out.n_points} points, arm mass fraction x arm motion duration at the
paper's mount offset, hover with the arm as the only disturbance; tables in
`{vm_rel.as_posix()}/`). A lumped plant is valid where its peak position and attitude errors
are within 20 % (or 1 mm / 1 mrad) of the multibody truth's under the same controller. {vm_text}

{vm_images}

**Fault envelope** ({fe_out.n_points} points: each single rotor, loss of effectiveness
0-100 %, onset in hover, multibody; tables in `{fe_rel.as_posix()}/`). Survived: the run
completes, position within 0.25 m, tilt within 0.35 rad, yaw within 0.5 rad, no working rotor
at a thrust limit for more than 0.5 s. {fe_text}

{fe_images}

**The same envelope on the {other.origin}** ({cmp_out.n_points} points; tables in
`{cmp_rel.as_posix()}/`): the same airframe, arm and controllers with {other.n_rotors}
rotors. {cmp_text}

{comparison}

{cmp_images}
"""
    if computed.margins is None:
        progress("coarse margins study ...")
        with ExitStack() as stack:
            if client is None and workers != 0:
                client = stack.enter_context(local_client(workers))
            spec, outcome = coarse_margins(out_dir, robot, client)
    else:
        spec, outcome = computed.margins
    folder = out_dir / "sweeps" / spec.name
    document = write_margins_outputs(spec, outcome, folder)
    summary[spec.name] = {
        "controllers": document["controllers"],
        "physical": document["physical"]["rotor_loss"],
        "unavailable": document["unavailable"],
        "wall_time_s": outcome.wall_time_s,
    }
    progress(f"margins {spec.name}: {outcome.counts.computed} runs in {outcome.wall_time_s:.1f} s")
    text += "\n" + margins_section(document, folder.relative_to(out_dir).as_posix(), level=3)
    return text, summary


def worst_single(entry: Mapping) -> float | None:
    """The smallest largest-loss-survived over single rotors (None: some rotor survives
    none)."""
    values = [v for k, v in entry["largest_loss_survived"].items() if "+" not in k]
    return None if not values or any(v is None for v in values) else min(values)


def _total_losses_survived(entry: Mapping) -> tuple[int, int]:
    total = {k: v for k, v in entry["total_loss"].items() if "+" not in k}
    return sum(v["survived"] for v in total.values()), len(total)


def envelope_comparison(own: Mapping, other: Mapping, own_name: str, other_name: str) -> str:
    """Two fault envelopes' summaries side by side in words: per controller and onset, the
    worst single-rotor loss each survives and how many total single-rotor losses."""
    rows = []
    for pair, by_onset in own["pairs"].items():
        for onset, entry in by_onset.items():
            theirs = other["pairs"].get(pair, {}).get(onset)
            if theirs is None:
                continue
            mine_worst, their_worst = worst_single(entry), worst_single(theirs)
            mine_total, their_total = _total_losses_survived(entry), _total_losses_survived(theirs)
            rows.append(
                f"| {pair} | {onset} | {_pct(mine_worst)} | {mine_total[0]} of {mine_total[1]} | "
                f"{_pct(their_worst)} | {their_total[0]} of {their_total[1]} |"
            )
    if not rows:
        return ""
    header = (
        f"| controller | onset [s] | {own_name}: worst single-rotor loss survived | "
        f"{own_name}: rotors whose total loss is survived | {other_name}: worst single-rotor "
        f"loss survived | {other_name}: rotors whose total loss is survived |\n"
        "|---|---|---|---|---|---|"
    )
    return header + "\n" + "\n".join(rows)


def _pct(x: float | None) -> str:
    return "none" if x is None else f"{100 * x:.0f} %"
