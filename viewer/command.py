"""``aero-pin view RESULT [--compare RESULT2] [--html OUT.html] [--port N]``: replay a run.

Both ways give the same self-contained page: the run's title, its legend, the 3D replay and
the time-series panels under it. Without ``--html``: serves it on the first free port at or
after ``--port`` (default 7000) of this machine, prints the URL and serves until Ctrl-C
(exit 130; SIGTERM 143). With ``--html``: writes it (no server, no network).
A mesh that would read a file outside the result's folder and the robot's package folders
is drawn as a sphere, with a warning (:mod:`aero_pin.viewer.mesh_access`). Unreadable
results, a result from another robot, an ``--html`` path that cannot be written
(a folder, a missing or read-only folder): one line on stderr, exit 2, checked before the page
is drawn. The page is written atomically (a temporary file beside it, renamed over it).
"""

from __future__ import annotations

import argparse
import errno
import os
import sys
import time
from pathlib import Path

from aero_pin.cli import Command, build_parser, run_command
from aero_pin.exceptions import FileAccessError
from aero_pin.io import atomic_write_text
from aero_pin.limits import MAX_REPLAY_FRAMES, require_at_most
from aero_pin.robot.options import add_robot_arguments, robot_given
from aero_pin.robot.source import resolve_robot
from aero_pin.sim.result import SimResult
from aero_pin.viewer.mesh_access import allowed_roots, confined_robot
from aero_pin.viewer.overlays import ViewStyle
from aero_pin.viewer.page import page_title, replay_page_html
from aero_pin.viewer.page_server import PageServer
from aero_pin.viewer.plots import plots_html
from aero_pin.viewer.server import DEFAULT_WEB_PORT, ViewerServerError
from aero_pin.viewer.trajectory import load_trajectory, read_result, trajectory_from_result


def choose_robot(result: SimResult, robot: str | None, urdf: str | None, rotors: str | None):
    """The robot to draw: the result's own (rebuilt from its run spec) unless ``--robot`` or
    ``--urdf`` names one, which must then be that same robot (checked by hash)."""
    if robot is None and urdf is None and rotors is None:
        return result.require_spec().make_robot()
    return resolve_robot(robot, urdf, rotors)


def _add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("result", type=Path, help="a saved result (.npz)")
    parser.add_argument(
        "--compare", type=Path, default=None, help="a second result, drawn as a translucent ghost"
    )
    parser.add_argument(
        "--html", type=Path, default=None, help="write a self-contained page here; no server"
    )
    parser.add_argument(
        "--port",
        type=int,
        default=DEFAULT_WEB_PORT,
        help=f"web port to serve on, or the next free one after it (default {DEFAULT_WEB_PORT})",
    )
    add_robot_arguments(
        parser,
        default_help="the result's own robot, rebuilt from its run spec; a robot given here "
        "must be that robot",
    )
    parser.add_argument("--member", type=int, default=0, help="batch member to show (default 0)")
    parser.add_argument(
        "--fps", type=float, default=ViewStyle().fps, help="animation keyframes per second"
    )


def check_html_path(path: Path) -> None:
    """Refuse, before anything is drawn, an ``--html`` path that cannot be written.

    Raises:
        FileAccessError: ``path`` is a folder, or its folder (the nearest that exists; the
            missing ones are made) is a file or not writable (a read-only file system
            included), or the name is too long.
    """
    text = os.fspath(path)
    folder = path.parent  # made if missing, so the nearest existing one must be writable
    while folder != folder.parent:
        try:
            if folder.exists():
                break
        except OSError:  # a name too long: said below
            pass
        folder = folder.parent
    limit = os.pathconf(folder, "PC_NAME_MAX") if folder.is_dir() else 255
    size = max(len(os.fsencode(part)) for part in path.parts)
    if size > limit:
        raise FileAccessError(
            f"--html {text[:40]}...: a name in it is {size} bytes long; this file system "
            f"allows at most {limit}",
            errno.ENAMETOOLONG,
            text,
        )
    if text == "" or path.is_dir():
        raise FileAccessError(
            f"--html {text or repr(text)} is a folder; give the page's file name, e.g. "
            "--html replay.html",
            errno.EISDIR,
            text,
        )
    if not folder.is_dir():
        raise FileAccessError(
            f"--html {text}: {folder} is a file, so no page can be written inside it",
            errno.ENOTDIR,
            str(folder),
        )
    if not os.access(folder, os.W_OK):
        try:
            read_only = bool(os.statvfs(folder).f_flag & os.ST_RDONLY)
        except OSError:
            read_only = False
        reason = "is on a read-only file system" if read_only else "is not writable"
        raise FileAccessError(
            f"--html {text}: its folder {folder} {reason}",
            errno.EROFS if read_only else errno.EACCES,
            str(folder),
        )


def _serve(page_html: str, port: int) -> int:
    """Serve the replay page until Ctrl-C or SIGTERM, which end the command with 130 / 143
    (``aero_pin.cli.run_command`` turns them into the interrupt that ends the wait)."""
    server = PageServer(page_html, port)
    try:
        if server.port != port:
            print(f"aero-pin view: port {port} is in use; using {server.port}", file=sys.stderr)
        print(f"aero-pin view: open {server.url} ; Ctrl-C stops serving", flush=True)
        while server.is_running():
            time.sleep(0.2)
        raise ViewerServerError("the page server stopped on its own")
    finally:
        server.stop()
        print("aero-pin view: stopped serving the page", file=sys.stderr)


def _run(args: argparse.Namespace) -> int:
    if args.html is not None:
        check_html_path(args.html)
    result = read_result(args.result)
    robot = choose_robot(result, args.robot, args.urdf, args.rotors)
    given = robot_given(args)
    roots = allowed_roots((args.result, args.compare), robot if given else None)
    robot = confined_robot(robot, roots)  # a result's names never read a file (mesh_access)
    style = ViewStyle(fps=args.fps)
    primary = trajectory_from_result(result, robot, args.member, where=str(args.result))
    ghost = None
    if args.compare is not None:
        ghost = load_trajectory(args.compare, robot, args.member)
    runs = [t for t in (primary, ghost) if t is not None]
    span_s = max(t.end_s for t in runs) - min(t.t_s[0] for t in runs)
    require_at_most(
        span_s * style.fps + 1,
        MAX_REPLAY_FRAMES,
        f"--fps {args.fps:g} over {span_s:g} s: the replay's keyframes",
        raise_with="lower --fps",
    )
    compare = None if args.compare is None else read_result(args.compare)
    panels = plots_html(result, primary, args.member, compare)
    page = replay_page_html(robot, primary, ghost, style, page_title(result, compare), panels)
    if args.html is None:
        return _serve(page, args.port)
    atomic_write_text(args.html, page)
    print(f"aero-pin view: wrote {args.html}")
    return 0


COMMAND = Command(
    name="view",
    help="replay a result in the browser (meshcat), optionally against a second one",
    add_arguments=_add_arguments,
    run=_run,
)


def main(argv: list[str] | None = None) -> int:
    """``aero-pin view`` without the entry point (``python -m aero_pin.viewer.command``)."""
    argv = [COMMAND.name, *(sys.argv[1:] if argv is None else argv)]
    args = build_parser({COMMAND.name: COMMAND}).parse_args(argv)
    return run_command(COMMAND, args, argv)


__all__ = ["COMMAND", "choose_robot", "main"]

if __name__ == "__main__":
    sys.exit(main())
