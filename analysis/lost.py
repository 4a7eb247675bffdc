"""A run that was lost (it diverged or was cut short), named as lost wherever it appears.

A result that stopped early keeps its samples up to the stop, so the metrics of its short
life are finite numbers that read like a performance (a "final error" of metres, a peak
"never" reached because the run ended before the onset). The report writers ask this module
instead: :func:`is_lost` says whether a run's metrics are those of a lost run, and
:func:`lost_cell` / :func:`lost_text` say it, with the time and the reason, in a table cell
or a sentence. Metrics are the JSON-ready dicts of :func:`aero_pin.metrics.result_metrics`
(``complete``, ``status``) with ``stopped_at_s``, the time of the last sample [s], when the
study recorded it (:func:`stop_time`).
"""

from __future__ import annotations

import math
import re
from collections.abc import Mapping

_TIME = re.compile(r"\bt = ([-+0-9.eE]+) s")
_PREFIXES = ("diverged: ", "simulation diverged: ")


def stop_time(result) -> float:
    """The time of the last logged sample of ``result`` (a SimResult) [s]."""
    return float(result.t_s[-1])


def is_lost(metrics: Mapping) -> bool:
    """True when the run behind ``metrics`` did not complete (diverged, or stopped early)."""
    return metrics.get("complete", True) is False


def lost_at_s(metrics: Mapping) -> float | None:
    """When a lost run stopped [s]: ``stopped_at_s`` if recorded, else the time its status
    names (``"... by t = 3.6 s ..."``), else None."""
    recorded = metrics.get("stopped_at_s")
    if recorded is not None and math.isfinite(recorded):
        return float(recorded)
    found = _TIME.search(str(metrics.get("status", "")))
    return float(found.group(1)) if found else None


def lost_reason(metrics: Mapping) -> str:
    """Why a lost run stopped, in a few words (its status without the time and the limit):
    ``"the vehicle tilted 94 deg from upright"``."""
    status = str(metrics.get("status", "")).strip()
    for prefix in _PREFIXES * 2:  # a sweep point's reason wraps the exception's message
        if status.startswith(prefix):
            status = status[len(prefix) :]
    status = re.split(r"\s+(?:by|from) t = ", status, maxsplit=1)[0]
    status = status.split("; kept ")[0].strip().rstrip(".")
    return status or "it stopped before the end of the run (no reason recorded)"


def lost_cell(metrics: Mapping) -> str:
    """A table cell that stands in for a lost run's metric: ``"lost at 3.6 s"``."""
    at = lost_at_s(metrics)
    return "**lost**" if at is None else f"**lost at {at:.3g} s**"


def lost_text(metrics: Mapping) -> str:
    """A lost run in words: ``"lost at 3.6 s (the vehicle tilted 94 deg from upright)"``."""
    at = lost_at_s(metrics)
    when = "lost" if at is None else f"lost at {at:.3g} s"
    return f"{when} ({lost_reason(metrics)})"


def outcome_cell(metrics: Mapping) -> str:
    """The outcome column of a table: ``"complete"``, or the lost run with its reason."""
    return f"**{lost_text(metrics)}**" if is_lost(metrics) else "complete"


PLACEHOLDERS = (
    re.compile(r"\bis - \("),
    re.compile(r"(?<![\w.])\(\s*\)"),
    re.compile(r"\b(?:None|nan|NaN|inf)\b"),
    re.compile(r"\{[a-z_]+\}"),
    re.compile(r"\bwith \d+ of the rotors gone"),
    re.compile(r"(?<![|!-])\s-\s\((?:rotor|on)\b"),
    re.compile(r" [,;]|,,|:\s*[;.]|;\s*\."),
)
"""Patterns of text generated with a value missing: a dash standing for a number in prose,
an empty parenthesis, a None / nan printed, an unfilled ``{name}``, a count where a rotor
list belongs, punctuation around nothing."""


def holes(text: str) -> list[str]:
    """Every place in ``text`` (Markdown) where generated prose has a value missing: the
    matched snippet with 30 characters either side (empty: none)."""
    found = []
    for line in text.splitlines():
        for pattern in PLACEHOLDERS:
            for match in pattern.finditer(line):
                found.append(line[max(0, match.start() - 30) : match.end() + 30])
    return found
