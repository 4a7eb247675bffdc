"""The claims audit as a Markdown table (``claims.md``)."""

from __future__ import annotations

from aero_pin.analysis.claims_rules import (
    DEPENDS,
    FORMULA_TOLERANCE,
    NOT_REPRODUCED,
    REPRODUCED,
    TOLERANCE,
    Claim,
    percent_text,
)


def claims_markdown(claims: list[Claim]) -> str:
    """The claims table as Markdown."""
    counts = {v: sum(c.verdict == v for c in claims) for v in (REPRODUCED, NOT_REPRODUCED, DEPENDS)}
    lines = [
        "# The paper's claims, audited",
        "",
        f"{len(claims)} claims: {counts[REPRODUCED]} reproduced, {counts[NOT_REPRODUCED]} not "
        f"reproduced, {counts[DEPENDS]} depend on an unstated choice. Every verdict is computed "
        "from the measured figure and the rule in its row (`claims.json` holds the numbers): "
        f"'about X' counts as reproduced within {percent_text(TOLERANCE)} of X, a closed-form "
        f"formula within {percent_text(FORMULA_TOLERANCE)}; in comparisons, values below a "
        "metric's resolution "
        "(1 mm or 1 mrad deviation, 0.1 % overshoot) count as equal; a claim decided by a "
        "parameter the paper never gives is judged at every setting tried and 'depends' when "
        "the verdicts differ. Runs on the paper's own plant (eqs. 4-6, corrected). Written by "
        "`aero-pin paper`.",
        "",
        "| id | section | the paper says | claimed | measured | rule | verdict | why |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for c in claims:
        cells = [
            c.id,
            c.section,
            f'"{c.quote}"',
            c.claimed,
            c.measured,
            c.tolerance.describe(),
            f"**{c.verdict}**",
            c.why,
        ]
        lines.append("| " + " | ".join(cell.replace("|", "\\|") for cell in cells) + " |")
    return "\n".join(lines) + "\n"


def claims_short_table(claims: list[Claim]) -> str:
    """The claims as a short table for the main report: id, section, what is claimed, what
    is measured, the verdict (the quote, the rule and the reason are in ``claims.md``)."""
    lines = ["| id | section | claimed | measured | verdict |", "|---|---|---|---|---|"]
    for c in claims:
        cells = [c.id, c.section, c.claimed, c.measured, f"**{c.verdict}**"]
        lines.append("| " + " | ".join(cell.replace("|", "\\|") for cell in cells) + " |")
    return "\n".join(lines) + "\n"
