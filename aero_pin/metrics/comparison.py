"""Two runs' metrics side by side: a lumped model's prediction against the truth's.

:func:`lumped_validity` judges whether a lumped plant predicts the peak errors of the
multibody truth under the same controller: within ``relative_tolerance`` of the truth's, or
within ``position_tolerance_m`` / ``attitude_tolerance_rad`` when that is larger. A run that
diverged (left the flight envelope) is an outcome: where the truth diverged the lumped plant
is valid if it diverged too (no ratio); where only the lumped plant diverged it is not.
:func:`metric_gaps` differences per-channel metrics of two runs.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from dataclasses import asdict, dataclass

from aero_pin.exceptions import ConfigError
from aero_pin.metrics.errors import RunErrors, finite_or_none


@dataclass(frozen=True)
class LumpedTolerance:
    """How close a lumped prediction of the peak errors must be to the truth's.

    Attributes:
        relative_tolerance: fraction of the truth's peak error (> 0).
        position_tolerance_m: absolute floor for the position error [m] (> 0).
        attitude_tolerance_rad: absolute floor for the attitude error [rad] (> 0).
    """

    relative_tolerance: float = 0.2
    position_tolerance_m: float = 1e-3
    attitude_tolerance_rad: float = 1e-3

    def __post_init__(self) -> None:
        for name, value in asdict(self).items():
            if isinstance(value, bool) or not isinstance(value, int | float) or not value > 0:
                raise ConfigError(f"lumped tolerance {name} = {value!r}: need a number > 0")

    @classmethod
    def from_options(cls, options: Mapping) -> LumpedTolerance:
        """The tolerance named by the fields of ``options`` (other keys are ignored)."""
        return cls(**{k: v for k, v in options.items() if k in cls.__dataclass_fields__})


@dataclass(frozen=True)
class LumpedValidity:
    """Gaps (lumped minus truth, None where either is not finite) and the verdict.

    Attributes:
        gap_peak_position_m, gap_rms_position_m: position error gaps [m].
        gap_peak_attitude_rad, gap_rms_attitude_rad: attitude error gaps [rad].
        validity_ratio: the larger of the position and attitude ``|gap| / allowed`` of the
            peak errors (None when a run diverged; the verdict is then by divergence).
        valid: ``validity_ratio <= 1``, or both runs diverged.
    """

    gap_peak_position_m: float | None
    gap_rms_position_m: float | None
    gap_peak_attitude_rad: float | None
    gap_rms_attitude_rad: float | None
    validity_ratio: float | None
    valid: bool

    def as_dict(self) -> dict:
        """Plain JSON-ready values."""
        return asdict(self)


def _gap(a: float | None, b: float | None) -> float | None:
    return None if a is None or b is None else a - b


def lumped_validity(
    truth: RunErrors, lumped: RunErrors, tolerance: LumpedTolerance
) -> LumpedValidity:
    """Whether ``lumped``'s peak errors are within ``tolerance`` of ``truth``'s (see the
    module docstring)."""
    ratios = []
    for a, b, floor in (
        (lumped.peak_position_error_m, truth.peak_position_error_m, tolerance.position_tolerance_m),
        (
            lumped.peak_attitude_error_rad,
            truth.peak_attitude_error_rad,
            tolerance.attitude_tolerance_rad,
        ),
    ):
        if a is None or b is None:
            ratios.append(math.inf)
        else:
            ratios.append(abs(a - b) / max(tolerance.relative_tolerance * b, floor))
    ratio = max(ratios)
    if truth.complete and lumped.complete:
        validity_ratio, valid = finite_or_none(ratio), bool(ratio <= 1.0)
    else:
        validity_ratio, valid = None, not truth.complete and not lumped.complete
    return LumpedValidity(
        gap_peak_position_m=_gap(lumped.peak_position_error_m, truth.peak_position_error_m),
        gap_rms_position_m=_gap(lumped.rms_position_error_m, truth.rms_position_error_m),
        gap_peak_attitude_rad=_gap(lumped.peak_attitude_error_rad, truth.peak_attitude_error_rad),
        gap_rms_attitude_rad=_gap(lumped.rms_attitude_error_rad, truth.rms_attitude_error_rad),
        validity_ratio=validity_ratio,
        valid=valid,
    )


def metric_gaps(
    other: Mapping[str, Mapping],
    reference: Mapping[str, Mapping],
    channels: Iterable[str],
    metrics: Iterable[str],
) -> dict[str, dict[str, float | None]]:
    """Per channel and metric, ``other`` minus ``reference`` (same unit as the metric; None
    where either is None).

    Args:
        other, reference: the ``channels`` part of two runs' ``metrics.json``
            (:func:`aero_pin.metrics.result_metrics`).
        channels: the channels to compare; metrics: the metric names.
    """
    names = tuple(metrics)
    return {ch: {m: _gap(other[ch][m], reference[ch][m]) for m in names} for ch in channels}
