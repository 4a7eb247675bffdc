"""MkDocs hooks: the generated pages of the docs site.

* ``<!-- cli-reference -->`` in a page becomes the ``--help`` of ``aero-pin`` and of every
  command, from the argument parsers the command line builds (so it cannot drift).
* ``<!-- module-list -->`` becomes a table of every module of the package, its analysis
  studies and its viewer, with the first line of the module's docstring.
* The viewer's screenshots are served as ``images/screenshot*.png``.
"""

from __future__ import annotations

import ast
import os
from pathlib import Path

from mkdocs.structure.files import File

REPO = Path(__file__).resolve().parent.parent
FOLDERS = ("aero_pin", "analysis", "viewer", "examples")
SCREENSHOTS = ("screenshot.png", "screenshot_compare.png", "screenshot_plots.png")


def _help(parser) -> str:
    return f"```text\n{parser.format_help().rstrip()}\n```\n"


def cli_reference() -> str:
    """Markdown: the top-level help, then one section per command with its full help."""
    os.environ["COLUMNS"] = "100"  # argparse wraps to the terminal; the page is fixed width
    from aero_pin.cli import build_parser, discover_commands

    parser = build_parser(discover_commands())
    sub = next(a for a in parser._actions if a.__class__.__name__ == "_SubParsersAction")
    parts = ["## aero-pin\n", _help(parser)]
    for name, command_parser in sorted(sub.choices.items()):
        parts += [f"## aero-pin {name}\n", _help(command_parser)]
    return "\n".join(parts)


def _first_line(path: Path) -> str:
    doc = ast.get_docstring(ast.parse(path.read_text(encoding="utf-8"))) or ""
    return " ".join(doc.split("\n\n")[0].split()) or "(no docstring)"


def module_list() -> str:
    """Markdown: every module under :data:`FOLDERS` with its docstring's first paragraph."""
    rows = ["| module | what it holds |", "|---|---|"]
    for folder in FOLDERS:
        for path in sorted((REPO / folder).rglob("*.py")):
            if path.name == "__init__.py" and path.stat().st_size < 80:
                continue
            text = _first_line(path).replace("|", "\\|")
            rows.append(f"| `{path.relative_to(REPO).as_posix()}` | {text} |")
    return "\n".join(rows) + "\n"


GENERATED = {"<!-- cli-reference -->": cli_reference, "<!-- module-list -->": module_list}


def on_page_markdown(markdown: str, page, config, files) -> str:
    for marker, make in GENERATED.items():
        if marker in markdown:
            markdown = markdown.replace(marker, make())
    return markdown


def on_files(files, config):
    for name in SCREENSHOTS:
        files.append(
            File.generated(config, f"images/{name}", abs_src_path=str(REPO / "viewer" / name))
        )
    return files
