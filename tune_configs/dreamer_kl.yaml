# DreamerV2 KL-scale grid (paper tuning advice: beta in 0.1, 0.3, 1, 3) on the thesis training
# task: the DreamerV2 of seeds.yaml at each of its budgets (quick: the CPU settings on the vector
# observation; full: thesis scale on the image; thesis: Table 3.7), with kl_scale searched.
#   python -m auv_ray.tune --sweep dreamer_kl --budget quick   # 4 trials, ~1 h on 2 cores
extends: seeds
description: "DreamerV2 KL-scale grid (paper tuning advice: beta in 0.1, 0.3, 1, 3) on auv_ray/MovingObstacles-v0"
seeds: 3
checkpoint: {num_to_keep: 2}
evaluation_episodes: 0

algorithms:
  ppo: null                  # DreamerV2 only
  dreamerv2:
    training: {kl_scale: null}
    search_space:
      kl_scale: [0.1, 0.3, 1.0, 3.0]

budgets:
  quick:
    seeds: 1                 # one seed per grid point, two trials side by side
