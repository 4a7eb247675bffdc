"""Feed-forward of the arm's effect: what a designer who knows the planned arm motion adds to
the commanded wrench, so that the observer only has the residual left to estimate
(docs/design.md 4.10).

A feed-forward returns ``w`` (N, 6) in the units of the virtual inputs: a world force
[N] on x, y, z and body torques [N m]. The control law commands ``u - w`` and tells the
observer ``u_applied + w``, i.e. the nominal model is extended by the predicted arm term and
the observer's gamma is what remains.

- ``lumped``: the paper's d_tau on pitch, ``w_ty = Iyy d_tau`` in the paper reading (d_tau an
  angular acceleration) or ``d_tau`` in the torque reading (Iyy the nominal model's).
- ``exact``: the reaction wrench Pinocchio predicts for the planned arm motion at the
  airframe's measured attitude and twist (RNEA with the airframe's spatial acceleration
  taken as zero: static and inertial parts, all six axes), less what the nominal model
  already holds (the arm's weight, as a point mass at the airframe CoM). Its force part acts
  on the airframe CoM; on a plant whose position channels measure the whole system's CoM
  (``multibody``), the arm's forces are internal to that point and the force part is zero.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from aero_pin.compiled_form import overrides
from aero_pin.coupling.arm_motion import CycloidMotion
from aero_pin.coupling.reaction import ArmReaction
from aero_pin.disturbances.arm import LumpedArmTerm
from aero_pin.dynamics.attitude import Pose, quaternion_from_euler
from aero_pin.exceptions import ConfigError
from aero_pin.registry import lookup
from aero_pin.robot.loader import AerialRobot
from aero_pin.timing import Timing, require_timing

PITCH_TORQUE = 4
"""Index of the pitch torque among the six virtual inputs."""


class FeedForward:
    """No feed-forward: ``w = 0``."""

    name = "none"

    timing: Timing | None = None
    """The run timing the feed-forward was built for (None: it has no period)."""

    def __call__(self, k: int, x1: np.ndarray, x2: np.ndarray) -> np.ndarray | None:
        """``w`` (N, 6) at sample ``k`` from the measured channels, or None for zero."""
        return None

    @property
    def adds_nothing(self) -> bool:
        """``w`` is zero at every sample (this class's own call): the loops need not call
        it. Every other feed-forward, a user's included, is called at each sample (the
        compiled loops call it at a pause)."""
        return not overrides(self, FeedForward, ("__call__",))


class LumpedFeedForward(FeedForward):
    """The paper's lumped d_tau, cancelled on the pitch torque.

    Args:
        term: the scenario's lumped arm term (reading, amplitude, window).
        iyy_kg_m2: the nominal pitch inertia [kg m^2].
        timing: the run's timing (sample k is at ``k * timing.dt_s`` [s]).
    """

    name = "lumped"

    def __init__(self, term: LumpedArmTerm, iyy_kg_m2: float, timing: Timing) -> None:
        self.term = term
        self.iyy_kg_m2 = float(iyy_kg_m2)
        self.timing = require_timing(timing, "the lumped feed-forward")

    def __call__(self, k, x1, x2):
        # the term is the pitch angular acceleration it adds (d_tau, or d_tau / Iyy)
        accel = float(self.term.at_time(k * self.timing.dt_s)[0, PITCH_TORQUE])
        if accel == 0.0:
            return None
        w = np.zeros_like(x1)
        w[:, PITCH_TORQUE] = self.iyy_kg_m2 * accel
        return w


class ExactFeedForward(FeedForward):
    """The arm reaction predicted by RNEA for the planned motion (module docstring).

    Args:
        robot: the robot flown.
        motion: the planned arm motion.
        timing: the run's timing (sample k is at ``k * timing.dt_s`` [s]).
        forces_on_airframe: True when the position channels measure the airframe CoM (the
            force part is then fed forward); False for the system CoM.
    """

    name = "exact"

    def __init__(
        self, robot: AerialRobot, motion: CycloidMotion, timing: Timing, forces_on_airframe: bool
    ) -> None:
        if len(motion.q0_rad) != robot.n_arm:
            raise ConfigError(
                f"exact feed-forward: the planned motion drives {len(motion.q0_rad)} joints but "
                f"{robot.name!r} has {robot.n_arm}"
            )
        self.robot = robot
        self.motion = motion
        self.timing = require_timing(timing, "the exact feed-forward")
        self.forces_on_airframe = forces_on_airframe
        self._reaction = ArmReaction(robot)
        self._weight = robot.arm_mass_kg * robot.gravity_m_s2

    def wrench(
        self, t_s: float, attitude: np.ndarray, rates: np.ndarray, pose: Pose | None = None
    ) -> np.ndarray:
        """The unmodelled arm wrench (6,), body frame about the airframe CoM [N, N m], at
        attitude (phi, theta, psi) [rad] and Euler rates [rad/s] (``pose``: that attitude's
        :class:`Pose`, if already built)."""
        robot, model = self.robot, self.robot.model
        q_arm, v_arm, a_arm = (np.atleast_1d(x) for x in self.motion(t_s))
        quat = quaternion_from_euler(*attitude)
        pose = pose or Pose(*quat)
        q = robot.configuration(quaternion_xyzw=quat, q_arm_rad=q_arm)
        v, a = np.zeros(model.nv), np.zeros(model.nv)
        v[3:6] = pose.body_rates(*rates)
        v[robot.arm_v_idx], a[robot.arm_v_idx] = v_arm, a_arm
        w = self._reaction(q, v, a)
        # the nominal model already has the arm's weight, as a point mass at the airframe CoM
        w[:3] -= np.asarray(pose.to_body((0.0, 0.0, -self._weight)))
        return w

    def __call__(self, k, x1, x2):
        t = k * self.timing.dt_s
        out = np.zeros_like(x1)
        for b in range(x1.shape[0]):
            pose = Pose(*quaternion_from_euler(*x1[b, 3:6]))
            w = self.wrench(t, x1[b, 3:6], x2[b, 3:6], pose)
            if self.forces_on_airframe:
                out[b, :3] = pose.to_world(tuple(w[:3]))
            out[b, 3:] = w[3:]
        return out


@dataclass(frozen=True)
class FeedForwardContext:
    """What a feed-forward may be built from (each constructor reads what it needs).

    Attributes:
        robot: the robot flown (None on the paper plant, which has no arm to predict).
        motion: the planned arm motion.
        arm_term: the scenario's lumped arm term, or None.
        iyy_kg_m2: the nominal pitch inertia [kg m^2].
        timing: the run's timing.
        forces_on_airframe: True when the position channels measure the airframe CoM.
    """

    robot: AerialRobot | None
    motion: CycloidMotion
    arm_term: LumpedArmTerm | None
    iyy_kg_m2: float
    timing: Timing
    forces_on_airframe: bool


def _lumped(context: FeedForwardContext) -> FeedForward:
    if context.arm_term is None:
        raise ConfigError(
            "feedforward = 'lumped' needs the scenario's lumped arm term ([arm_term] "
            "reading 'paper' or 'torque')"
        )
    return LumpedFeedForward(context.arm_term, context.iyy_kg_m2, context.timing)


def _exact(context: FeedForwardContext) -> FeedForward:
    if context.robot is None:
        raise ConfigError(
            "feedforward = 'exact' needs a plant with an arm (rigid-lumped, rigid-exact, "
            "multibody); the paper plant's arm is its lumped term"
        )
    return ExactFeedForward(
        context.robot, context.motion, context.timing, context.forces_on_airframe
    )


FEEDFORWARDS: dict[str, Callable[[FeedForwardContext], FeedForward]] = {
    "none": lambda context: FeedForward(),
    "lumped": _lumped,
    "exact": _exact,
}
"""The feed-forwards by name (``--feedforward``), each built from a :class:`FeedForwardContext`."""

FEEDFORWARD_NAMES = tuple(FEEDFORWARDS)
"""Feed-forward choices (``--feedforward``)."""


def make_feedforward(name: str, context: FeedForwardContext) -> FeedForward:
    """The feed-forward called ``name`` (one of :data:`FEEDFORWARD_NAMES`) for ``context``.

    Raises:
        UnknownNameError: an unknown name (the valid ones listed).
        ConfigError: ``lumped`` for a scenario without a lumped arm term; ``exact`` without
            a robot (the paper plant has no arm to predict).
    """
    return lookup(FEEDFORWARDS, name, "feed-forward")(context)
