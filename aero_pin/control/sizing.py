"""The shipped controller sized from the robot: the rule of docs/design.md 4.12.

The paper tunes its gains (Table 2) and its nominal model (Table 1) for one vehicle, whose
2-DOF arm is light next to the airframe. The gains are accelerations per error (the laws
divide by the input gain ``1/m`` or ``1/I`` only at the end), so they carry no mass or
inertia; what does not carry over to another robot is how hard its arm pulls on the
attitude channels. Two numbers of the robot's arm at rest (q = 0) measure it:

* its inertia about the airframe CoM, ``I_arm`` per body axis [kg m^2], against the
  airframe's own ``I_af``: the paper's arm is ``share_paper = 0.188`` of Iyy (0.16 kg at 0.3 m
  and 0.5 m below the CoM, Iyy = 0.29 kg m^2), which its model leaves to the observer;
* its pendulum rate ``w_arm^2 = g S / min(Ixx, Iyy)`` with ``S = sum_i m_i |c_i - c_af|``
  [kg m] (link CoMs ``c_i``): the largest gravity moment the arm at rest puts on the
  airframe per unit of the airframe's inertia; ``w_paper^2 = 9.8 x 0.128 / 0.29 = 4.33``.

The rule:

1. Nominal model: ``I = I_af + max(0, I_arm - share_paper I_af)`` per axis. The arm's
   inertia beyond the paper's share enters the model the controller and the observer divide
   by, instead of being left to the observer as an input-gain error.
2. Gains: the attitude channels (phi, theta, psi) run ``lambda`` times faster,
   ``lambda = sqrt(w_arm^2 / w_paper^2)`` when that exceeds 1, else 1
   (:meth:`~aero_pin.control.gains.NFTSMCGains.time_scaled`, the exact time scaling of the
   standard law: ``k2 -> k2 / lambda^a2``, ``k -> lambda^2 k``; SMC: ``c, k_p -> lambda c,
   lambda k_p``, ``eps_sw -> lambda^2 eps_sw``). The accelerations they command, and so the
   arm moment per unit inertia they hold at the paper's errors, grow by ``lambda^2 =
   w_arm^2 / w_paper^2``. The position channels keep Table 2.

Differences within :data:`RATIO_TOLERANCE` of the paper's count as none, so on the paper's
vehicle the model is Table 1's and every gain Table 2's, bit for bit.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from aero_pin.control.base import Controller
from aero_pin.control.gains import NFTSMCGains, SMCGains
from aero_pin.control.vehicle_model import (
    VehicleModel,
    attitude_scales,
    margin_report,
    vehicle_margin,
)
from aero_pin.exceptions import ConfigError, VehicleMarginWarning
from aero_pin.params import NominalVehicle, VehicleParams
from aero_pin.robot.loader import AerialRobot, require_robot

RATIO_TOLERANCE = 1e-9
"""Relative differences from the paper's vehicle below this count as none (rounding in the
robot's model)."""


def _paper_arm(params: VehicleParams) -> tuple[float, float]:
    """``(S, I_arm_yy)`` of the generated vehicle's point masses on the z axis [kg m, kg m^2]."""
    arm = params.arm
    elbow = arm.mount_below_com_m + arm.link1_m
    tip = elbow + arm.link2_m
    return (
        arm.elbow_mass_kg * elbow + arm.tip_mass_kg * tip,
        arm.elbow_mass_kg * elbow**2 + arm.tip_mass_kg * tip**2,
    )


def paper_arm_rate_sq(params: VehicleParams | None = None) -> float:
    """``w_arm^2`` of the generated vehicle (default: the paper's), closed form [rad^2/s^2]."""
    p = params or VehicleParams()
    moment, _ = _paper_arm(p)
    return p.gravity_m_s2 * moment / min(p.inertia_kg_m2[:2])


def paper_arm_inertia_share(params: VehicleParams | None = None) -> np.ndarray:
    """``I_arm / I_af`` of the generated vehicle per body axis (3,) [-], closed form (its
    point masses on the z axis have no yaw inertia)."""
    p = params or VehicleParams()
    _, arm_iyy = _paper_arm(p)
    return np.array([arm_iyy, arm_iyy, 0.0]) / np.array(p.inertia_kg_m2)


def arm_at_rest(robot: AerialRobot) -> tuple[float, np.ndarray]:
    """``(S, I_arm)`` of a loaded robot's arm at q = 0: ``sum_i m_i |c_i - c_af|`` [kg m] and
    its inertia about the airframe CoM, the diagonal in body axes (3,) [kg m^2]."""
    require_robot(robot, "arm_at_rest")
    model = robot.model
    data = model.createData()
    pin.forwardKinematics(model, data, robot.configuration())
    moment, inertia = 0.0, np.zeros((3, 3))
    for j in range(2, model.njoints):  # every joint after the free flyer carries arm links
        link, placement = model.inertias[j], data.oMi[j]
        offset = placement.act(link.lever) - robot.airframe_com_m
        moment += link.mass * float(np.linalg.norm(offset))
        rotation = placement.rotation
        inertia += rotation @ link.inertia @ rotation.T
        inertia += link.mass * (offset @ offset * np.eye(3) - np.outer(offset, offset))
    return moment, np.diag(inertia).copy()


@dataclass(frozen=True)
class GainSizing:
    """The rule's numbers for one robot.

    Attributes:
        arm_rate_sq: the robot's ``w_arm^2`` [rad^2/s^2].
        paper_rate_sq: the paper vehicle's [rad^2/s^2].
        time_scale: lambda >= 1, how much faster the attitude channels run [-].
        nominal: the channel model (mass, sized inertia, gravity).
    """

    arm_rate_sq: float
    paper_rate_sq: float
    time_scale: float
    nominal: NominalVehicle

    def __post_init__(self) -> None:
        for name in ("arm_rate_sq", "paper_rate_sq"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0):
                raise ConfigError(f"GainSizing.{name} = {value!r}; need a finite value >= 0")
        if not (math.isfinite(self.time_scale) and self.time_scale >= 1):
            raise ConfigError(f"GainSizing.time_scale = {self.time_scale!r}; need >= 1")

    @classmethod
    def of(cls, robot: AerialRobot) -> GainSizing:
        """The rule (module docstring) applied to ``robot``."""
        require_robot(robot, "GainSizing.of")
        moment, arm = arm_at_rest(robot)
        own = np.diag(robot.airframe_inertia_kg_m2)
        rate, paper = robot.gravity_m_s2 * moment / float(min(own[:2])), paper_arm_rate_sq()
        ratio = rate / paper
        scale = math.sqrt(ratio) if ratio > 1.0 + RATIO_TOLERANCE else 1.0
        excess = arm - paper_arm_inertia_share() * own
        inertia = np.where(excess > RATIO_TOLERANCE * own, own + excess, own)
        ixx, iyy, izz = (float(i) for i in inertia)
        nominal = NominalVehicle(robot.total_mass_kg, (ixx, iyy, izz), robot.gravity_m_s2)
        return cls(rate, paper, scale, nominal)

    @property
    def channel_scales(self) -> np.ndarray:
        """Per-channel time scale (6,): lambda on phi, theta, psi, 1 on x, y, z."""
        return attitude_scales(self.time_scale)

    def nftsmc(self, base: NFTSMCGains | None = None) -> NFTSMCGains:
        """``base`` (default Table 2) with the attitude channels sped up; ``base`` itself
        when lambda = 1."""
        base = base or NFTSMCGains.paper_table2()
        return base if self.time_scale == 1.0 else base.time_scaled(self.channel_scales)

    def smc(self, base: SMCGains | None = None) -> SMCGains:
        """``base`` (default the documented SMC gains) with the attitude channels sped up."""
        base = base or SMCGains.default()
        return base if self.time_scale == 1.0 else base.time_scaled(self.channel_scales)

    def sized(self, gains: NFTSMCGains | SMCGains) -> NFTSMCGains | SMCGains:
        """``gains`` of either controller family, sped up by the rule."""
        if isinstance(gains, NFTSMCGains):
            return self.nftsmc(gains)
        return self.smc(gains)


def sized_controller(
    name: str, robot: AerialRobot, vehicle: VehicleModel | None = None, dt_s: float = 0.001
) -> Controller:
    """The shipped controller called ``name`` (:func:`aero_pin.control.make_controller`) with
    its default gains sized for ``robot`` by the rule (the defaults themselves on the paper's
    vehicle) and, on a ``vehicle`` whose rotors lag or whose state arrives late, for its
    timing at the control period ``dt_s`` [s] (:func:`vehicle_sized`)."""
    from aero_pin.control import make_controller

    controller = make_controller(name)
    gains = GainSizing.of(robot).sized(controller.gains)
    if vehicle is not None:
        gains = vehicle_sized(gains, vehicle, dt_s)
    return make_controller(name, gains)


def vehicle_sized(
    gains: NFTSMCGains | SMCGains, vehicle: VehicleModel, dt_s: float
) -> NFTSMCGains | SMCGains:
    """``gains`` with the attitude channels slowed by the vehicle rule's ``lambda``
    (:mod:`aero_pin.control.vehicle_model`); ``gains`` itself when they keep the margin.
    Warns (:class:`~aero_pin.exceptions.VehicleMarginWarning`) when even the slowest scaling
    the rule allows does not keep it."""
    margin = None if vehicle.is_ideal else vehicle_margin(gains, vehicle, dt_s, resize=True)
    if margin is None:
        return gains
    if not margin.holds:
        warnings.warn(margin_report(margin, vehicle), VehicleMarginWarning, stacklevel=3)
    if margin.time_scale == 1.0:
        return gains
    return gains.time_scaled(attitude_scales(margin.time_scale))


def check_vehicle_margin(gains: object, vehicle: VehicleModel, dt_s: float) -> None:
    """Warn (:class:`~aero_pin.exceptions.VehicleMarginWarning`, with the numbers) when a
    controller given with its own ``gains`` keeps less margin on ``vehicle`` than the rule
    asks for; nothing for gains the rule does not know."""
    margin = None if vehicle.is_ideal else vehicle_margin(gains, vehicle, dt_s, resize=False)
    if margin is not None and not margin.holds:
        warnings.warn(margin_report(margin, vehicle), VehicleMarginWarning, stacklevel=3)


def sized_gains(robot: AerialRobot) -> NFTSMCGains:
    """The shipped NFTSMC's gains for ``robot`` (Table 2 on the paper's vehicle)."""
    return GainSizing.of(robot).nftsmc()


def sized_nominal_vehicle(robot: AerialRobot) -> NominalVehicle:
    """The channel model for ``robot`` by the rule (Table 1's on the paper's vehicle)."""
    return GainSizing.of(robot).nominal
