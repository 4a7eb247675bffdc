"""The paper's plant: eqs (4)-(6) with the corrections of docs/design.md 3.3, 3.4 and 3.12.

Six double integrators driven by the virtual inputs U1, U2, U3 (independent, as the paper
must have simulated them, docs/design.md 3.12) and the body torques, total mass m_T, Table 1
inertia, J_r = 0::

    xdd = f(x2) + g * rho(t) * u + d(t)

with ``f`` and ``g`` of :class:`~aero_pin.plants.base.ChannelModel` (gravity on z only: the
fault scales thrust, not gravity, docs/design.md 3.3), ``rho`` the effectiveness of the
multiplicative fault reading and ``d`` every additive term (the additive fault reading,
noise, the arm's lumped d_tau on pitch). The true uncertainty is
``gamma = g (rho - 1) u + d``.

Integration: one classical RK4 step per control period with u held. The acceleration does
not depend on x1, so the position update folds to ``x1 + h x2 + h^2/6 (k1 + k2 + k3)``.
The state is the pair ``(x1, x2)`` of (N, 6) arrays. The step is the compiled kernel
:func:`aero_pin.kernels.paper_loop.rk4_row`; :meth:`PaperPlant.kernel_tables` gives the
compiled closed loop (:mod:`aero_pin.sim.compiled`) the time-only inputs of a block of steps.
"""

from __future__ import annotations

import numpy as np

from aero_pin.compiled_form import overrides
from aero_pin.disturbances import Disturbance, FaultModel, FaultTarget, NoDisturbance
from aero_pin.disturbances.targets import effectiveness_for
from aero_pin.exceptions import DimensionError
from aero_pin.kernels.paper_loop import rk4_batch
from aero_pin.params import VehicleParams
from aero_pin.plants.base import ChannelModel, Plant
from aero_pin.plants.time_table import StageTable
from aero_pin.timing import Timing

PaperState = tuple[np.ndarray, np.ndarray]


class PaperPlant(Plant[PaperState]):
    """The lumped-disturbance model of the paper.

    Args:
        params: the vehicle (m_T, Table 1 inertia, g).
        fault: the fault schedule and its reading.
        disturbance: additive accelerations (noise, arm term) [m/s^2 | rad/s^2].
        dt_s: control period [s].
        duration_s: run length [s] (time-only inputs are tabulated up to it).
    """

    name = "paper"

    def __init__(
        self,
        params: VehicleParams | None = None,
        fault: FaultModel | None = None,
        disturbance: Disturbance | None = None,
        dt_s: float = 1e-3,
        duration_s: float = 20.0,
    ) -> None:
        self.params = params or VehicleParams()
        self.nominal = ChannelModel.from_params(self.params)
        self.fault = fault or FaultModel()
        self.disturbance = disturbance or NoDisturbance()
        self.timing = Timing(duration_s, dt_s)
        dt_s, last = self.timing.dt_s, self.timing.n_steps
        rho = effectiveness_for(self.fault, FaultTarget.CHANNELS, 6, self.timing, self.name)
        self._rho = None if rho is None else StageTable(rho, dt_s, last)
        additive = self.fault.additive + self.disturbance
        self._additive = StageTable(additive, dt_s, last)
        # Gravity is time-invariant forcing: fold it into a second table used by the RK4.
        offset = self.nominal.gravity_offset
        self._forcing = StageTable(lambda t: additive(t) + offset, dt_s, last)

    @property
    def runs_compiled(self) -> bool:
        """True: the paper loop's kernel is this period, unless a subclass replaces it."""
        return not overrides(self, PaperPlant, ("step", "true_gamma", "channels", "kernel_tables"))

    def initial_state(self, x1: np.ndarray, x2: np.ndarray) -> PaperState:
        return np.array(x1, dtype=float), np.array(x2, dtype=float)

    def channels(self, state: PaperState) -> PaperState:
        return state

    def _stage_forcing(self, k: int, u: np.ndarray) -> np.ndarray:
        """g rho u + d + gravity at the three RK4 stages of step k, (3, N, 6)."""
        gu = self.nominal.input_gain * u
        if self._rho is not None:
            gu = self._rho.stages(k)[:, None, :] * gu
        return self._forcing.stages(k) + gu

    def step(self, state: PaperState, k: int, u: np.ndarray) -> PaperState:
        x1, x2 = (np.array(a, dtype=float) for a in state)
        if x1.ndim != 2 or x1.shape[1] != 6 or x2.shape != x1.shape or np.shape(u) != x1.shape:
            raise DimensionError(
                f"state ({x1.shape}, {x2.shape}) and u {np.shape(u)} must all be (N, 6)"
            )
        forcing = np.ascontiguousarray(np.broadcast_to(self._stage_forcing(k, u), (3,) + x1.shape))
        rk4_batch(x1, x2, forcing, self.nominal.gyro_coeff, self.dt_s)
        return x1, x2

    def kernel_tables(
        self, k_first: int, count: int, n_batch: int
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The time-only inputs of steps ``k_first .. k_first + count - 1`` for the compiled
        loop: ``(forcing, rho, additive)``.

        ``forcing`` (count, 3, M, 6) is d + gravity at the three RK4 stages
        [m/s^2 | rad/s^2], M = N or 1 when every member has the same; ``rho`` the
        effectiveness at the same times, or shape (0, 3, 1, 6) without a multiplicative
        fault [-]; ``additive`` (count, M, 6) the additive term d at each step's start (for
        the true gamma).

        Raises:
            DimensionError: a table has neither one row nor one per member.
        """
        additive = self._additive.block(k_first, count).reshape((count, 3, -1, 6))
        forcing = additive + self.nominal.gravity_offset
        if self._rho is None:
            rho = np.empty((0, 3, 1, 6))
        else:
            rho = self._rho.block(k_first, count).reshape((count, 3, -1, 6))
        for table in (forcing, rho, additive):
            if table.shape[2] not in (1, n_batch):
                raise DimensionError(
                    f"a time-only input of the paper plant has {table.shape[2]} rows for "
                    f"{n_batch} batch members; give one noise seed per member"
                )
        return forcing, np.ascontiguousarray(rho), np.ascontiguousarray(additive[:, 0])

    def true_gamma(self, state: PaperState, k: int, u: np.ndarray) -> np.ndarray:
        additive = self._additive.stages(k)[0]
        if self._rho is None:
            return np.broadcast_to(additive, u.shape)
        return (self._rho.stages(k)[0] - 1.0) * (self.nominal.input_gain * u) + additive
