"""The lumped structure's open-loop error along an arm motion, airframe held level and still.

The exact wrench the arm puts on the airframe (Pinocchio) against what the lumped channel
model accounts for, along a scenario's scripted arm motion: the coupling study's fixed case
(:func:`~aero_pin.coupling.study.run_coupling_study`) at the scenario's step, from
``margin_s`` before the motion to ``margin_s`` after it.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np
import pinocchio as pin

from aero_pin.coupling.study import AXES, LumpedTerm, _trace, lumped_term_of
from aero_pin.metrics.errors import rms
from aero_pin.robot.loader import AerialRobot
from aero_pin.scenarios import Scenario


@dataclass(frozen=True)
class OpenLoopErrors:
    """What the lumped structure misses along the motion.

    Attributes:
        arm_mass_fraction: the arm's share of the total mass.
        pitch_moment_peak_n_m: peak of the exact pitch moment the arm-ignored model misses
            (the unmodelled ty) [N m].
        pitch_moment_rms_n_m: its RMS [N m].
        pitch_moment_range_n_m: peak to peak of the exact pitch moment [N m].
        force_peak_n: the largest unmodelled force component (no pitch-only term carries it)
            [N].
        force_rms_n: the largest RMS of an unmodelled force component [N].
        com_shift_x_m, com_shift_z_m: how far the system CoM moves in the body frame [m].
        paper_dtau_pitch_rms_error_n_m: RMS error of the paper's d_tau (paper reading,
            ``Iyy d_tau``) against the exact pitch moment [N m]; None unless asked for and
            the scenario has an arm term.
    """

    arm_mass_fraction: float
    pitch_moment_peak_n_m: float
    pitch_moment_rms_n_m: float
    pitch_moment_range_n_m: float
    force_peak_n: float
    force_rms_n: float
    com_shift_x_m: float
    com_shift_z_m: float
    paper_dtau_pitch_rms_error_n_m: float | None

    def as_dict(self) -> dict:
        """Plain JSON-ready values."""
        return asdict(self)


def open_loop_errors(
    robot: AerialRobot, scenario: Scenario, with_paper_dtau: bool, margin_s: float
) -> OpenLoopErrors:
    """The lumped structure against the exact wrench along ``scenario``'s arm motion.

    Args:
        robot: the robot; scenario: its arm motion and step ``dt_s`` [s].
        with_paper_dtau: also measure the paper's d_tau (the scenario's arm term).
        margin_s: time before and after the motion [s].
    """
    motion, dt = scenario.arm_motion, scenario.dt_s
    t0, t1 = motion.start_s - margin_s, motion.start_s + motion.duration_s + margin_s
    n = int(round((t1 - t0) / dt)) + 1
    t = t0 + dt * np.arange(n)
    q_arm, v_arm, a_arm = motion(t)
    nv = robot.model.nv
    states = []
    for qa, va, aa in zip(q_arm, v_arm, a_arm, strict=True):
        v, a = np.zeros(nv), np.zeros(nv)
        v[robot.arm_v_idx], a[robot.arm_v_idx] = va, aa
        states.append((robot.configuration(q_arm_rad=qa), v, a))
    trace = _trace(robot, *zip(*states, strict=True))
    unmod = trace.unmodelled
    ty = AXES.index("ty")
    data = robot.model.createData()
    coms = np.array([pin.centerOfMass(robot.model, data, s[0]).copy() for s in states])
    shift = np.max(np.abs(coms - coms[0]), axis=0)
    paper = None
    if with_paper_dtau and scenario.arm_term is not None:
        lumped: LumpedTerm = lumped_term_of(scenario)
        iyy = float(robot.airframe_inertia_kg_m2[1, 1])
        paper = rms(iyy * lumped(t) - unmod[:, ty])
    return OpenLoopErrors(
        arm_mass_fraction=robot.arm_mass_kg / robot.total_mass_kg,
        pitch_moment_peak_n_m=float(np.max(np.abs(unmod[:, ty]))),
        pitch_moment_rms_n_m=rms(unmod[:, ty]),
        pitch_moment_range_n_m=float(np.ptp(trace.exact[:, ty])),
        force_peak_n=float(np.max(np.abs(unmod[:, :3]))),
        force_rms_n=float(np.max([rms(unmod[:, i]) for i in range(3)])),
        com_shift_x_m=float(shift[0]),
        com_shift_z_m=float(shift[2]),
        paper_dtau_pitch_rms_error_n_m=paper,
    )
