"""``aero-pin bench`` runs headless and reports consistent numbers (a smoke test, not a timing)."""

from __future__ import annotations

import json

from tests.conftest import run_cli


def test_bench_json_has_every_number_and_they_agree(tmp_path):
    done = run_cli(
        "bench",
        "--json",
        "--duration",
        "0.5",
        "--batch",
        "4",
        "--repeat",
        "3",  # the least it takes (below is refused, not raised)
        "--workers",
        "2",
        "--sweep-points",
        "0",
        "--no-compile-probe",  # tested apart, on the paper kernels alone
        cwd=tmp_path,
        timeout=300,
    )
    assert done.returncode == 0, done.stderr
    numbers = json.loads(done.stdout)
    plants = {"paper", "rigid-lumped", "rigid-exact", "multibody", "vehicle"}
    assert set(numbers["realtime_factor"]) == set(numbers["wall"]["realtime_factor"]) == plants
    assert numbers["repeat"] >= 3  # medians of at least three runs
    for plant in plants:  # the real-time factor is the run's duration over its CPU time
        cpu = numbers["cpu_s"][plant]
        assert numbers["realtime_factor"][plant] == numbers["duration_s"] / cpu
    inter = numbers["interleaved"]
    assert inter["closed_cpu_s"] > inter["bare_cpu_s"] > 0
    assert inter["minv_floor_over_bare"] > 0
    assert numbers["multibody_over_bare"] == inter["multibody_over_bare"] > 1
    assert numbers["vehicle_over_multibody"] == inter["vehicle_over_multibody"] > 0
    assert len(numbers["loadavg"]["before"]) == len(numbers["loadavg"]["after"]) == 3
    assert numbers["batch_steps_per_s"] >= numbers["batch"]["steps_per_s_1_process"]
    assert "aero-pin bench:" in done.stderr  # progress goes to stderr, JSON alone on stdout
    assert all(0 < m < 2000 for m in numbers["peak_memory_mb"].values())
    assert numbers["batch"]["steps_per_s_2_processes"] > 0
    assert numbers["compile_s"] is None and numbers["cache_load_s"] is None  # skipped
    assert 0 < numbers["help_s"] < 30
    assert set(numbers["targets"]["realtime_factor"]) == plants


def test_a_cold_cache_compiles_and_a_warm_one_loads():
    from aero_pin.analysis.bench import compile_numbers

    # the paper plant's single run only: its kernels (the serial loop, the laws, the
    # observers) are enough to tell a compile from a load, and the parallel batch kernel
    # would more than double the cold compile this test waits for
    numbers = compile_numbers(plants=("paper",), batch=False)
    # the paper kernels take seconds to compile and a fraction of a second to load
    assert numbers["cold"] > 2.0
    assert numbers["cold"] > 5 * max(numbers["cache_load"], 0.01)  # differences: may be < 0
