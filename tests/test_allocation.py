"""The fault-aware allocation against scipy (lsq_linear, linprog, SLSQP) and the optimality
conditions, on random reachable and unreachable demands, healthy and degraded rotors."""

from __future__ import annotations

import json

import numpy as np
import pytest
from numba import njit
from scipy.optimize import linprog, lsq_linear, minimize

from aero_pin.control.allocation import FaultAwareAllocation
from aero_pin.exceptions import ConfigError, DimensionError
from aero_pin.kernels import allocation as kernels
from aero_pin.params import VehicleParams
from aero_pin.robot import load_robot
from aero_pin.robot.loader import load_robot_from_text
from aero_pin.robot.sidecar import format_sidecar
from aero_pin.robot.urdf_generator import default_sidecar, generate_urdf

SEEDS = range(120)


def build(params: VehicleParams):
    return load_robot_from_text(generate_urdf(params), format_sidecar(default_sidecar(params)))


@pytest.fixture(
    scope="module", params=["hexarotor", "octorotor", "quadrotor", "hextilt", "hextilt-free"]
)
def alloc(request):
    """The allocation of each vehicle; the hextilt holds its lateral force by default (rank
    6), and ``hextilt-free`` is the same vehicle with the four rows only."""
    if request.param == "hexarotor":
        robot = load_robot()
    elif request.param.startswith("hextilt"):
        from aero_pin.robot import load_hextilt

        robot = load_hextilt()
    else:
        robot = build(VehicleParams(rotor_count=8 if request.param == "octorotor" else 4))
    lateral = "free" if request.param == "hextilt-free" else "auto"
    return FaultAwareAllocation(robot.allocation, robot.thrust_limits_n, lateral=lateral)


def random_rho(rng, n):
    rho = rng.uniform(0.3, 1.0, n)
    if n > 4 and rng.random() < 0.5:
        rho[rng.integers(n)] = 0.0 if rng.random() < 0.5 else rng.uniform(0.0, 0.1)
    return rho


def least_norm_kkt_gap(B, c, lo, hi, tol=1e-7):
    """Largest violation of the optimality conditions of min |c|^2 s.t. B c = v, lo <= c <= hi:
    c + B^T lam = mu, mu_j >= 0 at lower bounds, <= 0 at upper, 0 on free rotors."""
    free = (c > lo + tol) & (c < hi - tol)
    lam = (
        np.linalg.lstsq(-B[:, free].T, c[free], rcond=None)[0]
        if free.any()
        else np.zeros(B.shape[0])
    )
    mu = c + B.T @ lam
    gap = np.abs(mu[free]).max(initial=0.0)
    at_lo, at_hi = (c <= lo + tol) & ~free, (c >= hi - tol) & ~free
    gap = max(gap, (-mu[at_lo]).max(initial=0.0), mu[at_hi].max(initial=0.0))
    return gap


def test_healthy_unsaturated_is_the_pseudo_inverse():
    robot = load_robot()
    alloc = FaultAwareAllocation(robot.allocation, robot.thrust_limits_n)
    pinv = np.linalg.pinv(robot.allocation[[2, 3, 4, 5]])
    weight = robot.total_mass_kg * robot.gravity_m_s2
    rng = np.random.default_rng(7)
    for _ in range(50):
        v = np.array([weight, *rng.normal(0, 0.5, 2), rng.normal(0, 0.02)])
        assert np.all((pinv @ v > 0) & (pinv @ v < 15))  # inside the box
        res = alloc(v)
        assert res.converged
        np.testing.assert_allclose(res.thrusts_n, pinv @ v, rtol=0, atol=1e-12)


def test_reachable_demands_are_met_exactly_with_the_least_norm_commands(alloc):
    """Every solved row met (the four demands, and the lateral force when it is held), with
    the least-norm commands that meet them."""
    n, lo, hi = alloc.n_rotors, alloc.t_min, alloc.t_max
    met = 0
    for seed in SEEDS:
        rng = np.random.default_rng(seed)
        rho = random_rho(rng, n)
        B = alloc.solved_rows * rho
        c0 = rng.uniform(lo, hi)
        v = (alloc.rows * rho) @ c0
        t = alloc.targets(v[None, :])[0]
        box = list(zip(lo, hi, strict=True))
        if alloc.holds_lateral and linprog(np.zeros(n), A_eq=B, b_eq=t, bounds=box).status:
            continue  # the held lateral force cannot be met inside the box: not reachable
        met += 1
        res = alloc(v, rho)
        c = res.thrusts_n
        assert res.converged
        assert np.all(c >= lo) and np.all(c <= hi)
        np.testing.assert_allclose(B @ c, t, rtol=0, atol=1e-9 * (1 + np.abs(t).max()))
        assert least_norm_kkt_gap(B, c, lo, hi) < 1e-7
        if seed % 12 == 0:  # a general QP solver finds the same commands
            ref = minimize(
                lambda x: x @ x,
                c0,
                jac=lambda x: 2 * x,
                constraints=[
                    {"type": "eq", "fun": lambda x, B=B, t=t: B @ x - t, "jac": lambda x, B=B: B}
                ],
                bounds=box,
                method="SLSQP",
                options={"ftol": 1e-14, "maxiter": 500},
            )
            np.testing.assert_allclose(c, ref.x, atol=1e-5)
    assert met >= 20, met


def test_unreachable_demands_keep_thrust_roll_pitch_first_then_yaw(alloc):
    n, lo, hi = alloc.n_rotors, alloc.t_min, alloc.t_max
    W1 = np.diag(alloc.weights[:3])
    for seed in SEEDS:
        rng = np.random.default_rng(1000 + seed)
        rho = random_rho(rng, n)
        B = alloc.rows * rho
        v = B @ rng.uniform(lo, hi) + rng.normal(0, 1, 4) * np.array([30.0, 5.0, 5.0, 2.0])
        res = alloc(v, rho)
        c = res.thrusts_n
        assert res.converged
        assert np.all(c >= lo) and np.all(c <= hi)
        # level 0: the box-constrained least squares of (U_z, tau_x, tau_y) is unique in B1 c
        ref = lsq_linear(W1 @ B[:3], W1 @ v[:3], bounds=(lo, hi), method="bvls", tol=1e-14)
        np.testing.assert_allclose(B[:3] @ c, B[:3] @ ref.x, atol=1e-7)
        # level 1: yaw as close as it gets with level 0 held
        held = B[:3] @ c
        span = [
            linprog(sign * B[3], A_eq=B[:3], b_eq=held, bounds=list(zip(lo, hi, strict=True))).fun
            * sign
            for sign in (1.0, -1.0)
        ]
        assert B[3] @ c == pytest.approx(np.clip(v[3], span[0], span[1]), abs=1e-7)
        if alloc.holds_lateral and seed % 6 == 0:  # level 2: the lateral force, rows held
            lateral, target = alloc.lateral_rows * rho, alloc.targets(v[None, :])[0, 4:]
            gap = lambda x, L=lateral, f=target: float(np.sum((L @ x - f) ** 2))  # noqa: E731
            ref = minimize(
                gap,
                c,
                constraints=[{"type": "eq", "fun": lambda x, B=B, h=B @ c: B @ x - h}],
                bounds=list(zip(lo, hi, strict=True)),
                method="SLSQP",
                options={"ftol": 1e-15, "maxiter": 500},
            )
            assert gap(c) <= gap(ref.x) + 1e-6


def test_dead_rotors_get_their_lower_limit_and_no_thrust():
    robot = load_robot()
    alloc = FaultAwareAllocation(robot.allocation, robot.thrust_limits_n)
    weight = robot.total_mass_kg * robot.gravity_m_s2
    for k in range(6):
        rho = np.ones(6)
        rho[k] = 0.0
        res = alloc([weight, 0.0, 0.0, 0.0], rho)
        assert res.thrusts_n[k] == robot.thrust_limits_n[0][k]
        # T_k = T_(k+3) on the alternating hexarotor, so the opposite rotor stops too
        assert res.thrusts_n[(k + 3) % 6] == pytest.approx(0.0, abs=1e-9)
        np.testing.assert_allclose(res.achieved, [weight, 0, 0, 0], atol=1e-9)


def test_the_kernel_runs_inside_other_compiled_code():
    robot = load_robot()
    rows = np.ascontiguousarray(robot.allocation[[2, 3, 4, 5]])
    lo, hi = robot.thrust_limits_n
    weight = robot.total_mass_kg * robot.gravity_m_s2

    @njit
    def loop(rows, lo, hi, demand, rho):
        n = rows.shape[1]
        w = np.empty((kernels.work_rows(n, rows.shape[0]), n))
        iw = np.empty((2, n), dtype=np.int64)
        out = np.empty((demand.shape[0], n))
        weights = np.array([1.0, 3.0, 3.0, 3.0])
        levels = np.array([0, 0, 0, 1])
        for b in range(demand.shape[0]):
            kernels.allocate_into(
                rows, rho, lo, hi, demand[b], weights, levels, np.zeros(n), out[b], w, iw
            )
        return out

    demand = np.array([[weight, 0.1 * i, 0.0, 0.0] for i in range(5)])
    out = loop(rows, lo, hi, demand, np.ones(6))
    ref = FaultAwareAllocation(robot.allocation, robot.thrust_limits_n, weights=(1, 3, 3, 3))
    np.testing.assert_allclose(out, ref.batch(demand), atol=0)


def test_bench_script_writes_its_timings(tmp_path):
    from aero_pin.analysis import allocation_bench

    allocation_bench.main(["--out", str(tmp_path), "--calls", "200"])
    data = json.loads((tmp_path / "allocation_bench.json").read_text())
    assert set(data["us_per_call"]) == {"healthy", "dead_rotor", "unreachable"}
    assert all(0 < t < 1e4 for t in data["us_per_call"].values())


def test_bad_input_gets_one_line_errors():
    robot = load_robot()
    lo, hi = robot.thrust_limits_n
    alloc = FaultAwareAllocation(robot.allocation, (lo, hi))
    with pytest.raises(DimensionError, match=r"need \(6, n\) with 4 <= n <= 12"):
        FaultAwareAllocation(np.zeros((6, 3)), (np.zeros(3), np.ones(3)))
    with pytest.raises(ConfigError, match=r"need min < max"):
        FaultAwareAllocation(robot.allocation, (hi, lo))
    with pytest.raises(ConfigError, match=r"levels = .*need 4 integers >= 0"):
        FaultAwareAllocation(robot.allocation, (lo, hi), levels=(0, 0, 1))
    with pytest.raises(ConfigError, match=r"effectiveness = .*must be in \[0, 1\]"):
        alloc([40.0, 0, 0, 0], [1, 1, 1, 1, 1, 1.5])
    with pytest.raises(DimensionError, match=r"effectiveness has shape \(5,\); need \(6,\)"):
        alloc([40.0, 0, 0, 0], np.ones(5))
    with pytest.raises(DimensionError, match=r"demand"):
        alloc([40.0, 0, 0])


def test_a_vehicle_that_can_push_sideways_holds_its_lateral_force():
    """The hextilt (tilted rotors, rank 6): healthy, its commands are the least-norm ones;
    after a 50 % loss of any rotor in hover the lateral force stays the healthy vehicle's,
    where the four-row allocation lets it grow to about 3 N (docs/allocation.md)."""
    from aero_pin.control.allocation import holds_lateral
    from aero_pin.robot import load_hextilt

    robot = load_hextilt()
    lo, hi = robot.thrust_limits_n
    held = FaultAwareAllocation(robot.allocation, (lo, hi))
    free = FaultAwareAllocation(robot.allocation, (lo, hi), lateral="free")
    assert held.holds_lateral and not free.holds_lateral
    rows4 = robot.allocation[[2, 3, 4, 5]]
    v = np.array([robot.total_mass_kg * robot.gravity_m_s2, 0.05, -0.03, 0.01])
    np.testing.assert_allclose(held(v).thrusts_n, np.linalg.pinv(rows4) @ v, atol=1e-10)
    healthy_lateral = robot.allocation[[0, 1]] @ np.linalg.pinv(rows4) @ v
    for k in range(6):
        rho = np.ones(6)
        rho[k] = 0.5
        a, b = held(v, rho), free(v, rho)
        np.testing.assert_allclose(a.achieved, v, atol=1e-9)
        np.testing.assert_allclose(a.lateral_n, healthy_lateral, atol=1e-9)
        assert np.linalg.norm(b.lateral_n - healthy_lateral) > 1.0  # the four rows let it go
    coplanar = load_robot().allocation
    assert not holds_lateral(coplanar) and holds_lateral(robot.allocation)
    with pytest.raises(ConfigError, match=r"lateral = 'hold': .*cannot push sideways"):
        holds_lateral(coplanar, "hold")
    with pytest.raises(ConfigError, match=r"lateral = 'sideways'; allowed: auto, free, hold"):
        holds_lateral(coplanar, "sideways")
