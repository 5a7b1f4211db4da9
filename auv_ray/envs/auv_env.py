"""``AUVEnv``: the Otter USV path-following and collision-avoidance Gymnasium environment.

The class orchestrates the pure layers: ``scenarios`` (path and obstacles), ``dynamics`` (the
vessel), ``rangefinder`` / ``image`` / ``lidar`` (senses), ``navigation`` (path geometry and dense
features), ``reward`` (per-term reward) and ``rendering``.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any, SupportsFloat

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from auv_ray.envs import dynamics
from auv_ray.envs.config import resolve_config
from auv_ray.envs.config import reward_params as resolve_reward_params
from auv_ray.envs.image import EgoImageRenderer
from auv_ray.envs.lidar import lidar_features, sector_features
from auv_ray.envs.navigation import N_DENSE, Navigation, dense_features, navigate
from auv_ray.envs.obstacles import body_to_world
from auv_ray.envs.rangefinder import (
    COLLISION_DISTANCE_M,
    Rangefinder,
    RangefinderReading,
    hull_overlap,
)
from auv_ray.envs.reward import los_colav_reward
from auv_ray.envs.scenarios import SCENARIOS, Scenario, generate_scenario
from auv_ray.envs.scene import Scene

if TYPE_CHECKING:
    from auv_ray.envs.rendering import SceneRenderer

IMAGE_SIZE_PX = 64  # side of the ego image [px]
IMAGE_VIEW_M = 320.0  # side of the square the ego image shows [m]
IMAGE_TRAIL_S = 100  # seconds of own trail drawn in the ego image


class AUVEnv(gym.Env[Any, np.ndarray]):
    """Path following with collision avoidance for the Otter USV (Brudeli 2023, after gym-auv).

    ## Description

    The agent steers a 2 m Otter USV (3-DoF model of thesis eqs. 2.1-2.5) along a curved path
    while avoiding static circular obstacles and vessels that cross on straight tracks. Each step
    lasts 1 s. ``auv_ray/MovingObstacles-v0`` is the thesis training task: a random PCHIP path
    through the origin (5 or 7 waypoints, start and end 400 m away), 17 moving vessels and 11
    circles placed along it; the other ids are listed in ``auv_ray.envs.ENV_IDS``.

    ## Action Space

    ``Box(-1, 1, (2,), float32)``: a0 -> surge force X = (a0 + 1)/2 * 100 N, a1 -> yaw moment
    N = a1 * 5 N m (positive turns to starboard, clockwise seen from above). The two propeller
    forces follow by pseudo-inverse allocation, each clipped to [0, 100] N. Finite values outside
    [-1, 1] are clipped; a NaN or infinite action raises ``ValueError``.

    ## Observation Space

    Fixed at construction by ``config["observation"]``:

    - default: ``Dict(dense=Box(-1, 1, (7,), float32), image=Box(0, 255, (64, 64, 3), uint8))``;
      ``"lidar": True`` adds ``lidar=Box(-1, 1, (3, n_rays), float32)`` (closeness 1 - d/range,
      radial and lateral obstacle speed / 3 m/s per ray); ``"image": False`` drops the image.
    - ``"vector": True``: one ``Box(-1, 1, (7 + 3 * n_sectors,), float32)``, the dense features
      followed by the sector-pooled rangefinder (Meyer et al.), for PPO.

    Dense features (thesis Table 3.1, scales in ``auv_ray.envs.navigation``): surge / 2 m/s,
    sway / 0.5 m/s, yaw rate / 0.2 rad/s, cross-track error / 150 m, heading error to the
    look-ahead point / pi, look-ahead heading error / pi, progress s/L. The image is 64 x 64 RGB,
    320 m across, centred on the vessel with the bow up.

    ## Rewards

    The raw LOS path + collision-avoidance reward of thesis eqs. 3.8-3.13
    (``auv_ray.envs.reward``), parameters from the preset in ``config["reward"]["preset"]``
    (``gym-auv-fe7dbb9`` by default, or ``thesis``) with per-parameter overrides. The reward is
    not squashed; ``info["reward_terms"]`` holds the terms, which sum to the reward.

    ## Starting State

    The vessel starts at rest: in the random scenarios within 25 m of the path start with a
    uniformly random heading (as in gym-auv), in the test scenarios at the path start heading
    along the path.

    ## Episode End

    ``terminated`` on collision (own hull overlaps an obstacle, or any ray closer than 1.255 m)
    or on reaching the goal (within ``goal_distance_m`` = 5 m of the path end, or progress
    >= ``goal_progress`` = 0.99). ``truncated`` after ``max_episode_steps`` = 2000 steps or when
    the raw return falls below ``min_cumulative_reward`` = -2000. The env truncates by itself;
    it is registered without a ``TimeLimit`` wrapper.

    ``info`` (reset and step): ``collision``, ``reached_goal``, ``progress``,
    ``cross_track_error`` [m], ``goal_distance`` [m], ``state`` = [x, y, psi, u, v, r] in SI
    units; step only: ``reward_terms``.

    ## Arguments

    ``AUVEnv(scenario="moving_obstacles", config=None, render_mode=None)``; ``scenario`` is a key
    of ``auv_ray.envs.scenarios.SCENARIOS``, ``config`` a JSON-serialisable dict deep-merged over
    ``auv_ray.envs.config.default_config()`` and validated (errors name the dotted key), and
    ``render_mode`` ``"rgb_array"`` (a full-scene frame) or ``"human"`` (a pygame window).
    ``gym.make("auv_ray/MovingObstacles-v0", config={...})`` passes them through.

    ## Bugs fixed relative to gym-auv (krisbrud/gym-auv fe7dbb9)

    1. Kinematics eta_dot = R(+psi) nu: the vessel moves where it points (gym-auv's R(-psi)
       mirrored the motion, so heading-based features, ray angles and the glyph disagreed with it).
    2. Heading wrapped to [-pi, pi) (gym-auv let it grow without bound).
    3. Every random draw (obstacle offsets, radii, widths, speeds, HeadOn's angle) comes from the
       env's seeded generator: same seed, same episode.
    4. Obstacles are regenerated on each reset; gym-auv's test scenarios accumulated copies.
    5. Dense features are scaled so that normal operation does not saturate [-1, 1] (gym-auv
       clipped raw values: surge at 1 m/s, heading errors at 1 rad), and emitted as float32.
    6. Test scenarios start heading along the path (with the mirrored kinematics most of them
       started moving away from it).
    7. Vessel hulls rotate about the vessel position (gym-auv rotated about the centroid, which
       offset the hull by 5w/18 along world x).
    8. The rangefinder reading and the obstacle radial speed reach the reward every step (gym-auv
       kept a stale reading and zeroed the speed term).
    9. Moving vessels advance analytically from their start (no 10,000-point tracks): ``reset``
       takes milliseconds instead of 1.3 s.

    ## Version History

    - v0: first release, the thesis task with the fixes above.
    """

    metadata = {"render_modes": ["human", "rgb_array"], "render_fps": 30}

    def __init__(
        self,
        scenario: str = "moving_obstacles",
        config: dict[str, Any] | None = None,
        render_mode: str | None = None,
    ):
        if scenario not in SCENARIOS:
            raise ValueError(f"unknown scenario {scenario!r}; choose one of {sorted(SCENARIOS)}")
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(
                f"render_mode must be None or one of {self.metadata['render_modes']}, "
                f"got {render_mode!r}"
            )
        self.scenario_name = scenario
        self.config = resolve_config(config)
        self.render_mode = render_mode
        self.metadata = {**type(self).metadata, "render_fps": self.config["render"]["fps"]}
        self._reward_params = resolve_reward_params(self.config)
        finder = self.config["rangefinder"]
        self._rangefinder = Rangefinder(finder["n_rays"], finder["range_m"])
        observation = self.config["observation"]
        self._vector_mode = observation["vector"]
        self._use_image = observation["image"] and not self._vector_mode
        self._use_lidar = observation["lidar"] and not self._vector_mode
        self._n_sectors = observation["n_sectors"]

        self.action_space = spaces.Box(-1.0, 1.0, shape=(2,), dtype=np.float32)
        self.observation_space = self._build_observation_space()

        self._image_renderer: EgoImageRenderer | None = None
        self._scene_renderer: SceneRenderer | None = None
        self._scenario: Scenario | None = None
        self._path_corners_m = np.zeros(0)  # arclengths of the path's corners [m]
        self._state = np.zeros(6)
        self._time_s = 0.0
        self._step_count = 0
        self._cumulative_reward = 0.0
        self._last_reward = 0.0
        self._trail_m = np.zeros((0, 2))
        self._scene: Scene | None = None
        self._reading: RangefinderReading | None = None
        self._navigation: Navigation | None = None

    def _build_observation_space(self) -> spaces.Space[Any]:
        if self._vector_mode:
            size = N_DENSE + 3 * self._n_sectors
            return spaces.Box(-1.0, 1.0, shape=(size,), dtype=np.float32)
        parts: dict[str, spaces.Space[Any]] = {
            "dense": spaces.Box(-1.0, 1.0, shape=(N_DENSE,), dtype=np.float32)
        }
        if self._use_image:
            parts["image"] = spaces.Box(
                0, 255, shape=(IMAGE_SIZE_PX, IMAGE_SIZE_PX, 3), dtype=np.uint8
            )
        if self._use_lidar:
            parts["lidar"] = spaces.Box(
                -1.0, 1.0, shape=(3, self._rangefinder.n_rays), dtype=np.float32
            )
        return spaces.Dict(parts)

    # ------------------------------------------------------------------ Gymnasium API

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[Any, dict[str, Any]]:
        """Start a new episode: a fresh scenario drawn from ``self.np_random``."""
        super().reset(seed=seed)
        if options:
            raise ValueError(f"AUVEnv.reset takes no options, got keys {sorted(options)}")
        self._scenario = generate_scenario(
            self.scenario_name, self.np_random, self.config["scenario"]
        )
        self._state = self._scenario.initial_state.astype(np.float64, copy=True)
        self._path_corners_m = self._scenario.path.corner_arclengths()
        self._time_s = 0.0
        self._step_count = 0
        self._cumulative_reward = 0.0
        self._last_reward = 0.0
        self._trail_m = np.zeros((self.config["max_episode_steps"], 2))
        collision = self._sense()
        _, _, navigation = self._sensed()
        reached_goal = self._reached_goal(navigation)
        if self.render_mode == "human":
            self.render()
        return self._observation(), self._info(navigation, collision, reached_goal)

    def step(self, action: Any) -> tuple[Any, SupportsFloat, bool, bool, dict[str, Any]]:
        """Advance 1 s: move obstacles, step the vessel, sense, reward, check the episode end."""
        if self._scenario is None:
            raise RuntimeError("AUVEnv.step() called before reset()")
        if self._step_count >= self.config["max_episode_steps"]:
            raise RuntimeError(
                f"AUVEnv.step() called after the episode was truncated at max_episode_steps "
                f"= {self.config['max_episode_steps']}; call reset()"
            )
        next_state = dynamics.step_with_action(self._state, action)  # raises on a NaN action
        self._trail_m[self._step_count] = self._state[:2]
        self._time_s += dynamics.STEP_S  # obstacles move first: they are placed at the new time
        self._state = next_state
        self._step_count += 1

        collision = self._sense()
        scene, reading, navigation = self._sensed()
        reached_goal = self._reached_goal(navigation)
        terms = los_colav_reward(
            self._reward_params,
            scene.velocity_ned_mps,
            navigation.lookahead_unit_ned,
            self._rangefinder.ray_angles_body_rad,
            reading,
            collision,
            reached_goal,
        )
        reward = float(sum(terms.values()))
        self._last_reward = reward
        self._cumulative_reward += reward
        terminated = collision or reached_goal
        truncated = (
            self._step_count >= self.config["max_episode_steps"]
            or self._cumulative_reward < self.config["min_cumulative_reward"]
        )
        info = self._info(navigation, collision, reached_goal)
        info["reward_terms"] = terms
        if self.render_mode == "human":
            self.render()
        return self._observation(), reward, terminated, truncated, info

    # gymnasium declares render() -> RenderFrame with an unbound type variable
    def render(self) -> np.ndarray | None:  # type: ignore[override]
        """A full-scene frame (``rgb_array``) or a window update (``human``)."""
        if self.render_mode is None:
            gym.logger.warn(
                "AUVEnv.render() called without a render_mode; pass render_mode='rgb_array' "
                "or 'human' to the constructor or to gym.make."
            )
            return None
        if self._scene is None:
            raise RuntimeError("AUVEnv.render() called before reset()")
        scene, reading, navigation = self._sensed()
        if self._scene_renderer is None:
            from auv_ray.envs.rendering import SceneRenderer

            render = self.config["render"]
            self._scene_renderer = SceneRenderer(
                self.render_mode, render["width_px"], render["height_px"]
            )
        overlay = {
            "step": float(self._step_count),
            "reward": self._last_reward,
            "return": self._cumulative_reward,
            "progress": navigation.progress,
            "cross-track error [m]": navigation.cross_track_error_m,
        }
        return self._scene_renderer.render(scene, overlay, reading)

    def close(self) -> None:
        if self._scene_renderer is not None:
            self._scene_renderer.close()
            self._scene_renderer = None

    # ------------------------------------------------------------------ read-only views

    @property
    def scenario(self) -> Scenario | None:
        """The current episode's path, initial state and obstacles (None before reset)."""
        return self._scenario

    @property
    def scene(self) -> Scene | None:
        """The snapshot the senses saw at the last reset or step (None before reset)."""
        return self._scene

    @property
    def navigation(self) -> Navigation | None:
        """Path-following quantities of the last reset or step (None before reset)."""
        return self._navigation

    @property
    def rangefinder(self) -> Rangefinder:
        return self._rangefinder

    @property
    def rangefinder_reading(self) -> RangefinderReading | None:
        """The rangefinder sweep of the last reset or step (None before reset)."""
        return self._reading

    @property
    def reward_params(self) -> dict[str, float]:
        """The reward parameters in use (the preset with the config's overrides), a copy."""
        return dict(self._reward_params)

    # ------------------------------------------------------------------ pickling

    def __getstate__(self) -> dict[str, Any]:
        state = self.__dict__.copy()
        state["_image_renderer"] = None  # pygame surfaces do not pickle; rebuilt on demand
        state["_scene_renderer"] = None
        return state

    def __setstate__(self, state: dict[str, Any]) -> None:
        """Take a pickled state, also one from an older auv_ray: config keys added since get
        their defaults (which reproduce the older behaviour) and the path corners are found
        again, so a checkpoint written before them resumes."""
        state = dict(state)
        state["config"] = resolve_config(state["config"])
        self.__dict__.update(state)
        if "_path_corners_m" not in state:
            scenario = state.get("_scenario")
            self._path_corners_m = (
                np.zeros(0) if scenario is None else scenario.path.corner_arclengths()
            )

    # ------------------------------------------------------------------ internals

    def _sense(self) -> bool:
        """Build the scene, cast the rays and navigate; returns whether the vessel collides."""
        self._scene = scene = self._build_scene()
        self._reading = reading = self._rangefinder.measure(scene)
        self._navigation = navigate(
            self._started().path,
            scene.position_m,
            scene.heading_rad,
            self.config["lookahead_m"],
            self.config["lookahead_mode"],
        )
        return bool(reading.distances_m.min() < COLLISION_DISTANCE_M or hull_overlap(scene))

    def _started(self) -> Scenario:
        """The current episode's scenario."""
        if self._scenario is None:
            raise RuntimeError("AUVEnv used before reset()")
        return self._scenario

    def _sensed(self) -> tuple[Scene, RangefinderReading, Navigation]:
        """The scene, rangefinder sweep and navigation of the last reset or step."""
        if self._scene is None or self._reading is None or self._navigation is None:
            raise RuntimeError("AUVEnv used before reset()")
        return self._scene, self._reading, self._navigation

    def _build_scene(self) -> Scene:
        scenario = self._started()
        position = self._state[:2].copy()
        heading = float(self._state[2])
        return Scene(
            position_m=position,
            heading_rad=heading,
            velocity_ned_mps=dynamics.velocity_ned(self._state),
            path_points_m=scenario.path.points_m,
            trail_m=self._trail_m[: self._step_count],
            circle_centers_m=scenario.circles.centers_m,
            circle_radii_m=scenario.circles.radii_m,
            vessel_hulls_m=scenario.vessels.hulls_at(self._time_s),
            vessel_velocities_mps=scenario.vessels.velocities_mps,
            own_hull_m=body_to_world(dynamics.HULL_BODY_M, position, heading),
        )

    def _reached_goal(self, navigation: Navigation) -> bool:
        return bool(
            navigation.goal_distance_m <= self.config["goal_distance_m"]
            or navigation.progress >= self.config["goal_progress"]
        )

    def _observation(self) -> Any:
        scene, reading, navigation = self._sensed()
        dense = dense_features(navigation, self._state)
        if self._vector_mode:
            sectors = sector_features(reading, self._rangefinder.range_m, self._n_sectors)
            vector = np.concatenate([dense, sectors]).astype(np.float32, copy=False)
            return np.clip(vector, -1.0, 1.0, out=vector)
        observation: dict[str, np.ndarray] = {"dense": dense}
        if self._use_image:
            if self._image_renderer is None:
                self._image_renderer = EgoImageRenderer(IMAGE_SIZE_PX, IMAGE_VIEW_M, IMAGE_TRAIL_S)
            observation["image"] = self._image_renderer.render(scene)
        if self._use_lidar:
            lidar = lidar_features(reading, self._rangefinder.range_m)
            observation["lidar"] = np.clip(lidar, -1.0, 1.0, out=lidar)
        return observation

    def _corner_distance_m(self, s_bar_m: float) -> float:
        """Arclength from the nearest path point to the nearest path corner [m] (inf: none)."""
        corners = self._path_corners_m
        return float(np.abs(corners - s_bar_m).min()) if corners.size else math.inf

    def _info(self, navigation: Navigation, collision: bool, reached_goal: bool) -> dict[str, Any]:
        return {
            "collision": collision,
            "reached_goal": reached_goal,
            "progress": navigation.progress,
            "cross_track_error": navigation.cross_track_error_m,
            "corner_distance": self._corner_distance_m(navigation.s_bar_m),
            "goal_distance": navigation.goal_distance_m,
            "state": self._state.copy(),
        }
