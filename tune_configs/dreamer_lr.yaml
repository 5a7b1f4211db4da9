# DreamerV2 world-model learning-rate grid on auv_ray/MovingObstacles-v0 (thesis: 1e-5).
# The other settings are those of seeds.yaml (thesis Table 3.7 at the full budget).
description: "DreamerV2 world-model learning-rate grid on auv_ray/MovingObstacles-v0 (thesis: 1e-5)"
env: auv_ray/MovingObstacles-v0
seeds: 3
checkpoint: {frequency: 10, num_to_keep: 2, at_end: true}
max_failures: 3

algorithms:
  dreamerv2:
    env_config:
      observation: {image: true, lidar: false, vector: false}
    env_runners: {num_env_runners: 0, num_envs_per_env_runner: 1}
    training:
      gamma: 0.995
      lambda_: 0.95
      horizon_H: 15
      kl_balance: 0.8
      kl_free_nats: 1.0
      kl_scale: 1.0
      reward_transform: tanh
    reporting: {min_sample_timesteps_per_iteration: 1000}
    search_space:
      world_model_lr: [1.0e-5, 1.0e-4, 3.0e-4]

budgets:
  quick:
    # one seed per grid point, two trials side by side (~20 minutes on 2 cores)
    seeds: 1
    stop: {time_total_s: 420, num_env_steps_sampled_lifetime: 200000}
    checkpoint: {frequency: 5}
    algorithms:
      dreamerv2:
        training:
          model_size: small
          model_overrides: {deter: 64, hidden: 64, stoch: 16, classes: 16, cnn_depth: 8,
                            mlp_units: 64, head_units: 64, actor_units: 64, critic_units: 64}
          batch_size_B: 16
          batch_length_L: 16
          prefill_steps: 1000
          training_ratio: 16
          actor_lr: 8.0e-5
          critic_lr: 8.0e-5
          replay_capacity: 100000   # 12328 B/row, 1.2 GB per trial (checked at setup)
        reporting: {min_sample_timesteps_per_iteration: 250}
  full:
    stop: {num_env_steps_sampled_lifetime: 1300000}
    checkpoint: {frequency: 50}
    algorithms:
      dreamerv2:
        learners: {num_gpus_per_learner: 1}
        training:
          model_size: thesis
          batch_size_B: 50
          batch_length_L: 50
          prefill_steps: 50000
          train_every: 10
          actor_lr: 1.0e-5
          critic_lr: 1.0e-5
          replay_capacity: 500000   # 12328 B/row, 6.2 GB per trial (checked at setup)
