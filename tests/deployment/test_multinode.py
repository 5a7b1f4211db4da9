"""A real two-node Ray cluster on this host, and the smoke sweep run against it.

The head and a worker node are separate `ray start --block` processes, each with one CPU and its
own temp dir, so two trials can only run at once if one of them goes to the worker node. The
cluster is token-authenticated, as the deployment files make every cluster: the sweep driver
joins with `--address` and the token, as on a real cluster, and writes to a storage path both
nodes reach; a client without the token is refused. Everything started here runs in its own
process group and is stopped by PID (never `ray stop`, which would kill every Ray instance on the
machine).
"""

from __future__ import annotations

import json
import os
import secrets
import shlex
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
import uuid
from dataclasses import dataclass
from pathlib import Path

import pytest

from auv_ray.experiments.sweeps import resolve_sweep

pytestmark = pytest.mark.slow

REPO_ROOT = Path(__file__).resolve().parents[2]
RAY_BIN = Path(sys.executable).with_name("ray")
SWEEP = "smoke"
BUDGET = "quick"
NODE_START_TIMEOUT_S = 90.0
SWEEP_TIMEOUT_S = 480.0  # a failsafe: the sweep takes ~1-1.5 min on 2 idle cores, more when shared
WORKER_RESOURCE = "worker_node"
JOB_ALGORITHM = "ppo"  # the job run repeats one algorithm of the sweep, to stay in time
CLUSTER_TOKEN = secrets.token_hex(32)  # what `ray get-auth-token --generate` writes


def _free_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as sock:
        sock.bind(("127.0.0.1", 0))
        return sock.getsockname()[1]


def _child_env() -> dict[str, str]:
    """This process's environment with the project's headless, single-thread settings.

    The interpreter's folder goes first on PATH, so `python` in a job entrypoint is this one,
    as it is in the image.
    """
    env = dict(os.environ)
    env["PATH"] = os.pathsep.join([str(Path(sys.executable).parent), env.get("PATH", "")])
    env.update(
        OMP_NUM_THREADS="1",
        MKL_NUM_THREADS="1",
        SDL_VIDEODRIVER="dummy",
        SDL_AUDIODRIVER="dummy",
        PYGAME_HIDE_SUPPORT_PROMPT="1",
        WANDB_MODE="disabled",
        RAY_AUTH_MODE="token",
        RAY_AUTH_TOKEN=CLUSTER_TOKEN,
        RAY_USAGE_STATS_ENABLED="0",
    )
    env.pop("RAY_ADDRESS", None)
    env.pop("RAY_AUTH_TOKEN_PATH", None)
    return env


def _tail(path: Path, lines: int = 40) -> str:
    return (
        "\n".join(path.read_text(errors="replace").splitlines()[-lines:]) if path.exists() else ""
    )


@dataclass
class RayNode:
    """One `ray start --block` process; its daemons share its process group."""

    name: str
    process: subprocess.Popen
    log_path: Path

    @classmethod
    def start(cls, name: str, args: list[str], log_path: Path) -> RayNode:
        with log_path.open("w") as log:
            process = subprocess.Popen(
                [str(RAY_BIN), "start", "--block", *args],
                stdout=log,
                stderr=subprocess.STDOUT,
                env=_child_env(),
                cwd=REPO_ROOT,
                start_new_session=True,
            )
        node = cls(name, process, log_path)
        node._wait_started()
        return node

    def _wait_started(self) -> None:
        deadline = time.monotonic() + NODE_START_TIMEOUT_S
        while time.monotonic() < deadline:
            if "Ray runtime started" in self.log_path.read_text(errors="replace"):
                return
            if self.process.poll() is not None:
                break
            time.sleep(0.5)
        self.stop()
        raise RuntimeError(f"Ray {self.name} node did not start:\n{_tail(self.log_path)}")

    def stop(self) -> None:
        """SIGTERM lets `ray start --block` drain and stop its daemons; SIGKILL the rest."""
        if self.process.poll() is None:
            self.process.send_signal(signal.SIGTERM)
            try:
                self.process.wait(timeout=40)
            except subprocess.TimeoutExpired:
                pass
        _kill_group(self.process.pid)
        if self.process.poll() is None:
            self.process.wait(timeout=10)


def _kill_group(pgid: int) -> None:
    try:
        os.killpg(pgid, signal.SIGKILL)
    except ProcessLookupError:
        pass


@dataclass(frozen=True)
class TwoNodeCluster:
    address: str  # the GCS, for `--address`
    root: Path  # temp dirs of both nodes and the shared storage paths live below
    job_server_url: str | None  # the head's dashboard, when Ray's job server can run here


def _job_server_missing() -> str | None:
    """Why the head cannot serve `ray job submit` here, or None if it can."""
    from ray._private.utils import get_dashboard_dependency_error

    error = get_dashboard_dependency_error()
    if error is None:
        return None
    return (
        f"`ray job submit` needs Ray's job server, which needs ray[default]==2.60.0 "
        f"(here: {error}); add it to the dependencies to run this test"
    )


@pytest.fixture(scope="module")
def two_node_cluster():
    # A short root: Ray's Unix socket paths under the temp dir must stay below 108 characters.
    root = Path(tempfile.mkdtemp(prefix="auvray-mn-", dir="/tmp"))
    gcs_port = _free_port()
    dashboard_port = _free_port()
    address = f"127.0.0.1:{gcs_port}"
    with_job_server = _job_server_missing() is None
    common = ["--num-cpus", "1", "--num-gpus", "0", "--node-ip-address", "127.0.0.1"]
    nodes: list[RayNode] = []
    try:
        nodes.append(
            RayNode.start(
                "head",
                [
                    "--head",
                    "--port",
                    str(gcs_port),
                    *common,
                    "--disable-usage-stats",
                    f"--include-dashboard={str(with_job_server).lower()}",
                    "--dashboard-port",
                    str(dashboard_port),
                    "--dashboard-agent-listen-port",
                    str(_free_port()),
                    "--temp-dir",
                    str(root / "head"),
                ],
                root / "head.log",
            )
        )
        nodes.append(
            RayNode.start(
                "worker",
                [
                    "--address",
                    address,
                    *common,
                    "--resources",
                    json.dumps({WORKER_RESOURCE: 1}),
                    "--dashboard-agent-listen-port",
                    str(_free_port()),
                    "--temp-dir",
                    str(root / "worker"),
                ],
                root / "worker.log",
            )
        )
        job_server_url = f"http://127.0.0.1:{dashboard_port}" if with_job_server else None
        yield TwoNodeCluster(address, root, job_server_url)
    finally:
        for node in reversed(nodes):
            node.stop()
        shutil.rmtree(root, ignore_errors=True)


def _cluster_nodes(address: str) -> dict[str, str]:
    """Alive node id -> 'head' or 'worker', asked from the cluster by a separate driver."""
    script = (
        "import json, ray\n"
        f"ray.init(address={address!r}, logging_level='ERROR')\n"
        "print(json.dumps({n['NodeID']: n['Resources'] for n in ray.nodes() if n['Alive']}))\n"
    )
    out = subprocess.run(
        [sys.executable, "-c", script],
        capture_output=True,
        text=True,
        env=_child_env(),
        timeout=60,
        check=True,
    )
    resources = json.loads(out.stdout.strip().splitlines()[-1])
    return {
        node_id: "worker" if WORKER_RESOURCE in res else "head"
        for node_id, res in resources.items()
    }


def _read_results(result_json: Path) -> list[dict]:
    return [json.loads(line) for line in result_json.read_text().splitlines() if line.strip()]


def _reached_stop(last: dict, stop: dict[str, float]) -> bool:
    return any(float(last.get(key, -1)) >= value for key, value in stop.items())


def _run_logged(command: list[str], log_path: Path, timeout_s: float) -> tuple[int, float]:
    """Run `command` in its own process group; returns (exit code, wall seconds)."""
    started = time.monotonic()
    with log_path.open("w") as log:
        process = subprocess.Popen(
            command,
            stdout=log,
            stderr=subprocess.STDOUT,
            env=_child_env(),
            cwd=REPO_ROOT,
            start_new_session=True,
        )
        try:
            returncode = process.wait(timeout=timeout_s)
        except subprocess.TimeoutExpired:
            _kill_group(process.pid)
            process.wait()
            pytest.fail(f"{shlex.join(command)} exceeded {timeout_s} s:\n{_tail(log_path)}")
    return returncode, time.monotonic() - started


def _trial_placements(storage: Path, nodes: dict[str, str]) -> dict[str, str]:
    """Trial name -> 'head' or 'worker', from the node id every result of the trial reports."""
    placements = {}
    for result_json in sorted(storage.rglob("result.json")):
        trial = result_json.parent.name
        node_ids = {r.get("node_id") for r in _read_results(result_json)}
        assert len(node_ids) == 1, f"{trial} reported node ids {node_ids}"
        (node_id,) = node_ids
        assert node_id in nodes, f"{trial} ran on {node_id!r}, not a node of this cluster"
        placements[trial] = nodes[node_id]
    return placements


def _assert_sweep_complete(storage: Path, algorithms: list[str] | None = None) -> None:
    """Every planned trial has results up to its stop criterion and an RLlib checkpoint."""
    plan = resolve_sweep(SWEEP, BUDGET, algorithms=algorithms, storage_path=storage)
    result_files = sorted(storage.rglob("result.json"))
    assert len(result_files) == plan.num_trials, [p.parent.name for p in result_files]
    stops = {experiment.algorithm: experiment.stop for experiment in plan.experiments}
    for result_json in result_files:
        trial_dir = result_json.parent
        algorithm = trial_dir.parent.name  # <storage>/<algorithm>/<trial>/
        assert algorithm in stops, f"{trial_dir} is not under an algorithm of the sweep"
        results = _read_results(result_json)
        assert results, f"{trial_dir.name} reported nothing"
        assert _reached_stop(results[-1], stops[algorithm]), (
            f"{trial_dir.name} stopped early: last result has "
            f"{ {k: results[-1].get(k) for k in stops[algorithm]} }, stop is {stops[algorithm]}"
        )
        checkpoints = sorted(trial_dir.glob("checkpoint_*"))
        assert checkpoints, f"{trial_dir.name} has no checkpoint"
        assert (checkpoints[-1] / "rllib_checkpoint.json").is_file(), (
            f"{checkpoints[-1]} is not an RLlib checkpoint"
        )


@pytest.fixture(scope="module")
def smoke_sweep_on_cluster(two_node_cluster):
    """The smoke sweep driven from outside the cluster's processes, joining with --address."""
    storage = two_node_cluster.root / "sweep_results"
    log_path = two_node_cluster.root / "sweep.log"
    command = [
        sys.executable,
        "-m",
        "auv_ray.tune",
        "--sweep",
        SWEEP,
        "--budget",
        BUDGET,
        "--address",
        two_node_cluster.address,
        "--storage-path",
        str(storage),
        "--wandb",
        "disabled",
    ]
    returncode, wall_s = _run_logged(command, log_path, SWEEP_TIMEOUT_S)
    assert returncode == 0, f"sweep driver exited with {returncode}:\n{_tail(log_path)}"
    return {"storage": storage, "wall_s": wall_s, "nodes": _cluster_nodes(two_node_cluster.address)}


def test_trials_ran_on_both_nodes(smoke_sweep_on_cluster):
    nodes = smoke_sweep_on_cluster["nodes"]
    assert sorted(nodes.values()) == ["head", "worker"], nodes
    placements = _trial_placements(smoke_sweep_on_cluster["storage"], nodes)
    print(
        f"\nsmoke sweep on 2 nodes: {smoke_sweep_on_cluster['wall_s']:.1f} s wall; "
        + ", ".join(f"{trial} -> {where}" for trial, where in sorted(placements.items()))
    )
    assert set(placements.values()) == {"head", "worker"}, placements


def test_every_trial_reached_its_stop_with_checkpoints(smoke_sweep_on_cluster):
    _assert_sweep_complete(smoke_sweep_on_cluster["storage"])


def test_sweep_submitted_as_a_ray_job_runs_on_both_nodes(two_node_cluster):
    """`ray job submit` runs the driver on the head; it finds the cluster through RAY_ADDRESS."""
    missing = _job_server_missing()
    if missing:
        pytest.skip(missing)
    storage = two_node_cluster.root / "job_results"
    log_path = two_node_cluster.root / "job.log"
    command = [
        str(RAY_BIN),
        "job",
        "submit",
        "--address",
        two_node_cluster.job_server_url,
        "--submission-id",
        f"auv-ray-{SWEEP}-{uuid.uuid4().hex[:8]}",
        "--",
        "python",
        "-m",
        "auv_ray.tune",
        "--sweep",
        SWEEP,
        "--budget",
        BUDGET,
        "--algo",
        JOB_ALGORITHM,
        "--storage-path",
        str(storage),
    ]
    returncode, wall_s = _run_logged(command, log_path, SWEEP_TIMEOUT_S)
    assert returncode == 0, f"ray job submit exited with {returncode}:\n{_tail(log_path)}"
    placements = _trial_placements(storage, _cluster_nodes(two_node_cluster.address))
    print(f"\nsmoke sweep as a Ray job: {wall_s:.1f} s wall; {placements}")
    assert set(placements.values()) == {"head", "worker"}, placements
    _assert_sweep_complete(storage, algorithms=[JOB_ALGORITHM])


def _refused_sweep(cluster: TwoNodeCluster, name: str, **env_changes: str | None):
    """Start the sweep CLI against the cluster with a changed environment; returns the process."""
    env = _child_env()
    env["HOME"] = str(cluster.root / name)  # no ~/.ray/auth_token to fall back on
    env["RAY_gcs_rpc_server_reconnect_timeout_s"] = "3"  # give up on a refusal sooner
    for key, value in env_changes.items():
        if value is None:
            env.pop(key, None)
        else:
            env[key] = value
    command = [sys.executable, "-m", "auv_ray.tune", "--sweep", SWEEP, "--algo", JOB_ALGORITHM]
    command += ["--address", cluster.address, "--storage-path", str(cluster.root / name / "r")]
    return subprocess.Popen(
        command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env, cwd=REPO_ROOT
    )


def test_clients_without_the_cluster_token_are_refused_in_one_line(two_node_cluster):
    no_token = _refused_sweep(
        two_node_cluster, "no_token", RAY_AUTH_MODE="disabled", RAY_AUTH_TOKEN=None
    )
    wrong_token = _refused_sweep(two_node_cluster, "wrong_token", RAY_AUTH_TOKEN="0" * 64)
    for process in (no_token, wrong_token):
        _, err = process.communicate(timeout=120)
        assert process.returncode == 2, err[-2000:]
        last = err.strip().splitlines()[-1]
        assert last.startswith(f"error: Ray cluster at '{two_node_cluster.address}' refused"), last
        assert "RAY_AUTH_TOKEN" in last
    assert not list(two_node_cluster.root.glob("*_token/r/*")), "a refused sweep wrote results"
    if two_node_cluster.job_server_url:  # the dashboard / Jobs API asks for the token too
        import urllib.error
        import urllib.request

        url = f"{two_node_cluster.job_server_url}/api/jobs/"
        with pytest.raises(urllib.error.HTTPError) as refused:
            urllib.request.urlopen(url, timeout=10)
        assert refused.value.code in (401, 403)
        request = urllib.request.Request(url, headers={"Authorization": f"Bearer {CLUSTER_TOKEN}"})
        with urllib.request.urlopen(request, timeout=10) as answer:
            assert answer.status == 200
