"""Report text says what happened: a lost run is named lost (time and reason) in every cell
and clause, none of its numbers is quoted as a performance, and no sentence has a hole."""

from __future__ import annotations

import re

import pytest

from aero_pin.analysis.controller_variants import VARIANTS, variants_conclusion
from aero_pin.analysis.fidelity_report import (
    fidelity_conclusion,
    fidelity_section,
    variants_table,
)
from aero_pin.analysis.lost import holes, is_lost, lost_at_s, lost_reason, lost_text
from aero_pin.analysis.sweep_envelope import envelope_text
from aero_pin.scenarios import load_scenario
from aero_pin.scenarios.document import scenario_document

TILTED = (
    "diverged: the vehicle tilted 94 deg from upright by t = 3.6 s (the envelope allows 90 deg)"
)
LOST_FINAL_M = 7.3217  # what a flipped run's "final error" would read (7.32e+03 mm)


def _plant(final_m: float, lost: bool = False) -> dict:
    channel = {
        "settling_time_s": 2.5,
        "peak_deviation_after_onset": final_m * 4,
        "final_error": final_m,
        "oscillation": {"amplitude": 0.0, "frequency_hz": None, "growing": False},
        "not_applicable": {},
    }
    return {
        "channels": {c: dict(channel) for c in ("x", "y", "z", "theta")},
        "estimation_vs_true_gamma": {"theta": {"rms_error_after_onset": 0.5}},
        "rotors": {"fraction_of_samples_saturated": 0.01},
        "complete": not lost,
        "status": TILTED if lost else "ok",
        "onset_s": 8.0,
        "stopped_at_s": 3.6 if lost else 20.0,
    }


def _document(lost: dict[tuple[str, str, str], bool]) -> dict:
    """A fidelity.json with every run complete except the (scenario, pair, plant) in ``lost``."""
    runs = {}
    for scenario in ("paper-exp1", "paper-exp2"):
        for pair in ("nftsmc + fto", "smc + none"):
            plants = {
                plant: _plant(
                    LOST_FINAL_M if lost.get((scenario, pair, plant)) else 0.004,
                    lost.get((scenario, pair, plant), False),
                )
                for plant in ("paper", "rigid-lumped", "rigid-exact", "multibody")
            }
            gap = {c: {"peak_deviation_after_onset": 0.0, "final_error": 0.0} for c in "x theta"}
            runs[f"{scenario}/{pair}"] = {
                "plants": plants,
                "gaps": {"rigid-lumped_minus_multibody": {"x": gap["x"], "theta": gap["x"]}},
            }
    return {
        "robot": "r",
        "robot_origin": "default",
        "paper_plant": "the paper's model",
        "scenarios": {s: scenario_document(load_scenario(s)) for s in ("paper-exp1", "paper-exp2")},
        "runs": runs,
        "figures": [],
    }


COUPLING = {
    "headline": {"exact_pitch_moment_range_n_m": 0.83},
    "lumped_term": {"amplitude": 0.18, "start_s": 8.0, "end_s": 11.0},
}


def test_the_lost_run_helpers_read_time_and_reason_from_the_status():
    m = {"complete": False, "status": TILTED}
    assert is_lost(m) and lost_at_s(m) == 3.6
    assert lost_reason(m) == "the vehicle tilted 94 deg from upright"
    assert lost_text(m) == "lost at 3.6 s (the vehicle tilted 94 deg from upright)"
    # a sweep point's reason wraps the exception's message; the recorded time wins
    wrapped = {
        "complete": False,
        "status": "diverged: simulation diverged: non-finite state by t = 1.25 s; kept 9 samples",
        "stopped_at_s": 1.2,
    }
    assert lost_text(wrapped) == "lost at 1.2 s (non-finite state)"
    assert not is_lost({"complete": True, "status": "ok"}) and not is_lost({})


def test_a_lost_multibody_run_is_named_in_every_cell_and_clause():
    document = _document({("paper-exp1", "smc + none", "multibody"): True})
    text, headline = fidelity_section({"document": document}, [], COUPLING)
    row = next(
        line for line in text.splitlines() if line.startswith("| paper-exp1/smc + none | multibody")
    )
    cells = [c.strip() for c in row.strip("|").split("|")]
    assert cells[2] == "**lost at 3.6 s (the vehicle tilted 94 deg from upright)**"
    assert cells[3:] == ["**lost at 3.6 s**"] * 7  # every metric cell, none a number
    conclusion = text.split("**Conclusion.**")[1].split("\n")[0]
    assert (
        "the SMC baseline is **lost** in paper-exp1 lost at 3.6 s (the vehicle tilted 94 deg "
        "from upright); which the rigid-lumped plant does not predict" in conclusion
    )
    # the rest of the SMC's runs are still compared, and said to be only those
    assert "holds position within 1 cm in paper-exp2 after the fault" in conclusion
    # the lost run's metres of "final error" appear nowhere, in the text or the headline
    assert "7.32" not in text and "29.3" not in text
    assert headline["paper-exp1/smc + none"]["multibody_x_final_error_m"] is None
    assert headline["paper-exp1/smc + none"]["multibody_outcome"].startswith("lost at 3.6 s")
    assert holes(text) == []


def test_every_run_lost_still_reads_as_sentences():
    """A robot with an arm too weak for the scenario: every rotorcraft run is lost."""
    everything = {
        (s, p, plant): True
        for s in ("paper-exp1", "paper-exp2")
        for p in ("nftsmc + fto", "smc + none")
        for plant in ("rigid-lumped", "rigid-exact", "multibody")
    }
    document = _document(everything)
    text, _ = fidelity_section({"document": document}, [], COUPLING)
    conclusion = fidelity_conclusion(document, COUPLING)
    assert conclusion.count("**lost**") == 2 and "the rigid-lumped plant loses it too" in conclusion
    assert "holds position" not in conclusion and "7.32" not in text
    assert holes(text) == []


def test_a_lumped_plant_lost_where_the_truth_flies_is_too_pessimistic():
    document = _document({("paper-exp2", "nftsmc + fto", "rigid-lumped"): True})
    conclusion = fidelity_conclusion(document, None)
    assert (
        "in paper-exp2 the rigid-lumped plant is lost at 3.6 s (the vehicle tilted 94 deg "
        "from upright) where the truth flies, too pessimistic" in conclusion
    )
    assert "7.32" not in conclusion and holes(conclusion) == []


def test_a_run_that_ends_before_the_onset_is_not_said_to_be_after_the_fault():
    document = _document({})
    for run in document["runs"].values():
        for m in run["plants"].values():
            m["onset_s"] = None
            for ch in m["channels"].values():
                ch["peak_deviation_after_onset"] = None
                ch["not_applicable"] = {"peak_deviation_after_onset": "no onset"}
    text, _ = fidelity_section({"document": document}, [], COUPLING)
    assert "after the fault" not in text.split("**Conclusion.**")[1].split("\n")[0]
    assert "at the end of the run (it ends before any fault or arm motion)" in text
    row = next(line for line in text.splitlines() if "| paper-exp2/smc + none | multibody" in line)
    assert "never" not in row and row.count("n/a") == 3


def _variants(lost_names: set[str]) -> dict:
    peaks = dict(zip((v[0] for v in VARIANTS), (0.02, 0.03, 0.064, 0.021, 0.064), strict=True))
    out = {}
    for controller in ("nftsmc", "smc"):
        out[controller] = {}
        for name, peak in peaks.items():
            lost = name in lost_names
            out[controller][name] = {
                "complete": not lost,
                "status": TILTED if lost else "ok",
                "stopped_at_s": 3.6 if lost else 8.0,
                "position_error_peak_m": 9.0 if lost else peak,
                "position_error_rms_m": peak / 2,
                "attitude_error_peak_rad": 0.001,
                "rotor_margin_min_n": 3.0,
                "observer_pitch_estimate_rms_rad_s2": 1.0,
            }
    return out


def test_a_lost_variant_is_named_and_never_ranked():
    variants = _variants({"observer only"})
    text = variants_conclusion(variants)
    # the best complete variant, with the paper's choice lost: no ratio against it
    assert "the best is **exact feed-forward + observer** (peak position error 21 mm" in text
    assert "the observer only variant is lost at 3.6 s (the vehicle tilted 94 deg" in text
    assert "9e+03" not in text and "x smaller" not in text
    table = variants_table(variants)
    row = next(line for line in table.splitlines() if "| nftsmc | observer only |" in line)
    assert row.count("**lost at 3.6 s**") == 5 and "9e+03" not in row
    everything = variants_conclusion(_variants({v[0] for v in VARIANTS}))
    assert "every variant is **lost**" in everything and holes(everything) == []


def _envelope(largest: dict) -> dict:
    return {
        "pairs": {
            "nftsmc+fto": {
                "8": {
                    "largest_loss_survived": largest,
                    "total_loss": {
                        k: {"survived": False, "reason": "tilted", "final_yaw_rate_rad_s": None}
                        for k in largest
                    },
                }
            }
        }
    }


def test_the_envelope_headline_has_no_dash_where_a_loss_belongs():
    none = envelope_text(_envelope({"1": None, "2": None}))
    assert "no loss of any single rotor is survived" in none and holes(none) == []
    some = envelope_text(_envelope({"1": 0.5, "2": None}))
    assert "50 % (rotor 1) at best and rotor 2 survives none of the losses swept" in some
    assert holes(some) == []


@pytest.mark.parametrize(
    "text",
    [
        "is - (rotor 1) at best",
        "lost with 6 of the rotors gone",
        "a final error of None mm",
        "peak nan mrad",
        "after the onset () the",
        "worst {value}",
        "position ; and",
    ],
)
def test_the_hole_finder_finds_placeholders(text):
    assert holes(text), text


@pytest.mark.xdist_group("reproduce")  # shares the session's reproduce run (conftest)
def test_a_real_report_has_no_holes(reproduced_borinot):
    report = (reproduced_borinot / "report.md").read_text()
    assert holes(report) == []
    assert re.search(r"\| outcome \|", report)  # the fidelity table states each run's outcome
    page = (reproduced_borinot / "report.html").read_text()
    assert page.count("data:image/png;base64,") == report.count("![") + report.count("<img ")


def test_the_fidelity_command_report_stands_alone():
    from aero_pin.analysis.fidelity import fidelity_report

    document = _document({("paper-exp2", "nftsmc + fto", "multibody"): True})
    text = fidelity_report(document)
    assert text.startswith("# Model fidelity") and "**Conclusion.**" in text
    assert "| paper-exp2/nftsmc + fto | multibody | **lost at 3.6 s" in text
    assert "coupling study" not in text  # no sentence about a study this command did not run
    assert holes(text) == []


def test_the_summary_opens_with_the_findings_and_names_a_lost_run():
    from aero_pin.analysis.fidelity_report import fidelity_headline, pair_clauses
    from aero_pin.analysis.report_summary import summary_section

    document = _document({("paper-exp1", "smc + none", "multibody"): True})
    summary = {
        "coupling": {
            "exact_pitch_moment_range_n_m": 0.83,
            "lumped_peak_torque_reading_n_m": 0.18,
            "lumped_peak_paper_reading_n_m": 0.056,
            "exact_range_over_lumped_peak_torque_reading": 4.6,
            "exact_range_over_lumped_peak_paper_reading": 14.8,
        },
        "paper_claims": {
            "total": 16,
            "reproduced": 3,
            "not_reproduced": 9,
            "depends_on_unstated_choice": 4,
        },
        "fidelity": fidelity_headline(document["runs"]),
        "fidelity_findings": pair_clauses(document),
    }
    text = summary_section(summary, ["fig02_observer_x.png", "fig04_exp1_x.png"])
    assert text.startswith("## Summary")
    assert "changes by 0.830 N m" in text and "Of its 16 quantitative claims 3 reproduce" in text
    assert "3 of 4 runs fly to the end" in text
    assert "**lost**: paper-exp1/smc + none lost at 3.6 s (the vehicle tilted 94 deg" in text
    assert 'src="paper/fig04_exp1_x.png"' in text and 'src="coupling/coupling.png"' in text
    assert "7.32" not in text and holes(text) == []


def _weak_arm_robot():
    """The toolkit's hexarotor with an arm of 10 g point masses: a nearly weightless arm."""
    import dataclasses

    from aero_pin.params import ArmParams, VehicleParams
    from aero_pin.sweep.point_specs import generated_robot

    arm = dataclasses.replace(ArmParams(), elbow_mass_kg=0.005, tip_mass_kg=0.005)
    return generated_robot(dataclasses.replace(VehicleParams(), arm=arm))


@pytest.mark.parametrize("which", ["default", "borinot", "weak arm"])
def test_the_coupling_report_has_no_holes_for_any_robot(which, tmp_path):
    from aero_pin.analysis.coupling_report import write_coupling_report
    from aero_pin.analysis.reproduce import coupling_section
    from aero_pin.robot.source import resolve_robot

    robot = _weak_arm_robot() if which == "weak arm" else resolve_robot(which)
    summary = write_coupling_report(robot, tmp_path, load_scenario("paper-exp1"))
    report = (tmp_path / "report.md").read_text()
    assert holes(report) == [] and holes(coupling_section(summary)) == []
    assert f"arm mass {summary['arm_mass_kg']:.3g} kg" in report
    if which == "weak arm":
        assert summary["arm_mass_kg"] == pytest.approx(0.01, abs=1e-9)
        assert "almost all static" in report  # 10 g of arm: its weight, not its inertia


def test_the_html_twin_holds_the_tables_and_the_figures_inline(tmp_path):
    import base64
    import struct
    import zlib

    from aero_pin.analysis.report_html import write_report_html

    def png(width: int, height: int) -> bytes:
        def chunk(kind: bytes, data: bytes) -> bytes:
            return (
                struct.pack(">I", len(data))
                + kind
                + data
                + struct.pack(">I", zlib.crc32(kind + data))
            )

        header = struct.pack(">IIBBBBB", width, height, 8, 0, 0, 0, 0)
        rows = zlib.compress(b"".join(b"\x00" + b"\x80" * width for _ in range(height)))
        return (
            b"\x89PNG\r\n\x1a\n"
            + chunk(b"IHDR", header)
            + chunk(b"IDAT", rows)
            + chunk(b"IEND", b"")
        )

    (tmp_path / "fig").mkdir()
    figure = png(3, 2)
    (tmp_path / "fig" / "a.png").write_bytes(figure)
    (tmp_path / "report.md").write_text(
        "# A study\n\n**Conclusion.** It holds.\n\n| run | outcome |\n|---|---|\n"
        "| exp1 | **lost at 3.6 s** |\n\n![a](fig/a.png)\n\n"
        '<img src="fig/a.png" width="300">\n\n[the replay](replay.html), ![gone](missing.png)\n'
    )
    page = write_report_html(tmp_path / "report.md").read_text()
    assert "<title>A study</title>" in page
    assert "<td><strong>lost at 3.6 s</strong></td>" in page  # the table, rendered
    inline = f"data:image/png;base64,{base64.b64encode(figure).decode()}"
    assert page.count(inline) == 2  # the Markdown image and the HTML one
    assert 'href="replay.html"' in page and 'src="missing.png"' in page  # left as they were


def test_a_lost_run_is_named_in_the_figures_legends_and_leaves_the_scale(tmp_path, monkeypatch):
    import dataclasses

    import numpy as np
    from matplotlib.figure import Figure
    from test_viewer import fault_flight

    from aero_pin.analysis import fidelity

    by_plant = {}
    for plant in fidelity.PLANTS:
        result = fault_flight(2.0)
        lost = plant == "multibody"
        if lost:  # it flips: x runs away to 7 m before it stops at 1.5 s
            keep = result.t_s <= 1.5
            x = result.x[keep].copy()
            x[:, 0, 0] = np.linspace(0.0, 7.0, keep.sum())
            extra = {name: v[keep] for name, v in result.extra.items()}
            arrays = {
                n: getattr(result, n)[keep] for n in ("v", "u", "s", "gamma_hat", "gamma_true")
            }
            result = dataclasses.replace(
                result,
                t_s=result.t_s[keep],
                x=x,
                extra=extra,
                complete=False,
                status=TILTED,
                **arrays,
            )
        metrics = {"onset_s": 1.0, "complete": not lost, "status": result.status}
        metrics["stopped_at_s"] = float(result.t_s[-1])
        by_plant[plant] = {"result": result, "metrics": metrics}
    drawn = []
    monkeypatch.setattr(fidelity, "save_figure", lambda fig, path: drawn.append(fig) or path)
    fidelity.plot_overlay(by_plant, tmp_path / "c.png", "t")
    fidelity.plot_rotors(by_plant, tmp_path / "r.png", "t", (np.zeros(6), np.full(6, 15.0)))
    channels, rotors = drawn
    assert isinstance(channels, Figure)
    x_axes = channels.axes[0]
    labels = [line.get_label() for line in x_axes.lines]
    assert "multibody (lost at 1.5 s)" in labels and "paper" in labels
    assert x_axes.get_ylim()[1] < 1.0  # the others' 0-0.6 m, not the lost run's 7 m
    assert "multibody (lost at 1.5 s)" in [line.get_label() for line in rotors.axes[0].lines]
