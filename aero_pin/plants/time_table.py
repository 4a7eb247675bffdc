"""Time-only inputs (faults, disturbances) tabulated on the RK4 stage grid, a chunk at a time.

Sampled-data RK4 evaluates time-only signals at ``t_k``, ``t_k + dt/2`` and the end of the
step. The end is taken as the left limit ``t_{k+1}^-`` so that a signal that switches at a
sample instant (a fault step, the held noise) stays constant across the step it holds over.
Evaluating a whole chunk of steps in one vectorised call keeps the per-step cost to an
index lookup.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

LEFT_LIMIT = 1e-9
"""The end stage is evaluated at ``t_{k+1} - LEFT_LIMIT * dt``."""


class StageTable:
    """Values of ``fn(t)`` at the three RK4 stage times of each control step.

    Args:
        fn: vectorised over time: ``fn(t)`` for t of shape (T,) returns ``(T, ...)``.
        dt_s: control period [s].
        last_step: the largest step index that will be asked for (the table never evaluates
            ``fn`` beyond ``(last_step + 1) dt``).
        chunk_steps: steps tabulated per call.
    """

    def __init__(
        self,
        fn: Callable[[np.ndarray], np.ndarray],
        dt_s: float,
        last_step: int,
        chunk_steps: int = 500,
    ):
        self._fn = fn
        self._dt = dt_s
        self._last = last_step
        self._chunk = chunk_steps
        self._count = 0
        self._first = -1
        self._values: np.ndarray | None = None
        self._offsets = np.array([0.0, 0.5, 1.0 - LEFT_LIMIT]) * dt_s

    def stages(self, k: int) -> np.ndarray:
        """The three stage values of step ``k``: array of shape ``(3, ...)``."""
        i = k - self._first
        if self._values is None or not 0 <= i < self._count:
            self._first = k
            self._values = self.chunk(k)
            self._count = self._values.shape[0]
            i = 0
        return self._values[i]

    def chunk(self, k_first: int) -> np.ndarray:
        """The chunk :meth:`stages` tabulates when step ``k_first`` starts one: the stage
        values of steps ``k_first ..`` up to ``chunk_steps`` of them (fewer at the end of the
        run), ``(count, 3, ...)``. A loop that reads whole chunks from step 0 on sees the
        numbers :meth:`stages` gives step by step."""
        return self.block(k_first, max(1, min(self._chunk, self._last - k_first + 1)))

    @property
    def chunk_steps(self) -> int:
        """Steps per chunk."""
        return self._chunk

    def block(self, k_first: int, count: int) -> np.ndarray:
        """The stage values of steps ``k_first .. k_first + count - 1`` at once:
        ``(count, 3, ...)``, the values :meth:`stages` gives for each (``fn`` is evaluated
        at the same times)."""
        steps = k_first + np.arange(count)
        t = (steps[:, None] * self._dt + self._offsets).ravel()
        # step ``last`` is only sampled, never integrated: keep its stages inside the run
        np.minimum(t, self._last * self._dt, out=t)
        values = np.asarray(self._fn(t))
        return values.reshape((count, 3) + values.shape[1:])
