"""What the viewer draws over time, built from a saved result and the robot it flew.

A :class:`Trajectory` holds, per logged sample: the airframe's pose, the arm's joint angles,
the six rotor thrusts and effectiveness, and the arm's reaction wrench on the airframe.
Higher-fidelity plants log these as ``SimResult.extra`` signals (see
``aero_pin.plants.base.Plant.log_extra``); each signal a result lacks is derived instead, the
way the paper plant defines it:

- pose from the channels: position ``(x, y, z)`` is the airframe CoM, attitude the ZYX Euler
  angles, ``R_body_to_world = Rz(psi) Ry(theta) Rx(phi)``;
- arm angles from the scripted cycloid of the scenario in the result's run spec;
- thrusts from the virtual inputs: ``u_eff = rho(t) u`` under a multiplicative fault (``u``
  unchanged under the additive reading), ``U_z = u_eff_z / (cos(theta) cos(phi))``, then the
  least-norm ``T = pinv(A[2:6]) [U_z, tau_x, tau_y, tau_z]`` (``A`` the robot's allocation);
  ``U1``, ``U2`` are the paper plant's independent x, y inputs and no rotor makes them;
- rotor effectiveness: the paper plant's fault acts on channels. When the six channels
  agree it is the same loss on every rotor (:func:`aero_pin.disturbances.targets.
  rotors_from_channels`, the mapping the plants use); when they differ no rotor fault is
  equivalent, and each rotor is drawn with the smallest of the z, roll, pitch and yaw
  effectiveness, which the page's legend says. Under the additive reading every rotor is
  healthy (the fault is an added acceleration);
- arm wrench: the lumped pitch term the paper plant applied, as a body torque
  ``tau_y = Iyy * d_theta`` [N m] (the paper plant's Table 1 Iyy), nothing on the other axes.

Everything comes from the result's own run spec: nothing is reloaded by name, and no string
of a result is ever opened as a path. Where each drawn quantity came from is in
:attr:`Trajectory.sources`.
"""

from __future__ import annotations

import zipfile
import zlib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from aero_pin.disturbances import FaultReading
from aero_pin.disturbances.targets import rotors_from_channels
from aero_pin.exceptions import AeroPinError, DimensionError, ResultFileError
from aero_pin.params import CHANNELS, VehicleParams
from aero_pin.plants.signals import ROTORCRAFT_SIGNALS
from aero_pin.robot import AerialRobot
from aero_pin.robot.source import RobotSource
from aero_pin.sim.result import SimResult

THRUST_CHANNELS = (2, 3, 4, 5)
"""Channels whose inputs the rotors make: z (U3), roll, pitch and yaw torques."""
PITCH = CHANNELS.index("theta")
NOT_DRAWN = (
    "attitude_reference_rad",
    "rotor_thrust_cmd_n",
    "measured_channels",
    "q_arm_ref_rad",
    "arm_torque_n_m",
)
"""The rotorcraft signals the viewer leaves out (it draws the rotors' actual thrusts)."""
DRAWN = {s.name: s for s in ROTORCRAFT_SIGNALS if s.name not in NOT_DRAWN}
"""The rotorcraft signals (:mod:`aero_pin.plants.signals`) the viewer draws."""
SIGNALS = tuple(DRAWN)
"""The ``SimResult.extra`` names the viewer reads (``Plant.log_extra``)."""


def quaternion_xyzw_from_euler_zyx(phi_rad, theta_rad, psi_rad) -> np.ndarray:
    """Unit quaternion ``[x, y, z, w]`` of ``R = Rz(psi) Ry(theta) Rx(phi)``.

    ``q = q_z(psi) q_y(theta) q_x(phi)``; inputs broadcast, output ``shape + (4,)``.
    """
    half = 0.5 * np.stack(np.broadcast_arrays(phi_rad, theta_rad, psi_rad), axis=-1)
    c, s = np.cos(half), np.sin(half)
    cr, cp, cy = c[..., 0], c[..., 1], c[..., 2]
    sr, sp, sy = s[..., 0], s[..., 1], s[..., 2]
    return np.stack(
        [
            sr * cp * cy - cr * sp * sy,
            cr * sp * cy + sr * cp * sy,
            cr * cp * sy - sr * sp * cy,
            cr * cp * cy + sr * sp * sy,
        ],
        axis=-1,
    )


def rotate_by_quaternion_xyzw(quat_xyzw: np.ndarray, vec: np.ndarray) -> np.ndarray:
    """``R(q) v`` for arrays of unit quaternions ``(..., 4)`` and vectors ``(..., 3)``.

    ``v' = v + 2 w (u x v) + 2 u x (u x v)`` with ``u`` the vector part.
    """
    u, w = quat_xyzw[..., :3], quat_xyzw[..., 3:]
    uv = np.cross(u, vec)
    return vec + 2.0 * w * uv + 2.0 * np.cross(u, uv)


def thrusts_from_virtual_inputs(
    u: np.ndarray, phi_rad: np.ndarray, theta_rad: np.ndarray, allocation: np.ndarray
) -> np.ndarray:
    """Least-norm rotor thrusts (n, rotors) [N] that make the virtual inputs ``u`` (n, 6).

    ``U_z = U3 / (cos(theta) cos(phi))``; ``T = pinv(A[2:6]) [U_z, u4, u5, u6]``.
    """
    tilt = np.cos(theta_rad) * np.cos(phi_rad)
    wrench = np.column_stack([u[:, 2] / tilt, u[:, 3:6]])
    return wrench @ np.linalg.pinv(allocation[list(THRUST_CHANNELS)]).T


def rotor_effectiveness_from_channels(
    rho: np.ndarray, reading: FaultReading, n_rotors: int
) -> tuple[np.ndarray, str]:
    """Per-rotor effectiveness (n, n_rotors) from per-channel rho (n, 6), and how it was
    derived (see the module docstring)."""
    if reading is FaultReading.ADDITIVE:
        return np.ones((rho.shape[0], n_rotors)), "all rotors healthy (additive reading)"
    same = rotors_from_channels(rho, n_rotors)
    if same is not None:
        return same, "the channel fault, equal on all six channels: the same on every rotor"
    worst = rho[:, list(THRUST_CHANNELS)].min(axis=1)
    note = (
        "the channel fault differs between channels (no equivalent rotor fault): each rotor "
        "drawn with the smallest z, roll, pitch, yaw effectiveness"
    )
    return np.repeat(worst[:, None], n_rotors, axis=1), note


@dataclass(frozen=True, eq=False)
class Trajectory:
    """Everything the viewer animates, per sample.

    Attributes:
        t_s: sample times (n,) [s], increasing.
        base_position_m: free-flyer (base-link origin) position in the world (n, 3) [m].
        base_quaternion_xyzw: body-to-world attitude (n, 4), unit.
        q_arm_rad: arm joint angles (n, n_arm) [rad].
        rotor_thrust_n: thrust each rotor produces (n, 6) [N].
        rotor_effectiveness: rho of each rotor (n, 6), 1 = healthy.
        arm_wrench_body: the arm's reaction on the airframe, body frame, about the airframe
            CoM (n, 6) [N, N m].
        target_position_m: the position set-point (3,) [m].
        wind_m_s: the wind the vehicle flew in, world frame (n, 3) [m/s], or None for still
            air (recomputed from the run spec's ``[wind]``: the mean, the gust and the
            member's seeded turbulence, as the plant read them).
        label: a name for legends ("multibody", a file name).
        sources: for each drawn quantity, where it came from (logged, or how derived).
    """

    t_s: np.ndarray
    base_position_m: np.ndarray
    base_quaternion_xyzw: np.ndarray
    q_arm_rad: np.ndarray
    rotor_thrust_n: np.ndarray
    rotor_effectiveness: np.ndarray
    arm_wrench_body: np.ndarray
    target_position_m: np.ndarray
    wind_m_s: np.ndarray | None = None
    label: str = ""
    sources: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        t = np.asarray(self.t_s, dtype=float)
        n = t.shape[0] if t.ndim == 1 else -1
        if n < 1 or not np.all(np.isfinite(t)) or np.any(np.diff(t) <= 0):
            raise DimensionError(
                f"Trajectory.t_s has shape {t.shape}; need (n,) finite, increasing, n >= 1"
            )
        n_arm, n_rotors = (
            np.shape(a)[-1] if np.ndim(a) else 0 for a in (self.q_arm_rad, self.rotor_thrust_n)
        )
        widths = {name: signal.size(n_arm, n_rotors) for name, signal in DRAWN.items()}
        object.__setattr__(self, "t_s", t)
        for name, width in widths.items():
            arr = np.asarray(getattr(self, name), dtype=float)
            if arr.ndim != 2 or arr.shape[0] != n or arr.shape[1] != width:
                want = f"({n}, {width})"
                raise DimensionError(f"Trajectory.{name} has shape {arr.shape}; need {want}")
            if not np.all(np.isfinite(arr)):
                raise ResultFileError(
                    f"{self.label or 'trajectory'}: {name} has non-finite values; cannot draw it"
                )
            object.__setattr__(self, name, arr)
        quat = self.base_quaternion_xyzw
        object.__setattr__(
            self, "base_quaternion_xyzw", quat / np.linalg.norm(quat, axis=1, keepdims=True)
        )
        target = np.asarray(self.target_position_m, dtype=float)
        if target.shape != (3,):
            raise DimensionError(
                f"Trajectory.target_position_m has shape {target.shape}; need (3,)"
            )
        object.__setattr__(self, "target_position_m", target)

    @property
    def n_samples(self) -> int:
        """Number of samples."""
        return self.t_s.shape[0]

    @property
    def end_s(self) -> float:
        """Last sample time [s]."""
        return float(self.t_s[-1])

    def indices_at(self, times_s: np.ndarray) -> np.ndarray:
        """Index of the last sample at or before each time (the first sample before t_s[0])."""
        idx = np.searchsorted(self.t_s, np.asarray(times_s, dtype=float) + 1e-9, side="right")
        return np.clip(idx - 1, 0, self.n_samples - 1)

    def configurations(self, robot: AerialRobot, idx: np.ndarray | None = None) -> np.ndarray:
        """Pinocchio configurations ``[x y z qx qy qz qw, q_arm]`` (k, nq) at samples ``idx``."""
        idx = np.arange(self.n_samples) if idx is None else np.asarray(idx)
        q = np.zeros((idx.shape[0], robot.model.nq))
        q[:, :3] = self.base_position_m[idx]
        q[:, 3:7] = self.base_quaternion_xyzw[idx]
        q[:, robot.arm_q_idx] = self.q_arm_rad[idx]
        return q

    def com_position_m(self, robot: AerialRobot) -> np.ndarray:
        """Airframe CoM in the world (n, 3) [m]: ``p + R c``."""
        com = np.broadcast_to(robot.airframe_com_m, self.base_position_m.shape)
        return self.base_position_m + rotate_by_quaternion_xyzw(self.base_quaternion_xyzw, com)


def check_result_robot(result: SimResult, robot: AerialRobot, where: str) -> None:
    """Refuse a result made for another robot (its run spec's robot hash, arm width).

    Raises:
        ResultFileError: one line naming both robots.
    """
    spec = result.require_spec()
    if RobotSource.of(robot).sha256 != spec.robot.sha256:
        raise ResultFileError(
            f"{where} was made for robot {spec.robot.name!r} (sha256 {spec.robot.sha256[:12]}), "
            f"but the viewer was given {robot.name!r} (sha256 "
            f"{RobotSource.of(robot).sha256[:12]}); leave out --robot/--urdf to draw the "
            "result's own robot"
        )
    q_arm = result.extra.get("q_arm_rad")
    if q_arm is not None and q_arm.shape[-1] != robot.n_arm:
        raise ResultFileError(
            f"{where} logs {q_arm.shape[-1]} arm joints, but robot {robot.name!r} has "
            f"{robot.n_arm} ({', '.join(robot.arm_joint_names)})"
        )


def trajectory_from_result(
    result: SimResult,
    robot: AerialRobot | None = None,
    member: int = 0,
    label: str = "",
    where: str = "",
) -> Trajectory:
    """The :class:`Trajectory` of batch member ``member`` of ``result``.

    ``robot`` is the result's own robot (default: rebuilt from its run spec); another robot
    is refused.

    Raises:
        ResultFileError: a result without a run spec, for another robot, or a member it
            does not have.
    """
    where = where or label or "the result"
    spec = result.require_spec()
    check_result_arrays(result, where)
    if not 0 <= member < result.n_batch:
        raise ResultFileError(
            f"{where} has {result.n_batch} batch member(s); member {member} does not exist"
        )
    if robot is None:
        robot = spec.make_robot()
    check_result_robot(result, robot, where)
    extra = {k: v[:, member] for k, v in result.extra.items() if k in SIGNALS}
    t = result.t_s
    x, u = result.x[:, member], result.u[:, member]
    scenario = spec.scenario
    scenario_note = f"scenario {scenario.name!r} (from the result's run spec)"
    sources = {}

    if "base_quaternion_xyzw" in extra and "base_position_m" in extra:
        quat, pos = extra["base_quaternion_xyzw"], extra["base_position_m"]
        sources["pose"] = "logged"
    else:
        quat = quaternion_xyzw_from_euler_zyx(x[:, 3], x[:, 4], x[:, 5])
        com = np.broadcast_to(robot.airframe_com_m, (len(t), 3))
        pos = x[:, :3] - rotate_by_quaternion_xyzw(quat, com)
        sources["pose"] = "channels (x, y, z CoM; ZYX Euler phi, theta, psi)"

    if "q_arm_rad" in extra:
        q_arm = extra["q_arm_rad"]
        sources["arm"] = "logged"
    else:
        q_arm = scenario.arm_motion(t)[0]
        if q_arm.shape[1] != robot.n_arm:
            raise ResultFileError(
                f"{where}: {scenario_note} scripts {q_arm.shape[1]} arm joints, but robot "
                f"{robot.name!r} has {robot.n_arm}"
            )
        sources["arm"] = f"scripted cycloid of {scenario_note}"

    fault = scenario.fault_model()
    rho_channels = fault.effectiveness(t)
    if "rotor_effectiveness" in extra:
        rho_rotors = extra["rotor_effectiveness"]
        sources["effectiveness"] = "logged"
    else:
        rho_rotors, how = rotor_effectiveness_from_channels(
            scenario.fault_schedule(t), scenario.fault_reading, robot.n_rotors
        )
        sources["effectiveness"] = f"{how}; {scenario_note}"

    if "rotor_thrust_n" in extra:
        thrust = extra["rotor_thrust_n"]
        sources["thrust"] = "logged"
    else:
        thrust = thrusts_from_virtual_inputs(u * rho_channels, x[:, 3], x[:, 4], robot.allocation)
        sources["thrust"] = "least-norm allocation of the virtual inputs (after the fault)"

    if "arm_wrench_body" in extra:
        wrench = extra["arm_wrench_body"]
        sources["arm wrench"] = "logged"
    else:
        wrench = np.zeros((len(t), 6))
        if scenario.arm_term is not None:
            paper_vehicle = VehicleParams()
            iyy = paper_vehicle.inertia_kg_m2[1]
            term = scenario.arm_term_disturbance(paper_vehicle)
            wrench[:, 4] = iyy * term.at_times(t)[:, 0, PITCH]
            sources["arm wrench"] = f"lumped pitch term of {scenario_note} (Iyy d_theta)"
        else:
            sources["arm wrench"] = "none (no arm term)"

    if thrust.shape[1] != robot.n_rotors or rho_rotors.shape[1] != robot.n_rotors:
        raise ResultFileError(
            f"{where}: the logged rotor signals have {thrust.shape[1]} and "
            f"{rho_rotors.shape[1]} columns, but robot {robot.name!r} has {robot.n_rotors} rotors"
        )
    return Trajectory(
        t_s=t,
        base_position_m=pos,
        base_quaternion_xyzw=quat,
        q_arm_rad=q_arm,
        rotor_thrust_n=thrust,
        rotor_effectiveness=rho_rotors,
        arm_wrench_body=wrench,
        target_position_m=result.target[member, :3],
        wind_m_s=_wind(spec, member, t, sources),
        label=label,
        sources=sources,
    )


def _wind(spec, member: int, t: np.ndarray, sources: dict) -> np.ndarray | None:
    """The wind member ``member`` flew in at the times ``t`` (n, 3) [m/s], or None (still
    air, or a plant that has no air): the run spec's ``[wind]`` read as the vehicle plant
    reads it (:meth:`aero_pin.vehicle.air.Wind.stage_velocity`, its seeds the spec's)."""
    wind = spec.scenario.wind
    if wind is None or spec.plant != "vehicle":
        return None
    seed = spec.seeds[member] if member < len(spec.seeds) else spec.seeds[0]
    field_at = wind.stage_velocity([seed], spec.timing.dt_s)
    sources["wind"] = "the run spec's [wind], recomputed (mean, gust, seeded turbulence)"
    return np.asarray(field_at(t)[:, 0, :], dtype=float)


def read_result(path: str | Path) -> SimResult:
    """``SimResult.load`` with every way a file can be unreadable as a one-line error.

    Raises:
        ModelFileNotFoundError: no such file.
        ResultFileError: not an aero_pin result, or corrupt.
    """
    path = Path(path)
    if path.is_file() and not zipfile.is_zipfile(path):
        raise ResultFileError(f"{path} is not an aero_pin result: not an .npz (zip) archive")
    try:
        return SimResult.load(path)
    except AeroPinError:
        raise
    except (EOFError, KeyError, TypeError, ValueError, zlib.error) as exc:
        raise ResultFileError(f"{path} is not a readable aero_pin result: {exc!r}") from None


def run_label(result: SimResult, fallback: str) -> str:
    """A short name for a run in legends: its plant (from the run spec) or ``fallback``."""
    return result.spec.plant if result.spec is not None else fallback


def load_trajectory(
    result: SimResult | str | Path,
    robot: AerialRobot | None = None,
    member: int = 0,
    label: str = "",
) -> Trajectory:
    """:func:`trajectory_from_result` for a result object or the path of a saved one.

    The label defaults to the run's plant name.

    Raises:
        ModelFileNotFoundError: no such file.
        ResultFileError: corrupt file, another robot's result, a missing member.
    """
    if isinstance(result, SimResult):
        return trajectory_from_result(result, robot, member, label or run_label(result, "run"))
    path = Path(result)
    loaded = read_result(path)
    label = label or run_label(loaded, path.stem)
    return trajectory_from_result(loaded, robot, member, label, where=str(path))


def check_result_arrays(result: SimResult, where: str) -> None:
    """Refuse a result whose arrays do not have the documented shapes.

    Raises:
        ResultFileError: one line naming the array and its shape.
    """
    n = np.shape(result.t_s)[0] if np.ndim(result.t_s) == 1 else -1
    if n < 1:
        raise ResultFileError(f"{where}: t_s has shape {np.shape(result.t_s)}; need (n,), n >= 1")
    for name in ("x", "u"):
        arr = getattr(result, name)
        if arr.ndim != 3 or arr.shape[0] != n or arr.shape[2] != 6:
            raise ResultFileError(
                f"{where}: {name} has shape {arr.shape}; need ({n}, N, 6) to match t_s"
            )
    if result.target.ndim != 2 or result.target.shape[1] != 6:
        raise ResultFileError(f"{where}: target has shape {result.target.shape}; need (N, 6)")
    for name, arr in result.extra.items():
        if name in SIGNALS and (arr.ndim != 3 or arr.shape[0] != n):
            raise ResultFileError(
                f"{where}: extra signal {name} has shape {arr.shape}; need ({n}, N, m)"
            )
