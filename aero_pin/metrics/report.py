"""All metrics of one run, typed, from the result and its run spec alone.

:func:`run_metrics` returns a :class:`RunMetrics`; ``.as_dict()`` is the JSON ``aero-pin
simulate`` writes as ``metrics.json``. Everything a metric needs (the fault onset, the
times gamma changes, the controller's gains for the closed-form reaching time, whether an
observer ran) is read from ``result.spec``: nothing is looked up by name.

Schema of ``channels.<x|y|z|phi|theta|psi>`` (SI units: m, rad, s):

* ``reference``: what the channel's error is measured against: ``"set-point"`` (the
  scenario's constant target) or ``"commanded attitude"`` (the roll and pitch references
  the cascade computes on rotorcraft plants, logged as ``attitude_reference_rad``).
* the tracking metrics of :class:`~aero_pin.metrics.tracking.ChannelTracking` (settling over
  the whole run and before/after the onset, overshoot, steady-state and final errors, peak
  deviation and recovery after the onset);
* ``reaching_time_s`` (sliding variable, simulated, first entry into the band
  ``|s| <= 1e-3 |s0|``) and ``reaching_time_formula_s`` (the corrected closed form);
* ``chattering_hf_rms`` (RMS of the virtual input above 20 Hz);
* ``estimation``: the observer's tracking of the true gamma after each abrupt change.
* ``oscillation``: over the run's last 4 s, the error's ``amplitude`` (half its peak to
  peak), its dominant ``frequency_hz`` and whether the envelope is ``growing``; a run that
  ends swinging is described by these, not by its final error alone.
* ``not_applicable``: ``{metric: reason}`` for every metric that does not apply to this run
  (its value is ``null``). A ``null`` time that is *not* listed there means "never".
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field

import numpy as np

from aero_pin.control import CONTROLLER_NAMES, SlidingModeController
from aero_pin.metrics.arm_servo import arm_servo_metrics
from aero_pin.metrics.estimation import estimation_metrics
from aero_pin.metrics.signals import chattering_rms, oscillation, reaching_time
from aero_pin.metrics.tracking import ChannelTracking, channel_tracking
from aero_pin.params import CHANNELS
from aero_pin.scenarios import Scenario
from aero_pin.sim.result import SimResult

ATTITUDE_REFERENCE = "attitude_reference_rad"
"""``SimResult.extra`` signal: the commanded roll, pitch, yaw (N, 3) [rad] of a cascade."""

COMMANDED_CHANNELS = ("phi", "theta")
"""Channels whose reference the cascade computes (yaw keeps its set-point)."""


def change_times(scenario: Scenario) -> list[tuple[float, ...]]:
    """Per channel, the times its true gamma changes abruptly [s] (always including 0)."""
    per_channel = [set(times) | {0.0} for times in scenario.fault_schedule.change_times()]
    if scenario.arm_term is not None:
        per_channel[CHANNELS.index("theta")] |= {scenario.arm_term_start_s, scenario.arm_term_end_s}
    return [tuple(sorted(t for t in times if t < scenario.duration_s)) for times in per_channel]


def onset_time(scenario: Scenario) -> float | None:
    """The first fault or disturbance time after t = 0 [s], None if there is none."""
    later = [t for times in change_times(scenario) for t in times if t > 0.0]
    return min(later) if later else None


def _finite_or_none(x: float | None) -> float | None:
    return None if x is None or not math.isfinite(x) else float(x)


@dataclass(frozen=True)
class ChannelMetrics:
    """Every metric of one channel (see the module docstring for the schema)."""

    reference: str
    tracking: ChannelTracking
    reaching_time_s: float | None
    reaching_time_formula_s: float | None
    chattering_hf_rms: float | None
    estimation: dict | None
    oscillation: dict | None = None
    not_applicable: dict[str, str] = field(default_factory=dict)

    def as_dict(self) -> dict:
        """Flat JSON-ready values (tracking metrics at the top level of the channel)."""
        out = {"reference": self.reference, **self.tracking.as_dict()}
        out |= {
            "reaching_time_s": self.reaching_time_s,
            "reaching_time_formula_s": self.reaching_time_formula_s,
            "chattering_hf_rms": self.chattering_hf_rms,
            "estimation": self.estimation,
            "oscillation": self.oscillation,
        }
        for key in self.not_applicable:
            out[key] = None
        out["not_applicable"] = dict(self.not_applicable)
        return out


@dataclass(frozen=True)
class RunMetrics:
    """The metrics of one batch member of one run.

    Attributes:
        complete: False when the run stopped early (diverged).
        status: "ok" or why it stopped.
        onset_s: the first fault or disturbance time [s] (None: none).
        title: scenario, plant, controller, observer and robot, from the run spec.
        label: ``"<controller> + <observer>"``.
        channels: by channel name.
        metadata: the result's metadata.
        arm_servo: the arm servo's tracking and torque-limit metrics
            (:mod:`aero_pin.metrics.arm_servo`), None when the run logs no servo torques.
    """

    complete: bool
    status: str
    onset_s: float | None
    title: str
    label: str
    channels: dict[str, ChannelMetrics]
    metadata: dict
    arm_servo: dict | None = None

    def as_dict(self) -> dict:
        """The ``metrics.json`` document."""
        out = asdict(self)
        out["channels"] = {name: ch.as_dict() for name, ch in self.channels.items()}
        return out


def run_metrics(result: SimResult, member: int = 0) -> RunMetrics:
    """Metrics of batch member ``member`` of ``result`` (which must carry its run spec).

    Raises:
        ResultFileError: the result has no run spec.
    """
    spec = result.require_spec()
    scenario = spec.scenario
    t = result.t_s
    x, u, s = result.x[:, member], result.u[:, member], result.s[:, member]
    target = result.target[member]
    onset = onset_time(scenario)
    sliding = spec.controller.name in CONTROLLER_NAMES  # the built-in sliding-mode family
    formula = np.full(6, np.nan)
    controller = spec.make_controller() if sliding else None
    if isinstance(controller, SlidingModeController):
        state = controller.init_state(
            (target - result.x[0, member])[None, :], -result.v[0, member][None, :]
        )
        formula = np.asarray(controller.reaching_time_formula(state))[0]
    changes = change_times(scenario)
    servo = arm_servo_metrics(result, member)
    commanded = result.extra.get(ATTITUDE_REFERENCE)
    has_observer = spec.observer.name != "none"
    channels = {}
    for i, name in enumerate(CHANNELS):
        skipped: dict[str, str] = {}
        if commanded is not None and name in COMMANDED_CHANNELS:
            reference = commanded[:, member, CHANNELS.index(name) - 3]
            tracking = channel_tracking(t, x[:, i], reference, onset)
            swing = oscillation(t, reference - x[:, i])
            why = (
                "the cascade's attitude channels track a moving commanded attitude that starts "
                "at the measured one"
            )
            skipped["overshoot_pct"] = f"{why}: there is no step to overshoot"
            skipped["reaching_time_s"] = f"{why}: the sliding variable starts on the surface"
            skipped["reaching_time_formula_s"] = skipped["reaching_time_s"]
            kind = "commanded attitude"
        else:
            tracking = channel_tracking(t, x[:, i], float(target[i]), onset)
            swing = oscillation(t, float(target[i]) - x[:, i])
            kind = "set-point"
        if not sliding:
            why = f"controller {spec.controller.name!r} is not a sliding-mode controller"
            skipped["reaching_time_s"] = f"{why}: it has no sliding variable"
            skipped["reaching_time_formula_s"] = skipped["reaching_time_s"]
        if onset is None:
            reason = "the scenario has no fault or disturbance onset"
            for key in (
                "settling_time_before_onset_s",
                "settling_time_after_onset_s",
                "peak_deviation_after_onset",
                "recovery_time_s",
            ):
                skipped[key] = reason
        if not has_observer:
            skipped["estimation"] = "no observer ran (observer = none)"
        chatter = chattering_rms(t, u[:, i])
        if chatter is None:
            skipped["chattering_hf_rms"] = "the run is too short for the chattering window"
        channels[name] = ChannelMetrics(
            reference=kind,
            tracking=tracking,
            reaching_time_s=reaching_time(t, s[:, i]),
            reaching_time_formula_s=_finite_or_none(float(formula[i])),
            chattering_hf_rms=chatter,
            estimation=None
            if not has_observer
            else estimation_metrics(
                t, result.gamma_hat[:, member, i], result.gamma_true[:, member, i], changes[i]
            ),
            oscillation=swing,
            not_applicable=skipped,
        )
    return RunMetrics(
        complete=result.complete,
        status=result.status,
        onset_s=onset,
        title=spec.title,
        label=spec.label,
        channels=channels,
        metadata=result.metadata,
        arm_servo=None if servo is None else servo.as_dict(),
    )


def result_metrics(result: SimResult, member: int = 0) -> dict:
    """:func:`run_metrics` as the JSON-ready dict ``metrics.json`` holds."""
    return run_metrics(result, member).as_dict()
