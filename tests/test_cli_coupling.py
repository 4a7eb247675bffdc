"""``aero-pin coupling`` end to end: the files it writes hold the study's numbers (run in this
process, ``tests.conftest.cli``; its entry point runs in a subprocess in test_bad_input)."""

from __future__ import annotations

import json

import pytest


def test_coupling_command_writes_json_and_figure(tmp_path, cli):
    out = tmp_path / "out"
    result = cli("coupling", "--out", str(out))
    assert result.returncode == 0, result.stderr
    summary = json.loads((out / "coupling.json").read_text())
    assert (out / "coupling.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    head = summary["headline"]
    # static pitch moments from hand statics (see test_coupling): 0.45475 -> -0.37132 N m
    assert head["exact_pitch_moment_range_n_m"] == pytest.approx(0.826062, abs=1e-5)
    assert head["exact_range_over_lumped_peak_torque_reading"] == pytest.approx(
        0.826062 / 0.18, abs=1e-4
    )
    assert summary["robot"] == "aero_pin_hexarotor"
    assert not list(out.glob(".*.tmp"))


def test_coupling_command_writes_a_report_that_quotes_its_json(tmp_path, cli):
    from aero_pin.analysis.lost import holes

    out = tmp_path / "out"
    assert cli("coupling", "--robot", "borinot", "--out", str(out)).returncode == 0
    summary = json.loads((out / "coupling.json").read_text())
    report = (out / "report.md").read_text()
    assert report.startswith("# The lumped arm term against the exact coupling")
    assert "robot **borinot_flynig_arm_2**" in report and "**Headline.**" in report
    assert f"**{summary['headline']['exact_pitch_moment_range_n_m']:.3f} N m**" in report
    assert "| axis | exact peak |" in report and "![coupling](coupling.png)" in report
    assert holes(report) == []
    page = (out / "report.html").read_text()  # the HTML twin, the figure inline
    assert "<table>" in page and page.count("data:image/png;base64,") == 1
