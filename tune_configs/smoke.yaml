# A tiny end-to-end run for CI: both algorithms, two seeds, a few iterations, nano DreamerV2,
# short episodes (200 steps) so that episodes finish and success/collision rates exist.
description: CI smoke test of the whole platform (both algorithms, 2 seeds, a few iterations)
env: auv_ray/MovingObstacles-v0
seeds: 2
checkpoint: {frequency: 1, num_to_keep: 2, at_end: true}
max_failures: 2
max_concurrent_trials: 2
evaluation_episodes: 2   # exercises the final evaluation of every trial's best checkpoint

algorithms:
  dreamerv2:
    env_config:
      max_episode_steps: 200
      observation: {image: true, lidar: false, vector: false}
    env_runners: {num_env_runners: 0, num_envs_per_env_runner: 1, rollout_fragment_length: 10}
    training:
      model_size: nano
      batch_size_B: 4
      batch_length_L: 8
      horizon_H: 5
      prefill_steps: 64
      training_ratio: 8
      replay_capacity: 5000
    reporting: {min_sample_timesteps_per_iteration: 50}
  ppo:
    env_config:
      max_episode_steps: 200
      observation: {image: false, lidar: false, vector: true}
    env_runners: {num_env_runners: 0, num_envs_per_env_runner: 1}
    training:
      lr: 3.0e-4
      train_batch_size_per_learner: 400
      minibatch_size: 100
      num_epochs: 1
    model: {fcnet_hiddens: [32, 32]}

budgets:
  quick:
    stop: {training_iteration: 3}
  full:
    stop: {training_iteration: 6}
