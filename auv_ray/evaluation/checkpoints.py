"""Finding RLlib checkpoints: an algorithm checkpoint folder, a Tune trial folder (its best
checkpoint by its score), or a whole sweep / experiment folder (its best trial, or every trial).

Checkpoint layout (RLlib new API stack)::

    <ckpt>/rllib_checkpoint.json, class_and_ctor_args.pkl, algorithm_state.pkl
    <ckpt>/learner_group/learner/rl_module/default_policy/   <- the RLModule alone
"""

from __future__ import annotations

import math
import pickle
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from auv_ray.experiments.checkpoint_fallback import results_by_checkpoint
from auv_ray.experiments.sweeps import SCORE_ATTRIBUTE

MODULE_SUBDIR = Path("learner_group") / "learner" / "rl_module" / "default_policy"
_MAX_SEARCH_DEPTH = 3


class CheckpointNotFoundError(FileNotFoundError):
    """The path is missing or holds no RLlib checkpoint, Tune trial or sweep."""


@dataclass(frozen=True)
class CheckpointInfo:
    """One algorithm checkpoint and what it was trained on."""

    path: Path  # the algorithm checkpoint folder
    module_path: Path  # its RLModule folder
    algorithm: str  # e.g. "PPO", "DreamerV2"
    env_id: str
    env_config: dict[str, Any]
    trial: str  # the trial folder name, or "" outside Tune
    score: float  # checkpoint_score recorded with the checkpoint (NaN if unknown)


def is_algorithm_checkpoint(path: Path) -> bool:
    return (path / "rllib_checkpoint.json").is_file() and (
        path / "class_and_ctor_args.pkl"
    ).is_file()


def is_trial_dir(path: Path) -> bool:
    return (path / "params.json").is_file() or (path / "result.json").is_file()


def read_algorithm_config(checkpoint: Path) -> tuple[Any, str]:
    """(the AlgorithmConfig or config dict pickled in a checkpoint, the algorithm class name).

    Unpickling needs the trained classes importable (auv_ray installed)."""
    with (checkpoint / "class_and_ctor_args.pkl").open("rb") as f:
        record = pickle.load(f)
    args, kwargs = record["ctor_args_and_kwargs"]
    config = kwargs.get("config", args[0] if args else None)
    if config is None:
        raise CheckpointNotFoundError(f"checkpoint {checkpoint} holds no algorithm config")
    return config, record["class"].__name__


def _checkpoint_scores(trial_dir: Path) -> dict[str, float]:
    """Checkpoint folder name -> score of the result it was saved with (from result.json): the
    ``checkpoint_score``, or the success rate in results written before there was one."""
    scores: dict[str, float] = {}
    for name, row in results_by_checkpoint(trial_dir).items():
        value = row.get(SCORE_ATTRIBUTE, row.get("success_rate"))
        scores[name] = float(value) if isinstance(value, int | float) else math.nan
    return scores


def _rank(score: float) -> float:
    return score if math.isfinite(score) else -math.inf


def describe_checkpoint(
    checkpoint: Path, trial: str = "", score: float = math.nan
) -> CheckpointInfo:
    config, algorithm = read_algorithm_config(checkpoint)
    if isinstance(config, dict):  # Tune hands the algorithm its config as a dict
        env_id, env_config = config.get("env"), config.get("env_config")
    else:
        env_id, env_config = config.env, config.env_config
    module_path = checkpoint / MODULE_SUBDIR
    if not module_path.is_dir():
        raise CheckpointNotFoundError(f"checkpoint {checkpoint} has no RLModule at {MODULE_SUBDIR}")
    return CheckpointInfo(
        path=checkpoint,
        module_path=module_path,
        algorithm=algorithm,
        env_id=str(env_id),
        env_config=dict(env_config or {}),
        trial=trial,
        score=score,
    )


def best_checkpoint_path(trial_dir: Path) -> tuple[Path, float]:
    """(the trial's checkpoint with the highest recorded score, latest among ties; that score
    or NaN), read from the folder and ``result.json`` alone (nothing is unpickled). The score
    is the training success rate with ties broken by path progress (``checkpoint_score``)."""
    candidates = sorted(p for p in trial_dir.glob("checkpoint_*") if is_algorithm_checkpoint(p))
    if not candidates:
        raise CheckpointNotFoundError(f"trial {trial_dir} has no checkpoint_* folder")
    scores = _checkpoint_scores(trial_dir)
    best = max(
        enumerate(candidates), key=lambda ic: (_rank(scores.get(ic[1].name, math.nan)), ic[0])
    )[1]
    return best, scores.get(best.name, math.nan)


def best_checkpoint_of_trial(trial_dir: Path) -> CheckpointInfo:
    """The trial's checkpoint with the highest recorded score (latest among ties)."""
    best, score = best_checkpoint_path(trial_dir)
    return describe_checkpoint(best, trial=trial_dir.name, score=score)


def _trial_dirs(root: Path) -> list[Path]:
    found: list[Path] = []
    frontier = [root]
    for _ in range(_MAX_SEARCH_DEPTH):
        next_frontier = []
        for folder in frontier:
            for child in sorted(p for p in folder.iterdir() if p.is_dir()):
                if is_trial_dir(child):
                    found.append(child)
                elif not child.name.startswith((".", "checkpoint_")):
                    next_frontier.append(child)
        frontier = next_frontier
    return found


def find_checkpoints(path: str | Path, *, trials: str = "best") -> list[CheckpointInfo]:
    """Checkpoints to evaluate at ``path``.

    For a sweep or experiment folder: the ``best`` trial of each algorithm (by the score of its
    best checkpoint), or ``all`` trials.
    """
    if trials not in ("best", "all"):
        raise ValueError(f"trials must be 'best' or 'all', got '{trials}'")
    root = Path(path).expanduser().resolve()  # RLlib reads relative paths as URIs
    if not root.exists():
        raise CheckpointNotFoundError(f"checkpoint path does not exist: {root}")
    if is_algorithm_checkpoint(root):
        trial_dir = root.parent if is_trial_dir(root.parent) else None
        score = _checkpoint_scores(trial_dir).get(root.name, math.nan) if trial_dir else math.nan
        return [describe_checkpoint(root, trial=trial_dir.name if trial_dir else "", score=score)]
    if root.is_dir() and is_trial_dir(root):
        return [best_checkpoint_of_trial(root)]
    trial_dirs = _trial_dirs(root) if root.is_dir() else []
    infos = []
    for trial_dir in trial_dirs:
        try:
            infos.append(best_checkpoint_of_trial(trial_dir))
        except CheckpointNotFoundError:
            continue
    if not infos:
        raise CheckpointNotFoundError(
            f"{root} is not an RLlib checkpoint, a Tune trial folder or a sweep folder with "
            "checkpoints (expected rllib_checkpoint.json or trial folders with checkpoint_*)"
        )
    if trials == "all":
        return infos
    best: dict[str, CheckpointInfo] = {}
    for info in infos:  # the best trial of each algorithm; the first among ties
        if info.algorithm not in best or _rank(info.score) > _rank(best[info.algorithm].score):
            best[info.algorithm] = info
    return [best[name] for name in sorted(best)]
