"""The built-in ``aero-pin`` commands' one-line help, without importing them.

``aero-pin --help`` lists every command with its one-line help. Reading ``Command.help``
means importing the command's module, which imports its whole stack (Pinocchio, Numba,
Matplotlib, Dask...): seconds, for a listing. So the built-in commands' help is written out
here once, keyed by the entry point's name and target, and the command line reads it from
here. A module is imported only for the command that runs.

``tests/test_cli_loading.py`` checks that this table names exactly the entry points of
``pyproject.toml`` (``[project.entry-points."aero_pin.commands"]``), with their targets, and
that each help equals the loaded ``Command.help``: change one, change the other. An entry
point not in the table (a third-party plug-in, or a built-in name pointing elsewhere) is
loaded for its help instead.

This module imports nothing.
"""

from __future__ import annotations

BUILTIN_COMMANDS: dict[str, tuple[str, str]] = {
    "bench": (
        "aero_pin.analysis.bench:COMMAND",
        "real-time factors and batch throughput of the closed loop on this machine",
    ),
    "coupling": (
        "aero_pin.analysis.coupling_report:COMMAND",
        "exact arm wrench on the airframe against the paper's lumped d_tau",
    ),
    "fidelity": (
        "aero_pin.analysis.fidelity:COMMAND",
        "the controller on plants of rising fidelity: paper, rigid-lumped, rigid-exact, "
        "multibody, vehicle",
    ),
    "motor-lag": (
        "aero_pin.analysis.motor_lag:COMMAND",
        "the shipped controller on the vehicle plant with its rotors lagging: a table",
    ),
    "paper": (
        "aero_pin.analysis.paper_report:COMMAND",
        "reproduce the paper's Figures 2-11 and audit its Section 5 claims",
    ),
    "presets": (
        "aero_pin.analysis.presets:COMMAND",
        "the vehicle presets a scenario may name (preset = ...), with their values",
    ),
    "reproduce": (
        "aero_pin.analysis.reproduce:COMMAND",
        "the main job: run every study and write report.md and summary.json",
    ),
    "simulate": (
        "aero_pin.simulate:COMMAND",
        "simulate one scenario and write result.npz and metrics.json",
    ),
    "sweep": (
        "aero_pin.analysis.sweep:COMMAND",
        "run a sweep (validity-map, fault-envelope or a spec .toml) on Dask, resumably",
    ),
    "validate": (
        "aero_pin.testing.command:COMMAND",
        "check a robot model (inertials, coupling, rotors, sidecar); write validation.json/.md",
    ),
    "view": (
        "aero_pin.viewer.command:COMMAND",
        "replay a result in the browser (meshcat), optionally against a second one",
    ),
}
"""Built-in command name -> (entry-point target ``module:attribute``, one-line help)."""


def builtin_help(name: str, target: str) -> str | None:
    """The one-line help of built-in command ``name`` if its entry point is ``target``;
    None for anything else (the command must be loaded to know its help)."""
    known = BUILTIN_COMMANDS.get(name)
    if known is None or known[0] != target:
        return None
    return known[1]


__all__ = ["BUILTIN_COMMANDS", "builtin_help"]
