"""Sweep files: load a ``tune_configs/<name>.yaml``, validate it, and resolve a budget plus
command-line overrides into explicit experiments and trials.

A sweep name is looked up in ``./tune_configs/`` (the working directory's, where users edit
their own) and then in the copy installed with the package (``auv_ray/tune_configs/`` in a wheel;
the checkout's ``tune_configs/`` in a source tree); a name ending in ``.yaml`` is a path to a
file anywhere.

A sweep file is plain YAML (see ``tune_configs/seeds.yaml`` for a commented example)::

    description: one line
    env: auv_ray/MovingObstacles-v0        # Gymnasium id
    seeds: 5                               # seeds 0 .. N-1
    checkpoint: {frequency: 10, num_to_keep: 3, at_end: true}
    max_failures: 3                        # restarts of a failed trial from its last checkpoint
    evaluation_episodes: 0                 # final evaluation of each trial's best checkpoint
    algorithms:
      ppo:
        env_config: {...}                  # the env's JSON config
        env_runners: {num_env_runners: 0}  # AlgorithmConfig.env_runners() keyword arguments
        learners: {}                       # AlgorithmConfig.learners() keyword arguments
        training: {lr: 2.0e-4}             # AlgorithmConfig.training() keyword arguments
        reporting: {}                      # AlgorithmConfig.reporting() keyword arguments
        model: {fcnet_hiddens: [64]}       # the RLModule's model_config
        search_space: {lr: [1e-4, 3e-4]}   # grid over training keys
        training_episode_limits:           # the TRAINING env only; evaluations use the task
          {max_episode_steps: 300, min_cumulative_reward: -500.0}
        stop: {time_total_s: 600}          # over the sweep's stop, for this algorithm only
    budgets:
      quick: {seeds: 2, stop: {...}, algorithms: {ppo: {training: {...}}}}
      full: {...}

A budget is deep-merged over the top level, so it only states what differs. A file may extend
another sweep (``extends: seeds`` at the top level: at each budget it starts from the parent's
resolved plan and merges its own top level and budget over it) and name blocks (``extends:
blocks/NAME`` in any mapping: ``tune_configs/blocks/NAME.yaml`` merged under that mapping's keys);
where a file extends, a ``null`` value removes the inherited key. Evaluations (the
sweep's ``evaluation_episodes`` and ``python -m auv_ray.evaluate``) always run the task as defined:
they drop ``max_episode_steps`` and ``min_cumulative_reward`` from the trained env config, whether
``training_episode_limits`` or ``env_config`` set them. Every mistake (an unknown key, a value
of the wrong kind) raises :class:`SweepConfigError` naming the dotted key and what is allowed.
"""

from __future__ import annotations

import copy
import itertools
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from auv_ray.config_rules import FLAG, NON_NEGATIVE_INT, POSITIVE, POSITIVE_INT, Rule
from auv_ray.envs.config import EPISODE_LIMIT_KEYS
from auv_ray.envs.config import SCHEMA as ENV_SCHEMA

LOCAL_SWEEP_DIR = Path("tune_configs")  # relative to the working directory
EXTENDS = "extends"  # the key that names a parent sweep (top level) or a block (any mapping)


def _installed_sweep_dir() -> Path:
    """The sweep files that come with the package: in a wheel install ``auv_ray/tune_configs``
    (see setup.py), in a source checkout the top-level ``tune_configs/`` beside the package."""
    package = Path(__file__).resolve().parents[1]
    installed = package / "tune_configs"
    return installed if installed.is_dir() else package.parent / "tune_configs"


SWEEP_DIR = _installed_sweep_dir()
# quick: a CPU laptop; full: thesis scale with the settings that learn here; thesis: the thesis's
# own Table 3.7 settings, for reproducing it. Every sweep has quick and full.
BUDGETS = ("quick", "full", "thesis")
ALGORITHMS = ("dreamerv2", "ppo", "dreamerv3")  # dreamerv3: RLlib's, flat vector only

# The training-result key checkpoints are ranked by (highest kept), written by the callbacks:
# the recent training success rate, ties broken by path progress (callbacks.checkpoint_score).
SCORE_ATTRIBUTE = "checkpoint_score"
# Result keys a sweep may stop on (Tune stops a trial when any one is reached).
STOP_KEYS = ("training_iteration", "time_total_s", "num_env_steps_sampled_lifetime")

_TOP_KEYS = {
    "description",
    "env",
    "seeds",
    "checkpoint",
    "max_failures",
    "max_concurrent_trials",
    "evaluation_episodes",
    "stop",
    "algorithms",
    "budgets",
}
_BUDGET_KEYS = _TOP_KEYS - {"description", "env", "budgets"}
_ALGORITHM_KEYS = (
    "env_config",
    "env_runners",
    "learners",
    "training",
    "reporting",
    "model",
    "search_space",
    "training_episode_limits",
    "stop",  # merged over the sweep's stop for this algorithm only
)

_CHECKPOINT_KEYS = ("frequency", "num_to_keep", "at_end")
_REQUIRED_TOP_KEYS = ("env", "algorithms", "budgets")


class SweepConfigError(ValueError):
    """A sweep file or an override is invalid; the message names the key and what is allowed."""


@dataclass(frozen=True)
class CheckpointPolicy:
    """Periodic plus final checkpoints; the best ``num_to_keep`` by success rate are kept."""

    frequency: int  # iterations between checkpoints
    num_to_keep: int
    at_end: bool = True


@dataclass(frozen=True)
class ExperimentPlan:
    """One algorithm of a sweep at one budget: a single Tune experiment."""

    sweep: str
    budget: str
    algorithm: str
    env: str
    env_config: dict[str, Any]
    env_runners: dict[str, Any]
    learners: dict[str, Any]
    training: dict[str, Any]
    reporting: dict[str, Any]
    model: dict[str, Any]
    search_space: dict[str, list[Any]]
    training_episode_limits: dict[str, Any]  # merged into the training env's config only
    seeds: tuple[int, ...]
    stop: dict[str, float]
    checkpoint: CheckpointPolicy
    max_failures: int
    max_concurrent_trials: int | None
    evaluation_episodes: int

    @property
    def training_env_config(self) -> dict[str, Any]:
        """The env config the trials train on: ``env_config`` with the training-only limits."""
        return {**self.env_config, **self.training_episode_limits}

    @property
    def num_env_runners(self) -> int:
        return int(self.env_runners["num_env_runners"])  # the resolver sets it (default 0)

    def trials(self) -> list[dict[str, Any]]:
        """The grid this experiment runs: one dict per trial with ``seed`` and the searched keys."""
        keys = sorted(self.search_space)
        points = itertools.product(*(self.search_space[k] for k in keys))
        return [
            {"seed": seed, **dict(zip(keys, point, strict=True))}
            for point in points
            for seed in self.seeds
        ]


@dataclass(frozen=True)
class SweepPlan:
    """Every experiment of a sweep at one budget, plus where results go."""

    name: str
    budget: str
    description: str
    storage_path: str  # a local directory (absolute) or a URI such as s3://bucket/prefix
    experiments: list[ExperimentPlan] = field(default_factory=list)
    source_file: str = ""  # the sweep file it was resolved from

    @property
    def num_trials(self) -> int:
        return sum(len(e.trials()) for e in self.experiments)


def sweep_dirs(sweep_dir: Path | None = None) -> list[Path]:
    """Where sweep names are looked up, first match wins: ``sweep_dir`` alone when given, else
    ``./tune_configs`` then the installed copy."""
    if sweep_dir is not None:
        return [Path(sweep_dir)]
    local = LOCAL_SWEEP_DIR.resolve()
    return [local, SWEEP_DIR] if local != SWEEP_DIR else [SWEEP_DIR]


def available_sweeps(sweep_dir: Path | None = None) -> list[str]:
    """Names of the sweep files that can be named (file stem = sweep name)."""
    return sorted({p.stem for d in sweep_dirs(sweep_dir) for p in d.glob("*.yaml")})


def budgets_of(name: str, sweep_dir: Path | None = None) -> tuple[str, ...]:
    """The budgets sweep ``name`` defines (with those of the sweep it extends), in
    :data:`BUDGETS` order."""
    return tuple(b for b in BUDGETS if b in _budget_names(name, sweep_dir, ()))


def find_sweep_file(name: str, sweep_dir: Path | None = None) -> Path:
    """The file of sweep ``name``: a path when it ends in .yaml/.yml, else the first
    ``<dir>/<name>.yaml`` of :func:`sweep_dirs`."""
    path = Path(name)
    if path.suffix in (".yaml", ".yml"):
        candidates = [path]
    else:
        candidates = [d / f"{name}.yaml" for d in sweep_dirs(sweep_dir)]
    for candidate in candidates:
        if candidate.is_file():
            return candidate
    where = " or ".join(str(d) for d in sweep_dirs(sweep_dir))
    raise SweepConfigError(
        f"unknown sweep '{name}': allowed are {', '.join(available_sweeps(sweep_dir))} "
        f"(from {where}) or a path to a .yaml file"
    )


def _read_yaml(path: Path) -> dict[str, Any]:
    try:
        with path.open() as f:
            raw = yaml.safe_load(f)
    except yaml.YAMLError as error:
        mark = getattr(error, "problem_mark", None)
        where = f" at line {mark.line + 1}" if mark else ""
        raise SweepConfigError(f"sweep file {path} is not valid YAML{where}") from None
    if not isinstance(raw, dict):
        raise SweepConfigError(f"sweep file {path} must hold a mapping at the top level")
    return raw


def load_sweep_file(name: str, sweep_dir: Path | None = None) -> dict[str, Any]:
    """The YAML of sweep ``name`` (a name, see :func:`find_sweep_file`, or a path) with every
    block it names expanded; its own top-level ``extends`` (a parent sweep) is kept."""
    path = find_sweep_file(name, sweep_dir)
    return _expand_blocks(_read_yaml(path), path, sweep_dir, (path.resolve(),), Path(name).stem)


def _extends_names(value: Any, where: str) -> list[str]:
    names = [value] if isinstance(value, str) else value
    if not isinstance(names, list) or not names or not all(isinstance(n, str) for n in names):
        raise SweepConfigError(
            f"'{where}.{EXTENDS}' must name a sweep or block (or a list of them), got {value!r}"
        )
    return names


def _find_extended(name: str, extending: Path, sweep_dir: Path | None, where: str) -> Path:
    """The file ``extends: name`` in file ``extending`` means: a .yaml path (relative to the
    extending file's folder), else ``<name>.yaml`` in the sweep folders (``blocks/<x>`` for a
    block)."""
    if name.endswith((".yaml", ".yml")):
        path = Path(name) if Path(name).is_absolute() else extending.parent / name
        if path.is_file():
            return path
    else:
        for folder in sweep_dirs(sweep_dir):
            if (folder / f"{name}.yaml").is_file():
                return folder / f"{name}.yaml"
    blocks = sorted(
        {f"blocks/{p.stem}" for d in sweep_dirs(sweep_dir) for p in d.glob("blocks/*.yaml")}
    )
    raise SweepConfigError(
        f"'{where}.{EXTENDS}': no sweep or block '{name}' (sweeps: "
        f"{', '.join(available_sweeps(sweep_dir))}; blocks: {', '.join(blocks) or 'none'}; "
        "or a path to a .yaml file)"
    )


def _expand_blocks(
    node: Any,
    path: Path,
    sweep_dir: Path | None,
    chain: tuple[Path, ...],
    where: str,
    *,
    top: bool = True,
) -> Any:
    """``node`` with every nested ``extends: <block>`` replaced by the block with the
    mapping's own keys merged over it (:func:`merge_over`). A sweep's top-level ``extends``
    (its parent sweep) is left for :func:`_budget_view`."""
    if not isinstance(node, dict):
        return node
    expanded = {
        key: _expand_blocks(value, path, sweep_dir, chain, f"{where}.{key}", top=False)
        for key, value in node.items()
        if not (key == EXTENDS and not top)
    }
    if top or EXTENDS not in node:
        return expanded
    base: dict[str, Any] = {}
    for name in _extends_names(node[EXTENDS], where):
        block_path = _find_extended(name, path, sweep_dir, where)
        if block_path.resolve() in chain:
            cycle = " -> ".join(p.name for p in (*chain, block_path))
            raise SweepConfigError(f"'{where}.{EXTENDS}': blocks extend each other ({cycle})")
        block = _expand_blocks(
            _read_yaml(block_path),
            block_path,
            sweep_dir,
            (*chain, block_path.resolve()),
            name,
            top=False,
        )
        base = merge_over(base, block)
    return merge_over(base, expanded)


def deep_merge(base: dict[str, Any], override: dict[str, Any]) -> dict[str, Any]:
    """``base`` with ``override`` merged in recursively (override wins; neither is changed)."""
    merged = copy.deepcopy(base)
    for key, value in override.items():
        if isinstance(value, dict) and isinstance(merged.get(key), dict):
            merged[key] = deep_merge(merged[key], value)
        else:
            merged[key] = copy.deepcopy(value)
    return merged


def merge_over(base: dict[str, Any], override: dict[str, Any]) -> dict[str, Any]:
    """What ``extends`` does: ``override`` deep-merged over ``base``, where a ``null`` value
    removes the inherited key (neither input is changed)."""
    merged = copy.deepcopy(base)
    for key, value in override.items():
        if value is None:
            merged.pop(key, None)
        elif isinstance(value, dict) and isinstance(merged.get(key), dict):
            merged[key] = merge_over(merged[key], value)
        else:
            merged[key] = _without_nulls(value)
    return merged


def _without_nulls(value: Any) -> Any:
    if isinstance(value, dict):
        return {k: _without_nulls(v) for k, v in value.items() if v is not None}
    return copy.deepcopy(value)


def _check_keys(section: Any, allowed: tuple[str, ...] | set[str], where: str) -> dict[str, Any]:
    if section is None:
        return {}
    if not isinstance(section, dict):
        raise SweepConfigError(f"'{where}' must be a mapping, got {type(section).__name__}")
    for key in section:
        if key not in allowed:
            raise SweepConfigError(
                f"unknown key '{where}.{key}' (allowed: {', '.join(sorted(allowed))})"
            )
    return section


def _checked(value: Any, rule: Rule, where: str) -> Any:
    """``value`` if ``rule`` allows it, else a one-line :class:`SweepConfigError`."""
    problem = rule.problem(value)
    if problem:
        raise SweepConfigError(f"'{where}' {problem}, got {value!r}")
    return value


def _resolve_stop(stop: Any, where: str) -> dict[str, float]:
    stop = _check_keys(stop, STOP_KEYS, where)
    if not stop:
        raise SweepConfigError(f"'{where}' needs at least one of {', '.join(STOP_KEYS)}")
    for key, value in stop.items():
        _checked(value, POSITIVE, f"{where}.{key}")
    return dict(stop)


def _resolve_checkpoint(section: Any, where: str) -> CheckpointPolicy:
    section = _check_keys(section, _CHECKPOINT_KEYS, where)
    frequency = _checked(section.get("frequency", 10), POSITIVE_INT, f"{where}.frequency")
    keep = _checked(section.get("num_to_keep", 3), POSITIVE_INT, f"{where}.num_to_keep")
    at_end = _checked(section.get("at_end", True), FLAG, f"{where}.at_end")
    return CheckpointPolicy(frequency=frequency, num_to_keep=keep, at_end=at_end)


def _resolve_algorithm(section: Any, where: str) -> dict[str, Any]:
    section = _check_keys(section, _ALGORITHM_KEYS, where)
    resolved = {}
    for key in _ALGORITHM_KEYS:
        value = section.get(key) or {}
        if not isinstance(value, dict):
            raise SweepConfigError(f"'{where}.{key}' must be a mapping, got {value!r}")
        resolved[key] = copy.deepcopy(value)
    for key, values in resolved["search_space"].items():
        if not isinstance(values, list) or not values:
            raise SweepConfigError(
                f"'{where}.search_space.{key}' must be a non-empty list of values, got {values!r}"
            )
        if key in resolved["training"]:
            raise SweepConfigError(
                f"'{where}.search_space.{key}' is also fixed in '{where}.training'; keep one"
            )
    if "num_env_runners" not in resolved["env_runners"]:
        resolved["env_runners"]["num_env_runners"] = 0
    _check_episode_limits(resolved["training_episode_limits"], f"{where}.training_episode_limits")
    return resolved


def _check_episode_limits(limits: dict[str, Any], where: str) -> None:
    """The limits' keys and values, by the env config's own rules."""
    _check_keys(limits, EPISODE_LIMIT_KEYS, where)
    for key, value in limits.items():
        _checked(value, ENV_SCHEMA[key], f"{where}.{key}")
    if "min_cumulative_reward" in limits:
        limits["min_cumulative_reward"] = float(limits["min_cumulative_reward"])


def _validate_env_config(env_id: str, env_config: dict[str, Any], where: str) -> None:
    """Check an auv_ray env config with the env's own validator (other envs are not checked)."""
    if not env_id.startswith("auv_ray/"):
        return
    from auv_ray.envs.config import resolve_config
    from auv_ray.experiments.environments import split_env_config

    try:
        resolve_config(split_env_config(env_config)[0])
    except (KeyError, ValueError) as error:
        raise SweepConfigError(f"'{where}': {error}") from None


def resolve_sweep(
    name: str,
    budget: str = "quick",
    *,
    algorithms: list[str] | None = None,
    num_seeds: int | None = None,
    num_env_runners: int | None = None,
    max_concurrent_trials: int | None = None,
    storage_path: str | Path | None = None,
    sweep_dir: Path | None = None,
) -> SweepPlan:
    """Resolve sweep ``name`` at ``budget`` with command-line overrides into a :class:`SweepPlan`.

    ``algorithms`` restricts the sweep to some of its algorithms, ``num_seeds`` replaces the seed
    count, ``num_env_runners`` replaces every algorithm's remote EnvRunner count.
    """
    raw = load_sweep_file(name, sweep_dir)
    sweep_name = Path(name).stem
    source = find_sweep_file(name, sweep_dir)
    merged = _merged_budget(raw, sweep_name, budget, source, sweep_dir)
    where = f"{sweep_name}[{budget}]"
    env_id = merged["env"]
    if not isinstance(env_id, str) or not env_id:
        raise SweepConfigError(f"'{where}.env' must be a Gymnasium id string, got {env_id!r}")
    policy = _resolve_run_policy(merged, where, num_seeds, max_concurrent_trials)
    sections = _chosen_algorithms(merged, where, sweep_name, algorithms)
    if num_env_runners is not None and num_env_runners < 0:
        raise SweepConfigError(f"--num-env-runners must be >= 0, got {num_env_runners}")

    experiments = []
    for algo, raw_section in sections:
        section = _resolve_algorithm(raw_section, f"{where}.algorithms.{algo}")
        algo_where = f"{where}.algorithms.{algo}"
        _validate_env_config(env_id, section["env_config"], f"{algo_where}.env_config")
        training_env = {**section["env_config"], **section["training_episode_limits"]}
        _validate_env_config(env_id, training_env, f"{algo_where}.training_episode_limits")
        if num_env_runners is not None:
            section["env_runners"]["num_env_runners"] = num_env_runners
        algo_stop = section.pop("stop")
        algo_policy = dict(policy)
        if algo_stop:
            algo_policy["stop"] = _resolve_stop(
                {**policy["stop"], **algo_stop}, f"{algo_where}.stop"
            )
        experiments.append(
            ExperimentPlan(
                sweep=sweep_name,
                budget=budget,
                algorithm=algo,
                env=env_id,
                **section,
                **algo_policy,
            )
        )
    return SweepPlan(
        name=sweep_name,
        budget=budget,
        description=str(merged.get("description", "")),
        storage_path=_storage(storage_path, sweep_name),
        experiments=experiments,
        source_file=str(source),
    )


def _merged_budget(
    raw: dict[str, Any], sweep_name: str, budget: str, source: Path, sweep_dir: Path | None
) -> dict[str, Any]:
    """The sweep's top level with budget ``budget`` deep-merged over it, over the same budget
    of the sweep it extends (keys checked)."""
    if budget not in BUDGETS:
        raise SweepConfigError(f"unknown budget '{budget}' (allowed: {', '.join(BUDGETS)})")
    return _budget_view(raw, sweep_name, budget, source.resolve(), (), sweep_dir)


def _budget_names(name: str, sweep_dir: Path | None, chain: tuple[Path, ...]) -> set[str]:
    """The budgets of sweep ``name``: its own and its parent's, less those it sets to null."""
    path = find_sweep_file(name, sweep_dir).resolve()
    raw = load_sweep_file(str(path), sweep_dir)
    names: set[str] = set()
    if EXTENDS in raw:
        parent = _parent_path(raw, path, sweep_dir, chain, path.stem)
        names = _budget_names(str(parent), sweep_dir, (*chain, path))
    budgets = raw.get("budgets") or {}
    if not isinstance(budgets, dict):
        return names
    return (names | {b for b, v in budgets.items() if v is not None}) - {
        b for b, v in budgets.items() if v is None
    }


def _parent_path(
    raw: dict[str, Any], path: Path, sweep_dir: Path | None, chain: tuple[Path, ...], where: str
) -> Path:
    """The file of the sweep that ``raw`` (read from ``path``) extends."""
    names = _extends_names(raw[EXTENDS], where)
    if len(names) != 1:
        raise SweepConfigError(f"'{where}.{EXTENDS}' names one sweep at the top level, got {names}")
    parent = _find_extended(names[0], path, sweep_dir, where).resolve()
    if parent in (*chain, path):
        cycle = " -> ".join(p.name for p in (*chain, path, parent))
        raise SweepConfigError(f"'{where}.{EXTENDS}': sweeps extend each other ({cycle})")
    return parent


def _budget_view(
    raw: dict[str, Any],
    sweep_name: str,
    budget: str,
    path: Path,
    chain: tuple[Path, ...],
    sweep_dir: Path | None,
) -> dict[str, Any]:
    """One sweep file at one budget: its top level with its budget merged in; when it extends
    another sweep, that merged over the parent's view of the same budget (nulls remove)."""
    _check_keys(raw, _TOP_KEYS | {EXTENDS}, sweep_name)
    budgets = _check_keys(raw.get("budgets"), BUDGETS, f"{sweep_name}.budgets")
    own_top = {k: v for k, v in raw.items() if k not in ("budgets", EXTENDS)}
    own_budget = _check_keys(budgets.get(budget), _BUDGET_KEYS, f"{sweep_name}.budgets.{budget}")
    if EXTENDS not in raw:
        for key in _REQUIRED_TOP_KEYS:
            if key not in raw:
                raise SweepConfigError(f"sweep '{sweep_name}' lacks the required key '{key}'")
        if budget not in budgets and not chain:  # a budget of the extending sweep alone
            raise SweepConfigError(
                f"sweep '{sweep_name}' has no budget '{budget}' (it has: {', '.join(budgets)})"
            )
        return deep_merge(own_top, own_budget)
    parent = _parent_path(raw, path, sweep_dir, chain, sweep_name)
    has = _budget_names(str(path), sweep_dir, chain)
    if budget not in has:
        listed = ", ".join(b for b in BUDGETS if b in has)
        raise SweepConfigError(f"sweep '{sweep_name}' has no budget '{budget}' (it has: {listed})")
    parent_raw = load_sweep_file(str(parent), sweep_dir)
    base = _budget_view(parent_raw, parent.stem, budget, parent, (*chain, path), sweep_dir)
    return merge_over(base, deep_merge(own_top, own_budget))


def _resolve_run_policy(
    merged: dict[str, Any],
    where: str,
    num_seeds: int | None,
    max_concurrent_trials: int | None,
) -> dict[str, Any]:
    """The fields every experiment of the sweep shares: seeds, stop, checkpoints, failures..."""
    seeds = num_seeds if num_seeds is not None else merged.get("seeds", 1)
    concurrent = (
        max_concurrent_trials
        if max_concurrent_trials is not None
        else merged.get("max_concurrent_trials")
    )
    if concurrent is not None:
        concurrent = _checked(concurrent, POSITIVE_INT, f"{where}.max_concurrent_trials")
    return {
        "seeds": tuple(range(_checked(seeds, POSITIVE_INT, f"{where}.seeds"))),
        "stop": _resolve_stop(merged.get("stop"), f"{where}.stop"),
        "checkpoint": _resolve_checkpoint(merged.get("checkpoint"), f"{where}.checkpoint"),
        "max_failures": _checked(
            merged.get("max_failures", 3), NON_NEGATIVE_INT, f"{where}.max_failures"
        ),
        "max_concurrent_trials": concurrent,
        "evaluation_episodes": _checked(
            merged.get("evaluation_episodes", 0), NON_NEGATIVE_INT, f"{where}.evaluation_episodes"
        ),
    }


def _chosen_algorithms(
    merged: dict[str, Any], where: str, sweep_name: str, algorithms: list[str] | None
) -> list[tuple[str, Any]]:
    """The raw sections of the algorithms to run, in the order asked for (default: the file's)."""
    algorithm_sections = _check_keys(merged["algorithms"], ALGORITHMS, f"{where}.algorithms")
    if not algorithm_sections:
        raise SweepConfigError(f"'{where}.algorithms' names no algorithm ({', '.join(ALGORITHMS)})")
    chosen = list(algorithm_sections) if algorithms is None else list(algorithms)
    for algo in chosen:
        if algo not in algorithm_sections:
            raise SweepConfigError(
                f"sweep '{sweep_name}' does not run '{algo}' "
                f"(it runs: {', '.join(algorithm_sections)})"
            )
    return [(algo, algorithm_sections[algo]) for algo in chosen]


def _storage(storage_path: str | Path | None, sweep_name: str) -> str:
    """Where results go: ``results/<sweep>`` by default; local paths made absolute, URIs kept."""
    storage = str(storage_path) if storage_path else str(Path("results") / sweep_name)
    if "://" not in storage:
        storage = str(Path(storage).expanduser().resolve())
    return storage


def concurrent_trials(cpus_available: float, cpus_per_trial: float, requested: int | None) -> int:
    """How many trials of one experiment run at once: as requested, else as many as fit."""
    if requested is not None:
        return requested
    return max(1, math.floor(cpus_available / max(cpus_per_trial, 1e-9)))
