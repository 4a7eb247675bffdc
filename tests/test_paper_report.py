"""``aero-pin paper`` end to end, and the claims logic on hand-made metrics."""

from __future__ import annotations

import json

import pytest

from aero_pin.analysis.claims_comparison import comparison_claims
from aero_pin.analysis.claims_facts import scenario_facts
from aero_pin.analysis.claims_rules import (
    DEPENDS,
    NOT_REPRODUCED,
    REPRODUCED,
    Tolerance,
    about,
    judge,
)
from aero_pin.scenarios import load_scenario

# Tests that share the session's reproduce run (conftest.reproduced_borinot) run on one
# xdist worker, so the main job runs once.
pytestmark = pytest.mark.xdist_group("reproduce")


@pytest.fixture(scope="module")
def paper_out(reproduced_borinot):
    """The paper study of the main job (the same command ``aero-pin paper`` runs)."""
    return reproduced_borinot / "paper"


def test_paper_writes_all_figures_and_an_audit(paper_out):
    names = sorted(p.name for p in paper_out.glob("fig*.png"))
    assert [n[:5] for n in names] == [f"fig{i:02d}" for i in range(2, 12)]
    claims = json.loads((paper_out / "claims.json").read_text())
    assert len(claims) >= 15
    assert {c["verdict"] for c in claims} <= {REPRODUCED, NOT_REPRODUCED, DEPENDS}
    assert all(c["measured"] and c["why"] for c in claims)
    for c in claims:  # every verdict is computed from the numbers and the rule it carries
        tolerance = Tolerance.from_dict(c["tolerance"])
        assert c["rule"] == tolerance.rule
        assert judge(tolerance, c["claimed_value"], c["measured_value"]) == c["verdict"]
    text = (paper_out / "claims.md").read_text()
    assert all(c["id"] in text and c["tolerance_text"] in text for c in claims)


def test_claimed_figures_are_the_metrics_of_the_runs(paper_out):
    """The audit quotes the run metrics, not numbers of its own."""
    claims = {c["id"]: c for c in json.loads((paper_out / "claims.json").read_text())}
    runs = json.loads((paper_out / "paper.json").read_text())["runs"]
    theta = runs["paper-exp1"]["nftsmc + fto"]["channels"]["theta"]
    pitch = theta["settling_time_before_onset_s"]
    assert f"exp1 {pitch:.3g} s" in claims["exp1-attitude-settling"]["measured"]
    assert claims["exp1-attitude-settling"]["measured_value"] == pitch
    verdict = "reproduced" if abs(pitch - 1.7) <= 0.25 * 1.7 else "not reproduced"
    assert claims["exp1-attitude-settling"]["verdict"] == verdict


def test_about_and_comparison_rules():
    band = about()
    assert judge(band, 1.7, 1.48) == REPRODUCED  # 13 % off
    assert judge(band, 1.7, 1.2) == NOT_REPRODUCED  # 29 % off
    assert judge(band, 2.5, None) == NOT_REPRODUCED  # never happened


def _metrics(**per_channel):
    keys = (
        "overshoot_pct",
        "settling_time_s",
        "settling_time_before_onset_s",
        "recovery_time_s",
        "chattering_hf_rms",
        "peak_deviation_after_onset",
    )
    return {
        "channels": {
            ch: {k: per_channel.get(ch, {}).get(k, 0.0) for k in keys}
            for ch in ("x", "y", "z", "theta")
        }
    }


def test_chattering_comparison_needs_every_channel_in_both_experiments():
    quiet = _metrics(**{ch: {"chattering_hf_rms": 0.01} for ch in "xyz"})
    loud = _metrics(**{ch: {"chattering_hf_rms": 0.4} for ch in "xyz"})
    runs = {e: {"nftsmc + fto": quiet, "smc + none": loud} for e in ("paper-exp1", "paper-exp2")}
    facts = scenario_facts(load_scenario("paper-exp1"))

    def chattering(sweep):
        claims = comparison_claims(runs, sweep, "nftsmc + fto", "smc + none", facts)
        return {c.id: c for c in claims}["vs-smc-chattering"].verdict

    assert chattering({"c x 1": loud}) == REPRODUCED
    runs["paper-exp2"] = {"nftsmc + fto": loud, "smc + none": quiet}
    assert chattering({"c x 1": loud}) == DEPENDS  # holds at the swept setting only
    runs["paper-exp1"] = {"nftsmc + fto": loud, "smc + none": quiet}
    assert chattering({"c x 1": quiet}) == NOT_REPRODUCED
