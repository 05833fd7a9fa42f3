"""Tests of rotor_rig.output_paths: an output path that cannot be written is a ConfigError naming the flag,
found before any work and without creating anything (issue 10 item 14)."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from rotor_rig.errors import ConfigError
from rotor_rig.output_paths import check_output_dir, check_output_file


def refused(fn, path: Path | str, fragment: str) -> None:
    with pytest.raises(ConfigError) as info:
        fn(path, "--out")
    assert info.value.key == "--out" and info.value.value == str(path)
    assert fragment in info.value.valid and "\n" not in str(info.value)


def test_file_paths_that_can_be_written(tmp_path: Path) -> None:
    assert check_output_file(tmp_path / "run.npz", "--out") == tmp_path / "run.npz"
    assert check_output_file(tmp_path / "a" / "b" / "run.npz", "--out") == tmp_path / "a" / "b" / "run.npz"
    (tmp_path / "old.npz").write_bytes(b"x")
    check_output_file(tmp_path / "old.npz", "--out")  # overwritten
    check_output_file("run.npz", "--out")  # relative, in the working directory
    assert sorted(p.name for p in tmp_path.iterdir()) == ["old.npz"]  # nothing created


def test_file_paths_that_cannot(tmp_path: Path) -> None:
    (tmp_path / "plain").write_text("x")
    refused(check_output_file, tmp_path, "not an existing directory")
    refused(check_output_file, "/dev/null/x.png", "(/dev/null is not a directory)")
    refused(check_output_file, tmp_path / "plain" / "deeper" / "x.png", f"({tmp_path / 'plain'} is not a dir")
    refused(check_output_file, "/dev/null", "a regular file path")


def test_directory_paths(tmp_path: Path) -> None:
    assert check_output_dir(tmp_path, "--out") == tmp_path
    check_output_dir(tmp_path / "new" / "deeper", "--out")
    assert list(tmp_path.iterdir()) == []  # nothing created
    (tmp_path / "plain").write_text("x")
    refused(check_output_dir, tmp_path / "plain", "not an existing file")
    refused(check_output_dir, tmp_path / "plain" / "figs", "is not a directory")
    refused(check_output_dir, "/dev/null/figs", "(/dev/null is not a directory)")


@pytest.mark.skipif(os.name != "posix" or os.geteuid() == 0, reason="root writes into read-only directories")
def test_unwritable_directory(tmp_path: Path) -> None:
    ro = tmp_path / "ro"
    ro.mkdir()
    ro.chmod(0o500)
    try:
        refused(check_output_file, ro / "x.png", "is not writable")
        refused(check_output_dir, ro / "figs", "is not writable")
        refused(check_output_dir, ro, "a writable directory")
    finally:
        ro.chmod(0o700)
