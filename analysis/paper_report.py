"""``aero-pin paper``: reproduce the paper's Figures 2-11 and audit its Section 5 claims.

Writes into ``DIR``: ``fig02_observer_x.png`` ... ``fig11_exp2_pitch.png``, ``claims.md`` and
``claims.json`` (each claim with the measured figure and a verdict), and ``paper.json``
(the metrics of every run).
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from aero_pin import __version__
from aero_pin.analysis import paper_runs
from aero_pin.analysis.claims_markdown import claims_markdown
from aero_pin.analysis.claims_observer import observer_claims
from aero_pin.analysis.claims_rules import DEPENDS, NOT_REPRODUCED, REPRODUCED
from aero_pin.analysis.claims_tracking import tracking_claims
from aero_pin.analysis.paper_figures import plot_observers, plot_tracking
from aero_pin.analysis.progress import Progress
from aero_pin.cli import Command
from aero_pin.io import atomic_write_json, atomic_write_text

FIGURES = {
    "paper-exp1": ((4, "x"), (5, "y"), (6, "z"), (7, "theta")),
    "paper-exp2": ((8, "x"), (9, "y"), (10, "z"), (11, "theta")),
}
"""Figure numbers of the tracking experiments, as the paper numbers them."""


def write_paper(out_dir: Path, progress=print) -> dict:
    """Run everything, write figures, claims and metrics into ``out_dir``; return the summary."""
    scenarios = paper_runs.paper_scenarios()
    observer_scenario = scenarios["paper-observer"]
    obs = paper_runs.observer_runs(progress, scenario=observer_scenario)
    obs_clean = paper_runs.observer_runs(progress, noise=False, scenario=observer_scenario)
    tracking = paper_runs.tracking_runs(progress, scenarios)
    lipschitz = paper_runs.lipschitz_sweep(progress, observer_scenario)
    dob = paper_runs.dob_sweep(progress, observer_scenario)
    smc = paper_runs.smc_sweep(progress, scenarios["paper-exp1"])

    figures = []
    shown = {"FTO": obs["fto"].result, "linear DOB (ref. [35] stand-in)": obs["dob"].result}
    for number, channel in ((2, "x"), (3, "theta")):
        name = f"fig{number:02d}_observer_{'pitch' if channel == 'theta' else channel}.png"
        title = (
            f"Figure {number}: observers on channel {channel} (paper-observer, paper plant, NFTSMC)"
        )
        figures.append(plot_observers(shown, channel, out_dir / name, title).name)
    for scenario, entries in FIGURES.items():
        results = {
            "NFTSMC + FTO": tracking[scenario]["nftsmc + fto"].result,
            "SMC (no observer)": tracking[scenario]["smc + none"].result,
        }
        for number, channel in entries:
            label = "pitch" if channel == "theta" else channel
            name = f"fig{number:02d}_{scenario[-4:]}_{label}.png"
            title = f"Figure {number}: {label} tracking, {scenario}, paper plant (Table 1 vehicle)"
            figures.append(plot_tracking(results, channel, out_dir / name, title).name)

    gap = float(np.max(np.abs(obs["fto"].result.gamma_hat - obs["reduced"].result.gamma_hat)))
    claims = observer_claims(
        {k: r.metrics for k, r in obs.items()},
        {k: r.metrics for k, r in obs_clean.items()},
        lipschitz,
        gap,
        observer_scenario,
        dob,
    )
    claims += tracking_claims(
        {s: {k: r.metrics for k, r in runs.items()} for s, runs in tracking.items()},
        smc,
        scenarios,
    )
    verdicts = [c.verdict for c in claims]
    summary = {
        "aero_pin_version": __version__,
        "figures": figures,
        "claims": {
            "total": len(claims),
            "reproduced": verdicts.count(REPRODUCED),
            "not_reproduced": verdicts.count(NOT_REPRODUCED),
            "depends_on_unstated_choice": verdicts.count(DEPENDS),
        },
    }
    runs = {
        "paper-observer": {k: r.metrics for k, r in obs.items()},
        "paper-observer-noise-free": {k: r.metrics for k, r in obs_clean.items()},
        **{s: {k: r.metrics for k, r in runs.items()} for s, runs in tracking.items()},
        "sweeps": {
            "fto_lipschitz": {f"{k:g}": m for k, m in lipschitz.items()},
            "dob_bandwidth_rad_s": {f"{k:g}": m for k, m in dob.items()},
            "smc_gains": smc,
        },
    }
    atomic_write_json(out_dir / "paper.json", {"summary": summary, "runs": runs})
    atomic_write_json(out_dir / "claims.json", [c.as_dict() for c in claims])
    atomic_write_text(out_dir / "claims.md", claims_markdown(claims))
    return {"summary": summary, "claims": claims, "tracking": tracking, "observer": obs}


def _add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--out", required=True, type=Path, help="output folder")


def _run(args: argparse.Namespace) -> int:
    progress = Progress()
    summary = write_paper(args.out, progress)["summary"]
    c = summary["claims"]
    progress(
        f"{c['total']} claims: {c['reproduced']} reproduced, {c['not_reproduced']} not "
        f"reproduced, {c['depends_on_unstated_choice']} depend on an unstated choice; wrote "
        f"{args.out / 'claims.md'} and {len(summary['figures'])} figures"
    )
    return 0


COMMAND = Command(
    name="paper",
    help="reproduce the paper's Figures 2-11 and audit its Section 5 claims",
    add_arguments=_add_arguments,
    run=_run,
)
