"""Typed, validated physical parameters of the default aerial manipulator.

Defaults are the paper's Table 1 plus the choices it leaves open (see the README's
"Model conventions"). Every field is SI: masses [kg], lengths [m], inertias [kg m^2],
thrusts [N], gravity [m/s^2].
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from aero_pin.exceptions import ConfigError

GRAVITY_M_S2 = 9.8
"""The paper's gravitational acceleration [m/s^2] (Pinocchio's default is 9.81)."""

CHANNELS = ("x", "y", "z", "phi", "theta", "psi")
"""Order of the paper's six channels: positions [m] then roll, pitch, yaw [rad]."""


def _require_positive(owner: str, **values: float) -> None:
    for name, value in values.items():
        if not (isinstance(value, int | float) and math.isfinite(value) and value > 0):
            raise ConfigError(f"{owner}.{name} = {value!r} is not allowed: it must be > 0")


@dataclass(frozen=True)
class ArmParams:
    """Planar 2-DOF arm: massless links, point masses at the elbow and the tip.

    Attributes:
        mount_below_com_m: shoulder joint distance below the airframe CoM [m].
        link1_m: shoulder-to-elbow length L1 [m].
        link2_m: elbow-to-tip length L2 [m].
        elbow_mass_kg: point mass at the elbow [kg].
        tip_mass_kg: point mass at the tip [kg].
    """

    mount_below_com_m: float = 0.10
    link1_m: float = 0.20
    link2_m: float = 0.20
    elbow_mass_kg: float = 0.16
    tip_mass_kg: float = 0.16

    def __post_init__(self) -> None:
        _require_positive(
            "ArmParams",
            link1_m=self.link1_m,
            link2_m=self.link2_m,
            elbow_mass_kg=self.elbow_mass_kg,
            tip_mass_kg=self.tip_mass_kg,
        )
        if not (math.isfinite(self.mount_below_com_m) and self.mount_below_com_m >= 0):
            raise ConfigError(
                f"ArmParams.mount_below_com_m = {self.mount_below_com_m!r} is not allowed: "
                "it must be >= 0"
            )

    @property
    def mass_kg(self) -> float:
        """Total arm mass m1 [kg]."""
        return self.elbow_mass_kg + self.tip_mass_kg

    def scaled(self, mass_factor: float) -> ArmParams:
        """The same geometry with both point masses multiplied by ``mass_factor``."""
        _require_positive("ArmParams.scaled", mass_factor=mass_factor)
        return ArmParams(
            self.mount_below_com_m,
            self.link1_m,
            self.link2_m,
            self.elbow_mass_kg * mass_factor,
            self.tip_mass_kg * mass_factor,
        )


@dataclass(frozen=True)
class VehicleParams:
    """Multirotor airframe (Table 1) and its rotors (a hexarotor by default).

    The ``rotor_count`` rotors sit on ``rotor_count / 2`` arms when ``coaxial`` (a pair per
    arm, one above the other) or one per arm otherwise. Arm j sits at azimuth
    ``first_azimuth_rad + 360 deg j / arms``, radius ``rotor_radius_m``, in the body x-y
    plane; every thrust is along body +z and the reaction torque is Q_k = s_k k_m T_k. The
    default is the paper's hexarotor: rotor k at 180 deg + 60 deg (k - 1), s = (+1, -1, +1,
    -1, +1, -1) (docs/design.md 2.1).

    Attributes:
        airframe_mass_kg: m, the airframe without the arm [kg].
        inertia_kg_m2: (Ixx, Iyy, Izz) of the airframe about its CoM [kg m^2].
        rotor_radius_m: l, distance from each rotor to the CoM [m].
        yaw_moment_coeff_m: k_m, rotor reaction torque per unit thrust [N m / N] = [m].
        thrust_min_n, thrust_max_n: per-rotor thrust limits [N].
        gravity_m_s2: g [m/s^2].
        arm: the arm's parameters.
        rotor_count: number of rotors (>= 4; even when ``coaxial``).
        spins: s_k per rotor (+1 / -1), or None for the default pattern: alternating
            (+1, -1, ...) round the arms; coaxial, +1 / -1 alternating round the top rotors
            with each bottom rotor spinning against the one above it.
        first_azimuth_rad: azimuth of arm 1 [rad] (pi: on the body's -x axis).
        coaxial: two rotors per arm, ``coaxial_spacing_m`` apart along z.
        coaxial_spacing_m: vertical distance between a coaxial pair [m] (the top rotor at
            +spacing / 2, the bottom at -spacing / 2).
    """

    airframe_mass_kg: float = 3.85
    inertia_kg_m2: tuple[float, float, float] = (0.29, 0.29, 0.15)
    rotor_radius_m: float = 0.36
    yaw_moment_coeff_m: float = 0.016
    thrust_min_n: float = 0.0
    thrust_max_n: float = 15.0
    gravity_m_s2: float = GRAVITY_M_S2
    arm: ArmParams = field(default_factory=ArmParams)
    rotor_count: int = 6
    spins: tuple[int, ...] | None = None
    first_azimuth_rad: float = math.pi
    coaxial: bool = False
    coaxial_spacing_m: float = 0.1

    def __post_init__(self) -> None:
        self._check_rotors()
        _require_positive(
            "VehicleParams",
            airframe_mass_kg=self.airframe_mass_kg,
            rotor_radius_m=self.rotor_radius_m,
            yaw_moment_coeff_m=self.yaw_moment_coeff_m,
            thrust_max_n=self.thrust_max_n,
            gravity_m_s2=self.gravity_m_s2,
        )
        if len(self.inertia_kg_m2) != 3:
            raise ConfigError(
                f"VehicleParams.inertia_kg_m2 = {self.inertia_kg_m2!r} is not allowed: "
                "it must be (Ixx, Iyy, Izz)"
            )
        ixx, iyy, izz = self.inertia_kg_m2
        _require_positive("VehicleParams", Ixx=ixx, Iyy=iyy, Izz=izz)
        if not (ixx + iyy >= izz and iyy + izz >= ixx and izz + ixx >= iyy):
            raise ConfigError(
                f"VehicleParams.inertia_kg_m2 = {self.inertia_kg_m2!r} breaks the triangle "
                "inequality of principal inertias (Ixx + Iyy >= Izz, and cyclic)"
            )
        if not (0 <= self.thrust_min_n < self.thrust_max_n):
            raise ConfigError(
                f"VehicleParams thrust limits ({self.thrust_min_n!r}, {self.thrust_max_n!r}) "
                "are not allowed: need 0 <= thrust_min_n < thrust_max_n"
            )

    @property
    def total_mass_kg(self) -> float:
        """m_T = m + m1 [kg]."""
        return self.airframe_mass_kg + self.arm.mass_kg

    def _check_rotors(self) -> None:
        count = self.rotor_count
        if isinstance(count, bool) or not isinstance(count, int) or count < 4:
            raise ConfigError(
                f"VehicleParams.rotor_count = {count!r} is not allowed: a multirotor with full "
                "thrust and attitude control needs an integer >= 4"
            )
        if self.coaxial and count % 2:
            raise ConfigError(
                f"VehicleParams.rotor_count = {count} with coaxial = true is not allowed: "
                "coaxial rotors come in pairs (give an even count)"
            )
        if self.spins is not None and (
            len(self.spins) != count or any(s not in (1, -1) for s in self.spins)
        ):
            raise ConfigError(
                f"VehicleParams.spins = {self.spins!r} is not allowed: give {count} entries, "
                "each +1 or -1"
            )
        if not math.isfinite(self.first_azimuth_rad):
            raise ConfigError(
                f"VehicleParams.first_azimuth_rad = {self.first_azimuth_rad!r} must be finite"
            )
        _require_positive("VehicleParams", coaxial_spacing_m=self.coaxial_spacing_m)

    @property
    def arm_count(self) -> int:
        """Number of airframe arms carrying rotors (half the rotors when coaxial)."""
        return self.rotor_count // 2 if self.coaxial else self.rotor_count

    @property
    def spin_directions(self) -> tuple[int, ...]:
        """s_k for rotors 1..n (+1: reaction torque along +z per unit thrust)."""
        if self.spins is not None:
            return tuple(self.spins)
        top = tuple(1 if j % 2 == 0 else -1 for j in range(self.arm_count))
        return top + tuple(-s for s in top) if self.coaxial else top

    @property
    def rotor_azimuths_rad(self) -> tuple[float, ...]:
        """Azimuth of rotor k in the body x-y plane [rad], k = 1..n (coaxial: the top
        rotors of arms 1..n/2, then the bottom rotors in the same order)."""
        arms = self.arm_count
        top = tuple(self.first_azimuth_rad + 2.0 * math.pi * j / arms for j in range(arms))
        return top + top if self.coaxial else top

    @property
    def rotor_heights_m(self) -> tuple[float, ...]:
        """Height of rotor k above the airframe CoM [m] (0 unless coaxial)."""
        if not self.coaxial:
            return (0.0,) * self.rotor_count
        half = 0.5 * self.coaxial_spacing_m
        return (half,) * self.arm_count + (-half,) * self.arm_count


@dataclass(frozen=True)
class NominalVehicle:
    """What the paper's channel model knows of a vehicle: total mass, inertia, gravity.

    The nominal model ``xdd = f(x2) + g u`` of every controller, observer and lumped plant is
    built from one of these (or from :class:`VehicleParams`, which has the same three
    attributes). For a loaded robot, :meth:`aero_pin.robot.AerialRobot.nominal_vehicle` gives
    the whole robot's mass and the airframe's principal-axis inertia about its CoM, which is
    what the paper's Table 1 gives for its vehicle (docs/design.md 2.1).

    Attributes:
        total_mass_kg: m_T, airframe plus arm [kg], > 0.
        inertia_kg_m2: (Ixx, Iyy, Izz) of the airframe about its CoM [kg m^2], each > 0.
        gravity_m_s2: |g| [m/s^2], > 0.
    """

    total_mass_kg: float
    inertia_kg_m2: tuple[float, float, float]
    gravity_m_s2: float = GRAVITY_M_S2

    def __post_init__(self) -> None:
        inertia = tuple(float(i) for i in self.inertia_kg_m2)
        if len(inertia) != 3:
            raise ConfigError(
                f"NominalVehicle.inertia_kg_m2 = {self.inertia_kg_m2!r} is not allowed: it "
                "must be (Ixx, Iyy, Izz)"
            )
        object.__setattr__(self, "inertia_kg_m2", inertia)
        _require_positive(
            "NominalVehicle",
            total_mass_kg=self.total_mass_kg,
            Ixx=inertia[0],
            Iyy=inertia[1],
            Izz=inertia[2],
            gravity_m_s2=self.gravity_m_s2,
        )
