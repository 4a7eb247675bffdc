"""Hostile disks: a full disk and a read-only mount (tmpfs mounts, skipped with the reason
where mounting is not allowed).
"""

from __future__ import annotations

import os
import re
import subprocess
from pathlib import Path

import pytest

from aero_pin.outdir import MANIFEST, verify_folder
from tests.hardening_cases import SHORT, _hidden, _main, _previous_output


def _mount_tmpfs(folder: Path, options: str) -> None:
    folder.mkdir()
    if os.geteuid() != 0:
        pytest.skip("mounting a tmpfs needs root; this test runs as another user")
    done = subprocess.run(
        ["mount", "-t", "tmpfs", "-o", options, "tmpfs", str(folder)],
        capture_output=True,
        text=True,
    )
    if done.returncode != 0:
        pytest.skip(f"cannot mount a tmpfs here ({done.stderr.strip() or done.returncode})")


@pytest.fixture
def mounts():
    made: list[Path] = []
    yield made
    for folder in reversed(made):
        subprocess.run(["umount", "-l", str(folder)], capture_output=True)


def test_a_full_disk_leaves_the_previous_output(tmp_path, mounts):
    disk = tmp_path / "disk"
    _mount_tmpfs(disk, "size=64k")
    mounts.append(disk)
    (tmp_path / "s.toml").write_text(SHORT)
    assert _main(tmp_path, "simulate", "s.toml", "--out", "disk/run") == (0, "")
    before = (disk / "run" / MANIFEST).read_bytes()
    code, err = _main(tmp_path, "simulate", "s.toml", "--out", "disk/run")
    assert code == 2
    assert re.fullmatch(
        r"aero-pin simulate: error: disk/run/\S+: cannot write: No space left on device; "
        r"disk/run left as it was",
        err.strip(),
    ), err
    assert (disk / "run" / MANIFEST).read_bytes() == before
    verify_folder(disk / "run")
    assert _hidden(disk) == []


def test_a_read_only_mount_is_refused_before_the_run(tmp_path, mounts):
    ro = tmp_path / "ro"
    _mount_tmpfs(ro, "size=1m")
    mounts.append(ro)
    _previous_output(ro)
    done = subprocess.run(["mount", "-o", "remount,ro", str(ro)], capture_output=True, text=True)
    if done.returncode != 0:
        pytest.skip(f"cannot remount the tmpfs read-only ({done.stderr.strip()})")
    (tmp_path / "s.toml").write_text(SHORT)
    for out in ("ro/run", "ro/new"):
        code, err = _main(tmp_path, "simulate", "s.toml", "--out", out)
        assert code == 2
        assert re.fullmatch(
            rf"aero-pin simulate: error: --out {out}: cannot create its lock file beside it: "
            rf"Read-only file system",
            err.strip(),
        ), err
    assert sorted(p.name for p in ro.iterdir()) == ["run"]
