"""The deployment files agree with the pinned stack and with the sweep CLI.

No Docker engine or Kubernetes cluster is needed: the Dockerfile and the manifests are parsed,
the versions are compared with pyproject.toml, the `ray up` files go through Ray's own schema
validation, and every sweep command a manifest runs is dry-run through `auv_ray.tune.main`.
"""

from __future__ import annotations

import copy
import json
import re
import shlex
import subprocess
import sys
import tomllib
from dataclasses import dataclass
from pathlib import Path

import pytest
import yaml
from packaging.requirements import Requirement
from packaging.specifiers import SpecifierSet
from packaging.version import Version

from auv_ray.tune import main as tune_main

REPO_ROOT = Path(__file__).resolve().parents[2]
DOCKER_DIR = REPO_ROOT / "docker"
DOCKERFILE = DOCKER_DIR / "Dockerfile"
DOCKERIGNORE = REPO_ROOT / ".dockerignore"
KUBERAY_FILES = sorted((DOCKER_DIR / "kuberay").glob("*.yaml"))
RAY_UP_FILES = sorted(DOCKER_DIR.glob("ray-cluster.*.yaml"))
CLI = ["python", "-m", "auv_ray.tune"]
PROJECT_IMAGE = re.compile(r"^[^\s:]+/auv_ray:[\w.-]+$")


# --------------------------------------------------------------------------------------------
# The pinned stack, read from pyproject.toml


def _pyproject() -> dict:
    with (REPO_ROOT / "pyproject.toml").open("rb") as f:
        return tomllib.load(f)


def _dependencies() -> dict[str, Requirement]:
    requirements = (Requirement(line) for line in _pyproject()["project"]["dependencies"])
    return {r.name.lower(): r for r in requirements}


def pinned_version(name: str) -> str:
    """The version `name==X` pins in pyproject.toml's dependencies."""
    specifiers = list(_dependencies()[name].specifier)
    assert len(specifiers) == 1 and specifiers[0].operator == "==", (
        f"pyproject.toml must pin {name} with ==, got {_dependencies()[name]}"
    )
    return specifiers[0].version


def python_tag() -> str:
    """`py3XY` of the single Python minor version pyproject's requires-python allows."""
    allowed = SpecifierSet(_pyproject()["project"]["requires-python"])
    minors = [m for m in range(8, 20) if Version(f"3.{m}") in allowed]
    assert len(minors) == 1, f"requires-python allows {minors}; the image needs exactly one"
    return f"py3{minors[0]}"


RAY_VERSION = pinned_version("ray")
BASE_TAG = f"{RAY_VERSION}-{python_tag()}"


# --------------------------------------------------------------------------------------------
# Dockerfile


@dataclass(frozen=True)
class Instruction:
    keyword: str
    arguments: str


def parse_dockerfile(text: str) -> list[Instruction]:
    """Instructions with continuation lines joined and comment lines dropped, as Docker does."""
    instructions, pending = [], ""
    for raw in text.splitlines():
        line = raw.strip()
        if not pending and (not line or line.startswith("#")):
            continue
        if pending and line.startswith("#"):
            continue
        if line.endswith("\\"):
            pending += line[:-1] + " "
            continue
        full = (pending + line).strip()
        pending = ""
        keyword, _, arguments = full.partition(" ")
        instructions.append(Instruction(keyword.upper(), arguments.strip()))
    assert not pending, "the Dockerfile ends inside a continued line"
    return instructions


INSTRUCTIONS = parse_dockerfile(DOCKERFILE.read_text())


def _build_args() -> dict[str, str]:
    args = {}
    for instruction in INSTRUCTIONS:
        if instruction.keyword == "ARG":
            name, _, default = instruction.arguments.partition("=")
            args[name] = default
    return args


def _expand(text: str, variables: dict[str, str]) -> str:
    return re.sub(r"\$\{(\w+)\}|\$(\w+)", lambda m: variables[m.group(1) or m.group(2)], text)


def _env_vars() -> dict[str, str]:
    env = {}
    for instruction in INSTRUCTIONS:
        if instruction.keyword == "ENV":
            for pair in shlex.split(instruction.arguments):
                key, _, value = pair.partition("=")
                env[key] = value
    return env


def _runs() -> list[str]:
    return [i.arguments for i in INSTRUCTIONS if i.keyword == "RUN"]


def test_base_image_is_the_pinned_ray_on_the_pinned_python():
    froms = [i for i in INSTRUCTIONS if i.keyword == "FROM"]
    assert len(froms) == 1, "one stage: the image users run is the one built"
    assert INSTRUCTIONS.index(froms[0]) > 0 and all(
        i.keyword == "ARG" for i in INSTRUCTIONS[: INSTRUCTIONS.index(froms[0])]
    )
    image = _expand(froms[0].arguments, _build_args())
    assert image == f"rayproject/ray:{BASE_TAG}"


def test_every_ray_tag_in_the_dockerfile_is_the_pinned_one():
    """The documented GPU tag too: `<ray>-<py>-gpu` with the same versions as the CPU tag."""
    tags = re.findall(r"\b(\d+\.\d+\.\d+)-(py\d+)(-\w+)?\b", DOCKERFILE.read_text())
    assert tags, "no Ray image tag found"
    assert {f"{version}-{py}" for version, py, _ in tags} == {BASE_TAG}
    assert "-gpu" in {variant for _, _, variant in tags}, "the CUDA build is not documented"


def test_torch_is_the_pinned_version_from_the_cpu_index_or_pypi_for_cuda():
    args = _build_args()
    assert Version(args["TORCH_VERSION"]) in _dependencies()["torch"].specifier
    assert args["TORCH_VARIANT"] == "cpu"
    assert args["TORCH_CPU_INDEX_URL"] == "https://download.pytorch.org/whl/cpu"
    (torch_run,) = [run for run in _runs() if "torch==${TORCH_VERSION}" in run]
    branches = dict(re.findall(r"(\w+)\)\s+(.*?);;", torch_run))
    assert set(branches) >= {"cpu", "cuda"}
    assert '--index-url "${TORCH_CPU_INDEX_URL}"' in branches["cpu"]
    assert "--index-url" not in branches["cuda"] and "--extra-index-url" not in branches["cuda"]
    assert all("--no-deps" in branches[b] for b in ("cpu", "cuda")), (
        "torch's own dependencies must be resolved under Ray's constraints"
    )


def test_project_is_installed_under_constraints_generated_from_the_image():
    (generate,) = [run for run in _runs() if "ray_constraints.py" in run]
    constraints_file = re.search(r">\s*(\S+)", generate).group(1)
    (install,) = [run for run in _runs() if "--editable ." in run]
    assert f"--constraint {constraints_file}" in install
    assert install.index("--constraint") < install.index("--editable")


def test_rendering_is_headless():
    env = _env_vars()
    assert env["SDL_VIDEODRIVER"] == "dummy"
    assert env["SDL_AUDIODRIVER"] == "dummy"


def test_default_command_prints_the_sweep_cli_help(capsys):
    (cmd,) = [i for i in INSTRUCTIONS if i.keyword == "CMD"]
    argv = json.loads(cmd.arguments)
    assert argv == [*CLI, "--help"]
    with pytest.raises(SystemExit) as exit_info:
        tune_main(argv[3:])
    assert exit_info.value.code == 0
    assert "--sweep" in capsys.readouterr().out


def _dockerignore_patterns() -> list[str]:
    lines = (line.strip() for line in DOCKERIGNORE.read_text().splitlines())
    return [line for line in lines if line and not line.startswith("#")]


def _glob_to_regex(pattern: str) -> re.Pattern:
    out, i = "", 0
    while i < len(pattern):
        if pattern.startswith("**/", i):
            out, i = out + "(?:.*/)?", i + 3
        elif pattern.startswith("**", i):
            out, i = out + ".*", i + 2
        elif pattern[i] == "*":
            out, i = out + "[^/]*", i + 1
        elif pattern[i] == "?":
            out, i = out + "[^/]", i + 1
        else:
            out, i = out + re.escape(pattern[i]), i + 1
    return re.compile(out + r"\Z")


def is_dockerignored(path: str) -> bool:
    """Docker's rule: last matching pattern wins; a pattern matching a folder covers its files."""
    parts = Path(path).parts
    candidates = ["/".join(parts[: n + 1]) for n in range(len(parts))]
    ignored = False
    for pattern in _dockerignore_patterns():
        negated = pattern.startswith("!")
        regex = _glob_to_regex(pattern.lstrip("!").strip("/"))
        if any(regex.match(candidate) for candidate in candidates):
            ignored = not negated
    return ignored


def test_dockerignore_keeps_local_state_out_of_the_build_context():
    for path in (
        ".venv/bin/python",
        ".git/HEAD",
        "results/seeds/ppo/progress.csv",
        "auv_ray/envs/__pycache__/otter.cpython-311.pyc",
        ".pytest_cache/v/x",
    ):
        assert is_dockerignored(path), path
    assert not is_dockerignored("auv_ray/tune.py")


def test_every_copied_path_exists_and_is_in_the_build_context():
    copies = [i for i in INSTRUCTIONS if i.keyword == "COPY"]
    assert copies
    for copy_instruction in copies:
        words = [w for w in shlex.split(copy_instruction.arguments) if not w.startswith("--")]
        for source in words[:-1]:
            assert (REPO_ROOT / source).exists(), f"COPY {source}: no such path in the repository"
            assert not is_dockerignored(source), f"COPY {source}: excluded by .dockerignore"
    assert (REPO_ROOT / "tune_configs" / "seeds.yaml").is_file()


def test_ray_constraints_pin_rays_closure_but_leave_torch_free():
    out = subprocess.run(
        [sys.executable, str(DOCKER_DIR / "ray_constraints.py")],
        capture_output=True,
        text=True,
        check=True,
        timeout=60,
    ).stdout
    pins = dict(line.split("==", 1) for line in out.splitlines())
    assert pins["ray"] == RAY_VERSION
    assert pins["gymnasium"] == pinned_version("gymnasium"), "RLlib's extra is part of the closure"
    assert "torch" not in pins, "the torch wheel (CPU or CUDA) must stay the Dockerfile's choice"
    for name, requirement in _dependencies().items():
        if name in pins:
            assert Version(pins[name]) in requirement.specifier, (
                f"Ray's {name}=={pins[name]} conflicts with pyproject's {requirement}"
            )


# --------------------------------------------------------------------------------------------
# Sweep commands: every one must be a valid `auv_ray.tune` invocation


def _option(argv: list[str], flag: str) -> str:
    assert flag in argv, f"{shlex.join(argv)} lacks {flag}"
    return argv[argv.index(flag) + 1]


def assert_valid_dry_run(argv: list[str], capsys) -> str:
    """Dry-run `argv` through the CLI; returns the storage path it resolved."""
    assert argv[:3] == CLI, f"not an auv_ray.tune invocation: {shlex.join(argv)}"
    capsys.readouterr()
    assert tune_main([*argv[3:], "--dry-run"]) == 0, shlex.join(argv)
    out = capsys.readouterr().out
    storage_lines = [line for line in out.splitlines() if line.strip().startswith("storage:")]
    assert len(storage_lines) == 1, f"the dry-run names no single storage path:\n{out}"
    storage = storage_lines[0].split(":", 1)[1].strip()
    assert storage == _option(argv, "--storage-path"), "the CLI resolved another storage path"
    return storage


# --------------------------------------------------------------------------------------------
# KubeRay


def _documents(path: Path) -> list[dict]:
    return [doc for doc in yaml.safe_load_all(path.read_text()) if doc]


def _cluster_specs(doc: dict) -> list[dict]:
    if doc["kind"] == "RayCluster":
        return [doc["spec"]]
    if doc["kind"] == "RayJob":
        return [doc["spec"]["rayClusterSpec"]]
    return []


def _ray_pods(cluster_spec: dict) -> list[tuple[str, dict]]:
    pods = [("head", cluster_spec["headGroupSpec"]["template"]["spec"])]
    pods += [(g["groupName"], g["template"]["spec"]) for g in cluster_spec["workerGroupSpecs"]]
    return pods


def _kuberay_commands(doc: dict) -> list[list[str]]:
    if doc["kind"] == "RayJob":
        return [shlex.split(doc["spec"]["entrypoint"])]
    commands = []
    if doc["kind"] == "Job":
        for container in doc["spec"]["template"]["spec"]["containers"]:
            words = container.get("command", []) + container.get("args", [])
            for start in range(len(words) - 2):
                if words[start : start + 3] == CLI:
                    commands.append(words[start:])
    return commands


def test_kuberay_files_exist():
    assert {p.name for p in KUBERAY_FILES} >= {"raycluster.yaml", "rayjob.yaml"}


@pytest.mark.parametrize("path", KUBERAY_FILES, ids=lambda p: p.name)
def test_kuberay_manifest_uses_ray_v1_the_pinned_ray_and_gpu_workers(path):
    ray_docs = [d for d in _documents(path) if d["kind"] in ("RayCluster", "RayJob")]
    assert ray_docs, f"{path.name} defines no RayCluster or RayJob"
    for doc in ray_docs:
        assert doc["apiVersion"] == "ray.io/v1"
        for spec in _cluster_specs(doc):
            assert spec["rayVersion"] == RAY_VERSION
            gpu_groups = 0
            for group, pod in _ray_pods(spec):
                for container in pod["containers"]:
                    image = container["image"]
                    assert PROJECT_IMAGE.match(image), f"{group}: {image} is not the auv_ray image"
                    limits = container.get("resources", {}).get("limits", {})
                    requests = container.get("resources", {}).get("requests", {})
                    gpus = int(limits.get("nvidia.com/gpu", 0))
                    if gpus:
                        gpu_groups += 1
                        assert image.endswith("-gpu"), f"{group} has GPUs but runs {image}"
                        assert int(requests.get("nvidia.com/gpu", gpus)) == gpus
            assert gpu_groups >= 1, f"{path.name}: no worker group requests nvidia.com/gpu"


@pytest.mark.parametrize("path", KUBERAY_FILES, ids=lambda p: p.name)
def test_kuberay_sweep_is_a_valid_cli_call_writing_to_the_volume_every_pod_mounts(path, capsys):
    docs = _documents(path)
    commands = [argv for doc in docs for argv in _kuberay_commands(doc)]
    assert commands, f"{path.name} runs no auv_ray.tune command"
    claims = {d["metadata"]["name"]: d for d in docs if d["kind"] == "PersistentVolumeClaim"}
    specs = [spec for doc in docs for spec in _cluster_specs(doc)]
    for argv in commands:
        assert (_option(argv, "--sweep"), _option(argv, "--budget")) == ("seeds", "full")
        storage = assert_valid_dry_run(argv, capsys)
        for spec in specs:
            for group, pod in _ray_pods(spec):
                volumes = {v["name"]: v for v in pod.get("volumes", [])}
                for container in pod["containers"]:
                    mounts = [
                        m
                        for m in container.get("volumeMounts", [])
                        if storage == m["mountPath"] or storage.startswith(m["mountPath"] + "/")
                    ]
                    assert mounts, f"{group}: {storage} is not on a mounted volume"
                    claim = volumes[mounts[0]["name"]]["persistentVolumeClaim"]["claimName"]
                    assert claim in claims, f"{group} mounts undeclared claim {claim}"
                    assert "ReadWriteMany" in claims[claim]["spec"]["accessModes"], (
                        f"{claim} must be ReadWriteMany: all pods write trials and checkpoints"
                    )


def _secret_env(container: dict) -> dict[str, dict | str]:
    return {e["name"]: e.get("value", e.get("valueFrom")) for e in container.get("env", [])}


@pytest.mark.parametrize("path", KUBERAY_FILES, ids=lambda p: p.name)
def test_kuberay_cluster_is_token_authenticated_and_not_exposed(path):
    docs = _documents(path)
    ray_docs = [d for d in docs if d["kind"] in ("RayCluster", "RayJob")]
    for doc in ray_docs:
        for spec in _cluster_specs(doc):
            assert spec.get("authOptions", {}).get("mode") == "token", (
                f"{path.name}: {doc['kind']} without authOptions.mode: token"
            )
            head = spec["headGroupSpec"]
            assert head.get("serviceType", "ClusterIP") == "ClusterIP", "the head is exposed"
            assert not head.get("enableIngress", False), "the dashboard is exposed by an Ingress"
    exposed = [
        d
        for d in docs
        if d["kind"] == "Ingress"
        or (d["kind"] == "Service" and d["spec"].get("type") in ("LoadBalancer", "NodePort"))
    ]
    assert not exposed, f"{path.name} exposes the cluster: {exposed}"
    clusters = {d["metadata"]["name"] for d in docs if d["kind"] == "RayCluster"}
    for doc in docs:
        if doc["kind"] != "Job":
            continue
        for container in doc["spec"]["template"]["spec"]["containers"]:
            env = _secret_env(container)
            assert env.get("RAY_AUTH_MODE") == "token", f"{container['name']} sends no token"
            secret = env["RAY_AUTH_TOKEN"]["secretKeyRef"]
            assert secret["key"] == "auth_token" and secret["name"] in clusters, (
                f"{container['name']} reads the token from {secret}, not the cluster's Secret"
            )


# --------------------------------------------------------------------------------------------
# `ray up` cluster files


def _ray_up_commands(path: Path) -> list[list[str]]:
    """The sweep commands the file's header tells users to run (quoted `ray exec` arguments)."""
    text = " ".join(line.lstrip("# ").rstrip("\\ ") for line in path.read_text().splitlines())
    return [shlex.split(c) for c in re.findall(r'"(python -m auv_ray\.tune [^"]*)"', text)]


def test_ray_up_files_cover_aws_and_on_premises():
    providers = {yaml.safe_load(p.read_text())["provider"]["type"] for p in RAY_UP_FILES}
    assert providers == {"aws", "local"}


@pytest.mark.parametrize("path", RAY_UP_FILES, ids=lambda p: p.name)
def test_ray_up_file_passes_rays_own_validation(path):
    from ray.autoscaler._private.util import prepare_config, validate_config

    config = yaml.safe_load(path.read_text())
    validate_config(prepare_config(copy.deepcopy(config)))
    docker = config["docker"]
    for key in ("image", "head_image", "worker_image"):
        if key in docker:
            assert PROJECT_IMAGE.match(docker[key]), f"docker.{key}: {docker[key]}"


@pytest.mark.parametrize("path", RAY_UP_FILES, ids=lambda p: p.name)
def test_ray_up_sweep_is_a_valid_cli_call_writing_to_storage_every_node_reaches(path, capsys):
    config = yaml.safe_load(path.read_text())
    commands = _ray_up_commands(path)
    assert commands, f"{path.name} documents no auv_ray.tune command"
    for argv in commands:
        assert (_option(argv, "--sweep"), _option(argv, "--budget")) == ("seeds", "full")
        assert _option(argv, "--address") == "auto", "the driver runs on the head: join its Ray"
        storage = assert_valid_dry_run(argv, capsys)
        if "://" in storage:
            assert storage.split("://", 1)[0] in ("s3", "gs", "abfss"), storage
            continue
        bind_mounts = [
            option.split(maxsplit=1)[1].split(":")[:2]
            for option in config["docker"].get("run_options", [])
            if option.split()[0] in ("-v", "--volume")
        ]
        assert any(
            host == container and (storage == container or storage.startswith(container + "/"))
            for host, container in bind_mounts
        ), f"{storage} is not on a directory bind-mounted at the same path on every host"


@pytest.mark.parametrize("path", RAY_UP_FILES, ids=lambda p: p.name)
def test_ray_up_cluster_is_token_authenticated_with_a_local_dashboard(path):
    config = yaml.safe_load(path.read_text())
    assert "--env RAY_AUTH_MODE=token" in config["docker"]["run_options"]
    mounts = config["file_mounts"]
    assert any(
        remote.endswith("/.ray/auth_token") and local == "~/.ray/auth_token"
        for remote, local in mounts.items()
    ), f"{path.name} does not copy the token to the nodes: {mounts}"
    starts = " ".join(config["head_start_ray_commands"] + config["worker_start_ray_commands"])
    assert "dashboard-host" not in starts, "the dashboard must stay on the head's localhost"
    assert "ray get-auth-token --generate" in path.read_text()
