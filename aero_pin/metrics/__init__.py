"""Metrics of simulation results: tracking, sliding variables and inputs, estimation, whole-
vector errors, rotor saturation, fault survival, lumped-against-truth comparisons."""

from aero_pin.metrics.comparison import (
    LumpedTolerance,
    LumpedValidity,
    lumped_validity,
    metric_gaps,
)
from aero_pin.metrics.errors import RunErrors, run_errors
from aero_pin.metrics.estimation import TRACKING_BAND, estimation_metrics, rms_error_after
from aero_pin.metrics.open_loop import OpenLoopErrors, open_loop_errors
from aero_pin.metrics.report import ChannelMetrics, RunMetrics, result_metrics, run_metrics
from aero_pin.metrics.rotors import (
    SATURATION_MARGIN_N,
    RotorSaturation,
    at_thrust_limit,
    pinned_rotors,
    rotor_saturation,
)
from aero_pin.metrics.signals import chattering_rms, reaching_time
from aero_pin.metrics.survival import FaultSurvival, SurvivalEnvelope, fault_survival
from aero_pin.metrics.tracking import ChannelTracking, channel_tracking, time_to_stay_within

__all__ = [
    "SATURATION_MARGIN_N",
    "TRACKING_BAND",
    "ChannelMetrics",
    "ChannelTracking",
    "FaultSurvival",
    "LumpedTolerance",
    "LumpedValidity",
    "OpenLoopErrors",
    "RotorSaturation",
    "RunErrors",
    "RunMetrics",
    "SurvivalEnvelope",
    "at_thrust_limit",
    "channel_tracking",
    "chattering_rms",
    "estimation_metrics",
    "fault_survival",
    "lumped_validity",
    "metric_gaps",
    "open_loop_errors",
    "pinned_rotors",
    "reaching_time",
    "result_metrics",
    "rms_error_after",
    "rotor_saturation",
    "run_errors",
    "run_metrics",
    "time_to_stay_within",
]
