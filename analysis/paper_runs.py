"""The runs behind the paper reproduction: each scenario with the controllers and observers
the paper compares, plus sweeps over the choices the paper does not state.

Everything here returns results and metrics; figures and the claims table are built from
them in ``paper_report.py`` and the ``claims_*.py`` modules. Every function takes the
scenario it runs (default: the shipped one), so the claims audit reads its scenario facts
(fault onset, change times, arm window) from the same objects the runs used.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from dataclasses import dataclass

from aero_pin.control import SMC, SMCGains
from aero_pin.metrics import result_metrics
from aero_pin.observers import make_observer
from aero_pin.scenarios import Scenario, load_scenario
from aero_pin.sim.result import SimResult
from aero_pin.sim.runner import run_scenario

PAPER_SCENARIOS = ("paper-observer", "paper-exp1", "paper-exp2")
"""The scenarios of the paper's Section 5 (5.1 observer test, 5.2 experiments 1 and 2)."""

OBSERVER_COMPARISON = ("fto", "reduced", "dob")
"""Observers run on ``paper-observer`` (all with the NFTSMC holding the vehicle)."""

TRACKING_PAIRS = (("nftsmc", "fto"), ("smc", "none"), ("nftsmc-printed", "fto"))
"""(controller, observer) pairs run on both experiments: the proposed method, the
conventional SMC baseline without an observer (the paper's comparison), the printed law."""

LIPSCHITZ_SWEEP = (2.0, 10.0, 50.0, 250.0)
"""Differentiator Lipschitz constants L [m/s^4 | rad/s^4] tried: the paper never gives it."""

DOB_BANDWIDTHS = (2.5, 10.0, 40.0)
"""Bandwidths [rad/s] of the linear DOB standing in for the paper's unspecified ref. [35]
observer: a quarter of, equal to and four times the default 10 rad/s."""

SMC_SLOPE_SCALES = (0.5, 1.0, 2.0)
"""Scalings of the SMC baseline's surface slope c tried: the paper gives no SMC gains."""

SMC_SWITCHING_SCALES = (3.0, 10.0, 30.0)
"""Scalings of the SMC baseline's switching gain eps_sw (default 0.1) tried. The default was
sized for a residual left by an observer; the baseline runs without one, so it must cover
the fault itself: a 10 % loss of the hover thrust is about 1 m/s^2 on z, i.e. x 10."""


@dataclass(frozen=True)
class PaperRun:
    """One run and its metrics."""

    label: str
    result: SimResult
    metrics: dict


Progress = Callable[[str], None]


def paper_scenarios() -> dict[str, Scenario]:
    """The shipped scenarios of :data:`PAPER_SCENARIOS`, by name."""
    return {name: load_scenario(name) for name in PAPER_SCENARIOS}


def _run(scenario, controller, observer, label: str) -> PaperRun:
    run = run_scenario(scenario, controller=controller, observer=observer)
    return PaperRun(label, run.result, result_metrics(run.result))


def _noise_free(scenario: Scenario) -> Scenario:
    return dataclasses.replace(scenario, noise_bound=0.0)


def observer_runs(
    progress: Progress, noise: bool = True, scenario: Scenario | None = None
) -> dict[str, PaperRun]:
    """``paper-observer`` (or ``scenario``) with each observer, keyed by observer name.

    With ``noise=False`` the scenario's bounded noise is removed: an observer cannot follow
    noise held at 100 Hz, so the paper's "error close to zero" can only be judged without it.
    """
    scenario = load_scenario("paper-observer") if scenario is None else scenario
    if not noise:
        scenario = _noise_free(scenario)
    runs = {}
    for name in OBSERVER_COMPARISON:
        progress(f"{scenario.name}{'' if noise else ' (noise-free)'}, nftsmc + {name}")
        runs[name] = _run(scenario, "nftsmc", name, f"nftsmc + {name}")
    return runs


def tracking_runs(
    progress: Progress, scenarios: dict[str, Scenario] | None = None
) -> dict[str, dict[str, PaperRun]]:
    """Both experiments with each (controller, observer) pair: ``runs[scenario][label]``."""
    if scenarios is None:
        scenarios = {name: load_scenario(name) for name in ("paper-exp1", "paper-exp2")}
    runs: dict[str, dict[str, PaperRun]] = {}
    for name in ("paper-exp1", "paper-exp2"):
        scenario = scenarios[name]
        runs[name] = {}
        for controller, observer in TRACKING_PAIRS:
            label = f"{controller} + {observer}"
            progress(f"{name}, {label}")
            runs[name][label] = _run(scenario, controller, observer, label)
    return runs


def lipschitz_sweep(progress: Progress, scenario: Scenario | None = None) -> dict[float, dict]:
    """``paper-observer`` with the FTO at each differentiator L: metrics by L."""
    scenario = load_scenario("paper-observer") if scenario is None else scenario
    out = {}
    for lipschitz in LIPSCHITZ_SWEEP:
        progress(f"{scenario.name}, FTO with differentiator L = {lipschitz:g}")
        observer = make_observer("fto", lipschitz=lipschitz)
        out[lipschitz] = _run(scenario, "nftsmc", observer, f"L = {lipschitz:g}").metrics
    return out


def dob_sweep(progress: Progress, scenario: Scenario | None = None) -> dict[float, dict]:
    """``paper-observer`` with the linear DOB at each bandwidth, with and without the noise:
    ``{bandwidth: {"noise": metrics, "noise_free": metrics}}``."""
    scenario = load_scenario("paper-observer") if scenario is None else scenario
    out = {}
    for bandwidth in DOB_BANDWIDTHS:
        out[bandwidth] = {}
        for key, run_on in (("noise", scenario), ("noise_free", _noise_free(scenario))):
            progress(f"{scenario.name}, DOB bandwidth {bandwidth:g} rad/s ({key})")
            observer = make_observer("dob", bandwidth_rad_s=bandwidth)
            out[bandwidth][key] = _run(run_on, "nftsmc", observer, f"dob {bandwidth:g}").metrics
    return out


def smc_settings() -> dict[str, SMCGains]:
    """The SMC gain settings of the sweep, by label: the slope c scaled by
    :data:`SMC_SLOPE_SCALES` (``"c x 1"`` is the default), then the switching gain eps_sw
    scaled by :data:`SMC_SWITCHING_SCALES`."""
    base = SMCGains()
    settings = {f"c x {s:g}": dataclasses.replace(base, c=base.c * s) for s in SMC_SLOPE_SCALES}
    for scale in SMC_SWITCHING_SCALES:
        settings[f"eps_sw x {scale:g}"] = dataclasses.replace(base, eps_sw=base.eps_sw * scale)
    return settings


def smc_sweep(progress: Progress, scenario: Scenario | None = None) -> dict[str, dict]:
    """``paper-exp1`` (or ``scenario``) with the SMC baseline at each gain setting of
    :func:`smc_settings`: metrics by setting label."""
    scenario = load_scenario("paper-exp1") if scenario is None else scenario
    out = {}
    for label, gains in smc_settings().items():
        progress(f"{scenario.name}, smc with {label}")
        out[label] = _run(scenario, SMC(gains), "none", f"smc {label}").metrics
    return out
