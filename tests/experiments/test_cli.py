"""The tune CLI: help text, fail-fast cluster address, exit codes."""

from __future__ import annotations

import socket
import subprocess
import sys
import time

import pytest

from auv_ray.experiments.cluster import ClusterUnreachableError, parse_address, probe_address
from auv_ray.tune import build_parser, main

FLAGS = (
    "--sweep",
    "--budget",
    "--algo",
    "--seeds",
    "--num-env-runners",
    "--max-concurrent-trials",
    "--storage-path",
    "--address",
    "--resume",
    "--wandb",
    "--dry-run",
)


def test_help_explains_every_flag(capsys):
    with pytest.raises(SystemExit) as info:
        main(["--help"])
    assert info.value.code == 0
    out = capsys.readouterr().out
    for flag in FLAGS:
        assert flag in out
    assert "quick" in out and "full" in out and "offline" in out


def test_module_help_runs_as_a_subprocess():
    done = subprocess.run(
        [sys.executable, "-m", "auv_ray.tune", "--help"],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert done.returncode == 0 and "--sweep" in done.stdout


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_unreachable_address_fails_fast_with_one_line(capsys, tmp_path):
    port = _free_port()  # closed again: nothing listens there
    start = time.monotonic()
    code = main(
        ["--sweep", "smoke", "--address", f"127.0.0.1:{port}", "--storage-path", str(tmp_path)]
    )
    elapsed = time.monotonic() - start
    assert code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err[-1].startswith("error: Ray cluster at '127.0.0.1:") and "unreachable" in err[-1]
    assert elapsed < 20


def test_ray_address_environment_variable_is_used(capsys, tmp_path, monkeypatch):
    monkeypatch.setenv("RAY_ADDRESS", f"127.0.0.1:{_free_port()}")
    assert main(["--sweep", "smoke", "--storage-path", str(tmp_path)]) == 2
    assert "unreachable" in capsys.readouterr().err


def test_probe_accepts_a_listening_port_and_refuses_it_once_closed():
    with socket.socket() as server:
        server.bind(("127.0.0.1", 0))
        server.listen(1)
        address = f"127.0.0.1:{server.getsockname()[1]}"
        assert probe_address(address, timeout_s=1.0) is None
    with pytest.raises(ClusterUnreachableError, match=f"'{address}' is unreachable"):
        probe_address(address, timeout_s=1.0)


@pytest.mark.parametrize(
    ("address", "expected"),
    [
        ("10.0.0.5:6379", ("10.0.0.5", 6379)),
        ("ray://head:10001", ("head", 10001)),
        ("head", ("head", 6379)),
    ],
)
def test_parse_address(address, expected):
    assert parse_address(address) == expected


def test_malformed_address_is_rejected():
    with pytest.raises(ClusterUnreachableError, match="cannot parse"):
        parse_address("head:port")


def test_bad_choices_exit_with_usage_error(capsys):
    parser = build_parser()
    for flag, bad, allowed in (("--budget", "huge", "quick"), ("--wandb", "sometimes", "offline")):
        with pytest.raises(SystemExit) as info:
            parser.parse_args(["--sweep", "seeds", flag, bad])
        assert info.value.code == 2
        err = capsys.readouterr().err
        assert f"argument {flag}: invalid choice: '{bad}'" in err and allowed in err
