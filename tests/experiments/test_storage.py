"""The storage probe: unusable result paths fail in one line before Ray starts, leaving nothing."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from auv_ray.experiments.storage import PROBE_NAME, StorageError, check_storage
from auv_ray.tune import main


def _tree(root: Path) -> list[str]:
    return sorted(str(p.relative_to(root)) for p in root.rglob("*"))


def test_writable_path_passes_and_leaves_the_tree_as_it_was(tmp_path):
    check_storage(str(tmp_path / "a" / "b" / "results"))
    assert _tree(tmp_path) == []
    (tmp_path / "existing").mkdir()
    check_storage(str(tmp_path / "existing"))
    assert _tree(tmp_path) == ["existing"]


def test_path_under_a_file_is_refused_without_leftovers(tmp_path):
    (tmp_path / "notes.txt").write_text("x")
    with pytest.raises(StorageError, match="notes.txt/results.*is a file, not a directory"):
        check_storage(str(tmp_path / "notes.txt" / "results"))
    with pytest.raises(StorageError, match="is a file, not a directory"):
        check_storage(str(tmp_path / "notes.txt"))
    assert _tree(tmp_path) == ["notes.txt"]


@pytest.mark.skipif(not Path("/proc/self").is_dir(), reason="needs Linux /proc")
def test_unwritable_path_is_refused():
    with pytest.raises(StorageError, match="'/proc/x/results' cannot hold results"):
        check_storage("/proc/x/results")


@pytest.mark.skipif(not Path("/dev/full").exists(), reason="needs /dev/full")
def test_full_disk_is_refused_and_created_folders_are_removed(tmp_path, monkeypatch):
    # /dev/full answers every write with ENOSPC: a probe file that lands on it sees a full disk.
    (tmp_path / "results").mkdir()
    os.symlink("/dev/full", tmp_path / "results" / PROBE_NAME)
    with pytest.raises(StorageError, match="the disk is full"):
        check_storage(str(tmp_path / "results"))
    assert _tree(tmp_path) == ["results"]  # the probe (here the link) is gone, the folder kept


def test_uris_are_left_to_ray():
    check_storage("s3://bucket/prefix")


def test_cli_refuses_a_bad_storage_path_in_one_line_before_ray(tmp_path, capsys):
    (tmp_path / "file").write_text("x")
    assert main(["--sweep", "smoke", "--storage-path", str(tmp_path / "file" / "r")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error: --storage-path") and "file" in err[0]
    assert _tree(tmp_path) == ["file"]
    import ray

    assert not ray.is_initialized()


def test_dry_run_does_not_probe(tmp_path, capsys):
    target = tmp_path / "cluster-only" / "results"
    assert main(["--sweep", "smoke", "--dry-run", "--storage-path", str(target)]) == 0
    assert not (tmp_path / "cluster-only").exists()
