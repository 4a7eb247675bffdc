"""Rigid-body rotorcraft plants: the airframe as one rigid body driven by six rotor thrusts.

The body is a one-joint Pinocchio model (a free flyer whose frame is the airframe's FLU body
frame with its origin at the body's CoM), so ``pin.aba`` gives the Newton-Euler equations
(gyroscopic term included) and :class:`~aero_pin.plants.rotorcraft.CommutatorFreeRK4`
integrates them on SE(3), fourth order. The rotor wrench is ``robot.allocation @ T`` about the
airframe CoM; rotor effectiveness, limits and additive accelerations are those of
:mod:`aero_pin.plants.rotorcraft`.

- ``rigid-lumped`` (:class:`RigidLumpedPlant`): mass m_T and the Table 1 inertia (the arm as
  a point mass at the airframe CoM), plus the paper's lumped d_tau as a torque about body y:
  ``Iyy d_tau`` in the paper reading (d_tau an angular acceleration), ``d_tau`` in the torque
  reading.
- ``rigid-exact`` (:class:`RigidExactPlant`): the airframe's own mass and inertia (3.85 kg,
  Table 1), plus the exact reaction wrench of the scripted arm on all six axes, from RNEA at
  the current attitude and twist with the airframe's **spatial acceleration taken as zero**
  (the wrench the arm would exert on an airframe moving along its current twist at constant
  body velocity). The arm's weight is inside the wrench. What this leaves out, the arm's
  inertial reaction to the airframe's own acceleration (``-Lambda a``, linear in the arm's
  mass), is the gap to the multibody plant.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
import pinocchio as pin

from aero_pin.coupling.arm_motion import CycloidMotion
from aero_pin.coupling.reaction import ArmReaction
from aero_pin.disturbances import Disturbance, FaultModel, LumpedArmTerm
from aero_pin.kernels.loop_layout import TOTAL
from aero_pin.kernels.rotorcraft import FOLD_RIGID, RIGID_EXACT
from aero_pin.kernels.rotorcraft_generator import RNEA
from aero_pin.params import CHANNELS, ChannelVehicle, VehicleParams
from aero_pin.plants.period import CONFIG_ORIGIN, Buffers, Pauses
from aero_pin.plants.rotorcraft import RotorcraftPlant, read_only
from aero_pin.plants.time_table import StageTable
from aero_pin.robot.loader import AerialRobot

PITCH = CHANNELS.index("theta")
TY = 4
"""Index of the body-y torque in a wrench ``[fx fy fz tx ty tz]``."""


def rigid_body_model(
    mass_kg: float,
    inertia_kg_m2: np.ndarray,
    gravity_m_s2: float,
    com_m: np.ndarray | None = None,
) -> pin.Model:
    """A Pinocchio model of one rigid body on a free-flyer joint.

    Args:
        mass_kg: mass [kg].
        inertia_kg_m2: rotational inertia about the CoM, body axes (3, 3) [kg m^2].
        gravity_m_s2: |g| along world -z [m/s^2].
        com_m: the CoM in the body frame (3,) [m] (default: the frame origin).
    """
    model = pin.Model()
    joint = model.addJoint(0, pin.JointModelFreeFlyer(), pin.SE3.Identity(), "body")
    lever = np.zeros(3) if com_m is None else np.asarray(com_m, dtype=float)
    inertia = pin.Inertia(float(mass_kg), lever, np.asarray(inertia_kg_m2, dtype=float))
    model.appendBodyToJoint(joint, inertia, pin.SE3.Identity())
    model.gravity = pin.Motion(np.array([0.0, 0.0, -gravity_m_s2]), np.zeros(3))
    return model


class _RigidPlant(RotorcraftPlant):
    """A rigid body at the airframe CoM: the rotor and arm wrenches go straight into ABA."""

    def __init__(
        self,
        robot: AerialRobot,
        params: ChannelVehicle,
        mass_kg: float,
        inertia_kg_m2: np.ndarray,
        fault: FaultModel | None,
        noise: Disturbance | None,
        arm_motion: CycloidMotion | None,
        dt_s: float,
        duration_s: float,
    ) -> None:
        model = rigid_body_model(mass_kg, inertia_kg_m2, robot.gravity_m_s2)
        super().__init__(
            robot,
            params,
            model,
            np.zeros(3),
            robot.allocation,
            fault,
            noise,
            arm_motion,
            dt_s,
            duration_s,
        )
        self._fold_mode = FOLD_RIGID  # additive accelerations: the wrench [m a_lin, I a_ang]
        self._mass = float(mass_kg)
        self._inertia = np.ascontiguousarray(inertia_kg_m2, dtype=float)
        self._airframe_com = np.ascontiguousarray(robot.airframe_com_m, dtype=float)
        self._airframe_com_is_origin = not np.any(self._airframe_com)

    def _model_fields(self) -> dict[str, Any]:
        offset = None if self._airframe_com_is_origin else read_only(self._airframe_com)
        return {
            **super()._model_fields(),
            "mass_kg": self._mass,
            "inertia_kg_m2": read_only(self._inertia),
            "base_offset_m": offset,
        }

    def pause_calls(self, pauses: Pauses) -> dict[int, Callable[[], None]]:
        """Each stage's configuration (``integrate``) and the ABA under the stage wrench, in
        the WORLD convention, for every member."""
        model, data = self.model, self.data
        aba, integrate, world = pin.aba, pin.integrate, pin.Convention.WORLD

        def stage_call(s: int) -> Callable[[], None]:
            o, at = CONFIG_ORIGIN[s], pauses.stage(s)  # unpacked as the MemberStage fields

            def call() -> None:
                for c, move, v, w, out, _ in at:
                    if move is not None:
                        c[s] = integrate(model, c[o], move)
                    a = aba(model, data, c[s], v, w, world)
                    if out is not None:
                        out[...] = a

            return call

        return {s: stage_call(s) for s in range(4)}


class RigidLumpedPlant(_RigidPlant):
    """``rigid-lumped``: mass m_T, Table 1 inertia, six rotors and the paper's lumped d_tau.

    Args:
        robot: rotor layout, limits and allocation (about the airframe CoM).
        params: m_T, Table 1 inertia (body and nominal model).
        fault: effectiveness schedule, read per rotor (see :mod:`~aero_pin.plants.rotorcraft`).
        noise: additive channel accelerations [m/s^2, rad/s^2].
        arm_term: the lumped d_tau (:class:`~aero_pin.disturbances.LumpedArmTerm`) or None;
            it becomes the body-y torque ``iyy_kg_m2 * d_theta`` [N m] (``Iyy d_tau`` in the
            paper reading, ``d_tau`` in the torque reading).
        arm_motion: the scripted arm motion (only logged: this plant has no arm).
        dt_s, duration_s: control period and run length [s].
    """

    name = "rigid-lumped"

    def __init__(
        self,
        robot: AerialRobot,
        params: ChannelVehicle | None = None,
        fault: FaultModel | None = None,
        noise: Disturbance | None = None,
        arm_term: LumpedArmTerm | None = None,
        arm_motion: CycloidMotion | None = None,
        dt_s: float = 1e-3,
        duration_s: float = 20.0,
    ) -> None:
        params = params or VehicleParams()
        inertia = np.diag(params.inertia_kg_m2)
        super().__init__(
            robot,
            params,
            params.total_mass_kg,
            inertia,
            fault,
            noise,
            arm_motion,
            dt_s,
            duration_s,
        )
        self.arm_term = arm_term
        if arm_term is not None:  # the body-y torque Iyy d_tau [N m]
            last = self.timing.n_steps
            iyy = arm_term.iyy_kg_m2
            lumped = StageTable(lambda t: iyy * arm_term(t)[..., 0, PITCH], self.dt_s, last)
            self._torque_table = lumped


class RigidExactPlant(_RigidPlant):
    """``rigid-exact``: the airframe's own mass and inertia plus the exact arm reaction wrench.

    The wrench is RNEA on the full robot at the airframe's attitude and twist, the scripted
    arm ``(q, v, a)(t)``, and zero airframe spatial acceleration; it is evaluated at every RK
    stage.

    Args:
        robot: the robot whose arm is simulated (and its airframe mass and inertia).
        params: the nominal model's vehicle (m_T, Table 1 inertia).
        fault: effectiveness schedule, read per rotor.
        noise: additive channel accelerations [m/s^2, rad/s^2].
        arm_motion: the scripted arm motion.
        dt_s, duration_s: control period and run length [s].
    """

    name = "rigid-exact"
    reaction: ArmReaction
    """The arm's reaction wrench model (never None on this plant)."""

    def __init__(
        self,
        robot: AerialRobot,
        params: ChannelVehicle | None = None,
        fault: FaultModel | None = None,
        noise: Disturbance | None = None,
        arm_motion: CycloidMotion | None = None,
        dt_s: float = 1e-3,
        duration_s: float = 20.0,
    ) -> None:
        super().__init__(
            robot,
            params or VehicleParams(),
            robot.airframe_mass_kg,
            robot.airframe_inertia_kg_m2,
            fault,
            noise,
            arm_motion,
            dt_s,
            duration_s,
        )
        self.reaction = ArmReaction(robot)
        com = robot.airframe_com_m
        # twist at the CoM -> twist at the base-link origin (same axes), used when the CoM is
        # off that origin (self.reaction.has_offset)
        self._twist_to_base = np.ascontiguousarray(pin.SE3(np.eye(3), com).toActionMatrix())

    def _model_fields(self) -> dict[str, Any]:
        return {
            **super()._model_fields(),
            "kind": RIGID_EXACT,
            "twist_to_base": read_only(self._twist_to_base),
            "reaction": self.reaction,
        }

    def result_buffers(self, n_batch: int) -> Buffers:
        """The ABA's ``ddq`` and the arm reaction's RNEA ``tau``."""
        reaction = self.reaction
        rq, rv = pin.neutral(reaction.model), np.linspace(0.1, 0.6, reaction.model.nv)

        def rnea() -> np.ndarray:
            return pin.rnea(reaction.model, reaction.data, rq, rv, rv)

        return {**super().result_buffers(n_batch), "tau": (lambda: reaction.data.tau, rnea)}

    def pause_calls(self, pauses: Pauses) -> dict[int, Callable[[], None]]:
        """Per stage s, event ``RNEA + s``: the stage configuration and the arm reaction's
        RNEA on the full robot at the airframe's attitude, its twist at the base-link
        origin and the scripted arm (the generator made those inputs; zero airframe
        acceleration); then event s: the ABA on the stage wrench (rotors plus reaction, the
        generator's sum), for every member."""
        model, data, d = self.model, self.data, pauses.data
        aba, rnea, integrate, world = pin.aba, pin.rnea, pin.integrate, pin.Convention.WORLD
        reaction_model, reaction_data = self.reaction.model, self.reaction.data
        rnea_rows = pauses.rows["tau"]

        def rnea_call(s: int) -> Callable[[], None]:
            o = CONFIG_ORIGIN[s]
            at = [
                (m.configs, m.move, d.qf[b, 3:7], rnea_rows[b], (d.qf[b], d.vf[b], d.af[b]))
                for b, m in enumerate(pauses.stage(s))
            ]

            def call() -> None:
                for c, move, attitude, out, inputs in at:
                    if move is not None:
                        c[s] = integrate(model, c[o], move)
                    attitude[...] = c[s][3:7]  # the airframe attitude of the stage
                    tau = rnea(reaction_model, reaction_data, *inputs)
                    if out is not None:
                        out[...] = tau

            return call

        def aba_call(s: int) -> Callable[[], None]:
            at = [(m.configs, m.velocity, d.W[m.member, TOTAL], m.ddq) for m in pauses.stage(s)]

            def call() -> None:
                for c, v, w, out in at:
                    a = aba(model, data, c[s], v, w, world)
                    if out is not None:
                        out[...] = a

            return call

        calls = {s: aba_call(s) for s in range(4)}
        calls.update({RNEA + s: rnea_call(s) for s in range(4)})
        return calls


def planned_pitch_moment(robot: AerialRobot, motion: CycloidMotion):
    """``t -> ty(t)`` [N m]: the exact pitch moment of the planned arm motion.

    The body-y moment of the arm's reaction wrench (about the airframe CoM) with the airframe
    held level and still and the arm on ``motion`` (its weight through the moving CoM plus its
    inertial reaction): the coupling study's fixed-airframe pitch moment
    (:func:`aero_pin.coupling.study.run_coupling_study`), vectorised over time.
    """
    reaction = ArmReaction(robot)
    q = robot.configuration()
    v = np.zeros(robot.model.nv)
    a = np.zeros(robot.model.nv)
    aq, av = robot.arm_q_idx, robot.arm_v_idx

    def moment(t_s: np.ndarray) -> np.ndarray:
        q_arm, v_arm, a_arm = motion(np.asarray(t_s, dtype=float))
        out = np.empty(q_arm.shape[0])
        for i in range(out.size):
            q[aq], v[av], a[av] = q_arm[i], v_arm[i], a_arm[i]
            out[i] = reaction(q, v, a)[TY]
        return out

    return moment


class RigidPitchExactPlant(RigidLumpedPlant):
    """``rigid-pitch-exact``: the rigid-lumped body (m_T, nominal inertia) whose lumped pitch
    term is the best a pitch-only term can be: the exact pitch moment of the planned arm motion
    (:func:`planned_pitch_moment`), as a body-y torque [N m].

    What it leaves out is everything the arm does that is not a pitch moment of the planned
    motion with the airframe level and still: the force axes of the reaction (beyond the point
    mass at the CoM), the moment's change with the airframe's attitude and motion, and the
    arm's inertial reaction to the airframe's acceleration.

    Args:
        robot: the robot (rotor layout, limits, allocation; its arm gives the moment).
        params: m_T, Table 1 inertia (body and nominal model).
        fault, noise: as :class:`RigidLumpedPlant`.
        arm_motion: the scripted arm motion (default Section 5.1's cycloid).
        dt_s, duration_s: control period and run length [s].
    """

    name = "rigid-pitch-exact"

    def __init__(
        self,
        robot: AerialRobot,
        params: ChannelVehicle | None = None,
        fault: FaultModel | None = None,
        noise: Disturbance | None = None,
        arm_motion: CycloidMotion | None = None,
        dt_s: float = 1e-3,
        duration_s: float = 20.0,
    ) -> None:
        super().__init__(robot, params, fault, noise, None, arm_motion, dt_s, duration_s)
        self._torque_table = StageTable(
            planned_pitch_moment(robot, self.arm_motion), self.dt_s, self.timing.n_steps
        )
