"""The ``aero-pin`` command line.

Commands are plug-ins: each is a ``Command`` registered under the entry-point group
``aero_pin.commands`` (see ``pyproject.toml``). The library's own commands and the studies
in ``analysis/`` register the same way, so the library never imports ``analysis`` or
``viewer``.

What every command gets from :func:`run_command`, in one place:

* **one line per failure, never a traceback**: an error the user can cause (``AeroPinError``,
  an OS or encoding error, running out of memory) prints ``aero-pin CMD: error: ...`` and
  exits 2; anything else is a bug in aero-pin and exits 1 with one line (set
  ``AERO_PIN_TRACEBACK=1`` to see the traceback);
* **signals**: SIGINT and SIGTERM (SIGINT re-armed if it was inherited ignored) print one
  line and exit 130 / 143 (one that arrives while numba compiles or loads a kernel is
  recorded and raised at the loops' next check, or when the command returns);
* **output folders as transactions** (``aero_pin.outdir``): a command with an ``--out``
  option has the folder checked and locked before anything runs, writes into a temporary
  sibling, and the folder is swapped into place with its ``manifest.json`` only when the
  command's exit status says to keep it (``Command.kept_exit_codes``). A failed or
  interrupted run leaves the previous output as it was, or nothing.

Commands are imported only when run: ``aero-pin --help`` lists the built-in commands' one-line
help from the table in :mod:`aero_pin.commands` (a plug-in not in it is imported for its help
only when the listing is printed), and ``aero-pin CMD ...`` imports CMD's module alone. A
command name registered twice, or an entry point that cannot be imported or does not hold a
``Command`` of its own name, is one line naming the entry point(s), exit 2 (exit 1 for an
exception other than an ImportError raised by importing a built-in command: a bug).
"""

from __future__ import annotations

import argparse
import importlib
import os
import re
import signal
import sys
import threading
import traceback
import warnings
from collections.abc import Callable, Iterator, Mapping, Sequence
from contextlib import ExitStack, contextmanager
from dataclasses import dataclass, field
from importlib.metadata import EntryPoint, entry_points
from pathlib import Path

from aero_pin import __version__, interrupts
from aero_pin.commands import builtin_help
from aero_pin.exceptions import AeroPinError, AeroPinWarning, Interrupted
from aero_pin.outdir import OutputFolder, os_error_message

ENTRY_POINT_GROUP = "aero_pin.commands"
EXIT_OK = 0
EXIT_INTERNAL_ERROR = 1
EXIT_USER_ERROR = 2
EXIT_SIGNAL_BASE = 128
"""A command stopped by signal N exits with 128 + N (130 for SIGINT, 143 for SIGTERM)."""
TRACEBACK_ENV = "AERO_PIN_TRACEBACK"
OUT_DEST = "_aero_pin_out_dest"
"""Attribute of the parsed arguments naming the dest of a command's ``--out`` option."""
FORCE_DEST = "_aero_pin_force"
"""Attribute of the parsed arguments holding ``--force`` (replace any existing ``--out``)."""
EXIT_STATUS_HELP = (
    "exit status: 0 done; 1 a bug in aero-pin (one line; AERO_PIN_TRACEBACK=1 shows the "
    "traceback); 2 bad input, a refused file or limit, or an output folder that cannot be "
    "used (one line: aero-pin CMD: error: ...); 3 simulate diverged (partial result kept, "
    "complete: false); 4 validate: a check fails; 130 / 143 interrupted by SIGINT / SIGTERM. "
    "Data files (scenarios, run and sweep specs, results) run no code: a spec's own part is "
    "imported only with --allow-import MODULE. --out replaces only an unchanged aero-pin "
    "output (--force: any folder)."
)
"""The epilog of ``aero-pin --help`` and of every command's help."""


@dataclass(frozen=True)
class Command:
    """One ``aero-pin`` sub-command.

    Attributes:
        name: the sub-command word.
        help: one line for ``aero-pin --help``.
        add_arguments: adds the command's options to its parser.
        run: runs it; returns the exit code.
        writes_folder: whether ``--out`` is an output folder written as a transaction
            (None: yes when the command has an ``--out`` option).
        kept_exit_codes: exit codes whose output folder is kept, each with the ``complete``
            flag its manifest gets (default: only 0, complete). Any other exit discards it.
    """

    name: str
    help: str
    add_arguments: Callable[[argparse.ArgumentParser], None]
    run: Callable[[argparse.Namespace], int]
    writes_folder: bool | None = None
    kept_exit_codes: dict[int, bool] = field(default_factory=lambda: {EXIT_OK: True})


class CommandLoadError(AeroPinError):
    """A registered command cannot be used: its name is registered twice, or its entry point
    cannot be imported or does not hold a :class:`Command` of its name. ``code`` is the exit
    status (2; 1 for a bug in a built-in command's module)."""

    def __init__(self, message: str, code: int = EXIT_USER_ERROR) -> None:
        super().__init__(message)
        self.code = code


def _one_line(text: str) -> str:
    return re.sub(r"\s*\n\s*", " ", text.strip())


def _origin(ep: EntryPoint) -> str:
    """``module:attribute (distribution version)``; the distribution when known."""
    dist = getattr(ep, "dist", None)
    if dist is None:
        return ep.value
    try:
        return f"{ep.value} ({dist.name} {dist.version})"
    except Exception:  # unreadable metadata: the target alone says enough
        return ep.value


def command_entry_points() -> dict[str, EntryPoint]:
    """The entry points of group ``aero_pin.commands`` by name, sorted, none imported.

    Raises:
        CommandLoadError: a name is registered by two entry points with different targets
            (the same target twice, e.g. one package seen twice, is one command).
    """
    found: dict[str, list[EntryPoint]] = {}
    for ep in entry_points(group=ENTRY_POINT_GROUP):
        same = found.setdefault(ep.name, [])
        if all(other.value != ep.value for other in same):
            same.append(ep)
    for name, eps in sorted(found.items()):
        if len(eps) > 1:
            targets = [_origin(ep) for ep in eps]
            listed = ", ".join(targets[:-1]) + " and " + targets[-1]
            count = "twice" if len(eps) == 2 else f"{len(eps)} times"
            raise CommandLoadError(
                f"command {name!r} is registered {count} in entry-point group "
                f"{ENTRY_POINT_GROUP}: {listed}; uninstall one of them"
            )
    return {name: eps[0] for name, eps in sorted(found.items())}


def load_command(ep: EntryPoint) -> Command:
    """Import the command an entry point names.

    Raises:
        CommandLoadError: its module cannot be imported (exit 2; exit 1 for an exception
            other than an ImportError raised by a built-in command's module: a bug), it has
            no such attribute, or that is not a :class:`Command`, or is a command of another
            name than the entry point's.
    """
    where = f"entry point {ep.name} = {_origin(ep)}"
    match = ep.pattern.match(ep.value)
    if match is None:
        raise CommandLoadError(f"{where}: the target is not of the form module:attribute")
    try:
        command = importlib.import_module(match.group("module"))
    except ImportError as exc:
        raise CommandLoadError(f"cannot import {where}: {type(exc).__name__}: {exc}") from exc
    except Exception as exc:
        if builtin_help(ep.name, ep.value) is None:
            raise CommandLoadError(
                f"cannot import {where}: {type(exc).__name__}: {exc} (a bug in that plug-in)"
            ) from exc
        raise CommandLoadError(
            f"cannot import {where}: {type(exc).__name__}: {exc} (a bug in aero-pin; set "
            f"{TRACEBACK_ENV}=1 to see where)",
            EXIT_INTERNAL_ERROR,
        ) from exc
    for attr in filter(None, (match.group("attr") or "").split(".")):
        try:
            command = getattr(command, attr)
        except AttributeError as exc:
            raise CommandLoadError(f"{where}: {type(exc).__name__}: {exc}") from exc
    if not isinstance(command, Command):
        raise CommandLoadError(
            f"{where} holds a {type(command).__module__}.{type(command).__qualname__}, "
            "not an aero_pin.cli.Command"
        )
    if command.name != ep.name:
        raise CommandLoadError(
            f"{where} holds the command {command.name!r}; an entry point's name must be its "
            "command's name"
        )
    return command


def discover_commands() -> dict[str, Command]:
    """All registered commands, by name, every one imported (the command line imports only
    the one it runs: see :func:`main`).

    Raises:
        CommandLoadError: as :func:`command_entry_points` and :func:`load_command`.
    """
    return {name: load_command(ep) for name, ep in command_entry_points().items()}


def _out_type(previous: Callable | None) -> Callable[[str], object]:
    """``--out``'s type: a Path, except that '' stays '' so that it is refused by name (a
    Path of '' would be '.', the current folder)."""

    def convert(text: str) -> object:
        if text == "":
            return ""
        return previous(text) if previous is not None else Path(text)

    return convert


def _declare_output(command: Command, parser: argparse.ArgumentParser) -> None:
    if command.writes_folder is False:
        return
    for action in parser._actions:
        if "--out" in action.option_strings:
            action.type = _out_type(action.type if callable(action.type) else None)
            parser.set_defaults(**{OUT_DEST: action.dest})
            parser.add_argument(
                "--force",
                action="store_true",
                dest=FORCE_DEST,
                help="replace --out even when it is not an unchanged aero-pin output (an empty "
                "folder, a symbolic link (the link only), a folder with other or edited files)",
            )
            return


class _Parser(argparse.ArgumentParser):
    """An argument parser some of whose commands' help lines are found only when the help
    is shown (a plug-in imported for its help)."""

    def __init__(self, *args, **kwargs) -> None:
        super().__init__(*args, **kwargs)
        self.deferred_help: list[tuple[argparse.Action, Callable[[], str]]] = []

    def format_help(self) -> str:
        while self.deferred_help:
            action, describe = self.deferred_help.pop()
            action.help = describe()
        return super().format_help()


def build_parser(
    commands: Mapping[str, Command],
    listed: Mapping[str, str | Callable[[], str]] | None = None,
) -> argparse.ArgumentParser:
    """The argument parser with one sub-parser per command.

    Args:
        commands: the commands to parse in full, by name.
        listed: other commands, by name, with their one-line help (or a function giving it,
            called only if the help is printed): listed in ``--help`` and accepted as the
            COMMAND word, but not parsed (their sub-parsers have no options).
    """
    listed = {} if listed is None else listed
    parser = _Parser(
        prog="aero-pin",
        description="Analyse an aerial manipulator: exact coupling, the paper's controller, "
        "fidelity studies.",
        epilog=EXIT_STATUS_HELP,
    )
    parser.add_argument("--version", action="version", version=f"aero-pin {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for name in sorted({*commands, *listed}):
        command = commands.get(name)
        if command is not None:
            p = sub.add_parser(
                command.name,
                help=command.help,
                description=command.help,
                epilog=EXIT_STATUS_HELP,
            )
            command.add_arguments(p)
            _declare_output(command, p)
            continue
        help_line = listed[name]
        sub.add_parser(name, help=help_line if isinstance(help_line, str) else "", add_help=False)
        if not isinstance(help_line, str):
            parser.deferred_help.append((sub._choices_actions[-1], help_line))
    return parser


def _in_compiler(frame) -> bool:
    """Whether ``frame`` or a frame below it runs numba's or llvmlite's own Python code."""
    files = (getattr(sys.modules.get(name), "__file__", None) for name in ("numba", "llvmlite"))
    roots = tuple(os.path.dirname(file) + os.sep for file in files if file)
    while roots and frame is not None:
        if frame.f_code.co_filename.startswith(roots):
            return True
        frame = frame.f_back
    return False


class _Signals:
    """SIGINT and SIGTERM raise :class:`Interrupted`, except while deferred (the output
    folder being swapped into place), when they are held until the swap is done, and while
    numba compiles or loads a kernel: an exception raised in the middle of llvmlite's
    bookkeeping can leave an object whose finaliser crashes the process later (seen once in
    80 signals under load), so the signal is only recorded there and raised at the loops'
    next check (:mod:`aero_pin.interrupts`) or when the command returns."""

    def __init__(self) -> None:
        self.deferring = False
        self.pending: int | None = None

    def handler(self, signum: int, frame) -> None:
        if self.deferring:
            self.pending = signum
            return
        interrupts.note(signum)  # in case compiled code drops the exception (aero_pin.interrupts)
        if _in_compiler(frame):
            return
        raise Interrupted(signum)

    @contextmanager
    def installed(self) -> Iterator[None]:
        previous = {}
        if threading.current_thread() is threading.main_thread():
            # SIGINT is installed whatever it was: a process started in the background by a
            # script inherits it ignored and could not be interrupted otherwise.
            for sig in (signal.SIGINT, signal.SIGTERM):
                previous[sig] = signal.signal(sig, self.handler)
        try:
            yield
        finally:
            for sig, old in previous.items():
                signal.signal(sig, old)

    @contextmanager
    def deferred(self) -> Iterator[None]:
        self.deferring = True
        try:
            yield
        finally:
            self.deferring = False
        if self.pending is not None:
            raise Interrupted(self.pending)


def _signal_name(signum: int) -> str:
    try:
        return signal.Signals(signum).name
    except ValueError:
        return f"signal {signum}"


@contextmanager
def _one_line_warnings(prog: str) -> Iterator[None]:
    """The package's own warnings as one line, ``aero-pin CMD: warning: ...``."""
    with warnings.catch_warnings():
        shown = warnings.showwarning

        def show(message, category, filename, lineno, file=None, line=None) -> None:
            if issubclass(category, AeroPinWarning):
                print(f"{prog}: warning: {message}", file=sys.stderr)
            else:
                shown(message, category, filename, lineno, file, line)

        warnings.showwarning = show
        yield


@contextmanager
def _quiet_lost_interrupts() -> Iterator[None]:
    """An :class:`Interrupted` raised where Python cannot propagate it (in a ``__del__``, a
    compiled library's callback) is not printed: it is recorded (:mod:`aero_pin.interrupts`)
    and raised again at the next check."""
    previous = sys.unraisablehook

    def hook(unraisable) -> None:
        if not isinstance(unraisable.exc_value, Interrupted):
            previous(unraisable)

    sys.unraisablehook = hook
    try:
        yield
    finally:
        sys.unraisablehook = previous


def run_command(command: Command, args: argparse.Namespace, argv: Sequence[str]) -> int:
    """Run one parsed command with the shared handling of errors, signals and output folders
    (see the module docstring); returns the exit status."""
    prog = f"aero-pin {command.name}"
    signals = _Signals()
    interrupts.clear()
    folder: OutputFolder | None = None
    committed = False

    def fail(message: str, code: int) -> int:
        signals.deferring = True  # a second signal must not interrupt the clean-up
        where = ""
        if folder is not None:
            where = "; " + (
                f"{folder.display} had been written in full" if committed else folder.abort_state()
            )
        text = re.sub(r"\s*\n\s*", " ", f"{message}{where}".strip())  # always one line
        print(f"{prog}: {text}", file=sys.stderr)
        return code

    try:
        with (
            signals.installed(),
            _quiet_lost_interrupts(),
            _one_line_warnings(prog),
            ExitStack() as stack,
        ):
            try:
                dest = getattr(args, OUT_DEST, None)
                if dest is not None and getattr(args, dest, None) is not None:
                    force = bool(getattr(args, FORCE_DEST, False))
                    folder = OutputFolder.open(getattr(args, dest), force=force)
                    stack.callback(folder.abort)
                    stack.enter_context(folder.streams_name_the_target())
                    setattr(args, dest, folder.work_for_command())
                code = command.run(args)
                interrupts.raise_if_received()  # a signal whose exception was lost on the way
                if folder is None:
                    return code
                complete = command.kept_exit_codes.get(code)
                if complete is None:
                    folder.abort()
                    return code
                with signals.deferred():
                    folder.commit(complete, code, ["aero-pin", *argv])
                    committed = True
                return code
            except Interrupted as exc:
                return fail(
                    f"interrupted by {_signal_name(exc.signum)}", EXIT_SIGNAL_BASE + exc.signum
                )
            except KeyboardInterrupt:
                return fail("interrupted", EXIT_SIGNAL_BASE + signal.SIGINT)
            except AeroPinError as exc:
                return fail(f"error: {exc}", EXIT_USER_ERROR)
            except UnicodeError as exc:
                return fail(f"error: a file is not UTF-8 text: {exc}", EXIT_USER_ERROR)
            except OSError as exc:
                return fail(f"error: {os_error_message(exc)}", EXIT_USER_ERROR)
            except MemoryError:
                return fail(
                    "error: out of memory; shorten the run (duration_s), lower control_rate_hz "
                    "or the batch size",
                    EXIT_USER_ERROR,
                )
            except Exception as exc:
                interrupt = interrupts.interrupt_behind(exc)
                if interrupt is not None:  # a signal that arrived inside a C extension's callback
                    signum = interrupt.signum
                    return fail(f"interrupted by {_signal_name(signum)}", EXIT_SIGNAL_BASE + signum)
                if os.environ.get(TRACEBACK_ENV):
                    traceback.print_exc()
                hint = f"set {TRACEBACK_ENV}=1 to see where"
                return fail(
                    f"internal error: {type(exc).__name__}: {exc} (a bug in aero-pin; {hint})",
                    EXIT_INTERNAL_ERROR,
                )
    finally:
        interrupts.clear()  # nothing recorded outlives the command (handlers restored)


def _listed_help(ep: EntryPoint) -> str | Callable[[], str]:
    """A command's line in ``aero-pin --help``: from :mod:`aero_pin.commands` for a built-in
    one; a plug-in is imported for it when the help is printed (a plug-in that cannot be
    imported is listed with the reason)."""
    known = builtin_help(ep.name, ep.value)
    if known is not None:
        return known

    def describe() -> str:
        try:
            return load_command(ep).help
        except CommandLoadError as exc:
            return _one_line(f"(cannot be used: {exc})")

    return describe


def _refuse(prog: str, exc: CommandLoadError) -> int:
    if os.environ.get(TRACEBACK_ENV) and exc.__cause__ is not None:
        traceback.print_exception(exc.__cause__)
    kind = "internal error" if exc.code == EXIT_INTERNAL_ERROR else "error"
    print(f"{prog}: {kind}: {_one_line(str(exc))}", file=sys.stderr)
    return exc.code


def main(argv: list[str] | None = None) -> int:
    """Entry point of ``aero-pin`` and ``python -m aero_pin``.

    Parses twice: first with every command only listed, which prints ``--help``, the version
    or a usage error without importing any command, and otherwise names the command; then
    with that command imported and parsed in full. A Ctrl-C before the command's own
    handling is installed (while its module imports) is one line and exit 130, like one
    during the run.
    """
    try:
        return _main(argv)
    except KeyboardInterrupt:
        print("aero-pin: interrupted", file=sys.stderr)
        if argv is None:  # the process's own entry point, and nothing has started yet:
            # leave now with the status, so the interpreter's shutdown cannot turn the
            # handled interrupt back into a death by SIGINT (seen on a loaded machine)
            sys.stderr.flush()
            os._exit(EXIT_SIGNAL_BASE + signal.SIGINT)
        return EXIT_SIGNAL_BASE + signal.SIGINT


def _main(argv: list[str] | None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    try:
        registered = command_entry_points()
    except CommandLoadError as exc:
        return _refuse("aero-pin", exc)
    listing = build_parser({}, {name: _listed_help(ep) for name, ep in registered.items()})
    name = listing.parse_known_args(argv)[0].command
    try:
        command = load_command(registered[name])
    except CommandLoadError as exc:
        return _refuse(f"aero-pin {name}", exc)
    others = {other: ep.value for other, ep in registered.items() if other != name}
    args = build_parser({name: command}, others).parse_args(argv)
    return run_command(command, args, argv)
