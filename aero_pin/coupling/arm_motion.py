"""The paper's scripted arm motion (Section 5.1) and its lumped pitch term d_tau (eq. 40).

The cycloid moves the joints from q0 to qf in ``duration_s`` starting at ``start_s``:
``q = q0 + (qf - q0) (s - sin(2 pi s) / (2 pi))``, ``s = (t - start_s) / duration_s``,
held at q0 before and at qf after. Velocity and acceleration are its exact derivatives.

A scenario lists the angles of some number of joints; :meth:`CycloidMotion.for_joints` is the
rule that drives an arm with another joint count (docs/design.md 2.3): the listed joints
drive the arm's first joints in model order, joints the scenario does not list are held at
rest at 0 rad (the URDF's zero pose), listed joints the arm does not have are dropped.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from aero_pin.exceptions import ConfigError

ARM_MOTION_FITS = ("first-joints", "exact")
"""What a scenario's motion does on an arm with another joint count than it lists:
``first-joints`` (:meth:`CycloidMotion.for_joints`) or ``exact`` (refuse)."""

LUMPED_AMPLITUDE = 0.18
"""Amplitude of the paper's d_tau (eq. 40), printed without a unit."""


@dataclass(frozen=True)
class CycloidMotion:
    """Rest-to-rest cycloidal joint motion.

    Attributes:
        q0_rad: start joint angles [rad].
        qf_rad: final joint angles [rad].
        start_s: start time [s].
        duration_s: duration [s].
    """

    q0_rad: tuple[float, ...] = (math.radians(-20.0), math.radians(-30.0))
    qf_rad: tuple[float, ...] = (math.radians(20.0), math.radians(10.0))
    start_s: float = 8.0
    duration_s: float = 3.0

    def __post_init__(self) -> None:
        if len(self.q0_rad) != len(self.qf_rad):
            raise ConfigError(
                f"CycloidMotion: q0_rad has {len(self.q0_rad)} joints but qf_rad has "
                f"{len(self.qf_rad)}; they must match"
            )
        if not self.duration_s > 0:
            raise ConfigError(f"CycloidMotion.duration_s = {self.duration_s!r} must be > 0")

    @property
    def n_joints(self) -> int:
        """Number of joints the motion drives."""
        return len(self.q0_rad)

    def for_joints(self, n_joints: int) -> CycloidMotion:
        """The motion of an arm with ``n_joints`` joints, by the first-joints rule.

        Joint ``i < min(n_joints, self.n_joints)`` moves as listed; joints ``i >=
        self.n_joints`` are held at 0 rad (``q0 = qf = 0``); listed joints ``i >= n_joints``
        are dropped. Start and duration are kept. ``self`` when the counts already match.

        Raises:
            ConfigError: ``n_joints`` is not an integer >= 0.
        """
        if isinstance(n_joints, bool) or not isinstance(n_joints, int) or n_joints < 0:
            raise ConfigError(
                f"CycloidMotion.for_joints: n_joints = {n_joints!r}; need an int >= 0"
            )
        if n_joints == self.n_joints:
            return self
        rest = (0.0,) * max(n_joints - self.n_joints, 0)
        return CycloidMotion(
            tuple(self.q0_rad[:n_joints]) + rest,
            tuple(self.qf_rad[:n_joints]) + rest,
            self.start_s,
            self.duration_s,
        )

    def __call__(self, t_s: float | np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Joint angle [rad], rate [rad/s] and acceleration [rad/s^2] at time(s) ``t_s``.

        Returns arrays of shape ``t.shape + (n_joints,)``.
        """
        t = np.asarray(t_s, dtype=float)
        s = np.clip((t - self.start_s) / self.duration_s, 0.0, 1.0)[..., None]
        moving = ((t > self.start_s) & (t < self.start_s + self.duration_s))[..., None]
        dq = np.asarray(self.qf_rad) - np.asarray(self.q0_rad)
        two_pi_s = 2.0 * math.pi * s
        q = np.asarray(self.q0_rad) + dq * (s - np.sin(two_pi_s) / (2.0 * math.pi))
        v = np.where(moving, dq * (1.0 - np.cos(two_pi_s)) / self.duration_s, 0.0)
        a = np.where(moving, dq * 2.0 * math.pi * np.sin(two_pi_s) / self.duration_s**2, 0.0)
        return q, v, a


def lumped_d_tau(
    t_s: float | np.ndarray,
    amplitude: float = LUMPED_AMPLITUDE,
    start_s: float = 8.0,
    end_s: float = 11.0,
) -> np.ndarray:
    """The paper's lumped arm term, eq. (40): ``amplitude cos(pi t / 3)`` for t in [8, 11].

    Zero outside [start_s, end_s]. The paper adds it to the pitch angular acceleration
    ([rad/s^2], "paper reading"); the torque reading takes it as [N m].
    """
    t = np.asarray(t_s, dtype=float)
    inside = (t >= start_s) & (t <= end_s)
    return np.where(inside, amplitude * np.cos(math.pi * t / 3.0), 0.0)
