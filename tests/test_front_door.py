"""The front door: ``import aero_pin`` offers what one run needs, and the docs' "From Python"
page (``docs/from-python.md``) uses only that and runs (shortened)."""

from __future__ import annotations

import ast
import contextlib
import importlib
import io
import re
import subprocess
import sys
import types
from pathlib import Path

import numpy as np
import pytest

import aero_pin

REPO = Path(__file__).resolve().parents[1]
FROM_PYTHON = REPO / "docs" / "from-python.md"
SHORT_S = 1.0
"""The run length the page's examples are cut to here [s] (1.2 s and 2.2 s of CPU)."""


def _from_python_blocks() -> list[str]:
    """The ```python blocks of the "From Python" page, in order."""
    text = FROM_PYTHON.read_text(encoding="utf-8")
    return re.findall(r"^```python\n(.*?)^```", text, re.S | re.M)


def _shortened(code: str) -> str:
    """``code`` with its one run length ``duration_s=10.0`` cut to :data:`SHORT_S`."""
    short, n = re.subn(r"duration_s=10\.0\b", f"duration_s={SHORT_S}", code)
    assert n <= 1, code
    return short


def _run_block(code: str, name: str) -> tuple[dict, str]:
    """Run ``code`` as the module ``name`` (so a class it defines can be imported back by a
    run spec, as from a user's script); its namespace and stdout."""
    module = types.ModuleType(name)
    sys.modules[name] = module
    out = io.StringIO()
    try:
        with contextlib.redirect_stdout(out):
            exec(compile(code, f"docs/from-python.md ({name})", "exec"), module.__dict__)
    finally:
        del sys.modules[name]
    return module.__dict__, out.getvalue()


# --- the names ---------------------------------------------------------------------------


def test_every_front_door_name_is_its_subpackages_object():
    lazy = aero_pin._LAZY
    assert set(aero_pin.__all__) == {"__version__", *lazy}
    assert set(aero_pin.__all__) <= set(dir(aero_pin))
    for name, module in lazy.items():
        assert getattr(aero_pin, name) is getattr(importlib.import_module(module), name), name
    with pytest.raises(AttributeError, match="has no attribute 'run_closed_loop'"):
        aero_pin.run_closed_loop  # noqa: B018  (a subpackage's name, not the front door's)


def test_type_checkers_see_the_same_names_as_the_lazy_table():
    """The ``if TYPE_CHECKING:`` imports (what mypy reads) equal ``_LAZY`` (what runs)."""
    tree = ast.parse((REPO / "aero_pin" / "__init__.py").read_text(encoding="utf-8"))
    guarded = next(
        node
        for node in tree.body
        if isinstance(node, ast.If) and getattr(node.test, "id", None) == "TYPE_CHECKING"
    )
    imported = {
        alias.name: node.module
        for node in guarded.body
        if isinstance(node, ast.ImportFrom)
        for alias in node.names
    }
    assert imported == aero_pin._LAZY


def test_import_aero_pin_loads_neither_numpy_nor_a_subpackage():
    code = (
        "import sys, aero_pin\n"
        "print(sorted(m for m in sys.modules if m.startswith(('aero_pin', 'numpy'))))"
    )
    done = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True, timeout=60
    )
    assert done.stdout.strip() == "['aero_pin']"


# --- the page ------------------------------------------------------------------------------


def test_from_python_page_from_python_uses_only_the_front_door():
    blocks = _from_python_blocks()
    assert len(blocks) == 3
    exported = set(aero_pin.__all__)
    for code in blocks:
        tree = ast.parse(code)
        for node in ast.walk(tree):
            if isinstance(node, ast.Import):
                bad = [a.name for a in node.names if a.name.startswith("aero_pin.")]
                assert bad == [], bad
            elif isinstance(node, ast.ImportFrom) and (node.module or "").startswith("aero_pin"):
                assert node.module == "aero_pin", node.module
                assert {a.name for a in node.names} <= exported
            elif isinstance(node, ast.Attribute) and getattr(node.value, "id", "") == "aero_pin":
                assert node.attr in exported, node.attr


def test_from_python_page_robot_example_gives_the_arms_weight_at_rest():
    ns, _ = _run_block(_from_python_blocks()[0], "readme_robot")
    robot, q, v, a = ns["robot"], ns["q"], ns["v"], ns["a"]
    wrench = aero_pin.reaction_wrench(robot, q, v, a)
    # At rest, with the airframe level, the arm pushes down on it with its weight.
    weight = robot.arm_mass_kg * robot.gravity_m_s2
    np.testing.assert_allclose(wrench[:3], [0.0, 0.0, -weight], atol=1e-12)
    assert ns["borinot"].n_arm == 2


def test_from_python_page_run_example_saves_reloads_and_scores_a_batch(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    ns, out = _run_block(_shortened(_from_python_blocks()[1]), "readme_run")
    result, again = ns["result"], ns["again"]
    assert result.x.shape[1] == 2 and result.t_s[-1] == pytest.approx(SHORT_S)
    np.testing.assert_array_equal(again.x, result.x)  # the file round-trips bit for bit
    assert not np.array_equal(result.x[:, 0], result.x[:, 1])  # two seeds, two noises
    title, error, toml = out.split("\n", 2)
    assert title == again.spec.title and "multibody" in title
    final = aero_pin.run_metrics(again, member=1).channels["x"].tracking.final_error
    assert float(error) == final
    assert toml.rstrip("\n") == again.spec.to_toml()[:200].rstrip("\n")


def test_from_python_page_controller_example_flies_and_is_recorded_by_import_path():
    ns, out = _run_block(_shortened(_from_python_blocks()[2]), "readme_controller")
    result = ns["result"]
    assert result.spec.controller.options["class"] == "readme_controller:PD"
    assert result.t_s[-1] == pytest.approx(SHORT_S)
    assert float(out) == aero_pin.run_metrics(result).channels["z"].tracking.final_error
    # z starts 0.2 m above its target: a critically damped PD at w = 2 rad/s brings the error
    # to 0.2 (1 + 2 t) exp(-2 t) = 0.081 m at 1 s (the cascade's lag adds about a tenth).
    z_error = result.x[-1, 0, 2] - result.target[0, 2]
    assert z_error == pytest.approx(0.2 * 3.0 * np.exp(-2.0), rel=0.2)
