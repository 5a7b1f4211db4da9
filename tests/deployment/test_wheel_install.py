"""The package installed from a wheel, outside the checkout, finds its sweeps and dry-runs one.

The wheel is built from this checkout and installed without dependencies into a fresh venv
that sees this interpreter's packages (torch, ray) through a ``.pth`` file, so nothing is
downloaded. The dry run runs in an empty folder, so only the installed sweep files can answer.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import sysconfig
import zipfile
from pathlib import Path

import pytest

REPO_ROOT = Path(__file__).resolve().parents[2]
SOURCES = ("pyproject.toml", "setup.py", "README.md", "auv_ray", "tune_configs")


def _run(args: list, cwd: Path, timeout: float = 300) -> str:
    """Run ``args`` without this process's PYTHONPATH (a checkout on it would shadow the wheel)."""
    result = subprocess.run(
        [str(a) for a in args],
        cwd=cwd,
        env={k: v for k, v in os.environ.items() if k != "PYTHONPATH"},
        capture_output=True,
        text=True,
        timeout=timeout,
    )
    assert result.returncode == 0, f"{args} failed:\n{result.stdout}\n{result.stderr}"
    return result.stdout


@pytest.mark.slow
def test_wheel_install_runs_the_seeds_dry_run_outside_the_checkout(tmp_path):
    # build from a copy: an in-tree build leaves build/ behind, whose stale files a later
    # wheel would pick up
    source = tmp_path / "source"
    source.mkdir()
    for name in SOURCES:
        if (REPO_ROOT / name).is_dir():
            ignore = shutil.ignore_patterns("__pycache__", "*.pyc")
            shutil.copytree(REPO_ROOT / name, source / name, ignore=ignore)
        else:
            shutil.copy2(REPO_ROOT / name, source / name)
    dist = tmp_path / "dist"
    _run(
        [sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation", "-q"]
        + ["-w", dist, source],
        cwd=tmp_path,
    )
    (wheel,) = dist.glob("auv_ray-*.whl")
    names = set(zipfile.ZipFile(wheel).namelist())
    assert {
        "auv_ray/tune_configs/seeds.yaml",
        "auv_ray/tune_configs/blocks/dreamerv2_cpu.yaml",
        "auv_ray/py.typed",
    } <= names

    venv = tmp_path / "venv"
    _run([sys.executable, "-m", "venv", "--without-pip", venv], cwd=tmp_path)
    python = venv / "bin" / "python"
    purelib = Path(
        _run(
            [python, "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
            cwd=tmp_path,
        ).strip()
    )
    _run(
        [
            sys.executable,
            "-m",
            "pip",
            "--python",
            python,
            "install",
            "--no-deps",
            "--no-index",
            "-q",
            wheel,
        ],
        cwd=tmp_path,
    )
    # then this interpreter's packages (torch, ray, ...), after the venv's own on sys.path
    (purelib / "host_packages.pth").write_text(sysconfig.get_paths()["purelib"] + "\n")

    work = tmp_path / "elsewhere"
    work.mkdir()
    location = _run([python, "-c", "import auv_ray; print(auv_ray.__file__)"], cwd=work)
    assert Path(location.strip()).is_relative_to(venv)
    out = _run([python, "-m", "auv_ray.tune", "--sweep", "seeds", "--dry-run"], cwd=work)
    assert "sweep 'seeds' at budget 'quick'" in out
    assert "[dreamerv2]" in out and "[ppo]" in out
    assert str(work / "results" / "seeds") in out  # results go to the working directory
