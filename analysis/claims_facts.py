"""What the claims audit reads: a scenario's facts, and figures out of a run's metrics.

Scenario facts (fault onsets, abrupt-change times, the arm window, the loss) come from the
:class:`~aero_pin.scenarios.Scenario` objects the runs used; the numbers the paper claims
are constants of the claim modules. The metrics are the ``metrics.json`` documents of
:func:`aero_pin.metrics.result_metrics`.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np

from aero_pin.metrics.report import change_times, onset_time
from aero_pin.params import CHANNELS
from aero_pin.scenarios import Scenario

POSITION = ("x", "y", "z")
CONTROLLED = (*POSITION, "theta")
"""The channels the paper's figures show: position and pitch."""

EXPERIMENTS = ("paper-exp1", "paper-exp2")
"""The paper's two tracking experiments (Section 5.2), as scenario names."""


@dataclass(frozen=True)
class ScenarioFacts:
    """What the audit reads from a scenario.

    Attributes:
        name: the scenario's name.
        duration_s: run length [s].
        onset_s: first fault or disturbance time [s] (None: none).
        changes: per channel, the times its true gamma changes abruptly [s] (with 0).
        fault_changes: per channel, the fault schedule's own change times after 0 [s].
        arm_window_s: the arm term's window [s], None without it.
        arm_term_at_start: the arm term on pitch at the window's start [rad/s^2].
        max_loss: the largest effectiveness loss ``1 - rho`` over the run and channels.
        noise_bound: per channel, the noise bound D [m/s^2 | rad/s^2].
        noise_rate_hz: the noise's sample-and-hold rate [Hz].
        initial_error: per channel, ``x_d - x(0)`` [m | rad].
        initial_error_rate: per channel, ``-v(0)`` [m/s | rad/s].
    """

    name: str
    duration_s: float
    onset_s: float | None
    changes: dict[str, tuple[float, ...]]
    fault_changes: dict[str, tuple[float, ...]]
    arm_window_s: tuple[float, float] | None
    arm_term_at_start: float | None
    max_loss: float
    noise_bound: dict[str, float]
    noise_rate_hz: float
    initial_error: dict[str, float]
    initial_error_rate: dict[str, float]

    @property
    def abrupt_faults(self) -> tuple[tuple[str, float], ...]:
        """``(channel, time)`` of every abrupt fault change after 0 (not the arm term)."""
        return tuple((ch, t) for ch in CHANNELS for t in self.fault_changes[ch] if t > 0.0)


def scenario_facts(scenario: Scenario) -> ScenarioFacts:
    """The facts of ``scenario`` the audit reads."""
    per_channel = change_times(scenario)
    fault = scenario.fault_schedule.change_times()
    t = np.linspace(0.0, scenario.duration_s, scenario.n_steps + 1)
    rho = np.asarray(scenario.fault_schedule.at_times(t))
    window = at_start = None
    if scenario.arm_term is not None:
        window = (scenario.arm_term_start_s, scenario.arm_term_end_s)
        term = scenario.arm_term_disturbance().at_time(window[0])
        at_start = float(np.asarray(term).reshape(-1, len(CHANNELS))[0, CHANNELS.index("theta")])
    return ScenarioFacts(
        name=scenario.name,
        duration_s=scenario.duration_s,
        onset_s=onset_time(scenario),
        changes=dict(zip(CHANNELS, per_channel, strict=True)),
        fault_changes={
            ch: tuple(x for x in times if x > 0.0)
            for ch, times in zip(CHANNELS, fault, strict=True)
        },
        arm_window_s=window,
        arm_term_at_start=at_start,
        max_loss=float(np.max(1.0 - rho)) if rho.size else 0.0,
        noise_bound=dict(zip(CHANNELS, map(float, scenario.noise_bound), strict=True)),
        noise_rate_hz=scenario.noise_rate_hz,
        initial_error={
            ch: float(xd - x0)
            for ch, xd, x0 in zip(CHANNELS, scenario.xd, scenario.x0, strict=True)
        },
        initial_error_rate={ch: -float(v) for ch, v in zip(CHANNELS, scenario.v0, strict=True)},
    )


def facts_of(scenario: Scenario | ScenarioFacts) -> ScenarioFacts:
    """``scenario``'s facts (facts are returned as they are)."""
    return scenario if isinstance(scenario, ScenarioFacts) else scenario_facts(scenario)


def check_onset(metrics: dict, facts: ScenarioFacts, label: str) -> None:
    """The metrics must have been computed on this scenario (same onset)."""
    if "onset_s" not in metrics:
        return
    got, want = metrics["onset_s"], facts.onset_s
    if (got is None) != (want is None) or (got is not None and abs(got - want) > 1e-9):
        raise ValueError(
            f"{label}: the metrics' onset {got} s is not {facts.name}'s {want} s; were they "
            "computed on another scenario?"
        )


def settling_before_onset(channel: dict) -> float | None:
    """2 % settling time on ``[0, onset)`` [s] (the transient the paper reports): the metrics'
    ``settling_time_before_onset_s``, not the whole-run ``settling_time_s``."""
    return channel["settling_time_before_onset_s"]


_READERS = {"settling_time_s": settling_before_onset}


def channel_value(metrics: dict, channel: str, key: str):
    """Metric ``key`` of ``channel`` (``settling_time_s`` is read as the settling before the
    onset, :func:`settling_before_onset`)."""
    entry = metrics["channels"][channel]
    return _READERS[key](entry) if key in _READERS else entry[key]


def change_at(metrics: dict, channel: str, at_s: float) -> dict:
    """The estimation metrics of ``channel`` after its gamma change at ``at_s`` [s].

    Raises:
        KeyError: the metrics have no change at that time.
    """
    changes = metrics["channels"][channel]["estimation"]["changes"]
    for c in changes:
        if abs(c["at_s"] - at_s) < 1e-9:
            return c
    have = ", ".join(f"{c['at_s']:g}" for c in changes)
    raise KeyError(f"no change at {at_s:g} s on {channel} in the metrics (they have {have} s)")


def worst_of(values: list[float | None]) -> float | None:
    """The largest value; None ("never") if any value is None."""
    return None if any(v is None for v in values) else max(values)


def figure_text(x: float | None, unit: str, digits: int = 3) -> str:
    """``x`` with its unit to ``digits`` significant figures; "never" for None."""
    return "never" if x is None else f"{x:.{digits}g} {unit}".rstrip()


def channel_name(ch: str) -> str:
    """The channel as the paper names it (``theta`` is pitch)."""
    return "pitch" if ch == "theta" else ch


def events_text(events: Iterable[tuple[str, float]]) -> str:
    """``(channel, time [s])`` events in words: "x at 8 s and pitch at 9 s"."""
    return " and ".join(f"{channel_name(ch)} at {t:g} s" for ch, t in events)
