"""Hostile input at the trust boundaries, at the command line (docs/trust.md).

Every case starts from files in a fresh folder, runs one ``aero-pin`` command in it (in this
process, through ``aero_pin.cli.main``), and checks the exit status, the one line on stderr
(or the first, for ``validate``'s exit 4) and the folder listed before and after: a refused
command must leave every entry exactly as it was (files by SHA-256, links by target), one that
is allowed to write may only add what it names.

The groups: a data file that names code (nothing is imported without ``--allow-import``, and
an allowed class is checked before it is called); ``--out`` folders aero-pin did not make, or
whose files changed; leftovers that look like aero-pin's; malformed robot models; sizes and
numbers refused before any work; the files a replay may read.
"""

from __future__ import annotations

import dataclasses
import re
import sys
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest

from aero_pin.robot import generate_sidecar
from aero_pin.scenarios import parse_scenario
from aero_pin.sim.runner import run
from aero_pin.sim.spec import run_spec
from tests import hostile_files as h
from tests.conftest import cli_main

pytestmark = pytest.mark.xdist_group("hostile-inputs")  # the results are made once

Check = Callable[[dict, dict], None]


def unchanged(before: dict, after: dict) -> None:
    """Nothing on disk changed."""
    assert after == before


def adds(*prefixes: str) -> Check:
    """Everything that was there is unchanged, and the new entries are under ``prefixes``
    (nothing hidden is left behind)."""

    def check(before: dict, after: dict) -> None:
        assert {k: v for k, v in after.items() if k in before} == before
        new = sorted(set(after) - set(before))
        assert new and all(k.startswith(prefixes) for k in new), new

    return check


def replaced(name: str, *kept: str) -> Check:
    """Folder ``name`` now holds a new aero-pin output; every other entry is as before except
    ``kept`` ones, which must still be there unchanged too; nothing hidden is left."""

    def check(before: dict, after: dict) -> None:
        outside = {k: v for k, v in before.items() if not (k == name or k.startswith(name + "/"))}
        assert {k: after.get(k) for k in outside} == outside
        assert after[name] == "/" and f"{name}/manifest.json" in after
        assert after[f"{name}/manifest.json"] != before.get(f"{name}/manifest.json")
        for key in kept:
            assert after[key] == before[key]
        hidden = [k for k in after if k.startswith(".") and k not in before]
        assert not hidden, hidden

    return check


def _cleared(leftover: str, before: dict, after: dict) -> None:
    """The killed run's leftover is gone (and only it), and the output is in place."""
    assert not [k for k in after if k.startswith(leftover)]
    rest = {k: v for k, v in before.items() if not k.startswith(leftover)}
    replaced("run")(rest, after)


@dataclasses.dataclass(frozen=True)
class Hostile:
    """One case: files, the command, the exit status, the stderr line and what disk may do."""

    id: str
    setup: h.Setup
    argv: tuple[str, ...]
    code: int
    line: str
    """Pattern searched in the stderr line (after ``aero-pin CMD: ``)."""
    after: Check = unchanged
    import_path: bool = False
    """Put the case's folder on ``sys.path`` (for the modules a spec names)."""


RESULTS: dict[str, Path] = {}
"""Results the cases copy, made once by the ``results`` fixture."""


def _result(name: str, dest: str = "result.npz") -> h.Setup:
    return lambda d: h.copy_result(RESULTS[name], dest)(d)


def _result_with(change: Callable[[dict], object], dest: str = "result.npz") -> h.Setup:
    return lambda d: h.result_with(RESULTS["short"], dest, change)(d)


def _inflated(dest: str = "result.npz") -> h.Setup:
    return lambda d: h.inflated(RESULTS["short"], dest)(d)


def _sweep(body: str, top: str = "") -> h.Setup:
    """A sweep spec ``sw.toml`` on the paper plant: ``top`` at its top level, ``body`` after
    its ``[base]`` table."""
    return h.file(
        "sw.toml", f'format = "aero_pin.sweep/1"\n{top}[base]\nplants = ["paper"]\n{body}'
    )


def _axis(name: str, values: str) -> str:
    return f'[[axes]]\nname = "{name}"\nvalues = {values}\n'


def _grid(n_axes: int, per_axis: int) -> str:
    names = ["seed", "log_every", "scenario.seed", "scenario.noise.bound", "scenario.duration_s"]
    values = "[" + ", ".join(str(i + 1) for i in range(per_axis)) + "]"
    return "".join(_axis(names[i], values) for i in range(n_axes))


SIM = ("simulate", "s.toml")
SPEC = ("simulate", "--spec", "spec.toml")
SWEEP = ("sweep", "sw.toml", "--out", "sw", "--workers", "0", "--no-progress")
URDF = ("--urdf", "r.urdf", "--rotors", "r.rotors.toml")
RANDOM_SEED_AXIS = '[[axes]]\nname = "seed"\nlow = 0.0\nhigh = 1.0\n'
NESTED = "x = " + "[" * 40 + "1" + "]" * 40 + "\n"
DEEP = "x = " + "[" * 3000 + "]" * 3000 + "\n"
IMPORT_REFUSED = r"needs module '{m}' imported, .*pass --allow-import {m} "


def _canary_case(case_id: str, part: str, allow: bool, code: int, line: str, after=unchanged):
    module = f"canary_{case_id}"
    path = f"{module}:Boom" if part != "abstract" else f"{module}:Half"
    extra = ("--allow-import", module) if allow else ()
    return Hostile(
        case_id,
        h.steps(
            h.canary(module), h.spec(h.user_part(part.replace("abstract", "controller"), path))
        ),
        (*SPEC, *extra, "--out", "out"),
        code,
        line.format(m=module),
        after,
        import_path=True,
    )


CASES = [
    # --- a data file names code: nothing is imported or called without the opt-in -----------
    _canary_case("spec_controller_not_allowed", "controller", False, 2, IMPORT_REFUSED),
    _canary_case("spec_observer_not_allowed", "observer", False, 2, IMPORT_REFUSED),
    # allowed: the module runs (the user's choice) but its class is no Controller: not called
    _canary_case(
        "allowed_class_not_a_part",
        "controller",
        True,
        2,
        r"'{m}:Boom' is not a subclass of Controller",
        adds("imported"),
    ),
    _canary_case(
        "allowed_observer_not_a_part",
        "observer",
        True,
        2,
        r"'{m}:Boom' is not a subclass of Observer",
        adds("imported"),
    ),
    _canary_case(
        "allowed_abstract_controller",
        "abstract",
        True,
        2,
        r"'{m}:Half' does not implement control",
        adds("imported"),
    ),
    Hostile(
        "spec_names_os_system",
        h.spec(h.user_part("controller", "os:system", {"command": "touch pwned"})),
        (*SPEC, "--out", "out"),
        2,
        IMPORT_REFUSED.format(m="os"),
    ),
    Hostile(
        "os_system_allowed_is_still_not_called",
        h.spec(h.user_part("controller", "os:system", {"command": "touch pwned"})),
        (*SPEC, "--allow-import", "os", "--out", "out"),
        2,
        r"'os:system' is not a subclass of Controller",
    ),
    Hostile(
        "subprocess_class_allowed_is_not_called",
        h.spec(h.user_part("observer", "subprocess:Popen", {"args": ["touch", "pwned"]})),
        (*SPEC, "--allow-import", "subprocess", "--out", "out"),
        2,
        r"'subprocess:Popen' is not a subclass of Observer",
    ),
    Hostile(
        "allowed_part_with_unknown_fields",
        h.spec(
            h.user_part(
                "observer", "aero_pin.observers:LinearDOB", {"bandwidth_rad_s": 1.0, "x": 2}
            )
        ),
        (*SPEC, "--allow-import", "aero_pin", "--out", "out"),
        2,
        r"has no field\(s\) \['x'\]; its fields: ",
    ),
    Hostile(
        "spec_class_is_a_path",
        h.spec(h.user_part("controller", "../evil.py:Boom")),
        (*SPEC, "--out", "out"),
        2,
        r"class = '\.\./evil\.py:Boom' is not an import path 'module:QualName'",
    ),
    Hostile(
        "allow_import_not_a_module_name",
        h.spec(),
        (*SPEC, "--allow-import", "os:system", "--out", "out"),
        2,
        r"allow-import 'os:system' is not a module name",
    ),
    Hostile(
        "allow_import_without_a_spec",
        h.short,
        (*SIM, "--allow-import", "os", "--out", "out"),
        2,
        r"--allow-import applies to --spec only",
    ),
    Hostile(
        "spec_unknown_top_level_key",
        h.spec(lambda doc: doc.__setitem__("hook", "os:system")),
        (*SPEC, "--out", "out"),
        2,
        r"unknown run-spec key 'hook'; allowed keys: format, plant",
    ),
    Hostile(
        "spec_part_table_unknown_key",
        h.spec(lambda doc: doc["controller"].__setitem__("factory", "os:system")),
        (*SPEC, "--out", "out"),
        2,
        r"\[controller\] takes a string 'name' and an 'options' table only",
    ),
    Hostile(
        "spec_user_part_unknown_option",
        h.spec(
            lambda doc: doc.__setitem__(
                "observer", {"name": "m", "options": {"class": "m:C", "init": "os:system"}}
            )
        ),
        (*SPEC, "--out", "out"),
        2,
        r"unknown option\(s\) \['init'\]; a user's part takes class, fields, timing_fields",
    ),
    Hostile(
        "spec_blank_robot_hash",
        h.spec(lambda doc: doc["robot"].__setitem__("sha256", "")),
        (*SPEC, "--out", "out"),
        2,
        r"'sha256' = '' is not a SHA-256 \(64 hex digits\)",
    ),
    Hostile(
        "spec_robot_text_altered",
        h.spec(lambda doc: doc["robot"].__setitem__("urdf_xml", doc["robot"]["urdf_xml"] + " ")),
        (*SPEC, "--out", "out"),
        2,
        r"does not match its URDF and sidecar text .*; the record was altered",
    ),
    Hostile(
        "spec_nested_deeper_than_the_limit",
        h.file("spec.toml", NESTED),
        (*SPEC, "--out", "out"),
        2,
        r"spec\.toml: tables or arrays nested 41 levels deep; the limit is 32",
    ),
    Hostile(
        "spec_nested_past_the_parser",
        h.file("spec.toml", DEEP),
        (*SPEC, "--out", "out"),
        2,
        r"spec\.toml: tables or arrays nested too deeply to read; the limit is 32 levels",
    ),
    Hostile(
        "sweep_names_a_class",
        _sweep('[set]\n"controller.options.class" = "os:system"\n'),
        SWEEP,
        2,
        r"'controller\.options\.class' would name code to import; a sweep runs the built-in",
    ),
    Hostile(
        "sweep_axis_names_an_observer_class",
        _sweep(_axis("observer.options.class", '["os:system"]')),
        SWEEP,
        2,
        r"'observer\.options\.class' would name code to import",
    ),
    Hostile(
        "result_naming_code_replays_without_importing",
        lambda d: (
            h.canary("canary_replay")(d),
            _result_with(h.with_spec(h.user_part("controller", "canary_replay:Boom")))(d),
        ),
        ("view", "result.npz", "--html", "page.html"),
        0,
        "",
        adds("page.html"),
        import_path=True,
    ),
    # --- --out: only an unchanged aero-pin output is replaced --------------------------------
    Hostile(
        "out_empty_folder",
        h.steps(h.short, h.folder("out")),
        (*SIM, "--out", "out"),
        2,
        r"--out out is an empty folder aero-pin did not write; .*\(or pass --force",
    ),
    Hostile(
        "out_empty_folder_forced",
        h.steps(h.short, h.folder("out")),
        (*SIM, "--force", "--out", "out"),
        0,
        "",
        replaced("out"),
    ),
    Hostile(
        "out_symlink_to_a_users_folder",
        h.steps(h.short, h.file("mine/notes.txt", "mine\n"), h.link("out", "mine")),
        (*SIM, "--out", "out"),
        2,
        r"--out out is a symbolic link \(to mine\); aero-pin replaces the folder it is given",
    ),
    Hostile(
        "out_symlink_to_an_output",
        h.steps(h.short, h.output("real"), h.link("out", "real")),
        (*SIM, "--out", "out"),
        2,
        r"--out out is a symbolic link \(to real\)",
    ),
    Hostile(
        "out_symlink_forced_replaces_the_link_only",
        h.steps(h.short, h.file("mine/notes.txt", "mine\n"), h.link("out", "mine")),
        (*SIM, "--force", "--out", "out"),
        0,
        "",
        replaced("out", "mine", "mine/notes.txt"),
    ),
    Hostile(
        "out_dangling_symlink",
        h.steps(h.short, h.link("out", "nowhere")),
        (*SIM, "--out", "out"),
        2,
        r"--out out is a symbolic link \(to nowhere\)",
    ),
    Hostile(
        "out_edited_output",
        h.steps(h.short, h.output(), h.file("run/metrics.json", '{"mine": 1}\n')),
        (*SIM, "--out", "run"),
        2,
        r"--out run no longer matches its manifest\.json \(metrics\.json differs from its "
        r"manifest\.json entry\)",
    ),
    Hostile(
        "out_edited_output_forced",
        h.steps(h.short, h.output(), h.file("run/metrics.json", '{"mine": 1}\n')),
        (*SIM, "--force", "--out", "run"),
        0,
        "",
        replaced("run"),
    ),
    Hostile(
        "out_output_missing_a_file",
        h.steps(
            h.short,
            h.output(files={"a.json": "1\n", "b.json": "2\n"}),
            lambda d: (d / "run/b.json").unlink(),
        ),
        (*SIM, "--out", "run"),
        2,
        r"\(b\.json is in its manifest\.json but missing\)",
    ),
    Hostile(
        "out_output_with_a_users_file",
        h.steps(h.short, h.output(), h.file("run/notes.txt", "mine\n")),
        (*SIM, "--out", "run"),
        2,
        r"\(notes\.txt is not in its manifest\.json\)",
    ),
    Hostile(
        "out_output_with_a_users_hidden_file",
        h.steps(h.short, h.output(), h.file("run/.notes", "mine\n")),
        (*SIM, "--out", "run"),
        2,
        r"\(\.notes is not in its manifest\.json\)",
    ),
    Hostile(
        "out_output_with_a_link_inside",
        h.steps(h.short, h.output(), h.folder("mine"), h.link("run/data", "../mine")),
        (*SIM, "--out", "run"),
        2,
        r"\(data is not in its manifest\.json\)",
    ),
    Hostile(
        "out_manifest_lists_a_file_outside",
        h.steps(
            h.short,
            h.output(),
            h.manifest_edit(
                "run", lambda m: m["files"].append({"path": "../s.toml", "bytes": 18, "sha256": ""})
            ),
        ),
        (*SIM, "--out", "run"),
        2,
        r"its manifest\.json has a malformed entry \{'path': '\.\./s\.toml'",
    ),
    Hostile(
        "out_manifest_not_a_table",
        h.steps(h.short, h.file("run/manifest.json", "[1, 2]\n")),
        (*SIM, "--out", "run"),
        2,
        r"--out run is not an aero-pin output folder \(it holds manifest\.json and no manifest",
    ),
    Hostile(
        "out_manifest_with_nan",
        h.steps(
            h.short,
            h.output(),
            h.manifest_edit("run", lambda m: m.__setitem__("complete", float("nan"))),
        ),
        (*SIM, "--out", "run"),
        2,
        r"--out run is not an aero-pin output folder",
    ),
    Hostile(
        "out_manifest_nested_deep",
        h.steps(h.short, h.output(), h.file("run/manifest.json", "[" * 5000 + "]" * 5000)),
        (*SIM, "--out", "run"),
        2,
        r"--out run is not an aero-pin output folder",
    ),
    Hostile(
        "out_users_folder_without_manifest",
        h.steps(h.short, h.file("run/data/table.csv", "1,2\n")),
        (*SIM, "--out", "run"),
        2,
        r"is not an aero-pin output folder \(it holds data/table\.csv and no manifest\.json\)",
    ),
    Hostile(
        "out_unchanged_output_is_replaced",
        h.steps(h.short, h.output()),
        (*SIM, "--out", "run"),
        0,
        "",
        replaced("run"),
    ),
    Hostile(
        "out_users_lookalike_temp_folder_is_kept",
        h.steps(
            h.short, h.work_folder(".run.tmp-0123456789ab", "run", "0123456789ab", marker=False)
        ),
        (*SIM, "--out", "run"),
        0,
        "",
        replaced("run", ".run.tmp-0123456789ab", ".run.tmp-0123456789ab/mine.txt"),
    ),
    Hostile(
        "out_lookalike_with_a_forged_marker_is_kept",
        h.steps(h.short, h.work_folder(".run.tmp-0123456789ab", "run", "ffffffffffff")),
        (*SIM, "--out", "run"),
        0,
        "",
        replaced("run", ".run.tmp-0123456789ab/mine.txt"),
    ),
    Hostile(
        "out_users_folder_named_like_an_old_one_is_kept",
        h.steps(h.short, h.work_folder(".run.old-notes", "run", "notes")),
        (*SIM, "--out", "run"),
        0,
        "",
        replaced("run", ".run.old-notes/mine.txt"),
    ),
    Hostile(
        "out_another_outputs_temp_folder_is_kept",
        h.steps(
            h.short,
            h.work_folder(".run.tmp-x.tmp-0123456789ab", "run.tmp-x", "0123456789ab"),
        ),
        (*SIM, "--out", "run"),
        0,
        "",
        replaced("run", ".run.tmp-x.tmp-0123456789ab/mine.txt"),
    ),
    Hostile(
        "out_stale_temp_folder_of_a_killed_run_is_cleared",
        h.steps(h.short, h.work_folder(".run.tmp-0123456789ab", "run", "0123456789ab")),
        (*SIM, "--out", "run"),
        0,
        "",
        lambda before, after: _cleared(".run.tmp-0123456789ab", before, after),
    ),
    Hostile(
        "out_refused_run_removes_the_folders_it_made",
        h.short,
        ("simulate", "nosuch.toml", "--out", "new/deeper/out"),
        2,
        r"scenario file not found: nosuch\.toml; nothing written to new/deeper/out",
    ),
    Hostile(
        "out_refused_run_leaves_an_earlier_output",
        h.steps(h.output(), h.file("bad.toml", "duration_s = -1\n")),
        ("simulate", "bad.toml", "--out", "run"),
        2,
        r"duration_s = -1.*; run left as it was",
    ),
    # --- robot models ---------------------------------------------------------------------
    Hostile(
        "urdf_two_masses",
        h.steps(
            h.short, h.robot(h.replace_once(h.AIRFRAME_MASS, h.AIRFRAME_MASS + '<mass value="1"/>'))
        ),
        (*SIM, "--plant", "multibody", *URDF, "--out", "out"),
        2,
        r"link 'base_link' has 2 <mass> elements in its <inertial>; give one",
    ),
    Hostile(
        "urdf_two_inertials",
        h.steps(
            h.short,
            h.robot(
                h.replace_once(
                    "<inertial>",
                    '<inertial><mass value="1"/>' + h.AIRFRAME_INERTIA + "</inertial><inertial>",
                )
            ),
        ),
        (*SIM, "--plant", "multibody", *URDF, "--out", "out"),
        2,
        r"link 'base_link' has 2 <inertial> elements; give one",
    ),
    Hostile(
        "urdf_two_origins_in_an_inertial",
        h.steps(
            h.short,
            h.robot(h.replace_once(h.AIRFRAME_MASS, h.AIRFRAME_MASS + '<origin xyz="1 0 0"/>')),
        ),
        (*SIM, "--plant", "multibody", *URDF, "--out", "out"),
        2,
        r"link 'base_link' has 2 <origin> elements in its <inertial>",
    ),
    Hostile(
        "urdf_inertia_missing_attributes",
        h.steps(
            h.short,
            h.robot(
                h.replace_once(h.AIRFRAME_INERTIA, '<inertia ixx="0.29" iyy="0.29" izz="0.15"/>')
            ),
        ),
        (*SIM, "--plant", "multibody", *URDF, "--out", "out"),
        2,
        r"link 'base_link' has an <inertia> without ixy, ixz, iyz; give all six",
    ),
    Hostile(
        "urdf_inertial_without_inertia",
        h.steps(h.short, h.robot(h.replace_once(h.AIRFRAME_INERTIA, ""))),
        (*SIM, "--plant", "multibody", *URDF, "--out", "out"),
        2,
        r"link 'base_link' has an <inertial> without <inertia>",
    ),
    Hostile(
        "urdf_mass_without_value",
        h.steps(h.short, h.robot(h.replace_once(h.AIRFRAME_MASS, "<mass/>"))),
        (*SIM, "--plant", "multibody", *URDF, "--out", "out"),
        2,
        r"link 'base_link' has a <mass> without its value attribute",
    ),
    Hostile(
        "urdf_zero_airframe_inertia",
        h.steps(
            h.short,
            h.robot(
                h.replace_once(
                    h.AIRFRAME_INERTIA, '<inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>'
                )
            ),
        ),
        (*SIM, "--plant", "multibody", *URDF, "--out", "out"),
        2,
        r"the airframe 'base_link' .* has principal moments of inertia 0, 0, 0 kg m\^2; each "
        r"must be > 0",
    ),
    Hostile(
        "urdf_triangle_inequality",
        h.steps(
            h.short,
            h.robot(
                h.replace_once(
                    h.AIRFRAME_INERTIA,
                    '<inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.5"/>',
                )
            ),
        ),
        (*SIM, "--plant", "multibody", *URDF, "--out", "out"),
        2,
        r"break the triangle inequality \(0\.5 > 0\.1 \+ 0\.1\); no rigid body has this inertia",
    ),
    Hostile(
        "validate_triangle_inequality_is_a_failed_check",
        h.robot(
            h.replace_once(
                h.AIRFRAME_INERTIA,
                '<inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.5"/>',
            )
        ),
        ("validate", *URDF, "--out", "v"),
        4,
        r"FAIL link_inertias: .*violate the triangle inequality",
        adds("v"),
    ),
    Hostile(
        "urdf_prismatic_arm_joint",
        h.steps(
            h.short,
            h.robot(h.replace_once(h.ARM_JOINT, '<joint name="arm_joint_1" type="prismatic">')),
        ),
        (*SIM, "--plant", "multibody", *URDF, "--out", "out"),
        2,
        r"arm joint 'arm_joint_1' is a prismatic joint; aero_pin's arm joints are revolute",
    ),
    Hostile(
        "validate_prismatic_arm_joint",
        h.robot(h.replace_once(h.ARM_JOINT, '<joint name="arm_joint_1" type="prismatic">')),
        ("validate", *URDF, "--out", "v"),
        4,
        r"FAIL sidecar_matches_urdf: .*arm joint 'arm_joint_1' is a prismatic joint",
        adds("v"),
    ),
    Hostile(
        "sidecar_of_another_robot",
        h.steps(
            h.short,
            h.robot(
                sidecar=generate_sidecar().replace(
                    'robot = "aero_pin_hexarotor"', 'robot = "borinot"'
                )
            ),
        ),
        (*SIM, "--plant", "multibody", *URDF, "--out", "out"),
        2,
        r"the sidecar was written for robot 'borinot', but the URDF is robot "
        r"'aero_pin_hexarotor'",
    ),
    Hostile(
        "validate_sidecar_of_another_robot",
        h.robot(
            sidecar=generate_sidecar().replace('robot = "aero_pin_hexarotor"', 'robot = "borinot"')
        ),
        ("validate", *URDF, "--out", "v"),
        4,
        r"FAIL sidecar_matches_urdf: the sidecar was written for robot 'borinot'",
        adds("v"),
    ),
    Hostile(
        "sidecar_nested_deep",
        h.steps(h.short, h.robot(sidecar=NESTED + generate_sidecar())),
        (*SIM, "--plant", "multibody", *URDF, "--out", "out"),
        2,
        r"r\.rotors\.toml: tables or arrays nested 41 levels deep; the limit is 32",
    ),
    # --- sizes and numbers, refused before any work ---------------------------------------
    Hostile(
        "sweep_grid_over_the_point_limit",
        _sweep(_grid(5, 11)),
        SWEEP,
        2,
        r"the sweep's points = 161051 is over the limit of 100000 \(--max-points N raises it\)",
    ),
    Hostile(
        "sweep_random_1e12_points",
        _sweep('[sampling]\nkind = "random"\nn = 1000000000000\n' + RANDOM_SEED_AXIS),
        SWEEP,
        2,
        r"the sweep's points = 1e\+12 is over the limit of 100000",
    ),
    Hostile(
        "sweep_over_a_lowered_limit",
        _sweep(_axis("seed", "[1, 2, 3]")),
        (*SWEEP, "--max-points", "2"),
        2,
        r"the sweep's points = 3 is over the limit of 2",
    ),
    Hostile(
        "sweep_nan_axis_value",
        _sweep(_axis("scenario.noise.bound", "[0.0, nan]")),
        SWEEP,
        2,
        r"axes\[0\]\.values\[1\] = nan: need a finite number",
    ),
    Hostile(
        "sweep_inf_set_value",
        _sweep('[set]\n"scenario.noise.bound" = inf\n'),
        SWEEP,
        2,
        r"set\.scenario\.noise\.bound = inf: need a finite number",
    ),
    Hostile(
        "sweep_unknown_scenario_key",
        _sweep(_axis("scenario.bogus", "[1]")),
        SWEEP,
        2,
        r"'scenario\.bogus': a scenario has no key 'bogus'; its keys: name, description",
    ),
    Hostile(
        "sweep_unknown_scenario_table_key",
        _sweep(_axis("scenario.noise.level", "[1]")),
        SWEEP,
        2,
        r"'scenario\.noise\.level': a scenario's \[noise\] has no key 'level'; its keys: bound, "
        r"rate_hz",
    ),
    Hostile(
        "sweep_unknown_observer_option",
        _sweep(_axis("observer.options.gain", "[1]")),
        SWEEP,
        2,
        r"'observer\.options\.gain': observer 'fto' has no option 'gain'",
    ),
    Hostile(
        "sweep_unknown_gain",
        _sweep(_axis("controller.options.gains.k9", "[1]")),
        SWEEP,
        2,
        r"'controller\.options\.gains\.k9': controller 'nftsmc' has no option 'gains\.k9'",
    ),
    Hostile(
        "sweep_unknown_top_level_key",
        _sweep("", top="hook = 1\n"),
        SWEEP,
        2,
        r"unknown key 'hook' in the top-level table",
    ),
    Hostile(
        "sweep_nested_past_the_parser",
        _sweep(DEEP),
        SWEEP,
        2,
        r"tables or arrays nested too deeply to read; the limit is 32 levels",
    ),
    Hostile(
        "scenario_nested_deep",
        h.file("s.toml", h.SHORT + NESTED),
        (*SIM, "--out", "out"),
        2,
        r"s\.toml: tables or arrays nested 41 levels deep; the limit is 32",
    ),
    Hostile(
        "scenario_target_far_away",
        h.file("s.toml", h.SHORT + "[target]\nposition = [1e5, 0, 0, 0, 0, 0]\n"),
        (*SIM, "--out", "out"),
        2,
        r"Scenario target is 100000 m from the initial position; the limit is 1000 m",
    ),
    Hostile(
        "view_fps_over_the_frame_limit",
        _result("short"),
        ("view", "result.npz", "--fps", "1e7", "--html", "page.html"),
        2,
        r"--fps 1e\+07 over 0\.05 s: the replay's keyframes = 500001 is over the limit of "
        r"200000 \(lower --fps\)",
    ),
    Hostile(
        "view_fps_nan",
        _result("short"),
        ("view", "result.npz", "--fps", "nan", "--html", "page.html"),
        2,
        r"ViewStyle\.fps = nan is not allowed",
    ),
    Hostile(
        "view_result_inflating_past_the_limit",
        _inflated(),
        ("view", "result.npz", "--html", "page.html"),
        2,
        r"result\.npz: its arrays' decompressed size = 8\.\d+e\+09 bytes is over the limit "
        r"of 4\.29497e\+09 bytes",
    ),
    Hostile(
        "view_result_header_with_nan",
        _result_with(lambda a: a.__setitem__("header_json", np.array('{"format": NaN}'))),
        ("view", "result.npz", "--html", "page.html"),
        2,
        r"result\.npz is not a readable aero_pin result: .*NaN is not a JSON number",
    ),
    Hostile(
        "validate_margin_nan",
        lambda d: None,
        ("validate", "--hover-margin", "nan", "--out", "v"),
        2,
        r"hover margin = nan: need a fraction of the thrust range in \[0, 1\)",
    ),
    Hostile(
        "validate_margin_inf",
        lambda d: None,
        ("validate", "--hover-margin", "inf", "--out", "v"),
        2,
        r"hover margin = inf: need a fraction",
    ),
    Hostile(
        "validate_negative_seed",
        lambda d: None,
        ("validate", "--seed", "-1", "--out", "v"),
        2,
        r"seed = -1: need an integer >= 0",
    ),
    Hostile(
        "bench_repeat_0",
        lambda d: None,
        ("bench", "--repeat", "0"),
        2,
        r"--repeat = 0: need an integer >= 3",
    ),
    Hostile(
        "bench_workers_0",
        lambda d: None,
        ("bench", "--workers", "0"),
        2,
        r"--workers = 0: need an integer >= 1",
    ),
    Hostile(
        "bench_batch_1e9",
        lambda d: None,
        ("bench", "--batch", "1000000000"),
        2,
        r"--batch = 1e\+09 is over the limit of 100000",
    ),
    # --- what a replay may read ---------------------------------------------------------
    Hostile(
        "view_mesh_outside_the_result",
        _result("mesh"),
        ("view", "result.npz", "--html", "page.html"),
        0,
        r"warning: mesh 'base_link_0' would read /\S+/secret/s\.stl, outside the result's "
        r"folder and the robot's package folders; drawn as a sphere",
        adds("page.html"),
    ),
    Hostile(
        "view_scenario_named_like_a_path",
        _result_with(
            h.with_spec(lambda doc: doc["scenario"].__setitem__("name", "../../etc/passwd"))
        ),
        ("view", "result.npz", "--html", "page.html"),
        0,
        "",
        adds("page.html"),
    ),
]


@pytest.fixture(scope="module")
def results(tmp_path_factory):
    """A short paper result, and a multibody one whose URDF names a mesh by an absolute path
    outside its folder (``secret/s.stl``, a real STL)."""
    d = tmp_path_factory.mktemp("hostile_results")
    short = parse_scenario({"duration_s": 0.05}, "short", "short")
    run(run_spec(short)).result.save(d / "short.npz")
    secret = d / "secret"
    secret.mkdir()
    _write_stl(secret / "s.stl")
    mesh = f'<visual><geometry><mesh filename="{secret / "s.stl"}"/></geometry></visual>'
    h.robot(h.replace_once('<link name="base_link">', '<link name="base_link">' + mesh))(d)
    from aero_pin.robot import load_robot

    robot = load_robot(d / "r.urdf", d / "r.rotors.toml")
    run(run_spec(short, "multibody", robot=robot)).result.save(d / "mesh.npz")
    RESULTS.update(short=d / "short.npz", mesh=d / "mesh.npz", secret=secret / "s.stl")
    return RESULTS


def _write_stl(path: Path, n: int = 2000) -> None:
    """A binary STL of ``n`` thin triangles (about 100 kB)."""
    import struct

    with path.open("wb") as fh:
        fh.write(b"\0" * 80 + struct.pack("<I", n))
        for i in range(n):
            fh.write(struct.pack("<12fH", 0, 0, 1, i * 1e-4, 0, 0, 0.1, 0, 0, 0, 0.1, 0, 0))


def test_there_are_at_least_60_hostile_cases():
    assert len(CASES) >= 60
    assert len({c.id for c in CASES}) == len(CASES)


@pytest.mark.parametrize("case", CASES, ids=[c.id for c in CASES])
def test_hostile_case(case, results, tmp_path, capfd, monkeypatch):
    folder = tmp_path / "case"
    folder.mkdir()
    case.setup(folder)
    if case.import_path:
        monkeypatch.syspath_prepend(str(folder))
    before = h.listing(folder)
    try:
        done = cli_main(*case.argv, cwd=folder, capture=capfd)
    finally:
        for name in [m for m in sys.modules if m.startswith("canary_")]:
            del sys.modules[name]
    after = h.listing(folder)
    assert "Traceback" not in done.stderr, done.stderr
    assert done.returncode == case.code, done.stderr
    lines = done.stderr.strip().splitlines()
    if case.line:
        assert lines, "no message"
        if case.code != 4:  # validate prints one line per failed check
            assert len(lines) == 1, done.stderr
        prefix = f"aero-pin {case.argv[0]}: "
        assert lines[0].startswith(prefix), lines[0]
        assert re.search(case.line, lines[0]), lines[0]
    else:
        assert lines == [], done.stderr
    case.after(before, after)
    assert not {"pwned", "instantiated"} & set(after), after  # no code a file named was called
