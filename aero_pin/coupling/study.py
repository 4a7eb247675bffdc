"""The exact arm coupling against the paper's lumped term, along the scripted arm motion.

Two cases:

* **fixed**: the airframe held level and still, gravity on. The wrench is what a test
  stand under the airframe would measure.
* **free**: the airframe free-floating with g = 0 and no thrust (hover under constant
  thrust is unstable, so the free case removes gravity instead of adding a stabilising
  loop). The airframe then moves in reaction to the arm, integrated with ``lie_rk4_step``.

The paper's rigid-body model already contains part of the arm: its mass m1 as a point at
the airframe CoM (total mass m_T). The **unmodelled** wrench is the exact reaction minus
that point mass's reaction ``[m1 (g_body - a_CoM), 0, 0, 0]``: it is what the lumped
``d_tau`` is meant to stand for, and what its error is measured against.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from aero_pin.coupling.arm_motion import LUMPED_AMPLITUDE, CycloidMotion, lumped_d_tau
from aero_pin.coupling.wrench import reaction_wrench, static_reaction_wrench
from aero_pin.dynamics.lie_rk4 import lie_rk4_step
from aero_pin.robot.loader import AerialRobot

AXES = ("fx", "fy", "fz", "tx", "ty", "tz")
"""Wrench component names, [N] then [N m]."""


@dataclass(frozen=True)
class CaseTrace:
    """Time series of one case (all arrays have n_samples rows).

    Attributes:
        exact: the arm's reaction on the airframe (n, 6) [N, N m], body frame, about its CoM.
        static: its gravity part (n, 6) (zero in the free case, g = 0).
        inertial: exact - static (n, 6).
        unmodelled: exact minus the reaction the paper's m_T point-mass model implies (n, 6).
        base_position_m: airframe CoM position in the world (n, 3).
        base_rpy_rad: airframe roll, pitch, yaw (n, 3).
        momentum: total spatial momentum [linear, angular about the system CoM] (n, 6).
    """

    exact: np.ndarray
    static: np.ndarray
    inertial: np.ndarray
    unmodelled: np.ndarray
    base_position_m: np.ndarray
    base_rpy_rad: np.ndarray
    momentum: np.ndarray


@dataclass(frozen=True)
class CouplingStudy:
    """Result of ``run_coupling_study``.

    Attributes:
        t_s: sample times (n,) [s].
        q_arm_rad, v_arm_rad_s, a_arm_rad_s2: the scripted motion (n, n_arm).
        fixed, free: the two cases.
        lumped_paper_n_m: d_tau in the paper reading (an angular acceleration) as the pitch
            torque it implies, Iyy d_tau (n,) [N m].
        lumped_torque_n_m: d_tau in the torque reading (n,) [N m].
        com_m: system CoM in the body frame, airframe level (n, 3) [m].
        inertia_kg_m2: total inertia about the system CoM, body axes (n, 3, 3) [kg m^2].
        iyy_kg_m2: the airframe's Iyy used for the paper reading [kg m^2].
        arm_mass_kg: m1 [kg].
        motion: the arm motion used.
        lumped: the lumped term compared against.
    """

    t_s: np.ndarray
    q_arm_rad: np.ndarray
    v_arm_rad_s: np.ndarray
    a_arm_rad_s2: np.ndarray
    fixed: CaseTrace
    free: CaseTrace
    lumped_paper_n_m: np.ndarray
    lumped_torque_n_m: np.ndarray
    com_m: np.ndarray
    inertia_kg_m2: np.ndarray
    iyy_kg_m2: float
    arm_mass_kg: float
    motion: CycloidMotion
    lumped: LumpedTerm


def _point_mass_reaction(mass_kg: float, g_body: np.ndarray, accel_com_body: np.ndarray):
    """Reaction of a point mass rigidly at the airframe CoM: [m (g - a), 0, 0, 0]."""
    return np.concatenate([mass_kg * (g_body - accel_com_body), np.zeros(3)])


def _com_classical_accel(robot: AerialRobot, v: np.ndarray, a: np.ndarray) -> np.ndarray:
    """Classical acceleration of the airframe CoM in the body frame [m/s^2]."""
    lin, ang = v[:3], v[3:6]
    c = robot.airframe_com_m
    a_origin = a[:3] + np.cross(ang, lin)
    return a_origin + np.cross(a[3:6], c) + np.cross(ang, np.cross(ang, c))


def _momentum(model: pin.Model, data: pin.Data, q: np.ndarray, v: np.ndarray) -> np.ndarray:
    return pin.computeCentroidalMomentum(model, data, q, v).vector.copy()


def _trace(robot, qs, vs, accels) -> CaseTrace:
    data = robot.model.createData()
    g_world = robot.model.gravity.linear
    rows: dict[str, list[np.ndarray]] = {
        k: [] for k in ("exact", "static", "unmod", "pos", "rpy", "mom")
    }
    for q, v, a in zip(qs, vs, accels, strict=True):
        exact = reaction_wrench(robot, q, v, a, data)
        static = static_reaction_wrench(robot, q, data)
        rot = pin.Quaternion(q[6], q[3], q[4], q[5]).toRotationMatrix()
        implied = _point_mass_reaction(
            robot.arm_mass_kg, rot.T @ g_world, _com_classical_accel(robot, v, a)
        )
        rows["exact"].append(exact)
        rows["static"].append(static)
        rows["unmod"].append(exact - implied)
        rows["pos"].append(q[:3] + rot @ robot.airframe_com_m)
        rows["rpy"].append(pin.rpy.matrixToRpy(rot))
        rows["mom"].append(_momentum(robot.model, data, q, v))
    exact, static = np.array(rows["exact"]), np.array(rows["static"])
    return CaseTrace(
        exact=exact,
        static=static,
        inertial=exact - static,
        unmodelled=np.array(rows["unmod"]),
        base_position_m=np.array(rows["pos"]),
        base_rpy_rad=np.array(rows["rpy"]),
        momentum=np.array(rows["mom"]),
    )


def without_gravity(robot: AerialRobot) -> AerialRobot:
    """A copy of ``robot`` whose model has g = 0."""
    model = pin.Model(robot.model)
    model.gravity = pin.Motion.Zero()
    return dataclasses.replace(robot, model=model)


def free_floating_accel(robot: AerialRobot, a_arm_of_t):
    """Dynamics of the free-floating system with prescribed arm acceleration, no thrust.

    The airframe rows of ``M a + h = 0`` give its acceleration:
    ``M_bb a_b = -(h_b + M_ba a_arm)``.
    """
    model = robot.model
    data = model.createData()
    nb = 6
    arm_v = robot.arm_v_idx

    def accel(t: float, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        a_arm = a_arm_of_t(t)
        M = pin.crba(model, data, q)
        M = np.triu(M) + np.triu(M, 1).T
        h = pin.nonLinearEffects(model, data, q, v)
        a = np.zeros(model.nv)
        a[arm_v] = a_arm
        a[:nb] = np.linalg.solve(M[:nb, :nb], -(h[:nb] + M[:nb, arm_v] @ a_arm))
        return a

    return accel


@dataclass(frozen=True)
class LumpedTerm:
    """The lumped d_tau the study compares against (eq. 40's shape).

    Attributes:
        amplitude: peak [rad/s^2 in the paper reading; N m in the torque reading].
        start_s, end_s: its window [s].
    """

    amplitude: float = LUMPED_AMPLITUDE
    start_s: float = 8.0
    end_s: float = 11.0

    def __call__(self, t_s: np.ndarray) -> np.ndarray:
        return lumped_d_tau(t_s, self.amplitude, self.start_s, self.end_s)


def lumped_term_of(scenario) -> LumpedTerm:
    """The lumped term of a :class:`~aero_pin.scenarios.Scenario` (its amplitude and window;
    eq. 40's defaults when the scenario has no arm term)."""
    return LumpedTerm(
        scenario.arm_term_amplitude, scenario.arm_term_start_s, scenario.arm_term_end_s
    )


def run_coupling_study(
    robot: AerialRobot,
    motion: CycloidMotion | None = None,
    dt_s: float = 1e-3,
    margin_s: float = 1.0,
    lumped: LumpedTerm | None = None,
) -> CouplingStudy:
    """Compare the exact arm wrench with the paper's lumped d_tau along ``motion``.

    Args:
        robot: the loaded robot.
        motion: the arm motion (default: Section 5.1's cycloid, 8 s to 11 s).
        dt_s: sample and integration step [s].
        margin_s: time before and after the motion that is included [s].
        lumped: the lumped term compared against (default: eq. 40, 0.18 on [8, 11] s).
    """
    motion = motion or CycloidMotion()
    lumped = lumped or LumpedTerm()
    if robot.n_arm != len(motion.q0_rad):
        from aero_pin.exceptions import DimensionError

        raise DimensionError(
            f"the motion drives {len(motion.q0_rad)} joints but {robot.name!r} has "
            f"{robot.n_arm} arm joints"
        )
    t0, t1 = motion.start_s - margin_s, motion.start_s + motion.duration_s + margin_s
    n = int(round((t1 - t0) / dt_s)) + 1
    t = t0 + dt_s * np.arange(n)
    q_arm, v_arm, a_arm = motion(t)
    model = robot.model
    nv = model.nv

    def full(qa, va, aa, q_base=None):
        q = robot.configuration(q_arm_rad=qa) if q_base is None else q_base
        v, a = np.zeros(nv), np.zeros(nv)
        v[robot.arm_v_idx], a[robot.arm_v_idx] = va, aa
        return q, v, a

    fixed_states = [full(*row) for row in zip(q_arm, v_arm, a_arm, strict=True)]
    fixed = _trace(robot, *zip(*fixed_states, strict=True))

    free_robot = without_gravity(robot)
    accel = free_floating_accel(free_robot, lambda tt: motion(tt)[2])
    q, v, _ = full(q_arm[0], v_arm[0], a_arm[0])
    qs, vs, accs = [], [], []
    for k, tk in enumerate(t):
        qs.append(q)
        vs.append(v)
        accs.append(accel(tk, q, v))
        if k + 1 < n:
            q, v = lie_rk4_step(free_robot.model, tk, q, v, dt_s, accel)
    free = _trace(free_robot, qs, vs, accs)

    data = model.createData()
    coms, inertias = [], []
    for qa in q_arm:
        qf = robot.configuration(q_arm_rad=qa)
        coms.append(pin.centerOfMass(model, data, qf).copy())
        pin.ccrba(model, data, qf, np.zeros(nv))
        inertias.append(data.Ig.inertia.copy())
    iyy = float(robot.airframe_inertia_kg_m2[1, 1])
    d_tau = lumped(t)
    return CouplingStudy(
        t_s=t,
        q_arm_rad=q_arm,
        v_arm_rad_s=v_arm,
        a_arm_rad_s2=a_arm,
        fixed=fixed,
        free=free,
        lumped_paper_n_m=iyy * d_tau,
        lumped_torque_n_m=d_tau,
        com_m=np.array(coms),
        inertia_kg_m2=np.array(inertias),
        iyy_kg_m2=iyy,
        arm_mass_kg=robot.arm_mass_kg,
        motion=motion,
        lumped=lumped,
    )


def _rms(x: np.ndarray, axis: int = 0) -> np.ndarray:
    return np.sqrt(np.mean(np.square(x), axis=axis))


def _lumped_wrench(pitch_n_m: np.ndarray) -> np.ndarray:
    w = np.zeros((pitch_n_m.size, 6))
    w[:, AXES.index("ty")] = pitch_n_m
    return w


def _case_summary(study: CouplingStudy, case: CaseTrace) -> dict:
    per_axis = {}
    errors = {
        reading: _rms(_lumped_wrench(lumped) - case.unmodelled)
        for reading, lumped in (
            ("paper", study.lumped_paper_n_m),
            ("torque", study.lumped_torque_n_m),
        )
    }
    for i, axis in enumerate(AXES):
        per_axis[axis] = {
            "exact_peak": float(np.max(np.abs(case.exact[:, i]))),
            "exact_rms": float(_rms(case.exact[:, i])),
            "exact_range": float(np.ptp(case.exact[:, i])),
            "unmodelled_peak": float(np.max(np.abs(case.unmodelled[:, i]))),
            "unmodelled_rms": float(_rms(case.unmodelled[:, i])),
            "lumped_rms_error_paper_reading": float(errors["paper"][i]),
            "lumped_rms_error_torque_reading": float(errors["torque"][i]),
        }
    ty = AXES.index("ty")
    pitch = {
        part: {
            "peak_n_m": float(np.max(np.abs(trace[:, ty]))),
            "rms_n_m": float(_rms(trace[:, ty])),
            "start_n_m": float(trace[0, ty]),
            "end_n_m": float(trace[-1, ty]),
            "range_n_m": float(np.ptp(trace[:, ty])),
        }
        for part, trace in (
            ("total", case.exact),
            ("static", case.static),
            ("inertial", case.inertial),
        )
    }
    momentum_drift = np.max(np.abs(case.momentum - case.momentum[0]), axis=0)
    return {
        "axes": per_axis,
        "pitch_moment_split": pitch,
        "airframe_displacement_m": float(
            np.max(np.linalg.norm(case.base_position_m - case.base_position_m[0], axis=1))
        ),
        "airframe_peak_pitch_rad": float(np.max(np.abs(case.base_rpy_rad[:, 1]))),
        "momentum_drift_max": [float(x) for x in momentum_drift],
    }


def summarize(study: CouplingStudy) -> dict:
    """Headline numbers of a coupling study, as plain JSON-ready values (SI units)."""
    fixed_pitch = study.fixed.exact[:, AXES.index("ty")]
    lumped = study.lumped_torque_n_m
    com_shift = study.com_m - study.com_m[0]
    inertia_diag = np.diagonal(study.inertia_kg_m2, axis1=1, axis2=2)
    return {
        "window_s": [float(study.t_s[0]), float(study.t_s[-1])],
        "samples": int(study.t_s.size),
        "dt_s": float(study.t_s[1] - study.t_s[0]),
        "motion": {
            "q0_rad": list(study.motion.q0_rad),
            "qf_rad": list(study.motion.qf_rad),
            "start_s": study.motion.start_s,
            "duration_s": study.motion.duration_s,
        },
        "lumped_term": {
            "amplitude": study.lumped.amplitude,
            "start_s": study.lumped.start_s,
            "end_s": study.lumped.end_s,
        },
        "arm_mass_kg": study.arm_mass_kg,
        "iyy_kg_m2": study.iyy_kg_m2,
        "headline": {
            "exact_pitch_moment_range_n_m": float(np.ptp(fixed_pitch)),
            "exact_pitch_moment_peak_n_m": float(np.max(np.abs(fixed_pitch))),
            "lumped_peak_torque_reading_n_m": float(np.max(np.abs(lumped))),
            "lumped_peak_paper_reading_n_m": float(np.max(np.abs(study.lumped_paper_n_m))),
            "exact_range_over_lumped_peak_torque_reading": float(
                np.ptp(fixed_pitch) / np.max(np.abs(lumped))
            ),
            "exact_range_over_lumped_peak_paper_reading": float(
                np.ptp(fixed_pitch) / np.max(np.abs(study.lumped_paper_n_m))
            ),
        },
        "fixed_airframe": _case_summary(study, study.fixed),
        "free_airframe_g0": _case_summary(study, study.free),
        "system_com_body_m": {
            "start": [float(x) for x in study.com_m[0]],
            "end": [float(x) for x in study.com_m[-1]],
            "max_shift": [float(x) for x in np.max(np.abs(com_shift), axis=0)],
        },
        "system_inertia_diag_kg_m2": {
            "start": [float(x) for x in inertia_diag[0]],
            "end": [float(x) for x in inertia_diag[-1]],
            "min": [float(x) for x in inertia_diag.min(axis=0)],
            "max": [float(x) for x in inertia_diag.max(axis=0)],
        },
    }
