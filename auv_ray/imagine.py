"""What the world model expects: ``python -m auv_ray.imagine --checkpoint PATH``.

Runs the trained DreamerV2 agent (deterministic actions) for ``context + horizon`` steps per
episode, feeds the first ``context`` real observations to the world model's posterior, imagines the
next ``horizon`` steps open loop with the actions the agent actually took, and writes per episode
under ``--out`` (default ``outputs/imagine``):

- ``episode_K/strip.png``: rows truth / prediction / |error| at a readable subset of steps;
- ``episode_K/truth_vs_prediction.gif``: the two side by side, step by step;
- ``episode_K/dense.png``: each dense feature, truth against prediction;
- ``episode_K/rangefinder.png`` (models that see the rangefinder: its rays or the flat vector's
  sectors): the measured and the predicted distances around the vessel, truth beside prediction;
- ``episode_K/errors.csv``: per step the image, dense and rangefinder errors with their yardsticks
  "nothing changes after the context" and "nothing there" (``context + horizon`` rows);

and across episodes ``error_vs_horizon.csv`` / ``.png``, for image models ``classes_vs_horizon.csv``
/ ``.png`` (recall and precision of the path, static and vessel obstacles, see
``auv_ray.interpret.image_metrics``), and ``summary.md`` with both tables. The context steps are
the posterior's reconstructions, so a reader sees whether a model cannot *see* or cannot
*predict*.
Time alignment: observation ``t`` is what the agent saw before its action ``a_t``; the model
receives ``a_{t-1}`` with observation ``t`` (zero at the episode start), so the imagined step
``C + k`` is driven by ``a_{C+k-1}``. Episode ``K`` is reset with seed ``S + K``.

``PATH`` may be an RLlib algorithm checkpoint folder, a Tune trial folder (its best checkpoint by
success rate) or a sweep folder (its best DreamerV2 trial), found as ``python -m auv_ray.evaluate``
finds them.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from auv_ray.interpret import imagination
from auv_ray.interpret.imagined_episodes import (
    dreamer_checkpoint,
    imagine_episodes,
    load_world_model,
)


def run(
    checkpoint_path: str | Path,
    env_id: str | None = None,
    seed: int = 0,
    context: int = 5,
    horizon: int = 45,
    episodes: int = 20,
    out_dir: str | Path = "outputs/imagine",
    pictures: int = 3,
) -> dict[str, Any]:
    """The whole tool as a function; returns the horizon summary it writes.

    Every episode adds to the numbers; the first ``pictures`` of them also get their pictures.
    """
    if context < 1 or horizon < 1 or episodes < 1 or pictures < 0:
        raise ValueError(
            "context, horizon and episodes must be >= 1 and pictures >= 0, got "
            f"{context}, {horizon}, {episodes}, {pictures}"
        )
    from auv_ray.experiments.environments import make_experiment_env
    from auv_ray.experiments.threads import limit_torch_threads

    limit_torch_threads()
    checkpoint = dreamer_checkpoint(checkpoint_path)
    model = load_world_model(checkpoint.module_path)
    env = make_experiment_env(
        env_id or checkpoint.env_id, checkpoint.env_config, inject_faults=False
    )
    out = Path(out_dir)
    try:
        all_errors, all_counts = imagine_episodes(
            env, model, range(seed, seed + episodes), context, horizon, out, pictures
        )
    finally:
        env.close()
    if not all_errors:
        raise ValueError(
            f"every episode ended within the {context}-step context; nothing was imagined"
        )
    summary = imagination.horizon_summary(all_errors, context)
    imagination.write_summary_csv(summary, out / "error_vs_horizon.csv")
    imagination.plot_summary(summary, context, out / "error_vs_horizon.png")
    classes = None
    if all_counts:
        classes = imagination.class_summary(all_counts, context)
        imagination.write_class_csv(classes, context, out / "classes_vs_horizon.csv")
        imagination.plot_class_summary(classes, context, out / "classes_vs_horizon.png")
    (out / "summary.md").write_text(
        imagination.summary_markdown(summary, context, str(checkpoint.path), classes)
    )
    return summary


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="python -m auv_ray.imagine",
        description="World-model predictions against reality, as pictures.",
    )
    parser.add_argument(
        "--checkpoint",
        required=True,
        help="DreamerV2 checkpoint (algorithm, trial or module folder)",
    )
    parser.add_argument(
        "--env", default=None, help="env id (default: the one the checkpoint was trained on)"
    )
    parser.add_argument(
        "--seed", type=int, default=0, help="seed of episode 0 (episode K uses seed + K)"
    )
    parser.add_argument(
        "--context", type=int, default=5, help="real steps observed before imagining (thesis: 5)"
    )
    parser.add_argument("--horizon", type=int, default=45, help="imagined steps (thesis: 45)")
    parser.add_argument(
        "--episodes", type=int, default=20, help="episodes whose errors and class rates count"
    )
    parser.add_argument(
        "--pictures", type=int, default=3, help="of them, how many get strips, GIFs and plots"
    )
    parser.add_argument("--out", default="outputs/imagine", help="output folder")
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        run(
            args.checkpoint,
            args.env,
            args.seed,
            args.context,
            args.horizon,
            args.episodes,
            args.out,
            args.pictures,
        )
    except (
        FileNotFoundError,
        ValueError,
    ) as error:  # CheckpointError and CheckpointNotFoundError too
        print(f"error: {error}", file=sys.stderr)
        return 2
    print(f"pictures and summary: {Path(args.out) / 'summary.md'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
