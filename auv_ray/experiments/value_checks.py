"""Check a resolved sweep's algorithm settings before anything starts.

Each algorithm module (``experiments/ppo.py``, ``experiments/dreamer.py``) declares
``TRAINING_RULES``, the allowed values of its ``training`` keys (``auv_ray.config_rules``), and
``trial_errors(config)``, the checks that combine keys. :func:`check_plan` applies them to every
fixed and searched value and to every trial's built config, then lets the algorithm's own
``validate()`` speak; the first problem raises :class:`SweepConfigError` in one line that names
the sweep file, the dotted key, the value and what is allowed. It starts no Ray and writes nothing.
"""

from __future__ import annotations

import logging
from typing import Any

from auv_ray.experiments.runner import algorithm_module, trial_config
from auv_ray.experiments.sweeps import ExperimentPlan, SweepConfigError, SweepPlan

# RLlib's _value_error() appends this hint on a second line; the first line is the message.
_RLLIB_HINT = "To suppress all validation errors"


def check_plan(plan: SweepPlan) -> None:
    """Raise :class:`SweepConfigError` for the first bad setting of any experiment of ``plan``.

    RLlib's warnings while the configs are built (its new-API-stack notice) are held back, so
    that a bad value is reported in its one line alone."""
    for exp in plan.experiments:
        algorithm_module(exp.algorithm)  # RLlib sets its logger's level when first imported
    rllib_logger = logging.getLogger("ray.rllib")
    level = rllib_logger.level
    rllib_logger.setLevel(logging.ERROR)
    try:
        for exp in plan.experiments:
            check_experiment(exp)
    except SweepConfigError as error:
        raise SweepConfigError(f"{plan.source_file}: {error}") from None
    finally:
        rllib_logger.setLevel(level)


def check_experiment(exp: ExperimentPlan) -> None:
    """Every fixed and searched training value against its rule, then every trial's config."""
    module = algorithm_module(exp.algorithm)
    where = f"{exp.sweep}[{exp.budget}].algorithms.{exp.algorithm}"
    for key, value in exp.training.items():
        _check_value(module.TRAINING_RULES, key, value, f"{where}.training.{key}")
    for key, values in exp.search_space.items():
        for value in values:
            _check_value(module.TRAINING_RULES, key, value, f"{where}.search_space.{key}")
    for trial in exp.trials():
        config = trial_config(exp, trial)
        problems = module.trial_errors(config)
        if problems:
            key, message = problems[0]
            raise SweepConfigError(f"'{where}.training.{key}' {message}{_trial_text(exp, trial)}")
        try:
            config.validate()
        except ValueError as error:
            first_line = str(error).split(_RLLIB_HINT)[0].strip().splitlines()[0]
            raise SweepConfigError(
                f"'{where}.training': {first_line}{_trial_text(exp, trial)}"
            ) from None


def _check_value(rules: dict[str, Any], key: str, value: Any, dotted: str) -> None:
    rule = rules.get(key)
    problem = None if rule is None else rule.problem(value)
    if problem:
        raise SweepConfigError(f"'{dotted}' = {value!r}: {problem}")


def _trial_text(exp: ExperimentPlan, trial: dict[str, Any]) -> str:
    searched = {k: v for k, v in trial.items() if k != "seed"}
    return f" (in the trial with {searched})" if searched else ""
