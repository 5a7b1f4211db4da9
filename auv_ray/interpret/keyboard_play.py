"""Keyboard play: the key mapping, the key sources (pygame or scripted), the window with its
live panel, and the play loop that records every episode (``python -m auv_ray.play``)."""

from __future__ import annotations

import logging
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Protocol

import numpy as np

from auv_ray.interpret.env_probe import EnvProbe
from auv_ray.interpret.recording import EpisodeRecorder, EpisodeRecording

logger = logging.getLogger(__name__)

PLAY_KEYS = ("w", "a", "s", "d")
KEY_HELP = (
    "W  full thrust",
    "A  turn to port",
    "D  turn to starboard",
    "W+A / W+D  thrust + turn",
    "S  stop (thrust off)",
    "R  next episode   Esc/Q  quit",
)
PANEL_WIDTH_PX = 280


def keys_to_action(pressed: Iterable[str]) -> np.ndarray:
    """The action ``[thrust, turn]`` for a set of pressed keys (module docstring table).

    Thrust ``+1`` is full surge force, ``-1`` none (the Otter cannot reverse); turn ``+1`` is the
    full yaw moment to starboard (heading increases clockwise seen from above).
    """
    keys = {key.lower() for key in pressed}
    if "s" in keys:
        return np.array([-1.0, 0.0], dtype=np.float32)
    thrust = 1.0 if "w" in keys else -1.0
    turn = float(("d" in keys) - ("a" in keys))
    return np.array([thrust, turn], dtype=np.float32)


@dataclass(frozen=True)
class KeyState:
    """What the player asked for at one step."""

    pressed: frozenset[str]
    quit: bool = False
    next_episode: bool = False


class KeySource(Protocol):
    def poll(self) -> KeyState: ...


class ScriptedKeys:
    """Key states from a script: one string per step (``"wa"``), ``"R"`` next episode, ``"Q"`` quit.

    After the script ends it asks to quit.
    """

    def __init__(self, script: Sequence[str]):
        self._script = list(script)
        self._index = 0

    def poll(self) -> KeyState:
        if self._index >= len(self._script):
            return KeyState(frozenset(), quit=True)
        item = self._script[self._index]
        self._index += 1
        if item == "Q":
            return KeyState(frozenset(), quit=True)
        if item == "R":
            return KeyState(frozenset(), next_episode=True)
        return KeyState(frozenset(item.lower()))


class PygameKeys:
    """Key states from the pygame window's keyboard (held keys are read every step)."""

    def __init__(self):
        from auv_ray.envs._pygame import import_pygame

        pygame = import_pygame()
        self._pygame = pygame
        self._codes = {key: pygame.key.key_code(key) for key in PLAY_KEYS}

    def poll(self) -> KeyState:
        pygame = self._pygame
        quit_requested = next_episode = False
        for event in pygame.event.get():
            if event.type == pygame.QUIT:
                quit_requested = True
            elif event.type == pygame.KEYDOWN:
                if event.key in (pygame.K_ESCAPE, pygame.K_q):
                    quit_requested = True
                elif event.key == pygame.K_r:
                    next_episode = True
        held = pygame.key.get_pressed()
        pressed = frozenset(key for key, code in self._codes.items() if held[code])
        return KeyState(pressed, quit=quit_requested, next_episode=next_episode)


class PlayWindow:
    """The window: the env's rgb frame on the left, a text panel on the right."""

    def __init__(self, frame_shape: tuple[int, int], fps: int):
        from auv_ray.envs._pygame import import_pygame

        pygame = import_pygame()
        pygame.init()
        height_px, width_px = frame_shape
        self._pygame = pygame
        self._screen = pygame.display.set_mode((width_px + PANEL_WIDTH_PX, height_px))
        pygame.display.set_caption("auv_ray play")
        self._font = pygame.font.Font(None, 22)
        self._clock = pygame.time.Clock()
        self._fps = fps
        self._frame_width_px = width_px

    def show(self, frame_HxWx3: np.ndarray, lines: list[str]) -> None:
        pygame = self._pygame
        surface = pygame.surfarray.make_surface(
            np.ascontiguousarray(frame_HxWx3.transpose(1, 0, 2))
        )
        self._screen.fill((20, 30, 45))
        self._screen.blit(surface, (0, 0))
        y_px = 10
        for line in lines:
            text = self._font.render(line, True, (235, 235, 235))
            self._screen.blit(text, (self._frame_width_px + 12, y_px))
            y_px += 20
        pygame.display.flip()
        if self._fps > 0:
            self._clock.tick(self._fps)

    def pixels(self) -> np.ndarray:
        """The window's current pixels [H, W, 3] (for tests and screenshots)."""
        return self._pygame.surfarray.array3d(self._screen).transpose(1, 0, 2)

    def close(self) -> None:
        self._pygame.display.quit()


def hud_lines(
    step: int, action: np.ndarray, reward: float, episode_return: float, info: dict, saving: bool
) -> list[str]:
    """The panel text: keys, action, reward terms live, episode numbers."""
    lines = list(KEY_HELP) + [
        "",
        f"step {step}",
        f"action thrust {action[0]:+.0f} turn {action[1]:+.0f}",
    ]
    lines.append(f"reward {reward:+.3f}")
    for name, value in info.get("reward_terms", {}).items():
        lines.append(f"  {name:<10} {value:+.3f}")
    lines.append(f"return {episode_return:+.1f}")
    lines.append(f"progress {100 * info.get('progress', 0.0):.1f} %")
    lines.append(f"cross-track {info.get('cross_track_error', 0.0):+.1f} m")
    if info.get("collision"):
        lines.append("COLLISION")
    if info.get("reached_goal"):
        lines.append("GOAL REACHED")
    lines.append("recording to file" if saving else "not saving (no --record)")
    return lines


def recording_path(base: Path, episode_index: int) -> Path:
    """``FILE.npz`` for episode 0, ``FILE_k.npz`` for episode k."""
    return (
        base if episode_index == 0 else base.with_name(f"{base.stem}_{episode_index}{base.suffix}")
    )


def play(
    env,
    keys: KeySource,
    seed: int | None = 0,
    window: PlayWindow | None = None,
    max_episodes: int | None = None,
    label: str = "human",
    saving: bool = True,
) -> list[EpisodeRecording]:
    """Run episodes driven by ``keys`` until quit; returns one recording per episode played.

    ``env`` must be an ``auv_ray`` env (a ``gym.make`` result is fine). A window, if given, shows
    the env's ``render()`` frame (``render_mode="rgb_array"``) and the live panel, which says
    whether the episodes will be saved (``saving``).
    """
    probe = EnvProbe(env)
    recordings: list[EpisodeRecording] = []
    episode = 0
    quit_requested = False
    while not quit_requested and (max_episodes is None or episode < max_episodes):
        episode_seed = None if seed is None else seed + episode
        _, info = env.reset(seed=episode_seed)
        recorder = EpisodeRecorder(label=label, **probe.episode_header(episode_seed))
        recorder.record_reset(info)
        terminated = truncated = False
        episode_return = 0.0
        step = 0
        while not (terminated or truncated):
            key_state = keys.poll()
            if key_state.quit or key_state.next_episode:
                quit_requested = key_state.quit
                break
            action = keys_to_action(key_state.pressed)
            _, reward, terminated, truncated, info = env.step(action)
            recorder.record_step(action, reward, info, *probe.reward_inputs())
            episode_return += float(reward)
            step += 1
            if window is not None:
                window.show(
                    env.render(),
                    hud_lines(step, action, float(reward), episode_return, info, saving),
                )
        if step > 0:
            recordings.append(
                recorder.finish(terminated, truncated, meta={"episode_index": episode})
            )
            logger.info("episode %d: %d steps, return %.1f", episode, step, episode_return)
        episode += 1
    return recordings
