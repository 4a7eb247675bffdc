"""The docs site builds with warnings as errors, its generated pages hold what they promise,
and the Python snippets of the README and the tutorials run as a reader would run them."""

from __future__ import annotations

import contextlib
import io
import re
import subprocess
import sys
import types
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parent.parent
SNIPPET_PAGES = (
    "README.md",
    *sorted(f"docs/tutorials/{p.name}" for p in (REPO / "docs/tutorials").glob("*.md")),
)
SHORT_S = 1.0
"""The run length the snippets' ``duration_s=10.0`` is cut to here [s]."""


def _python_blocks(page: str) -> list[str]:
    text = (REPO / page).read_text(encoding="utf-8")
    return re.findall(r"^```python\n(.*?)^```", text, re.S | re.M)


@pytest.mark.parametrize("page", SNIPPET_PAGES)
def test_the_snippets_of_a_page_run_in_order(page, tmp_path, monkeypatch):
    """Each page's ```python blocks run one after the other in one namespace, as a module (a
    class a block defines can be imported back by a run spec), in an empty folder."""
    blocks = _python_blocks(page)
    if page == "README.md" or page.startswith("docs/tutorials/"):
        assert blocks, f"{page} has no Python snippet"
    monkeypatch.chdir(tmp_path)
    name = "snippets_" + re.sub(r"\W", "_", Path(page).stem)
    module = types.ModuleType(name)
    sys.modules[name] = module
    out = io.StringIO()
    try:
        with contextlib.redirect_stdout(out):
            for k, code in enumerate(blocks):
                code = re.sub(r"duration_s=10\.0\b", f"duration_s={SHORT_S}", code)
                exec(compile(code, f"{page} (block {k + 1})", "exec"), module.__dict__)
    finally:
        del sys.modules[name]
    printed = out.getvalue()
    assert "Traceback" not in printed
    if page == "README.md":
        assert printed.startswith("SimResult(paper-exp1, multibody plant, nftsmc + fto")


def test_the_tutorials_say_what_their_snippets_print(tmp_path, monkeypatch):
    """Numbers the tutorials' prose or comments quote match what the code gives."""
    from aero_pin.robot.urdf_generator import write_robot_files

    urdf, rotors = write_robot_files(tmp_path)
    assert (urdf.name, rotors.name) == ("aero_pin_hexarotor.urdf", "aero_pin_hexarotor.rotors.toml")
    tutorial = (REPO / "docs/tutorials/own-robot.md").read_text()
    for line in ("yaw_moment_coeff_m = 0.016", "thrust_max_n = 15.0", 'frame = "rotor_1"'):
        assert line in tutorial and line in rotors.read_text()


def test_the_site_builds_with_warnings_as_errors(tmp_path):
    pytest.importorskip("mkdocs")
    pytest.importorskip("mkdocstrings")
    done = subprocess.run(
        [sys.executable, "-m", "mkdocs", "build", "--strict", "--site-dir", str(tmp_path)],
        cwd=REPO,
        capture_output=True,
        text=True,
        timeout=180,
    )
    assert done.returncode == 0, done.stderr[-3000:]
    cli = (tmp_path / "cli/index.html").read_text()
    from aero_pin.commands import BUILTIN_COMMANDS

    for name in BUILTIN_COMMANDS:  # every command's options, from its parser
        assert f"aero-pin {name}" in cli, name
    assert "--workers" in cli and "--scheduler" in cli
    layout = (tmp_path / "layout/index.html").read_text()
    modules = [p for p in (REPO / "aero_pin").rglob("*.py") if p.name != "__init__.py"]
    missing = [str(p.relative_to(REPO)) for p in modules if str(p.relative_to(REPO)) not in layout]
    assert missing == []
    api = (tmp_path / "api/index.html").read_text()
    for name in (
        "robot.loader.load_robot",
        "sim.spec.RunSpec",
        "sim.result.SimResult.plot",
        "metrics.report.run_metrics",
        "control.base.Controller",
    ):  # each documented from its docstring, under its full path
        assert f'id="aero_pin.{name}"' in api, name
    assert (tmp_path / "images/screenshot.png").read_bytes()[:4] == b"\x89PNG"
    assert not (tmp_path / "hooks.py").exists()


def test_the_readme_is_short_and_links_only_to_files_that_exist():
    text = (REPO / "README.md").read_text()
    assert len(text.splitlines()) < 200
    links = re.findall(r"\]\(([^)#]+)(?:#[^)]*)?\)", text)
    assert links and [link for link in links if not (REPO / link).exists()] == []
    assert "## Dependencies" in text  # why each dependency is there
