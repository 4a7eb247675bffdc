"""A report's HTML twin: ``report.html`` beside ``report.md``, the figures inline.

The Markdown is rendered by Python-Markdown (tables included) and every local PNG it shows
(a Markdown image or an ``<img src>``) is embedded as a ``data:`` URL, so the page is one
file that opens anywhere, mailed or moved, with no folder beside it and no network. Links to
other files of the folder (the replays, the JSON) stay relative.
"""

from __future__ import annotations

import base64
import html
import re
from pathlib import Path

import markdown

from aero_pin.io import atomic_write_text

STYLE = """
body { font: 15px/1.5 system-ui, sans-serif; max-width: 1100px; margin: 2em auto; padding: 0 1em; }
table { border-collapse: collapse; font-size: 13px; margin: 1em 0; display: block;
  overflow-x: auto; }
th, td { border: 1px solid #ccc; padding: 3px 6px; text-align: left; vertical-align: top; }
th { background: #f3f3f3; }
img { max-width: 100%; }
code { background: #f5f5f5; padding: 0 3px; }
"""

_SRC = re.compile(r'(<img\b[^>]*?\bsrc=")([^"]+)(")')


def _inline_images(body: str, folder: Path) -> str:
    """``body`` with every ``<img src>`` naming a PNG in ``folder`` turned into a data URL
    (a source that is not a file there is left as it is)."""

    def embed(match: re.Match) -> str:
        source = html.unescape(match.group(2))
        path = (folder / source).resolve()
        if source.startswith(("data:", "http:", "https:")) or path.suffix.lower() != ".png":
            return match.group(0)
        if not path.is_file() or folder.resolve() not in path.parents:
            return match.group(0)
        data = base64.b64encode(path.read_bytes()).decode("ascii")
        return f"{match.group(1)}data:image/png;base64,{data}{match.group(3)}"

    return _SRC.sub(embed, body)


def report_html(text: str, folder: Path, title: str) -> str:
    """The HTML page of the Markdown ``text`` whose figures live in ``folder``."""
    body = markdown.markdown(text, extensions=["tables"], output_format="html")
    return (
        '<!DOCTYPE html>\n<html lang="en">\n<head>\n<meta charset="utf-8">\n'
        f"<title>{html.escape(title)}</title>\n<style>{STYLE}</style>\n</head>\n<body>\n"
        f"{_inline_images(body, folder)}\n</body>\n</html>\n"
    )


def write_report_html(report_md: Path) -> Path:
    """Write ``report.html`` beside ``report_md`` (atomically); its title is the report's
    first heading."""
    text = report_md.read_text(encoding="utf-8")
    heading = re.search(r"^# (.+)$", text, re.M)
    title = heading.group(1).strip() if heading else report_md.parent.name
    page = report_html(text, report_md.parent, title)
    return atomic_write_text(report_md.with_suffix(".html"), page)
