"""The multibody plant: the full Pinocchio model of the airframe and its arm. This is the truth.

``robot.model`` (free-flyer airframe + arm joints) with forward dynamics by ``pin.aba``. The
six rotor thrusts act at the rotor frames: each is the force ``T_k z_k`` plus the reaction
torque ``s_k k_m T_k z_k`` at rotor frame k, moved to the airframe joint by the frame's
placement (:func:`rotor_wrench_matrix`); gravity comes from the model (9.8 m/s^2). The state is
integrated on the configuration Lie group with
:class:`~aero_pin.plants.rotorcraft.CommutatorFreeRK4` (fourth order).

Arm joint servo: an ideal continuous computed-torque servo on the full free-floating model.
At every RK stage it applies the joint torques that make the joint accelerations exactly

    a_cmd = a_ref(t) + k_d (v_ref(t) - v_arm) + k_p (q_ref(t) - q_arm),

``k_p = w^2``, ``k_d = 2 w`` (critically damped, ``w = servo_bandwidth_rad_s``), with the
airframe free. Two Pinocchio calls per RK stage: one ABA with zero arm torque gives a0, and
``computeMinverse(model, data)`` gives ``Minv`` from that ABA's kinematics and articulated
inertias (it skips the pass over the configuration); the joint torques are
``tau = Minv_aa^-1 (a_cmd - a0_arm)`` and the acceleration is ``a = a0 + Minv[:, arm] tau``
(the acceleration is linear in tau, so no second ABA). The ABA runs in the WORLD convention
because the reusing ``computeMinverse`` needs it: after the default LOCAL convention it
returns a wrong matrix, with no error (``tests/test_multibody_calls.py`` checks ``Minv``
against the inverse of ``crba``). Started on the cycloid at rest, the arm follows it to
rounding; the PD only removes drift. The servo has no torque limit (an ideal actuator).

Additive channel accelerations (noise) are added to the airframe's acceleration after the
servo, which is the same as an external wrench on the airframe that the servo compensates.

The position channels are the whole system's centre of mass (airframe and arm, from
``pin.centerOfMass``), the point whose motion the paper's total-mass equations describe:
``m_T a_com = R T z + m_T g`` holds exactly however the arm moves, while the airframe's own
CoM is pushed around by the arm and, 27 mm above the system CoM on the default robot,
accelerates with every pitch acceleration (docs/design.md 4.8). It costs one
``pin.centerOfMass`` per state, and one more (with the first-stage acceleration) for
``true_gamma``: the channels are read before the input, so before any stage of that state,
and a stage's ABA leaves the kinematics of a0 in its data, not of a. The attitude channels are
the airframe's. The channel point at t = 0 is the system CoM with the arm at the start of
its motion, at rest.

The reported arm wrench is the reaction of
:func:`aero_pin.coupling.reaction_wrench` at the true ``(q, v, a)``.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any

import numpy as np
import pinocchio as pin

from aero_pin.coupling.arm_motion import CycloidMotion
from aero_pin.coupling.reaction import ArmReaction
from aero_pin.disturbances import Disturbance, FaultModel
from aero_pin.dynamics.cf4 import CommutatorFreeRK4
from aero_pin.dynamics.lie_rk4 import lie_rk4_step
from aero_pin.exceptions import ConfigError
from aero_pin.kernels.lie_group import ACC
from aero_pin.kernels.rotorcraft import MULTIBODY
from aero_pin.kernels.rotorcraft_generator import LOG, MOVE
from aero_pin.params import ChannelVehicle, VehicleParams
from aero_pin.plants.period import CONFIG_ORIGIN, Buffers, Pauses
from aero_pin.plants.rotorcraft import RotorcraftPlant, RotorcraftState
from aero_pin.plants.time_table import StageTable
from aero_pin.robot.loader import AerialRobot

DEFAULT_SERVO_BANDWIDTH_RAD_S = 50.0
"""Natural frequency w of the servo's error loop [rad/s] (chosen; it only corrects drift)."""


def rotor_wrench_matrix(robot: AerialRobot) -> np.ndarray:
    """(6, n): rotor thrusts -> wrench on the airframe joint, in its frame, about its origin.

    Column k is ``placement_k.act(Force([0, 0, 1], [0, 0, s_k k_m]))``: a unit thrust along
    rotor frame k's z axis with its reaction torque, moved from the rotor frame to the joint.
    """
    model = robot.model
    k_m = robot.sidecar.yaw_moment_coeff_m
    columns = []
    for fid, spin in zip(robot.rotor_frame_ids, robot.spins, strict=True):
        frame = model.frames[fid]
        local = pin.Force(np.array([0.0, 0.0, 1.0]), np.array([0.0, 0.0, spin * k_m]))
        columns.append(frame.placement.act(local).vector)
    return np.array(columns).T


def system_com_in_base(robot: AerialRobot, q_arm_rad) -> np.ndarray:
    """The whole system's CoM in the base-link frame with the arm at ``q_arm_rad`` (3,) [m]."""
    model = robot.model
    q = robot.configuration(q_arm_rad=np.asarray(q_arm_rad, dtype=float))
    return pin.centerOfMass(model, model.createData(), q).copy()


class MultibodyPlant(RotorcraftPlant):
    """``multibody``: the full free-floating model with rotors at their frames and a joint servo.

    Args:
        robot: the robot (model, rotor frames, limits, arm joints).
        params: the nominal model's vehicle (m_T, Table 1 inertia).
        fault: effectiveness schedule, read per rotor.
        noise: additive channel accelerations [m/s^2, rad/s^2].
        arm_motion: the cycloid the servo tracks.
        dt_s, duration_s: control period and run length [s].
        servo_bandwidth_rad_s: w of the servo's PD on the tracking error [rad/s], > 0.
        servo_damping: its damping ratio zeta (k_d = 2 zeta w), > 0 (1: critical).
    """

    name = "multibody"
    position_point = "system CoM"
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
        servo_bandwidth_rad_s: float = DEFAULT_SERVO_BANDWIDTH_RAD_S,
        servo_damping: float = 1.0,
    ) -> None:
        for name, value in (
            ("servo_bandwidth_rad_s", servo_bandwidth_rad_s),
            ("servo_damping", servo_damping),
        ):
            if not value > 0:
                raise ConfigError(f"{name} = {value!r} is not allowed: it must be > 0")
        arm_start = arm_motion or CycloidMotion()
        super().__init__(
            robot,
            params or VehicleParams(),
            robot.model,
            system_com_in_base(robot, arm_start.q0_rad),
            rotor_wrench_matrix(robot),
            fault,
            noise,
            arm_motion,
            dt_s,
            duration_s,
        )
        self.kp = servo_bandwidth_rad_s**2
        self.kd = 2.0 * servo_damping * servo_bandwidth_rad_s
        self._closed_form = True  # the servo's closed form for one or two joints (tests: False)
        self._com_data = robot.model.createData()
        self.reaction = ArmReaction(robot)
        kp, kd, motion = self.kp, self.kd, self.arm_motion
        last = self.timing.n_steps

        def servo_reference(t: np.ndarray) -> np.ndarray:
            q_ref, v_ref, a_ref = motion(t)
            return a_ref + kd * v_ref + kp * q_ref

        self._servo_table = StageTable(servo_reference, self.dt_s, last)

    def _position_point(self, state: RotorcraftState):
        """The whole system's CoM (airframe and arm) and its velocity, world frame."""
        Q, V = state[0], state[1]
        pos, vel = np.empty((len(Q), 3)), np.empty((len(Q), 3))
        for b in range(len(Q)):
            self._point_into(Q[b], V[b], pos[b], vel[b])
        return pos, vel

    def point_at(self, q, v, a=None) -> pin.Data:
        """Pinocchio's centre-of-mass call for one member at (q, v) (and a): the data whose
        ``com[0]``, ``vcom[0]`` (and ``acom[0]``) are then the system CoM, its velocity
        (and acceleration) [m, m/s, m/s^2] (the compiled loop's driver reads them there)."""
        if a is None:
            pin.centerOfMass(self.model, self._com_data, q, v)
        else:
            pin.centerOfMass(self.model, self._com_data, q, v, a)
        return self._com_data

    def _point_into(self, q, v, position, velocity) -> None:
        """One member's system CoM and its velocity at (q, v) into ``position``,
        ``velocity`` (3,) [m, m/s]."""
        data = self.point_at(q, v)
        position[...] = data.com[0]
        velocity[...] = data.vcom[0]

    def _model_fields(self) -> dict[str, Any]:
        return {
            **super()._model_fields(),
            "kind": MULTIBODY,
            "arm_from_state": True,
            "servo_kp": self.kp,
            "servo_kd": self.kd,
            "servo_closed_form": bool(self._closed_form),
            "reaction": self.reaction,
        }

    def _arm_start(self) -> tuple[list[float], list[float]]:
        q0 = [float(x) for x in self.arm_motion.q0_rad]
        return q0, [0.0] * len(q0)

    def result_buffers(self, n_batch: int) -> Buffers:
        """The ABA's ``ddq``, the reusing ``Minv``, the channel point's ``com``, ``vcom``,
        ``acom`` (its CoM data's element 0) and the arm reaction's RNEA ``tau``."""
        model, data = self.model, self.data
        q = pin.neutral(model)
        v, a = np.linspace(0.1, 0.6, model.nv), np.linspace(1.0, 2.0, model.nv)
        buffers = super().result_buffers(n_batch)
        aba = buffers["ddq"][1]

        def minverse() -> np.ndarray:  # reuses the ABA (WORLD: docs/design.md 5.9)
            aba()
            return pin.computeMinverse(model, data)

        def point() -> None:  # writes com[0], vcom[0], acom[0]; the checks read them afresh
            self.point_at(q, v, a)

        com_data = self.point_at(q, v)
        buffers["Minv"] = (lambda: data.Minv, minverse)
        for name in ("com", "vcom", "acom"):

            def read_point(name: str = name) -> np.ndarray:
                return getattr(com_data, name)[0]

            buffers[name] = (read_point, point)
        reaction = self.reaction
        rq, rv = pin.neutral(reaction.model), np.linspace(0.1, 0.6, reaction.model.nv)

        def rnea() -> np.ndarray:
            return pin.rnea(reaction.model, reaction.data, rq, rv, rv)

        buffers["tau"] = (lambda: reaction.data.tau, rnea)
        return buffers

    def pause_calls(self, pauses: Pauses) -> dict[int, Callable[[], None]]:
        """Per stage s (event s): the stage configuration, the ABA with zero arm torque and
        the reusing Minv (the generator then solves the servo); after each move
        (``MOVE``): the system CoM and its velocity (the channel point); at a logged
        sample (``LOG``): its acceleration at the first stage and the RNEA of the arm's
        reaction there; for every member."""
        model, data, d = self.model, self.data, pauses.data
        aba, minverse, integrate = pin.aba, pin.computeMinverse, pin.integrate
        world, rows = pin.Convention.WORLD, pauses.rows

        def stage_call(s: int) -> Callable[[], None]:
            o = CONFIG_ORIGIN[s]
            at = [(*m[:5], rows["Minv"][m.member], d.qs[m.member]) for m in pauses.stage(s)]

            def call() -> None:
                for c, move, v, w, out, minv_out, q_out in at:
                    if move is not None:
                        c[s] = integrate(model, c[o], move)
                    q = c[s]
                    a = aba(model, data, q, v, w, world)
                    if out is not None:
                        out[...] = a
                    m = minverse(model, data)  # reuses that ABA (WORLD: docs/design.md 5.9)
                    if minv_out is not None:
                        minv_out[...] = m
                    q_out[...] = q

            return call

        point_at, reaction, rnea = self.point_at, self.reaction, pin.rnea
        position, velocity, accel = rows["com"], rows["vcom"], rows["acom"]
        a1, states = d.W[:, ACC], list(zip(d.Q, d.V, strict=True))
        members = pauses.members

        def move_point() -> None:
            for b in members:
                com = point_at(*states[b])
                if position[b] is not None:
                    position[b][...] = com.com[0]
                if velocity[b] is not None:
                    velocity[b][...] = com.vcom[0]

        def log_point() -> None:
            for b in members:
                q, v = states[b]
                com = point_at(q, v, a1[b])
                if accel[b] is not None:
                    accel[b][...] = com.acom[0]
                tau = rnea(reaction.model, reaction.data, q, v, a1[b])
                if rows["tau"][b] is not None:
                    rows["tau"][b][...] = tau

        calls = {s: stage_call(s) for s in range(4)}
        calls[MOVE], calls[LOG] = move_point, log_point
        return calls


def bare_loop_seconds(
    robot: AerialRobot,
    n_steps: int = 20000,
    dt_s: float = 1e-3,
    integrator: str = "lie_rk4",
    with_minverse: bool = False,
) -> float:
    """Wall time [s] of a bare multibody loop: ABA under constant torques, no control.

    The base gets the hover wrench of the whole robot and the arm joints their gravity
    torques at the neutral pose (constant ``tau``), integrated with ``lie_rk4_step``
    (``integrator="lie_rk4"``) or the plant's CF4 (``"cf4"``), one pin.Data reused. With
    ``with_minverse`` each stage of either integrator also makes the servo's Minv (the ABA
    in the WORLD convention, then ``computeMinverse``): the Pinocchio floor of a closed loop
    whose servo stays exact.
    """
    model = robot.model
    data = model.createData()
    q = robot.configuration()
    v = np.zeros(model.nv)
    tau = pin.rnea(model, data, q, v, np.zeros(model.nv)).copy()

    def aba(t, q, v):  # t: the time (lie_rk4) or the stage's time index (cf4), unused
        return pin.aba(model, data, q, v, tau)

    def aba_and_minverse(t, q, v):  # the servo's pair (WORLD: docs/design.md 5.9)
        a = pin.aba(model, data, q, v, tau, pin.Convention.WORLD)
        pin.computeMinverse(model, data)
        return a

    accel = aba_and_minverse if with_minverse else aba
    if integrator == "lie_rk4":

        def one(k, q, v):
            return lie_rk4_step(model, k * dt_s, q, v, dt_s, accel)
    elif integrator == "cf4":
        cf4 = CommutatorFreeRK4(model, dt_s)

        def one(k, q, v):
            return cf4.step(q, v, accel)
    else:
        raise ConfigError(f"integrator = {integrator!r}; valid: 'lie_rk4', 'cf4'")
    start = time.perf_counter()
    for k in range(n_steps):
        q, v = one(k, q, v)
    return time.perf_counter() - start
