"""Drive the vessel with the keyboard.

``python -m auv_ray.play [--env ID] [--seed S] [--record FILE]``

A pygame window shows the environment's full-scene frame beside a panel with the keys, the action,
the live reward terms and the episode's return. Keys (as gym-auv's ``play_gym_auv.py``, in this
env's action space ``a = [thrust, turn]`` in [-1, 1]):

    W        full thrust ahead             A / D      turn to port / starboard
    W+A/W+D  full thrust while turning     S          stop: thrust off, rudder amidships
    (none)   thrust off                    R          end this episode, start the next
    Esc / Q  quit (the current episode is saved too)

With ``--record FILE.npz`` every episode is written as an ``EpisodeRecording`` (episode ``k > 0``
goes to ``FILE_k.npz``) that ``python -m auv_ray.reward_tuning`` reloads without a window.
Episode ``k`` is reset with seed ``S + k``. The key source is pluggable (``ScriptedKeys``) so the
loop and the recording run headless under ``SDL_VIDEODRIVER=dummy``.
"""

from __future__ import annotations

import argparse
import logging
import os
import sys
from pathlib import Path

import numpy as np

from auv_ray.interpret.keyboard_play import PlayWindow, PygameKeys, play, recording_path

logger = logging.getLogger(__name__)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="python -m auv_ray.play", description=__doc__.split("\n")[0]
    )
    parser.add_argument("--env", default="auv_ray/MovingObstacles-v0", help="environment id")
    parser.add_argument(
        "--seed", type=int, default=0, help="seed of the first episode (episode k uses seed + k)"
    )
    parser.add_argument(
        "--record", default=None, metavar="FILE.npz", help="write each episode as a recording"
    )
    parser.add_argument(
        "--fps", type=int, default=10, help="simulation steps per wall-clock second (1 step = 1 s)"
    )
    parser.add_argument("--episodes", type=int, default=None, help="stop after this many episodes")
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    if args.record is not None and not args.record.endswith(".npz"):
        print(f"error: --record must name a .npz file, got {args.record}", file=sys.stderr)
        return 2
    import gymnasium as gym

    import auv_ray.envs  # noqa: F401  (registers the ids)

    try:
        env = gym.make(args.env, render_mode="rgb_array")
    except gym.error.Error as error:
        print(f"error: unknown environment {args.env!r} ({error})", file=sys.stderr)
        return 2
    _, _ = env.reset(seed=args.seed)
    window = PlayWindow(np.asarray(env.render()).shape[:2], args.fps)
    if os.environ.get("SDL_VIDEODRIVER") == "dummy":
        logger.warning("SDL_VIDEODRIVER=dummy: no window will appear and the keyboard is not read")
    try:
        recordings = play(
            env,
            PygameKeys(),
            seed=args.seed,
            window=window,
            max_episodes=args.episodes,
            saving=args.record is not None,
        )
    finally:
        window.close()
        env.close()
    if args.record is not None:
        for index, recording in enumerate(recordings):
            path = recording.save(recording_path(Path(args.record), index))
            print(
                f"recorded {recording.n_steps} steps, "
                f"return {recording.episode_return:.1f} -> {path}"
            )
    return 0


if __name__ == "__main__":
    sys.exit(main())
