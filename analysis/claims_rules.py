"""How a claim of the paper is judged: tolerances, verdicts and the :class:`Claim` record.

Every verdict is computed: :func:`judge` applied to the claim's :class:`Tolerance`, its
claimed value and its measured value(s), all stored in the :class:`Claim` (and in
``claims.json``), so a change in the model that moves a figure across its tolerance flips
the verdict. The rules:

* ``within``: reproduced when ``|measured - claimed| <= relative |claimed| + absolute``.
  "About X" claims use ``relative = TOLERANCE`` (25 %); a closed-form formula, which claims
  an exact value, ``FORMULA_TOLERANCE`` (5 %); "close to zero" ``absolute = CLOSE_TO_ZERO``.
  A figure that never happened (None) is not reproduced.
* ``outside``: the opposite (a claimed effect: the figure differs from ``claimed`` by more
  than the tolerance).
* ``not-worse``: a comparison, measured as ``[proposed, baseline]`` pairs (per channel,
  per experiment): reproduced when ``proposed (1 + relative) <= baseline`` on every pair,
  values at or below ``absolute`` (the metric's resolution) counting as 0, a baseline
  figure that never happened (None) counting as infinitely bad and a proposed one as a
  failure.
* ``all``: every part (each with its own rule) must hold: not reproduced if any part is
  not, depends if any part depends, else reproduced.
* ``sweep``: the figure is decided by a parameter the paper never gives (the differentiator
  gain, the comparison observer, the SMC gains, the reading of a phrase); the inner rule is
  applied at every setting tried, and the verdict is that one verdict when they agree and
  **depends on an unstated choice** when they differ, i.e. when the sweep's figures
  straddle the claim's tolerance band.

The claims themselves are built by :mod:`~aero_pin.analysis.claims_observer` (Section 5.1)
and :mod:`~aero_pin.analysis.claims_tracking` (Section 5.2).
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from aero_pin.metrics.estimation import TRACKING_BAND

TOLERANCE = 0.25
"""Relative tolerance for "about X" claims."""

FORMULA_TOLERANCE = 0.05
"""Relative tolerance for a closed-form formula: it claims an exact value; 5 % covers what
separates an exact integration from the 1 kHz sampled-data run (about 2 % for the reaching
time)."""

CLOSE_TO_ZERO = 0.1 * TRACKING_BAND
"""An observation error "close to zero": within a tenth of the band the estimation metrics
count as tracking [m/s^2 | rad/s^2]."""

COMPARISON_MARGIN = 0.25
""""Large(r) errors", "a delay": the comparison observer must be worse by more than the
"about" tolerance, so that two figures within 25 % of each other count as the same size."""

REPRODUCED, NOT_REPRODUCED, DEPENDS = (
    "reproduced",
    "not reproduced",
    "depends on an unstated choice",
)
WITHIN, OUTSIDE, NOT_WORSE, ALL, SWEEP = ("within", "outside", "not-worse", "all", "sweep")
RULES = (WITHIN, OUTSIDE, NOT_WORSE, ALL, SWEEP)


@dataclass(frozen=True)
class Tolerance:
    """How a claim is judged (see the module docstring for the rules).

    Attributes:
        rule: one of :data:`RULES`.
        relative: ``within``/``outside``: fraction of |claimed|; ``not-worse``: the margin by
            which the baseline must be worse.
        absolute: ``within``/``outside``: an absolute allowance; ``not-worse``: the metric's
            resolution (values at or below it count as 0).
        parts: ``all``: ``(name, tolerance)`` of each part.
        inner: ``sweep``: the rule applied at each setting.
        over: ``sweep``: the unstated choice that is swept.
    """

    rule: str
    relative: float = 0.0
    absolute: float = 0.0
    parts: tuple[tuple[str, Tolerance], ...] = ()
    inner: Tolerance | None = None
    over: str = ""

    def __post_init__(self) -> None:
        if self.rule not in RULES:
            raise ValueError(f"unknown rule {self.rule!r}; valid rules: {', '.join(RULES)}")
        if (self.rule == ALL) != bool(self.parts):
            raise ValueError("the 'all' rule, and only it, needs parts")
        if (self.rule == SWEEP) != (self.inner is not None):
            raise ValueError("the 'sweep' rule, and only it, needs an inner rule")

    def as_dict(self) -> dict:
        """Plain JSON-ready values (see :meth:`from_dict`)."""
        out: dict[str, Any] = {"rule": self.rule}
        if self.rule in (WITHIN, OUTSIDE, NOT_WORSE):
            out |= {"relative": self.relative, "absolute": self.absolute}
        if self.parts:
            out["parts"] = {name: t.as_dict() for name, t in self.parts}
        if self.inner is not None:
            out |= {"over": self.over, "inner": self.inner.as_dict()}
        return out

    @classmethod
    def from_dict(cls, d: Mapping) -> Tolerance:
        """The tolerance :meth:`as_dict` wrote."""
        return cls(
            rule=d["rule"],
            relative=d.get("relative", 0.0),
            absolute=d.get("absolute", 0.0),
            parts=tuple((n, cls.from_dict(t)) for n, t in d.get("parts", {}).items()),
            inner=cls.from_dict(d["inner"]) if "inner" in d else None,
            over=d.get("over", ""),
        )

    def describe(self) -> str:
        """The rule in words, for claims.md."""
        if self.rule in (WITHIN, OUTSIDE):
            bits = [f"{percent_text(self.relative)} of the claim"] if self.relative else []
            bits += [f"{self.absolute:g}"] if self.absolute else []
            band = " + ".join(bits) or "0"
            return f"{'within' if self.rule == WITHIN else 'differs by more than'} {band}"
        if self.rule == NOT_WORSE:
            if self.relative:
                text = f"baseline >= {1 + self.relative:g} x proposed"
            else:
                text = "proposed <= baseline"
            text += ", every pair"
            return text + (f" (<= {self.absolute:g} counts as 0)" if self.absolute else "")
        if self.rule == ALL:
            return "all of: " + "; ".join(f"{name}: {t.describe()}" for name, t in self.parts)
        return f"at each setting of {self.over}: {self.inner.describe()}; 'depends' if they differ"


def about(relative: float = TOLERANCE, absolute: float = 0.0) -> Tolerance:
    """``within`` the relative (default 25 %) and absolute tolerance."""
    return Tolerance(WITHIN, relative, absolute)


def not_worse(resolution: float = 0.0, margin: float = 0.0) -> Tolerance:
    """``not-worse`` on every ``[proposed, baseline]`` pair."""
    return Tolerance(NOT_WORSE, margin, resolution)


def all_of(parts: Mapping[str, Tolerance]) -> Tolerance:
    """``all`` the named parts."""
    return Tolerance(ALL, parts=tuple(parts.items()))


def over(choice: str, inner: Tolerance) -> Tolerance:
    """``sweep`` ``inner`` over the settings of an unstated ``choice``."""
    return Tolerance(SWEEP, inner=inner, over=choice)


def _pairs(measured) -> Iterable[tuple]:
    if isinstance(measured, Mapping):
        for value in measured.values():
            yield from _pairs(value)
    else:
        ours, theirs = measured
        yield ours, theirs


def judge(tolerance: Tolerance, claimed, measured) -> str:
    """The verdict of ``measured`` against ``claimed`` under ``tolerance`` (pure).

    Shapes by rule: ``within``/``outside``: numbers (measured may be None); ``not-worse``:
    measured a (nested) mapping of ``[proposed, baseline]`` pairs, claimed unused; ``all``:
    claimed and measured mappings by part name; ``sweep``: measured a mapping by setting of
    what the inner rule takes, claimed what the inner rule takes.
    """
    t = tolerance
    if t.rule in (WITHIN, OUTSIDE):
        if measured is None or not math.isfinite(measured):
            return NOT_REPRODUCED
        inside = abs(measured - claimed) <= t.relative * abs(claimed) + t.absolute
        return REPRODUCED if inside == (t.rule == WITHIN) else NOT_REPRODUCED
    if t.rule == NOT_WORSE:

        def level(x):
            return 0.0 if x <= t.absolute else x

        holds = all(
            ours is not None and (theirs is None or level(ours) * (1 + t.relative) <= level(theirs))
            for ours, theirs in _pairs(measured)
        )
        return REPRODUCED if holds else NOT_REPRODUCED
    if t.rule == ALL:
        verdicts = {
            judge(part, None if claimed is None else claimed[name], measured[name])
            for name, part in t.parts
        }
        if NOT_REPRODUCED in verdicts:
            return NOT_REPRODUCED
        return DEPENDS if DEPENDS in verdicts else REPRODUCED
    verdicts = {judge(t.inner, claimed, m) for m in measured.values()}
    if not verdicts:
        raise ValueError(f"a sweep over {t.over} needs at least one setting")
    return verdicts.pop() if len(verdicts) == 1 else DEPENDS


def _plain(x):
    if isinstance(x, Mapping):
        return {str(k): _plain(v) for k, v in x.items()}
    if isinstance(x, list | tuple):
        return [_plain(v) for v in x]
    if isinstance(x, np.generic):
        return x.item()
    return x


@dataclass(frozen=True)
class Claim:
    """One audited claim; its verdict is computed from the numbers it carries.

    Attributes:
        id: short identifier (``obs-tracking-time``).
        section: where the paper says it.
        quote: the claim, as the paper states it.
        claimed: the paper's figure, for humans ("" for comparisons).
        measured: the toolkit's figure, with its unit, for humans.
        why: what was measured, how, and what the verdict rests on.
        claimed_value: the paper's figure(s) as numbers (None for comparisons).
        measured_value: the measured figure(s) as numbers, shaped for the rule.
        tolerance: how they are compared.
        verdict: ``judge(tolerance, claimed_value, measured_value)`` (not an argument).
    """

    id: str
    section: str
    quote: str
    claimed: str
    measured: str
    why: str
    claimed_value: Any
    measured_value: Any
    tolerance: Tolerance
    verdict: str = field(init=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "claimed_value", _plain(self.claimed_value))
        object.__setattr__(self, "measured_value", _plain(self.measured_value))
        verdict = judge(self.tolerance, self.claimed_value, self.measured_value)
        object.__setattr__(self, "verdict", verdict)

    @property
    def rule(self) -> str:
        """The tolerance's rule name."""
        return self.tolerance.rule

    def as_dict(self) -> dict:
        """Plain JSON-ready values."""
        return {
            "id": self.id,
            "section": self.section,
            "quote": self.quote,
            "claimed": self.claimed,
            "measured": self.measured,
            "verdict": self.verdict,
            "why": self.why,
            "rule": self.rule,
            "tolerance": self.tolerance.as_dict(),
            "tolerance_text": self.tolerance.describe(),
            "claimed_value": self.claimed_value,
            "measured_value": self.measured_value,
        }


def percent_text(fraction: float) -> str:
    """A fraction as a percentage, 3 significant figures (``0.25`` -> ``"25 %"``)."""
    return f"{fraction * 100:.3g} %"


def settings_text(tolerance: Tolerance, claimed, by_setting: dict) -> str:
    """``setting: verdict`` per swept setting."""
    return ", ".join(
        f"{name} {'holds' if judge(tolerance, claimed, m) == REPRODUCED else 'fails'}"
        for name, m in by_setting.items()
    )
