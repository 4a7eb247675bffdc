"""``aero-pin bench``: how fast the closed loop runs on this machine, measured honestly.

The machines are shared and noisy, so every timing is taken in CPU time
(``time.process_time``) as well as wall time, as the median of ``--repeat`` (at least 3)
runs, and the load average is recorded before and after. Measured:

* the real-time factor of a 20 s, 1 kHz ``paper-exp1`` run, NFTSMC + FTO, full logging, on
  each plant (20 s over the run's CPU time; the wall-time factor beside it), and its peak
  memory (a fresh process per plant, so the memory is its own);
* the multibody closed loop over a bare loop that only integrates the multibody model (ABA
  under constant inputs) with the plant's CF4: the two are run *interleaved* in one process
  (closed, bare, closed, bare, ...), and the ratio is the median of the per-pair CPU ratios,
  so a change of load between them cancels; beside it, the bare loop with the servo's Minv
  per stage over the bare loop (``minv_floor_over_bare``: the Pinocchio floor of a closed
  loop whose servo stays exact);
* the throughput of a batch of ``--batch`` paper-plant scenarios (one noise seed each) in
  scenario-steps per second of wall time, in one process (the compiled loop runs the
  members on every core) and split over ``--workers`` processes (a batch equals its members
  run alone, so splitting it changes no number; it logs every 100th sample: full logging
  of 1000 members would need 5.8 GB);
* the compile time of the kernels, apart from the run time: a fresh process with an empty
  numba cache runs short runs twice (a single and a batch paper run, one on each rotorcraft
  plant), and the first runs' excess over the second is the cold compile; the same with the
  project's cache is the cost of loading it;
* the wall time of ``aero-pin --help`` (median of five fresh processes);
* the sweep throughput on Dask at one and two workers (``--sweep-points``).

Progress lines go to stderr, so ``--json`` prints only the JSON object on stdout.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from concurrent.futures import ProcessPoolExecutor

from aero_pin import load_robot
from aero_pin.cli import Command
from aero_pin.limits import MAX_BATCH, require_at_most, require_count
from aero_pin.plants.factory import PLANT_NAMES
from aero_pin.plants.multibody import bare_loop_seconds
from aero_pin.scenarios import load_scenario
from aero_pin.sim.runner import run_scenario
from aero_pin.vehicle.air import Aero, Wind
from aero_pin.vehicle.arm_servo import ArmServo
from aero_pin.vehicle.presets import with_vehicle_preset
from aero_pin.vehicle.rotor_dynamics import RotorDynamics

SCENARIO = "paper-exp1"
BATCH_LOG_EVERY = 100


MIN_REPEAT = 3
"""Timings are medians of at least this many runs."""


def _timed(fn) -> tuple[float, float]:
    """(CPU seconds, wall seconds) of ``fn()``."""
    cpu, wall = time.process_time(), time.perf_counter()
    fn()
    return time.process_time() - cpu, time.perf_counter() - wall


def _progress(message: str) -> None:
    print(f"aero-pin bench: {message}", file=sys.stderr, flush=True)


def _scenario(duration_s: float | None):
    scenario = load_scenario(SCENARIO)
    if duration_s is None:
        return scenario
    return dataclasses.replace(scenario, duration_s=duration_s)


VEHICLE_LAG = RotorDynamics(0.0125, 0.025)
"""The vehicle plant's rotors in the bench: the RotorS Firefly hexarotor's time constants,
12.5 ms up and 25 ms down (rotors_simulator, ``firefly.xacro``)."""


def vehicle_effects(scenario):
    """``scenario`` with every effect of the vehicle plant on that the default robot can
    have (its sidecar gives no rotor radius, so no ground effect): the Firefly's rotor lag, a
    10 ms delay at 250 Hz with the Firefly's gyro noise and bias walk (preset
    ``rotors-firefly``), a mean wind with a gust and Dryden turbulence, body and rotor drag
    (the Firefly's coefficient), and the arm servo with a torque limit. The values are a
    load, not a vehicle: the bench measures cost."""
    return dataclasses.replace(
        with_vehicle_preset(scenario, "rotors-firefly"),
        rotor_dynamics=VEHICLE_LAG,
        sensing=dataclasses.replace(
            with_vehicle_preset(scenario, "rotors-firefly").sensing,
            delay_s=0.01,
            sample_rate_hz=250.0,
            position_noise_m=0.001,
        ),
        wind=Wind(
            mean_m_s=(2.0, 0.0, 0.0),
            gust_amplitude_m_s=2.0,
            gust_start_s=0.25 * scenario.duration_s,
            gust_length_s=0.25 * scenario.duration_s,
            turbulence_w20_m_s=5.0,
            turbulence_altitude_m=10.0,
        ),  # fmt: skip
        aero=Aero(body_drag_coeff_n_s2_m2=(0.2, 0.2, 0.4), rotor_drag_coeff_n_s2_m=8.06428e-05),
        arm_servo=ArmServo(bandwidth_rad_s=30.0, damping=0.7, torque_max_n_m=5.0),
    )


def _plant_scenario(plant: str, duration_s: float | None):
    """The bench scenario of ``plant``: the vehicle's with its effects on
    (:func:`vehicle_effects`)."""
    scenario = _scenario(duration_s)
    if plant == "vehicle":
        return vehicle_effects(scenario)
    return scenario


def _single_run(plant: str, repeat: int, duration_s: float | None) -> tuple[float, float, float]:
    """(median CPU [s], median wall [s], peak resident memory of this process [MB])."""
    scenario = _plant_scenario(plant, duration_s)
    times = [_timed(lambda: run_scenario(scenario, plant=plant)) for _ in range(repeat)]
    peak_kb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    return (
        statistics.median(t[0] for t in times),
        statistics.median(t[1] for t in times),
        peak_kb / 1024.0,
    )


def single_runs(repeat: int, duration_s: float | None) -> dict[str, tuple[float, float, float]]:
    """Per plant, (CPU, wall, peak memory) measured in a fresh process (memory of its own)."""
    out = {}
    for plant in PLANT_NAMES:
        _progress(f"single {plant} runs x {repeat}")
        with ProcessPoolExecutor(max_workers=1) as pool:
            out[plant] = pool.submit(_single_run, plant, repeat, duration_s).result()
    return out


def interleaved_ratio(repeat: int, duration_s: float | None) -> dict:
    """The multibody closed loop against the bare CF4 loop, run alternately in this process:
    the median of the per-pair CPU ratios, and the medians of each; and the bare loop with
    the servo's Minv per stage (the floor of an exact servo) over the bare loop."""
    scenario = _scenario(duration_s)
    lagged = _plant_scenario("vehicle", duration_s)
    robot = load_robot()
    closed, bare, floor, vehicle = [], [], [], []

    def bare_loop(with_minverse: bool) -> tuple[float, float]:
        cpu = time.process_time()
        wall = bare_loop_seconds(
            robot, n_steps=scenario.n_steps, integrator="cf4", with_minverse=with_minverse
        )
        return time.process_time() - cpu, wall

    for i in range(repeat):
        _progress(f"interleaved multibody closed loop / bare loop, pair {i + 1} of {repeat}")
        closed.append(_timed(lambda: run_scenario(scenario, plant="multibody", robot=robot)))
        bare.append(bare_loop(False))
        floor.append(bare_loop(True))
        vehicle.append(_timed(lambda: run_scenario(lagged, plant="vehicle", robot=robot)))
    return {
        "vehicle_over_multibody": statistics.median(
            v[0] / c[0] for v, c in zip(vehicle, closed, strict=True)
        ),
        "minv_floor_over_bare": statistics.median(
            f[0] / b[0] for f, b in zip(floor, bare, strict=True)
        ),
        "multibody_over_bare": statistics.median(
            c[0] / b[0] for c, b in zip(closed, bare, strict=True)
        ),
        "closed_cpu_s": statistics.median(c[0] for c in closed),
        "bare_cpu_s": statistics.median(b[0] for b in bare),
        "wall_ratio": statistics.median(c[1] / b[1] for c, b in zip(closed, bare, strict=True)),
    }


def _batch_part(seeds: list[int], duration_s: float | None = None) -> int:
    scenario = _scenario(duration_s)
    run_scenario(scenario, seeds=seeds, log_every=BATCH_LOG_EVERY)
    return len(seeds) * scenario.n_steps


def batch_throughput(n_batch: int, workers: int, duration_s: float | None = None) -> float:
    """Scenario-steps per second of an ``n_batch`` batch split over ``workers`` processes."""
    seeds = list(range(n_batch))
    started = time.perf_counter()
    if workers == 1:
        steps = _batch_part(seeds, duration_s)
    else:
        parts = [seeds[i::workers] for i in range(workers)]
        with ProcessPoolExecutor(max_workers=workers) as pool:
            steps = sum(pool.map(_batch_part, parts, [duration_s] * workers))
    return steps / (time.perf_counter() - started)


_COMPILE_PROBE = """
import dataclasses, json, sys, time
from aero_pin.scenarios import load_scenario
from aero_pin.sim.runner import run_scenario
scenario = dataclasses.replace(load_scenario("paper-exp1"), duration_s=0.5)
excess = 0.0
for plant, seeds in json.loads(sys.argv[1]):
    times = []
    for _ in range(2):
        start = time.perf_counter()
        run_scenario(scenario, plant=plant, seeds=seeds)
        times.append(time.perf_counter() - start)
    excess += times[0] - times[1]
print(json.dumps(excess))
"""


def _probe_runs(plants: tuple[str, ...], batch: bool) -> list[tuple[str, list[int]]]:
    """The probe's runs as ``(plant, seeds)``: one single run per plant, and on the paper
    plant a batch of two as well when ``batch`` (the parallel kernel)."""
    runs = []
    for plant in plants:
        runs.append((plant, [0]))
        if batch and plant == "paper":
            runs.append((plant, [0, 1]))
    return runs


def _probe_first_runs(cache_dir: str | None, runs: list[tuple[str, list[int]]]) -> float:
    """Seconds the first of each of ``runs`` (``(plant, seeds)``, see :func:`_probe_runs`)
    takes in a fresh process beyond the second, summed, with the numba cache in
    ``cache_dir`` (None: the project's own)."""
    env = dict(os.environ)
    if cache_dir is not None:
        env["NUMBA_CACHE_DIR"] = cache_dir
    out = subprocess.run(
        [sys.executable, "-c", _COMPILE_PROBE, json.dumps(runs)],
        env=env,
        capture_output=True,
        text=True,
        check=True,
    )
    return float(json.loads(out.stdout))


def compile_numbers(plants: tuple[str, ...] = tuple(PLANT_NAMES), batch: bool = True) -> dict:
    """The kernels' cold compile time and the time to load them from the cache [s], for the
    kernels that runs on ``plants`` use (with ``batch=False`` the paper plant's single run
    alone, without the parallel batch kernel, which takes longer to compile than the rest
    of the paper kernels)."""
    runs = _probe_runs(plants, batch)
    with tempfile.TemporaryDirectory(prefix="aero-pin-numba-") as empty:
        cold = _probe_first_runs(empty, runs)
    _probe_first_runs(None, runs)  # fill the project's cache if it was empty
    return {"cold": cold, "cache_load": _probe_first_runs(None, runs)}


def help_seconds(repeat: int = 5) -> float:
    """Median wall time of ``aero-pin --help`` in a fresh process [s]."""
    code = "import sys; from aero_pin.cli import main; sys.argv = ['aero-pin', '--help']; main()"
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        subprocess.run([sys.executable, "-c", code], capture_output=True, check=False)
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def sweep_numbers(points: int, duration_s: float | None) -> dict | None:
    """Sweep throughput on Dask at one and two local workers (None when ``points`` is 0)."""
    if points <= 0:
        return None
    from aero_pin.analysis.sweep_throughput import sweep_throughput

    length = 2.0 if duration_s is None else min(2.0, duration_s)
    one = sweep_throughput(points=points, workers=1, duration_s=length)
    two = sweep_throughput(points=points, workers=2, duration_s=length)
    return {
        "points": points,
        "run_s": length,
        "points_per_s_1_worker": one,
        "points_per_s_2_workers": two,
        "speedup_2_over_1": two / one,
    }


def measure(
    repeat: int,
    n_batch: int,
    workers: int,
    duration_s: float | None = None,
    sweep_points: int = 16,
    compile_probe: bool = True,
) -> dict:
    """Every benchmark number, as one JSON-ready dict.

    ``duration_s`` shortens the runs (and the bare loop) for a quick check; the targets are
    defined for the scenario's own 20 s. ``sweep_points`` multibody runs measure the sweep
    throughput at one and two Dask workers (0 skips it). ``compile_probe=False`` skips the
    cold compile of every kernel (``compile_s`` and ``cache_load_s`` are then None).
    """
    repeat = max(MIN_REPEAT, repeat)
    scenario = _scenario(duration_s)
    duration = scenario.duration_s
    load_before = os.getloadavg()
    runs = single_runs(repeat, duration_s)
    ratio = interleaved_ratio(repeat, duration_s)
    compile_s = {"cold": None, "cache_load": None}
    if compile_probe:
        _progress("compile time of the kernels (cold cache and warm cache)")
        compile_s = compile_numbers()
    _progress("aero-pin --help x 5")
    help_s = help_seconds()
    _progress(f"batch of {n_batch} in 1 and {workers} processes")
    batch = {
        "size": n_batch,
        "log_every": BATCH_LOG_EVERY,
        "steps_per_s_1_process": batch_throughput(n_batch, 1, duration_s),
        f"steps_per_s_{workers}_processes": batch_throughput(n_batch, workers, duration_s),
    }
    if sweep_points > 0:
        _progress(f"sweep of {sweep_points} points on 1 and 2 Dask workers")
    sweep = sweep_numbers(sweep_points, duration_s)
    return {
        "scenario": SCENARIO,
        "duration_s": duration,
        "repeat": repeat,
        "cpu_count": os.cpu_count(),
        "loadavg": {"before": list(load_before), "after": list(os.getloadavg())},
        "realtime_factor": {plant: duration / cpu for plant, (cpu, _, _) in runs.items()},
        "wall": {
            "realtime_factor": {plant: duration / wall for plant, (_, wall, _) in runs.items()},
            "multibody_over_bare": ratio["wall_ratio"],
        },
        "cpu_s": {plant: cpu for plant, (cpu, _, _) in runs.items()},
        "peak_memory_mb": {plant: mem for plant, (_, _, mem) in runs.items()},
        "multibody_over_bare": ratio["multibody_over_bare"],
        "vehicle_over_multibody": ratio["vehicle_over_multibody"],
        "interleaved": ratio,
        "batch": batch,
        "batch_steps_per_s": max(v for k, v in batch.items() if k.startswith("steps_per_s")),
        "compile_s": compile_s["cold"],
        "cache_load_s": compile_s["cache_load"],
        "help_s": help_s,
        "sweep": sweep,
        "targets": {
            "realtime_factor": {
                "paper": 300.0,
                "rigid-lumped": 60.0,
                "rigid-exact": 60.0,
                "multibody": 40.0,
                "vehicle": 32.0,  # at most 1.25 x the multibody plant's cost per step
            },
            "multibody_over_bare": 1.5,
            "vehicle_over_multibody": 1.25,
            "batch_steps_per_s": 2.5e6,
            "peak_memory_mb": 300.0,
            "help_s": 0.4,
            "sweep_speedup_2_over_1": 1.7,
        },
    }


def _add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.add_argument(
        "--repeat", type=int, default=3, help=f"runs per timing (median; at least {MIN_REPEAT})"
    )
    parser.add_argument("--batch", type=int, default=1000, help=f"batch size (1 to {MAX_BATCH})")
    parser.add_argument("--workers", type=int, default=os.cpu_count() or 1, help="processes")
    parser.add_argument(
        "--duration", type=float, default=None, help="shorten the runs [s] (quick check only)"
    )
    parser.add_argument(
        "--sweep-points",
        type=int,
        default=16,
        help="multibody runs for the Dask sweep throughput at 1 and 2 workers (0 skips it)",
    )
    parser.add_argument(
        "--no-compile-probe",
        action="store_true",
        help="skip the cold compile of every kernel (about 45 s): compile_s is then null",
    )


def _run(args: argparse.Namespace) -> int:
    require_count(args.repeat, "--repeat", MIN_REPEAT)
    require_count(args.workers, "--workers", 1)
    require_count(args.batch, "--batch", 1)
    require_at_most(args.batch, MAX_BATCH, "--batch", raise_with="measure in several runs")
    require_count(args.sweep_points, "--sweep-points", 0)
    numbers = measure(
        args.repeat,
        args.batch,
        args.workers,
        args.duration,
        args.sweep_points,
        not args.no_compile_probe,
    )
    if args.json:
        print(json.dumps(numbers, indent=2))
        return 0
    for plant, factor in numbers["realtime_factor"].items():
        memory = numbers["peak_memory_mb"][plant]
        print(
            f"{plant:>14}: {factor:7.1f}x real time (CPU; wall "
            f"{numbers['wall']['realtime_factor'][plant]:.1f}x), peak {memory:5.0f} MB "
            "(20 s, 1 kHz, NFTSMC + FTO, full logging)"
        )
    inter = numbers["interleaved"]
    print(
        f"multibody closed loop / bare CF4 loop, interleaved, CPU: "
        f"{numbers['multibody_over_bare']:.1f} (closed {inter['closed_cpu_s']:.2f} s, bare "
        f"{inter['bare_cpu_s']:.2f} s; wall ratio {inter['wall_ratio']:.1f}); the bare loop "
        f"with the servo's Minv per stage: {inter['minv_floor_over_bare']:.2f}"
    )
    if numbers["compile_s"] is not None:
        print(
            f"kernels: cold compile {numbers['compile_s']:.1f} s, loaded from the cache in "
            f"{numbers['cache_load_s']:.2f} s"
        )
    print(f"aero-pin --help {numbers['help_s']:.2f} s wall")
    load = numbers["loadavg"]
    print(f"load average {load['before'][0]:.2f} before, {load['after'][0]:.2f} after")
    batch = numbers["batch"]
    for key, value in batch.items():
        if key.startswith("steps_per_s"):
            print(f"batch of {batch['size']} ({key[12:].replace('_', ' ')}): {value:,.0f} steps/s")
    sweep = numbers["sweep"]
    if sweep is not None:
        print(
            f"sweep of {sweep['points']} multibody runs of {sweep['run_s']:g} s on Dask: "
            f"{sweep['points_per_s_1_worker']:.2f} points/s with 1 worker, "
            f"{sweep['points_per_s_2_workers']:.2f} with 2 ({sweep['speedup_2_over_1']:.2f}x)"
        )
    return 0


COMMAND = Command(
    name="bench",
    help="real-time factors and batch throughput of the closed loop on this machine",
    add_arguments=_add_arguments,
    run=_run,
)
