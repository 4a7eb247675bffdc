"""The rotorcraft log schema: the signals a rotorcraft run logs beside the channels, declared
once.

The rotorcraft plants' ``log_extra`` and the cascade's log these names
(``SimResult.extra[name]``, each (samples, N, width)); the compiled loop sizes and lays out
its log from :func:`columns`; the run's memory check counts :func:`extra_floats`; the viewer
reads the names it draws from here. A width is a number, or one per arm joint
(:data:`PER_ARM_JOINT`) or per rotor (:data:`PER_ROTOR`).
"""

from __future__ import annotations

from dataclasses import dataclass

PER_ARM_JOINT = -1
"""A width of one entry per arm joint."""
PER_ROTOR = -2
"""A width of one entry per rotor."""


@dataclass(frozen=True)
class Signal:
    """One logged signal.

    Attributes:
        name: its key in ``SimResult.extra``.
        width: entries per sample and member, or :data:`PER_ARM_JOINT` / :data:`PER_ROTOR`.
        unit: the unit of its entries.
        meaning: what it is, in words.
    """

    name: str
    width: int
    unit: str
    meaning: str

    def size(self, n_arm: int, n_rotors: int) -> int:
        """Entries per sample and member for a robot with ``n_arm`` joints, ``n_rotors`` rotors."""
        if self.width == PER_ARM_JOINT:
            return n_arm
        if self.width == PER_ROTOR:
            return n_rotors
        return self.width


ROTORCRAFT_SIGNALS = (
    Signal("base_position_m", 3, "m", "the base-link origin in the world"),
    Signal("base_quaternion_xyzw", 4, "1", "the airframe's attitude, body to world"),
    Signal("q_arm_rad", PER_ARM_JOINT, "rad", "the arm joint angles"),
    Signal("q_arm_ref_rad", PER_ARM_JOINT, "rad", "the arm's scripted reference angles"),
    Signal(
        "arm_torque_n_m",
        PER_ARM_JOINT,
        "N m",
        "the arm servo's joint torques at the sample (zero on a rigid body)",
    ),
    Signal("rotor_thrust_n", PER_ROTOR, "N", "each rotor's applied thrust at the sample"),
    Signal(
        "rotor_thrust_cmd_n",
        PER_ROTOR,
        "N",
        "each rotor's commanded thrust, held over the next period",
    ),
    Signal("rotor_effectiveness", PER_ROTOR, "1", "each rotor's effectiveness rho (1: healthy)"),
    Signal(
        "arm_wrench_body",
        6,
        "N, N m",
        "the arm's reaction on the airframe, body frame, about the airframe CoM",
    ),
    Signal(
        "measured_channels",
        12,
        "m, rad, m/s, rad/s",
        "the channels the controller and observer saw: positions, then rates (the truth "
        "without sensing)",
    ),
    Signal(
        "attitude_reference_rad",
        3,
        "rad",
        "the cascade's roll and pitch references and the yaw set-point",
    ),
)
"""Every signal of a rotorcraft run, in the order the loops log them."""

SIGNAL_NAMES = tuple(s.name for s in ROTORCRAFT_SIGNALS)


def columns(n_arm: int, n_rotors: int) -> dict[str, slice]:
    """Each signal's columns in one sample's row of all of them, in :data:`ROTORCRAFT_SIGNALS`
    order."""
    out, start = {}, 0
    for signal in ROTORCRAFT_SIGNALS:
        width = signal.size(n_arm, n_rotors)
        out[signal.name] = slice(start, start + width)
        start += width
    return out


def extra_floats(n_arm: int, n_rotors: int) -> int:
    """Floats per sample and member of every signal together."""
    return sum(s.size(n_arm, n_rotors) for s in ROTORCRAFT_SIGNALS)
