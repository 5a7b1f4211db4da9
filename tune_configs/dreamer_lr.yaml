# DreamerV2 world-model learning-rate grid on the thesis training task (thesis: 1e-5): the
# DreamerV2 of seeds.yaml at each of its budgets, with world_model_lr searched.
#   python -m auv_ray.tune --sweep dreamer_lr --budget quick   # 3 trials, ~1 h on 2 cores
extends: seeds
description: "DreamerV2 world-model learning-rate grid on auv_ray/MovingObstacles-v0 (thesis: 1e-5)"
seeds: 3
checkpoint: {num_to_keep: 2}
evaluation_episodes: 0

algorithms:
  ppo: null                  # DreamerV2 only
  dreamerv2:
    training: {world_model_lr: null}
    search_space:
      world_model_lr: [1.0e-5, 1.0e-4, 3.0e-4]

budgets:
  quick:
    seeds: 1                 # one seed per grid point, two trials side by side
