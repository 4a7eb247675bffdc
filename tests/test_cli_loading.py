"""``import aero_pin`` and ``aero-pin --help`` stay light; commands are imported only when run.

What each import pulls in is checked in a fresh interpreter (``sys.executable -c ...``), since
this test process has imported everything already. The command registry's failures
(a name registered twice, an entry point that cannot be imported or holds no ``Command``) go
through ``aero_pin.cli.main`` in this process, with the entry-point discovery replaced.
"""

from __future__ import annotations

import importlib
import json
import subprocess
import sys
import textwrap
import tomllib
from importlib.metadata import EntryPoint
from pathlib import Path

import pytest

from aero_pin import cli
from aero_pin.cli import ENTRY_POINT_GROUP, EXIT_INTERNAL_ERROR, EXIT_USER_ERROR, Command, main
from aero_pin.commands import BUILTIN_COMMANDS, builtin_help

REPO = Path(__file__).resolve().parents[1]
HEAVY = ("numba", "matplotlib", "meshcat", "scipy.signal", "dask", "distributed", "tqdm")
"""Never imported by ``import aero_pin`` or ``aero-pin --help``."""
COMMAND_MODULES = sorted({target.partition(":")[0] for target, _ in BUILTIN_COMMANDS.values()})


def _modules_after(code: str) -> tuple[dict, str]:
    """Run ``code`` in a fresh interpreter; return what it reports and its stdout, where the
    report is {"modules": sorted sys.modules, "exit": SystemExit code or None}."""
    script = textwrap.dedent(
        """
        import json, sys
        exit_code = None
        try:
        {code}
        except SystemExit as exc:
            exit_code = exc.code
        sys.stderr.write("\\nREPORT " + json.dumps(
            {{"modules": sorted(sys.modules), "exit": exit_code}}))
        """
    ).format(code=textwrap.indent(textwrap.dedent(code).strip(), "    "))
    done = subprocess.run(
        [sys.executable, "-c", script], capture_output=True, text=True, cwd=REPO, timeout=120
    )
    assert done.returncode == 0, done.stderr
    report = json.loads(done.stderr.rpartition("\nREPORT ")[2])
    return report, done.stdout


def _imported(modules: list[str], name: str) -> bool:
    return name in modules or any(m.startswith(name + ".") for m in modules)


def _squeezed(text: str) -> str:
    return "".join(text.split())


# --- what importing costs ---------------------------------------------------------------


def test_import_aero_pin_imports_no_heavy_library_nor_pinocchio():
    report, _ = _modules_after("import aero_pin")
    modules = report["modules"]
    assert [name for name in HEAVY if _imported(modules, name)] == []
    assert not _imported(modules, "pinocchio")
    assert not _imported(modules, "aero_pin.robot")


def test_exported_robot_names_load_on_first_use():
    report, out = _modules_after(
        """
        import aero_pin
        print(sorted(set(aero_pin.__all__) - set(dir(aero_pin))))
        print(aero_pin.load_robot.__module__, aero_pin.AerialRobot.__name__)
        from aero_pin import load_borinot
        print(load_borinot is aero_pin.robot.load_borinot)
        """
    )
    assert out.split("\n")[:3] == ["[]", "aero_pin.robot.loader AerialRobot", "True"]
    assert _imported(report["modules"], "pinocchio")
    with pytest.raises(AttributeError, match="has no attribute 'no_such_name'"):
        importlib.import_module("aero_pin").no_such_name  # noqa: B018


def test_help_imports_no_command_module_and_lists_every_command():
    report, out = _modules_after('from aero_pin.cli import main\nmain(["--help"])')
    modules = report["modules"]
    assert report["exit"] == 0
    assert [name for name in HEAVY if _imported(modules, name)] == []
    assert [name for name in COMMAND_MODULES if name in modules] == []
    assert not _imported(modules, "pinocchio")
    assert not _imported(modules, "numpy")
    assert out.startswith("usage: aero-pin [-h] [--version] COMMAND ...")
    listing = _squeezed(out)
    for name, (_, help_line) in BUILTIN_COMMANDS.items():
        assert _squeezed(f"{name} {help_line}") in listing, name


def test_version_imports_no_command_module():
    report, out = _modules_after('from aero_pin.cli import main\nmain(["--version"])')
    assert report["exit"] == 0
    assert out == "aero-pin 0.1.0\n"
    assert [name for name in COMMAND_MODULES if name in report["modules"]] == []


def test_simulate_help_imports_the_simulate_module_alone():
    report, out = _modules_after('from aero_pin.cli import main\nmain(["simulate", "--help"])')
    modules = report["modules"]
    assert report["exit"] == 0
    assert out.startswith("usage: aero-pin simulate")
    assert "--out" in out
    assert [name for name in COMMAND_MODULES if name in modules] == ["aero_pin.simulate"]
    assert "aero_pin.analysis.reproduce" not in modules


def test_unknown_command_is_refused_without_importing_any():
    report, _ = _modules_after('from aero_pin.cli import main\nmain(["simulat"])')
    assert report["exit"] == 2
    assert [name for name in COMMAND_MODULES if name in report["modules"]] == []


# --- the static help table ------------------------------------------------------------


def test_help_table_names_exactly_the_entry_points_of_pyproject():
    pyproject = tomllib.loads((REPO / "pyproject.toml").read_text())
    declared = pyproject["project"]["entry-points"][ENTRY_POINT_GROUP]
    assert {name: target for name, (target, _) in BUILTIN_COMMANDS.items()} == declared


@pytest.mark.parametrize("name", sorted(BUILTIN_COMMANDS))
def test_help_table_equals_each_command_help(name):
    target, help_line = BUILTIN_COMMANDS[name]
    command = cli.load_command(EntryPoint(name, target, ENTRY_POINT_GROUP))
    assert isinstance(command, Command)
    assert command.name == name
    assert command.help == help_line
    assert builtin_help(name, target) == help_line
    assert builtin_help(name, "elsewhere:COMMAND") is None


# --- the registry's failures ------------------------------------------------------------


def _registered(monkeypatch, *pairs: tuple[str, str]) -> None:
    """Make the entry-point discovery return these (name, target) pairs."""
    eps = [EntryPoint(name, target, ENTRY_POINT_GROUP) for name, target in pairs]

    def fake(group: str):
        assert group == ENTRY_POINT_GROUP
        return eps

    monkeypatch.setattr(cli, "entry_points", fake)


BUILTINS = tuple((name, target) for name, (target, _) in BUILTIN_COMMANDS.items())


@pytest.mark.parametrize(
    "argv",
    [["simulate", "s.toml", "--out", "run"], ["--help"], ["coupling", "--out", "x"]],
)
def test_a_name_registered_twice_is_refused_naming_both_targets(monkeypatch, capsys, argv):
    _registered(monkeypatch, *BUILTINS, ("simulate", "other_plugin.commands:SIMULATE"))
    assert main(argv) == EXIT_USER_ERROR
    out, err = capsys.readouterr()
    assert out == ""
    assert err == (
        "aero-pin: error: command 'simulate' is registered twice in entry-point group "
        "aero_pin.commands: aero_pin.simulate:COMMAND and other_plugin.commands:SIMULATE; "
        "uninstall one of them\n"
    )


def test_a_name_registered_three_times_names_all_three(monkeypatch, capsys):
    _registered(monkeypatch, ("view", "a:C"), ("view", "b:C"), ("view", "c:C"))
    assert main(["view"]) == EXIT_USER_ERROR
    assert capsys.readouterr().err == (
        "aero-pin: error: command 'view' is registered 3 times in entry-point group "
        "aero_pin.commands: a:C, b:C and c:C; uninstall one of them\n"
    )


def test_the_same_target_registered_twice_is_one_command(monkeypatch, capsys):
    _registered(monkeypatch, *BUILTINS, ("simulate", "aero_pin.simulate:COMMAND"))
    with pytest.raises(SystemExit) as stop:
        main(["--help"])
    assert stop.value.code == 0
    assert _squeezed("simulate " + BUILTIN_COMMANDS["simulate"][1]) in _squeezed(
        capsys.readouterr().out
    )


@pytest.fixture
def plugins(tmp_path, monkeypatch):
    """Plug-in modules on sys.path: a working one, one whose import fails, one that is a bug
    at import time, and one holding something other than a Command."""
    (tmp_path / "hello_plugin.py").write_text(
        textwrap.dedent(
            """
            from aero_pin.cli import Command

            def _add(parser):
                parser.add_argument("--who", default="world")

            def _run(args):
                print(f"hello {args.who}")
                return 0

            COMMAND = Command(name="hello", help="greet someone", add_arguments=_add, run=_run)
            NOT_A_COMMAND = {"name": "hello"}
            """
        )
    )
    (tmp_path / "missing_dep_plugin.py").write_text("import no_such_module_for_aero_pin\n")
    (tmp_path / "buggy_plugin.py").write_text("COMMAND = 1 / 0\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    for name in ("hello_plugin", "missing_dep_plugin", "buggy_plugin"):
        monkeypatch.delitem(sys.modules, name, raising=False)


def test_a_plugin_runs_and_is_listed_with_its_own_help(monkeypatch, capsys, plugins):
    _registered(monkeypatch, *BUILTINS, ("hello", "hello_plugin:COMMAND"))
    assert main(["hello", "--who", "you"]) == 0
    assert capsys.readouterr() == ("hello you\n", "")
    with pytest.raises(SystemExit) as stop:
        main(["--help"])
    assert stop.value.code == 0
    assert _squeezed("hello greet someone") in _squeezed(capsys.readouterr().out)


def test_a_plugin_is_not_imported_to_run_another_command(monkeypatch, capsys, plugins):
    _registered(monkeypatch, ("hello", "hello_plugin:COMMAND"), ("broken", "buggy_plugin:X"))
    with pytest.raises(SystemExit) as stop:
        main(["hello", "--help"])
    assert stop.value.code == 0
    assert "buggy_plugin" not in sys.modules
    assert capsys.readouterr().out.startswith("usage: aero-pin hello [-h] [--who WHO]")


@pytest.mark.parametrize(
    ("target", "code", "line"),
    [
        (
            "hello_plugin",
            EXIT_USER_ERROR,
            "aero-pin hello: error: entry point hello = hello_plugin holds a builtins.module, "
            "not an aero_pin.cli.Command",
        ),
        (
            "missing_dep_plugin:COMMAND",
            EXIT_USER_ERROR,
            "aero-pin hello: error: cannot import entry point hello = missing_dep_plugin:COMMAND:"
            " ModuleNotFoundError: No module named 'no_such_module_for_aero_pin'",
        ),
        (
            "buggy_plugin:COMMAND",
            EXIT_USER_ERROR,
            "aero-pin hello: error: cannot import entry point hello = buggy_plugin:COMMAND:"
            " ZeroDivisionError: division by zero (a bug in that plug-in)",
        ),
        (
            "hello_plugin:NO_SUCH_NAME",
            EXIT_USER_ERROR,
            "aero-pin hello: error: entry point hello = hello_plugin:NO_SUCH_NAME: "
            "AttributeError: module 'hello_plugin' has no attribute 'NO_SUCH_NAME'",
        ),
        (
            "hello_plugin:NOT_A_COMMAND",
            EXIT_USER_ERROR,
            "aero-pin hello: error: entry point hello = hello_plugin:NOT_A_COMMAND holds a "
            "builtins.dict, not an aero_pin.cli.Command",
        ),
    ],
)
def test_an_unusable_entry_point_is_one_line_naming_it(
    monkeypatch, capsys, plugins, target, code, line
):
    _registered(monkeypatch, *BUILTINS, ("hello", target))
    assert main(["hello", "--who", "you"]) == code
    out, err = capsys.readouterr()
    assert (out, err) == ("", line + "\n")
    # the listing still works, and says why that command cannot be used
    with pytest.raises(SystemExit) as stop:
        main(["--help"])
    assert stop.value.code == 0
    listing = _squeezed(capsys.readouterr().out)
    assert _squeezed(f"hello (cannot be used: {line.partition(': error: ')[2]})") in listing
    assert _squeezed("simulate " + BUILTIN_COMMANDS["simulate"][1]) in listing


def test_an_entry_point_named_unlike_its_command_is_refused(monkeypatch, capsys, plugins):
    _registered(monkeypatch, ("greet", "hello_plugin:COMMAND"))
    assert main(["greet"]) == EXIT_USER_ERROR
    assert capsys.readouterr().err == (
        "aero-pin greet: error: entry point greet = hello_plugin:COMMAND holds the command "
        "'hello'; an entry point's name must be its command's name\n"
    )


def test_a_builtin_command_failing_on_import_is_an_internal_error(monkeypatch, capsys, plugins):
    monkeypatch.setitem(BUILTIN_COMMANDS, "buggy", ("buggy_plugin:COMMAND", "a bug"))
    _registered(monkeypatch, ("buggy", "buggy_plugin:COMMAND"))
    assert main(["buggy"]) == EXIT_INTERNAL_ERROR
    assert capsys.readouterr().err == (
        "aero-pin buggy: internal error: cannot import entry point buggy = "
        "buggy_plugin:COMMAND: ZeroDivisionError: division by zero (a bug in aero-pin; set "
        "AERO_PIN_TRACEBACK=1 to see where)\n"
    )


def test_discover_commands_loads_every_command_and_refuses_duplicates(monkeypatch, plugins):
    _registered(
        monkeypatch, ("hello", "hello_plugin:COMMAND"), ("view", BUILTIN_COMMANDS["view"][0])
    )
    commands = cli.discover_commands()
    assert list(commands) == ["hello", "view"]
    assert all(isinstance(c, Command) and c.name == n for n, c in commands.items())
    _registered(monkeypatch, ("hello", "hello_plugin:COMMAND"), ("hello", "x:COMMAND"))
    with pytest.raises(cli.CommandLoadError, match="'hello' is registered twice"):
        cli.discover_commands()
