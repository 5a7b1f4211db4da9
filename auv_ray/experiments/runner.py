"""Run a resolved sweep with Ray Tune: one Tune experiment per algorithm, under
``<storage>/<algorithm>/``, with checkpoints, restarts of failed trials and resume.

Every trial checkpoints every ``checkpoint.frequency`` iterations and at the end; Tune keeps the
best ``num_to_keep`` by ``success_rate`` (plus the latest). ``FailureConfig(max_failures)``
restarts a failed trial from its latest checkpoint; ``resume=True`` continues an interrupted
sweep with ``Tuner.restore`` without redoing finished trials.
"""

from __future__ import annotations

import importlib
import json
import logging
import os
import re
from dataclasses import dataclass
from types import ModuleType
from typing import Any

from auv_ray.experiments.recorded_plan import experiment_path, save_plan
from auv_ray.experiments.sweeps import (
    SCORE_ATTRIBUTE,
    ExperimentPlan,
    SweepPlan,
    concurrent_trials,
)

logger = logging.getLogger(__name__)

# Algorithm name -> module with ``build_config(plan, seed=..., search_overrides=...)`` and
# ``ALGORITHM_CLASS``; imported on first use (DreamerV2 imports are heavier than PPO's).
ALGORITHM_MODULES = {
    "ppo": "auv_ray.experiments.ppo",
    "dreamerv2": "auv_ray.experiments.dreamer",
    "dreamerv3": "auv_ray.experiments.dreamerv3",
}
REPORTER_METRICS = {
    "training_iteration": "iter",
    "num_env_steps_sampled_lifetime": "env steps",
    "success_rate": "success",
    "collision_rate": "collision",
    "episode_return_mean": "return",
    "time_total_s": "time [s]",
}
REPORT_EVERY_S = 30


@dataclass(frozen=True)
class ExperimentOutcome:
    """How one Tune experiment of a sweep ended."""

    algorithm: str
    path: str
    num_trials: int
    num_finished: int  # reached a stop criterion
    num_errors: int  # failed more than max_failures times

    @property
    def interrupted(self) -> bool:
        return self.num_finished + self.num_errors < self.num_trials


def algorithm_module(algorithm: str) -> ModuleType:
    return importlib.import_module(ALGORITHM_MODULES[algorithm])


def trial_config(plan: ExperimentPlan, trial: dict[str, Any]):
    """The concrete AlgorithmConfig of one trial of ``plan`` (no Tune search objects)."""
    overrides = {k: v for k, v in trial.items() if k != "seed"}
    return algorithm_module(plan.algorithm).build_config(
        plan, seed=trial["seed"], search_overrides=overrides
    )


def param_space(plan: ExperimentPlan):
    """The AlgorithmConfig with ``tune.grid_search`` over the seeds and the search space."""
    from ray import tune

    overrides = {k: tune.grid_search(list(v)) for k, v in plan.search_space.items()}
    return algorithm_module(plan.algorithm).build_config(
        plan, seed=tune.grid_search(list(plan.seeds)), search_overrides=overrides
    )


def trial_resources(plan: ExperimentPlan) -> dict[str, float]:
    """Resources one trial of ``plan`` reserves (the algorithm actor, its runners, learners)."""
    config = trial_config(plan, plan.trials()[0])
    module = algorithm_module(plan.algorithm)
    factory = module.ALGORITHM_CLASS.default_resource_request(config)
    return {k: float(v) for k, v in factory.required_resources.items() if v}


def describe(plan: SweepPlan, *, cpus_available: float | None) -> str:
    """The human-readable dry-run listing: every trial, its resources and where it writes."""
    lines = [
        f"sweep '{plan.name}' at budget '{plan.budget}': {plan.num_trials} trials",
        f"  {plan.description}" if plan.description else "",
        f"  storage: {plan.storage_path}",
    ]
    for exp in plan.experiments:
        resources = trial_resources(exp)
        cpus = resources.get("CPU", 1.0)
        concurrent = (
            concurrent_trials(cpus_available, cpus, exp.max_concurrent_trials)
            if cpus_available is not None
            else exp.max_concurrent_trials or "as many as the cluster fits"
        )
        lines += [
            f"[{exp.algorithm}] env {exp.env}, {len(exp.trials())} trials, "
            f"per trial {json.dumps(resources, sort_keys=True)}, concurrent {concurrent}",
            f"  stop: {json.dumps(exp.stop, sort_keys=True)}",
            f"  checkpoints: every {exp.checkpoint.frequency} iterations"
            f"{' and at the end' if exp.checkpoint.at_end else ''}, keep best "
            f"{exp.checkpoint.num_to_keep} by {SCORE_ATTRIBUTE}; max_failures {exp.max_failures}",
            f"  env_config: {json.dumps(exp.env_config, sort_keys=True)}",
            f"  training-only episode limits: {json.dumps(exp.training_episode_limits)} "
            "(evaluations use the task's)"
            if exp.training_episode_limits
            else "",
            f"  training: {json.dumps(exp.training, sort_keys=True)}",
            f"  results: {experiment_path(plan, exp)}",
            f"  then: {exp.evaluation_episodes} evaluation episodes of each trial's best "
            "checkpoint on held-out seeds"
            if exp.evaluation_episodes
            else "",
        ]
        lines += [
            f"  trial {i}: {json.dumps(t, sort_keys=True)}" for i, t in enumerate(exp.trials())
        ]
    return "\n".join(line for line in lines if line)


def _trial_dirname(trial) -> str:
    params = "_".join(
        f"{key.rsplit('/', 1)[-1]}={value}" for key, value in sorted(trial.evaluated_params.items())
    )
    return re.sub(r"[^A-Za-z0-9_.=-]", "-", f"{trial.trainable_name}_{params}_{trial.trial_id}")


def _run_config(plan: SweepPlan, exp: ExperimentPlan, wandb_mode: str):
    from ray import tune

    from auv_ray.experiments.tracking import tune_callbacks

    return tune.RunConfig(
        name=exp.algorithm,
        storage_path=plan.storage_path,
        stop=dict(exp.stop),
        checkpoint_config=tune.CheckpointConfig(
            checkpoint_frequency=exp.checkpoint.frequency,
            checkpoint_at_end=exp.checkpoint.at_end,
            num_to_keep=exp.checkpoint.num_to_keep,
            checkpoint_score_attribute=SCORE_ATTRIBUTE,
            checkpoint_score_order="max",
        ),
        failure_config=tune.FailureConfig(max_failures=exp.max_failures),
        callbacks=tune_callbacks(wandb_mode, project=f"auv_ray-{plan.name}", group=exp.algorithm),
        progress_reporter=tune.CLIReporter(
            metric_columns=REPORTER_METRICS,
            parameter_columns=["seed", *sorted(exp.search_space)],
            max_report_frequency=REPORT_EVERY_S,
            max_column_length=12,
            print_intermediate_tables=True,  # else decided by the verbosity a previous run left
        ),
        verbose=1,
    )


def run_experiment(
    plan: SweepPlan, exp: ExperimentPlan, *, resume: bool, wandb_mode: str, cpus_available: float
) -> ExperimentOutcome:
    """Run (or resume) one algorithm's Tune experiment and report how it ended."""
    from ray import tune

    from auv_ray.experiments.environments import register_experiment_env

    register_experiment_env(exp.env)
    trainable = algorithm_module(exp.algorithm).ALGORITHM_CLASS
    path = experiment_path(plan, exp)
    if tune.Tuner.can_restore(path):
        if not resume:
            raise FileExistsError(
                f"results of an earlier run exist at {path}; pass --resume to continue it "
                "or choose another --storage-path"
            )
        logger.info("resuming %s", path)
        tuner = tune.Tuner.restore(
            path,
            trainable=trainable,
            resume_unfinished=True,
            resume_errored=True,
            restart_errored=False,
        )
    else:
        save_plan(plan, exp)
        cpus = trial_resources(exp).get("CPU", 1.0)
        tuner = tune.Tuner(
            trainable,
            param_space=param_space(exp),
            tune_config=tune.TuneConfig(
                max_concurrent_trials=concurrent_trials(
                    cpus_available, cpus, exp.max_concurrent_trials
                ),
                trial_dirname_creator=_trial_dirname,
                trial_name_creator=_trial_dirname,
            ),
            run_config=_run_config(plan, exp, wandb_mode),
        )
    grid = tuner.fit()
    # A trial that met its stop criterion has ``done`` in its last result; after Ctrl-C Tune
    # reports the stopped trials as terminated too, so the status alone cannot tell.
    results = [grid[i] for i in range(len(grid))]
    return ExperimentOutcome(
        algorithm=exp.algorithm,
        path=path,
        num_trials=len(results),
        num_finished=sum(1 for r in results if r.error is None and (r.metrics or {}).get("done")),
        num_errors=sum(1 for r in results if r.error is not None),
    )


def configure_tune_output() -> None:
    """Use Tune's classic console output, so the CLIReporter's metric columns are shown."""
    os.environ.setdefault("RAY_AIR_NEW_OUTPUT", "0")
    os.environ.setdefault("TUNE_WARN_EXCESSIVE_EXPERIMENT_CHECKPOINT_SYNC_THRESHOLD_S", "0")
