"""The check that every part of a run was built for the run's timing.

Each part declares the :class:`~aero_pin.timing.Timing` it was built for: the plant always
(its time tables), the cascade law (its filter's discretisation), a feed-forward (sample k
at ``k dt``), and a user's controller or observer when it has a period of its own; a part
without a period declares None. The closed loop and the compiled loops call
:func:`check_timings` before they start, so a part built for another period is refused
instead of silently running with the wrong one.
"""

from __future__ import annotations

from aero_pin.control.law import ControlLaw
from aero_pin.observers import Observer
from aero_pin.plants import Plant
from aero_pin.timing import Timing


def part_timings(law: ControlLaw, observer: Observer) -> dict[str, Timing | None]:
    """Every part but the plant, described for an error message, with its declared timing."""
    return law.part_timings() | {f"observer {observer.name!r}": observer.timing}


def check_timings(timing: Timing, plant: Plant, law: ControlLaw, observer: Observer) -> None:
    """Refuse a run whose parts were built for another timing than ``timing`` (the run's).

    The plant must have the run's period and cover at least its steps; every other part
    that declares a timing must have the run's period.

    Raises:
        ConfigError: one line naming the part and both periods (or both durations), e.g.
            "the cascade law was built for dt = 0.002 s but the run steps at 0.001 s; ...".
    """
    plant.timing.require_covers(timing, f"plant {plant.name!r}")
    for what, part in part_timings(law, observer).items():
        timing.require_period(part, what)
