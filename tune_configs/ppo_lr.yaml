# PPO learning-rate grid on the thesis training task: the PPO of seeds.yaml (Meyer et al.'s
# settings) with lr searched.
#   python -m auv_ray.tune --sweep ppo_lr --budget quick   # 3 trials, two at a time, ~20 min
extends: seeds
description: PPO learning rate grid on auv_ray/MovingObstacles-v0
seeds: 3
checkpoint: {num_to_keep: 2}
evaluation_episodes: 0

algorithms:
  dreamerv2: null            # PPO only
  ppo:
    training: {lr: null}
    search_space:
      lr: [5.0e-5, 2.0e-4, 8.0e-4]

budgets:
  quick:
    seeds: 1
    stop: {time_total_s: 360, num_env_steps_sampled_lifetime: 300000}
  full:
    stop: {num_env_steps_sampled_lifetime: 3000000}
    checkpoint: {frequency: 25}
  thesis: null               # Meyer's PPO is the full budget's
