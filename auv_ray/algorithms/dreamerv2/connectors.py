"""Env-to-module connector that marks the first step of every episode with ``is_first``."""

from __future__ import annotations

from typing import Any

from ray.rllib.connectors.connector_v2 import ConnectorV2


class AddIsFirstToBatch(ConnectorV2):
    """Adds ``is_first`` (1.0 on an episode's reset observation, else 0.0) per episode.

    The DreamerV2 module resets h, z and the previous action of the rows with
    ``is_first == 1`` before its step, which is how a new episode starts from the zero state
    in each vectorised env of each EnvRunner.
    """

    def __call__(
        self,
        *,
        rl_module,
        batch: dict[str, Any],
        episodes,
        explore=None,
        shared_data=None,
        **kwargs,
    ) -> Any:
        if "is_first" in batch:
            return batch
        for episode in self.single_agent_episode_iterator(episodes):
            self.add_batch_item(
                batch,
                "is_first",
                item_to_add=1.0 if episode.t_started == 0 and len(episode) == 0 else 0.0,
                single_agent_episode=episode,
            )
        return batch
