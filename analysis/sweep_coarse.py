"""The main job's coarse sweeps: :data:`COARSE_SWEEPS` computed, and their report section."""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from contextlib import ExitStack
from pathlib import Path

from aero_pin.analysis.sweep_report import write_study_outputs
from aero_pin.robot import AerialRobot
from aero_pin.robot.source import RobotSource
from aero_pin.sweep import SweepSpec, load_sweep, run_sweep
from aero_pin.sweep.runner import SweepOutcome, local_client

COARSE_SWEEPS = ("validity-map-coarse", "fault-envelope-coarse")
"""The coarse sweeps of the main job, in the report's order."""


def run_coarse_sweeps(
    out_dir: str | Path,
    robot: AerialRobot | None = None,
    workers: int | None = None,
    client=None,
) -> list[tuple[SweepSpec, SweepOutcome]]:
    """Compute :data:`COARSE_SWEEPS` into ``out_dir/sweeps/<name>/`` (points and tables, no
    figures): ``(sweep, outcome)`` each; raises RuntimeError if a point is missing.

    The validity map generates the toolkit's arm for every point, so it always maps the
    default hexarotor; the fault envelope flies ``robot`` (default: the toolkit's hexarotor).
    ``workers``: local worker processes (default one per core; 0: in this process);
    ``client``: an existing ``distributed.Client`` to run on instead (left open). Nothing
    here draws, so it may run in a thread beside the figures of other studies.
    """
    studies = [load_sweep(name) for name in COARSE_SWEEPS]
    if robot is not None:
        studies[1] = dataclasses.replace(studies[1], robot=RobotSource.of(robot))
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
    return done


def coarse_sweeps_section(
    out_dir: str | Path,
    robot: AerialRobot | None = None,
    progress: Callable[[str], None] = print,
    workers: int | None = None,
    client=None,
    computed: list[tuple[SweepSpec, SweepOutcome]] | None = None,
) -> tuple[str, dict]:
    """The coarse sweeps' figures, report section (Markdown; figure paths relative to
    ``out_dir``) and summary, from :func:`run_coarse_sweeps` (its arguments), or from what
    it returned (``computed``)."""
    out_dir = Path(out_dir)
    if computed is None:
        progress(f"sweeps {', '.join(COARSE_SWEEPS)} ...")
        computed = run_coarse_sweeps(out_dir, robot, workers, client)
    parts, summary = [], {}
    for sweep, outcome in computed:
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
    (vm, vm_out, vm_text, vm_images, vm_rel), (fe, fe_out, fe_text, fe_images, fe_rel) = parts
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
"""
    return text, summary
