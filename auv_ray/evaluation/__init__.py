"""Evaluation of trained policies from RLlib checkpoints: seeded episodes, task metrics with
95 % confidence intervals, and reports (``metrics.json``, ``episodes.csv``, ``summary.md``,
trajectory pictures). ``python -m auv_ray.evaluate`` is the command-line front end.
"""

from auv_ray.evaluation.evaluator import EvaluationResult, evaluate_checkpoint

__all__ = ["EvaluationResult", "evaluate_checkpoint"]
