"""The paper plant's RK4 step in numpy (what the compiled kernel replaced)."""

from __future__ import annotations

from aero_pin.plants import PaperPlant


class PaperPlantOracle(PaperPlant):
    """:class:`PaperPlant` whose step is numpy, with the Euler terms from the channel model."""

    kernel_tables = None  # no compiled form: the closed loop runs this step in Python

    def step(self, state, k, u):
        h = self.dt_s
        x1, x2 = state
        forcing = self._stage_forcing(k, u)
        gyro = self.nominal.gyroscopic
        k1 = gyro(x2) + forcing[0]
        k2 = gyro(x2 + (0.5 * h) * k1) + forcing[1]
        k3 = gyro(x2 + (0.5 * h) * k2) + forcing[1]
        k4 = gyro(x2 + h * k3) + forcing[2]
        k23 = k2 + k3
        k123 = k1 + k23
        return x1 + h * x2 + (h * h / 6.0) * k123, x2 + (h / 6.0) * (k123 + k23 + k4)
