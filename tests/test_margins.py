"""The margins study: brackets that agree with direct runs, the coarse study containing the
full one, the JSON's schema, the vehicle's physical limit as hover_limit computes it, and
refusals of unknown names."""

from __future__ import annotations

import dataclasses
import json

import pytest

import aero_pin
from aero_pin.analysis.margins import write_margins_outputs
from aero_pin.analysis.margins_report import margins_section, margins_table
from aero_pin.analysis.sweep_envelope import envelope_summary, envelope_text, physical_limit
from aero_pin.exceptions import ConfigError, UnknownNameError
from aero_pin.metrics import SurvivalEnvelope, fault_survival
from aero_pin.robot.hover_limit import hover_limit
from aero_pin.sim.runner import run
from aero_pin.sim.spec import run_spec
from aero_pin.sweep.factors import FACTORS
from aero_pin.sweep.margins import (
    VARIANTS,
    MarginsOutcome,
    margins_document,
    margins_spec,
    run_margins,
)

CHEAP = {"controllers": ["nftsmc + fto"], "factors": ["gust_m_s"], "seeds": (0,)}
"""A cheap configuration: one controller, one factor whose threshold is inside its range
(about 7 m/s for the shipped cascade), one seed: a few 5 s runs per study."""


@pytest.fixture(scope="module")
def cheap_studies(tmp_path_factory):
    """The cheap configuration bisected coarse (1 step) and full (3 steps), in process."""
    robot = aero_pin.load_robot()
    out = {}
    for name, steps in (("coarse", 1), ("full", 3)):
        spec = margins_spec("margins", robot, steps=steps, **CHEAP)
        folder = tmp_path_factory.mktemp(name)
        out[name] = (spec, run_margins(spec, folder, workers=0), folder)
    return out


def test_the_coarse_bracket_contains_the_full_one(cheap_studies):
    coarse = cheap_studies["coarse"][1].brackets["nftsmc + fto"]["gust_m_s"]
    full = cheap_studies["full"][1].brackets["nftsmc + fto"]["gust_m_s"]
    assert None not in (*coarse.values(), *full.values()), (coarse, full)  # inside the range
    assert coarse["survived"] <= full["survived"] < full["failed"] <= coarse["failed"]
    assert full["failed"] - full["survived"] == pytest.approx(20.0 / 2**3)
    assert coarse["failed"] - coarse["survived"] == pytest.approx(20.0 / 2**1)


def test_the_bracket_agrees_with_direct_runs_on_either_side(cheap_studies):
    """Flown directly (run_spec, run, fault_survival), the value the study calls survived
    survives and the one it calls lost is lost."""
    spec, outcome, _ = cheap_studies["full"]
    bracket = outcome.brackets["nftsmc + fto"]["gust_m_s"]
    verdicts = {}
    for side in ("survived", "failed"):
        (case,) = FACTORS["gust_m_s"].apply(spec.scenario, spec.robot, bracket[side])
        assert case.scenario.wind.gust_amplitude_m_s == bracket[side]
        direct = run_spec(case.scenario, "vehicle", "nftsmc", "fto", robot=spec.robot)
        result = run(direct, spec.robot).result
        judged = fault_survival(result, 0.0, SurvivalEnvelope(), spec.robot.thrust_limits_n)
        verdicts[side] = judged.survived
    assert verdicts == {"survived": True, "failed": False}


def test_a_rerun_resumes_from_the_stored_points(cheap_studies):
    spec, outcome, folder = cheap_studies["coarse"]
    again = run_margins(spec, folder, workers=0)
    assert again.counts.computed == 0 and again.counts.reused == outcome.counts.computed
    assert again.brackets == outcome.brackets


def test_a_folder_of_another_study_is_refused(cheap_studies):
    spec, _, folder = cheap_studies["coarse"]
    other = dataclasses.replace(spec, steps=2)
    with pytest.raises(ConfigError, match="holds the points of another sweep spec"):
        run_margins(other, folder, workers=0)


def test_the_json_schema_and_the_report(cheap_studies):
    spec, outcome, folder = cheap_studies["full"]
    document = write_margins_outputs(spec, outcome, folder)
    on_disk = json.loads((folder / "margins.json").read_text())
    assert on_disk == json.loads(json.dumps(document))
    assert set(on_disk) >= {
        "controllers",
        "physical",
        "criteria",
        "factors",
        "seeds",
        "steps",
        "versions",
        "unavailable",
    }
    bracket = on_disk["controllers"]["nftsmc + fto"]["gust_m_s"]
    assert set(bracket) == {"survived", "failed"}
    assert on_disk["factors"]["gust_m_s"]["range"] == [0.0, 20.0]
    assert on_disk["seeds"] == [0] and on_disk["steps"] == 3
    assert on_disk["criteria"]["position_limit_m"] == SurvivalEnvelope().position_limit_m
    assert set(on_disk["versions"]) == {"aero_pin", "numpy", "pinocchio"}
    # the bisection's evaluations, in order: the two ends, then the midpoints
    values = [v for v, _ in on_disk["evaluations"]["nftsmc + fto"]["gust_m_s"]]
    assert values[:3] == [0.0, 20.0, 10.0]
    report = (folder / "report.md").read_text()
    assert margins_table(on_disk) in report
    cell = f"{bracket['survived']:.3g} m/s (lost at {bracket['failed']:.3g} m/s)"
    assert cell in report
    assert (folder / "margins.png").stat().st_size > 0
    assert "(sweeps/x/margins.png)" in margins_section(on_disk, "sweeps/x")


def test_the_physical_limit_is_hover_limits():
    robot = aero_pin.load_robot()
    spec = margins_spec("margins", robot, **CHEAP)
    physical = margins_document(spec, MarginsOutcome())["physical"]
    limit = hover_limit(robot)
    worst = limit.worst_single()
    assert physical["rotor_loss"]["interior_hover"] == worst.largest_loss
    assert physical["rotor_loss"]["least_norm"] == worst.least_norm_loss
    assert physical["rotor_loss"]["survives_total_loss"] == worst.survives_total_loss
    assert physical["hover_limit"] == json.loads(json.dumps(limit.to_json()))
    # the alternating-spin hexarotor: an interior hover for every loss short of total, none at
    # total loss (docs/allocation.md's hand-checked case)
    assert worst.largest_loss == pytest.approx(1.0, abs=1e-9)
    assert not worst.survives_total_loss


def test_the_fault_envelope_states_the_physical_limit():
    """Beside the fault envelope: the vehicle's limit per rotor, hover_limit's numbers, and the
    gap between the controller's worst survived loss and it, in words."""
    robot = aero_pin.load_robot()
    limit = hover_limit(robot, pairs=False)
    rows = [
        {"status": "ok", "fault.rotors": str(k), "fault.loss_fraction": loss, **flags}
        for k in range(1, 7)
        for loss, flags in (
            (0.0, {"nftsmc+fto.survived": True}),
            (0.3, {"nftsmc+fto.survived": True}),
            (0.6, {"nftsmc+fto.survived": k != 2}),
            (1.0, {"nftsmc+fto.survived": False}),
        )
    ]
    summary = envelope_summary(rows, robot, 1.0)
    physical = summary["physical"]
    assert physical == physical_limit(robot)
    for single in limit.single:
        entry = physical["per_rotor"][str(single.rotors[0] + 1)]
        assert entry["interior_hover"] == single.largest_loss
        assert entry["least_norm"] == single.least_norm_loss
    text = envelope_text(summary)
    assert "loses any fraction of its thrust short of all of it (with the rotor gone" in text
    gap = 100 * (limit.worst_single().largest_loss - 0.3)
    assert f"survives 30 % at worst of the losses swept, {gap:.3g} points short" in text


def test_unknown_names_are_refused_in_one_line():
    with pytest.raises(UnknownNameError, match=r"unknown controller 'pid'; known: 'nftsmc \+ fto'"):
        margins_spec("margins", controllers=["pid"])
    with pytest.raises(UnknownNameError, match=r"unknown factor 'wind'; known: motor_time"):
        margins_spec("margins", factors=["wind"])
    with pytest.raises(UnknownNameError, match=r"unknown margins study 'margin'"):
        margins_spec("margin")
    with pytest.raises(ConfigError, match=r"seeds = \[1, 1\]: need distinct seeds"):
        margins_spec("margins", seeds=(1, 1))


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (("--controller", "pid"), "unknown controller 'pid'"),
        (("--factor", "wind"), "unknown factor 'wind'"),
    ],
)
def test_the_command_refuses_unknown_names(cli, tmp_path, args, message):
    done = cli("sweep", "margins", *args, "--workers", "0", "--out", tmp_path / "m")
    assert done.returncode == 2
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and message in lines[0] and "Traceback" not in done.stderr
    assert not (tmp_path / "m").exists() or not any((tmp_path / "m" / "points").glob("*"))


def test_the_margins_options_are_refused_for_a_grid_sweep(cli, tmp_path):
    done = cli("sweep", "fault-envelope-coarse", "--factor", "gust_m_s", "--out", tmp_path / "s")
    assert done.returncode == 2
    assert "--factor" in done.stderr and len(done.stderr.strip().splitlines()) == 1


def test_the_fault_aware_variant_is_one_entry_flown_when_the_run_spec_takes_it():
    variant = VARIANTS["nftsmc + fto + fault-aware"]
    assert variant.options == {"allocation": "fault-aware"}
    import inspect

    takes = "allocation" in inspect.signature(run_spec).parameters
    assert (variant.unavailable() is None) == takes
    if not takes:
        assert "allocation" in variant.unavailable()


def test_with_pairs_swept_the_envelope_states_the_worst_pair_the_vehicle_allows():
    robot = aero_pin.load_robot()
    rows = [
        {
            "status": "ok",
            "fault.rotors": rotors,
            "fault.loss_fraction": loss,
            "nftsmc+fto.survived": loss < 0.5,
        }
        for rotors in ("1", "1+2")
        for loss in (0.0, 0.3, 0.6)
    ]
    summary = envelope_summary(rows, robot, 1.0)
    pairs = hover_limit(robot).pairs
    worst = min(pairs, key=lambda p: p.largest_loss)
    assert summary["physical"]["worst_pair"]["interior_hover"] == worst.largest_loss
    assert summary["physical"]["worst_pair"]["least_norm"] == worst.least_norm_loss
    assert f"keeps one up to {100 * worst.largest_loss:.3g} % at worst" in envelope_text(summary)


def test_the_vehicle_rule_note_is_what_run_spec_warns():
    """The note margins.json keeps (said once, not once per run) is run_spec's own warning,
    word for word, where the rule runs short, and none where it holds."""
    from aero_pin.exceptions import VehicleMarginWarning
    from aero_pin.sweep.margins import margins_scenario, rule_shortfall

    robot = aero_pin.load_robot()
    variant = VARIANTS["nftsmc + fto"]
    for tau, short in ((0.02, False), (0.3, True)):
        (case,) = FACTORS["motor_time_constant_s"].apply(margins_scenario(), robot, tau)
        note = rule_shortfall(variant, robot, case.scenario)
        if not short:
            assert note is None
            run_spec(case.scenario, "vehicle", "nftsmc", "fto", robot=robot)  # no warning
            continue
        with pytest.warns(VehicleMarginWarning) as raised:
            run_spec(case.scenario, "vehicle", "nftsmc", "fto", robot=robot)
        assert note == str(raised[0].message) and "300 ms" in note


def test_a_tilted_rotor_vehicle_s_limit_is_also_stated_tilted():
    """The hextilt's rotors push sideways: its limit at a level hover (lateral force zero) and
    tilted to cancel that force (hover_limit's lateral = "free") differ, and both are stated;
    the gap is taken to the tilted one, which a cascade that steers by tilting can use. A
    coplanar vehicle has one limit (tilted: None)."""
    from aero_pin.analysis.margins_report import margins_table
    from aero_pin.robot import load_hextilt

    hextilt = load_hextilt()
    level = hover_limit(hextilt, pairs=False).worst_single()
    free = hover_limit(hextilt, lateral="free", pairs=False).worst_single()
    physical = physical_limit(hextilt)
    assert physical["interior_hover"] == level.largest_loss < 0.7  # 0.660 (level)
    assert physical["tilted"]["interior_hover"] == free.largest_loss == pytest.approx(1.0)
    assert physical_limit(aero_pin.load_robot())["tilted"] is None
    rows = [
        {"status": "ok", "fault.rotors": str(k), "fault.loss_fraction": loss,
         "nftsmc+fto.survived": loss <= 0.7}
        for k in range(1, 7)
        for loss in (0.0, 0.7, 0.8)
    ]  # fmt: skip
    text = envelope_text(envelope_summary(rows, hextilt, 1.0))
    assert "tilted to cancel the side force its rotors make, it keeps one" in text
    gap = 100 * (free.largest_loss - 0.7)
    assert f"survives 70 % at worst of the losses swept, {gap:.3g} points short" in text
    spec = margins_spec("margins", hextilt, **(CHEAP | {"factors": ["rotor_loss"]}))
    document = margins_document(spec, MarginsOutcome())
    assert document["physical"]["rotor_loss_tilted"]["interior_hover"] == free.largest_loss
    assert "tilted to cancel its side force: interior hover up to 100 %" in margins_table(document)
