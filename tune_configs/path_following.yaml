# DreamerV2 and PPO on auv_ray/PathFollowing-v0 (no obstacles), the same flat vector observation
# for both (7 dense features + the rangefinder pooled into 9 sectors, constant here: there is
# nothing to see). The DreamerV2 settings are the ones benchmarks/dreamer_ablation.py found to
# learn this task on a CPU budget; every line that differs from the official DreamerV2 defaults
# says why. Evaluation always runs the task as defined (2000 steps, -2000 return threshold).
#   python -m auv_ray.tune --sweep path_following --budget quick
description: DreamerV2 and PPO on auv_ray/PathFollowing-v0 (vector observation for both)
env: auv_ray/PathFollowing-v0
seeds: 3
checkpoint: {frequency: 5, num_to_keep: 3, at_end: true}
max_failures: 3
evaluation_episodes: 50   # held-out seeds, best checkpoint of each trial, after training

algorithms:
  dreamerv2:
    env_config:
      observation: {image: false, lidar: false, vector: true}
    # Training episodes end after 300 steps (evaluation keeps 2000): 11 starts per 3000 prefill
    # steps instead of 3, 36 % instead of 22 % of the states facing the path. Without them the
    # ablation's seed 0 reached 95 % but with a slow, low-return policy (+23 against +211).
    training_episode_limits: {max_episode_steps: 300}
    env_runners: {num_env_runners: 0, num_envs_per_env_runner: 1, rollout_fragment_length: 10}
    training:
      model_size: small
      batch_size_B: 16
      batch_length_L: 32      # official 50; shorter windows halve the CPU cost of an update
      horizon_H: 15
      gamma: 0.99             # official 0.99; the thesis's 0.995 circled at full rudder (0 %)
      reward_transform: tanh  # official clip_rewards: tanh (thesis eq. 3.14)
      # official 2e-3 (DMC 1e-4). With 3e-3, 1 of 3 seeds idled at zero thrust; with 1e-2 that
      # seed left the idling between 9 k and 11 k env steps and all 3 reached 100 % by 11 k.
      actor_entropy: 1.0e-2
      return_normalization: true  # DreamerV3 eq. 7, off in V2: returns on one scale for the entropy
      world_model_lr: 3.0e-4  # DMC learning rates (official dmc_proprio)
      actor_lr: 8.0e-5
      critic_lr: 8.0e-5
      prefill_steps: 3000     # official 10000; 5000 left 202 updates by 6 k steps (0 %)
      train_every: 5          # official 5; every 10 (the old setting) was at 0 % by 6 k
      replay_capacity: 200000  # 148 B/row, 30 MB per trial (checked at setup)
    reporting: {min_sample_timesteps_per_iteration: 1000}
  ppo:
    env_config:
      observation: {image: false, lidar: false, vector: true}
    env_runners: {num_env_runners: 0, num_envs_per_env_runner: 4}
    # Meyer et al.'s PPO hyperparameters, as in seeds.yaml.
    training:
      lr: 2.0e-4
      gamma: 0.999
      lambda_: 0.98
      entropy_coeff: 0.01
      clip_param: 0.2
      vf_loss_coeff: 0.5
      grad_clip: 0.5
      use_kl_loss: false
      vf_clip_param: 1000.0
      num_epochs: 4
      train_batch_size_per_learner: 4096
      minibatch_size: 256
    model:
      fcnet_hiddens: [256, 128, 64]
      fcnet_activation: tanh
      vf_share_layers: false

budgets:
  quick:
    # One trial per algorithm, one after the other, about 15 minutes in all on 2 cores: 7 min
    # of DreamerV2 (~5 k env steps), 4 min of PPO (~80 k env steps), then 50 evaluation
    # episodes each.
    seeds: 1
    stop: {time_total_s: 420, num_env_steps_sampled_lifetime: 500000}
    checkpoint: {frequency: 2}
    algorithms:
      dreamerv2:
        # ~5 k env steps: entropy 3e-3 learns seed 0 by then (100 % at 5-6 k), 1e-2 only by 7 k.
        # 3e-3 idles on some seeds (1 of 3), which the full budget's 1e-2 does not.
        training: {actor_entropy: 3.0e-3}
      ppo:
        stop: {time_total_s: 240}
  full:
    # Three seeds to 50 k env steps each (DreamerV2: ~9,400 updates; hours on a CPU core).
    stop: {num_env_steps_sampled_lifetime: 50000}
    checkpoint: {frequency: 5}
