"""The margins study's factors: what each one changes in the scenario or the robot.

A factor is a number the vehicle departs from the nominal by; at 0 it is the nominal vehicle
(no table: the ``vehicle`` plant is then the multibody plant bit for bit). Each value is
flown as one or more *cases* (a scenario, the robot flown, and the time the survival is
judged from):

* ``motor_time_constant_s`` [s]: ``[rotor_dynamics]`` with the same time constant up and down
  (:class:`~aero_pin.vehicle.rotor_dynamics.RotorDynamics`, its other keys at their defaults);
  judged from the start of the run.
* ``sensing_delay_s`` [s]: ``[sensing] delay_s``, a whole number of control periods (the
  bisection runs on the period grid); judged from the start.
* ``gust_m_s`` [m/s]: a 1 - cos gust of that peak speed (``[wind] gust_amplitude_m_s``) along
  world x, from :data:`GUST_START_S` for :data:`GUST_LENGTH_S`, on a body with the drag
  :data:`GUST_DRAG_N_S2_M2` (``[aero]``: without drag the wind pushes nothing); judged from
  the start.
* ``payload_mass_kg`` [kg]: a point mass added at the arm's tip
  (:func:`aero_pin.robot.payload.with_tip_payload`: any robot whose arm tip is known, from
  its sidecar's ``arm_tip_link`` or its URDF's link tree), carried while the arm swings; the
  cascade's nominal model is the loaded robot's (every rotorcraft plant derives it from the
  robot it flies) and the gains are sized for it as ``run_spec`` sizes them: the margin is
  how heavy a known payload the vehicle and the controller carry through the swing; judged
  from the start.
* ``rotor_loss`` [0..1]: a step loss of that fraction of one rotor's effectiveness at
  :data:`FAULT_ONSET_S` (``[fault]`` on the rotors, as the fault envelope's points), one case
  per rotor: the value is survived when the loss of every rotor is (the worst single rotor);
  judged from the onset, as the fault envelope.

A controller flying the lag and the delay is sized for them as ``run_spec`` sizes it on the
``vehicle`` plant (a flight controller is configured with its vehicle's actuator and sensor
timing, docs/design.md); the gust and the rotor loss are unknown to it.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from dataclasses import dataclass

from aero_pin.disturbances import FaultReading, FaultTarget, StepEffectiveness
from aero_pin.exceptions import ConfigError, UnknownNameError
from aero_pin.robot.loader import AerialRobot
from aero_pin.robot.payload import payload_unavailable, with_tip_payload
from aero_pin.scenarios import Scenario
from aero_pin.vehicle.air import Aero, Wind
from aero_pin.vehicle.rotor_dynamics import RotorDynamics
from aero_pin.vehicle.sensing import Sensing

FAULT_ONSET_S = 1.0
"""When the rotor loss starts [s] (in hover, before the arm moves; the fault envelope's)."""
GUST_START_S = 1.0
"""When the gust starts [s]."""
GUST_LENGTH_S = 1.0
"""How long the gust lasts [s] (its peak at half of it)."""
GUST_DIRECTION = (1.0, 0.0, 0.0)
"""The gust's direction, world frame."""
GUST_DRAG_N_S2_M2 = (0.2, 0.2, 0.4)
"""The body's drag coefficients under the gust, per body axis [N s^2 / m^2] (chosen: about
``0.5 rho C_d A`` of a half-metre multirotor, ``0.5 x 1.2 x 1 x 0.33``, twice that seen from
above; the real-vehicle tutorial's values)."""


@dataclass(frozen=True)
class Case:
    """One run of a factor's value (before the controller and the seed).

    Attributes:
        scenario: the scenario flown.
        robot: the robot flown, or None for the study's robot.
        judged_from_s: the survival is judged from this time on [s].
        rotor: the faulty rotor (1-based), or None.
    """

    scenario: Scenario
    robot: AerialRobot | None
    judged_from_s: float
    rotor: int | None = None


Apply = Callable[[Scenario, AerialRobot, float], list[Case]]


@dataclass(frozen=True)
class Factor:
    """A factor of the margins study (module docstring).

    Attributes:
        name: its name, with its unit.
        unit: the unit of its values.
        low, high: the range bisected (low: the nominal vehicle, 0).
        on_period_grid: whether it takes whole control periods only.
        meaning: one line on how it is applied (the report and the JSON quote it).
        apply: ``(scenario, robot, value) -> cases``.
    """

    name: str
    unit: str
    low: float
    high: float
    on_period_grid: bool
    meaning: str
    apply: Apply

    def grid(self, scenario: Scenario) -> float | None:
        """The bisection's grid step in the factor's unit (the control period), or None."""
        return scenario.timing.dt_s if self.on_period_grid else None

    def available(self, robot: AerialRobot) -> str | None:
        """None when the factor can be applied to ``robot``, else why not (one line)."""
        if self.name == "payload_mass_kg":
            return payload_unavailable(robot)
        return None

    def describe(self) -> dict:
        """The factor as JSON: name, unit, range, grid and meaning."""
        return {
            "unit": self.unit,
            "range": [self.low, self.high],
            "on_period_grid": self.on_period_grid,
            "meaning": self.meaning,
        }


def _lag(scenario: Scenario, robot: AerialRobot, value: float) -> list[Case]:
    lag = RotorDynamics(value, value) if value > 0 else None
    return [Case(dataclasses.replace(scenario, rotor_dynamics=lag), None, 0.0)]


def _delay(scenario: Scenario, robot: AerialRobot, value: float) -> list[Case]:
    sensing = Sensing(delay_s=value) if value > 0 else None
    return [Case(dataclasses.replace(scenario, sensing=sensing), None, 0.0)]


def _gust(scenario: Scenario, robot: AerialRobot, value: float) -> list[Case]:
    if value <= 0:
        return [Case(scenario, None, 0.0)]
    wind = Wind(
        gust_amplitude_m_s=value,
        gust_direction=GUST_DIRECTION,
        gust_start_s=GUST_START_S,
        gust_length_s=GUST_LENGTH_S,
    )
    flown = dataclasses.replace(scenario, wind=wind, aero=Aero(GUST_DRAG_N_S2_M2))
    return [Case(flown, None, 0.0)]


def _payload(scenario: Scenario, robot: AerialRobot, value: float) -> list[Case]:
    if value <= 0:
        return [Case(scenario, None, 0.0)]
    return [Case(scenario, with_tip_payload(robot, value), 0.0)]


def _rotor_loss(scenario: Scenario, robot: AerialRobot, value: float) -> list[Case]:
    if value <= 0:
        return [Case(scenario, None, 0.0)]
    n = robot.n_rotors
    cases = []
    for k in range(1, n + 1):
        rho = tuple(1.0 - value if j == k else 1.0 for j in range(1, n + 1))
        fault = StepEffectiveness(t_step_s=FAULT_ONSET_S, rho_after=rho, rho_before=1.0)
        flown = dataclasses.replace(
            scenario,
            fault_schedule=fault,
            fault_reading=FaultReading.MULTIPLICATIVE,
            fault_acts_on=FaultTarget.ROTORS,
        )
        cases.append(Case(flown, None, FAULT_ONSET_S, k))
    return cases


FACTORS: dict[str, Factor] = {
    f.name: f
    for f in (
        Factor(
            "motor_time_constant_s",
            "s",
            0.0,
            0.5,
            False,
            "[rotor_dynamics] time constant, the same up and down",
            _lag,
        ),
        Factor(
            "sensing_delay_s",
            "s",
            0.0,
            0.256,
            True,
            "[sensing] delay_s, whole control periods",
            _delay,
        ),
        Factor(
            "gust_m_s",
            "m/s",
            0.0,
            20.0,
            False,
            f"a 1 - cos gust's peak speed along world x ([wind]), from {GUST_START_S:g} s for "
            f"{GUST_LENGTH_S:g} s, body drag {list(GUST_DRAG_N_S2_M2)} N s^2/m^2 ([aero])",
            _gust,
        ),
        Factor(
            "payload_mass_kg",
            "kg",
            0.0,
            6.0,
            False,
            "a point mass added at the arm's tip, carried through the arm's swing",
            _payload,
        ),
        Factor(
            "rotor_loss",
            "fraction",
            0.0,
            1.0,
            False,
            f"a step loss of one rotor's effectiveness at {FAULT_ONSET_S:g} s, every rotor in "
            "turn: survived when every rotor's loss is (the worst single rotor)",
            _rotor_loss,
        ),
    )
}
"""The factors by name, in the report's order."""


def factor(name: str) -> Factor:
    """The factor called ``name``.

    Raises:
        UnknownNameError: naming the factor and the known ones.
    """
    if name not in FACTORS:
        raise UnknownNameError(f"unknown factor {name!r}; known: {', '.join(FACTORS)}")
    return FACTORS[name]


def require_factor_value(f: Factor, value: float) -> None:
    """Refuse a value outside the factor's range.

    Raises:
        ConfigError: naming the value and the range.
    """
    if not f.low <= value <= f.high:
        raise ConfigError(f"{f.name} = {value!r}: outside its range [{f.low:g}, {f.high:g}]")
