"""Cost per call of the compiled fault-aware allocation on the default hexarotor [us]."""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

from aero_pin.control.allocation import FaultAwareAllocation
from aero_pin.robot import load_robot


def time_per_call_us(alloc: FaultAwareAllocation, demand: np.ndarray, rho: np.ndarray) -> float:
    """Best of three batches of ``len(demand)`` calls, per call [us] (compiled before)."""
    alloc.batch(demand[:2], rho[:2])
    best = np.inf
    for _ in range(3):
        start = time.perf_counter()
        alloc.batch(demand, rho)
        best = min(best, time.perf_counter() - start)
    return 1e6 * best / len(demand)


def main(argv: list[str] | None = None) -> dict:
    """Times three cases and writes ``allocation_bench.json`` into ``--out``."""
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--out", type=Path, required=True)
    parser.add_argument("--calls", type=int, default=20000)
    args = parser.parse_args(argv)
    robot = load_robot()
    alloc = FaultAwareAllocation(robot.allocation, robot.thrust_limits_n)
    rng = np.random.default_rng(0)
    weight = robot.total_mass_kg * robot.gravity_m_s2
    n = args.calls
    hover = np.column_stack([np.full(n, weight), rng.normal(0, 0.3, (n, 3))])
    healthy = np.ones((n, 6))
    dead = healthy.copy()
    dead[:, 0] = 0.0
    far = hover * np.array([2.5, 20.0, 20.0, 20.0])
    timings = {
        "healthy": time_per_call_us(alloc, hover, healthy),
        "dead_rotor": time_per_call_us(alloc, hover, dead),
        "unreachable": time_per_call_us(alloc, far, dead),
    }
    result = {"robot": robot.name, "calls": n, "us_per_call": timings}
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "allocation_bench.json").write_text(json.dumps(result, indent=2) + "\n")
    return result


if __name__ == "__main__":
    print(json.dumps(main(), indent=2))
