# DreamerV2 on the flat vector observation with the settings that learn the vessel tasks on a
# CPU budget, found by benchmarks/dreamer_ablation.py (docs: DreamerV2 ablation). Every line that
# differs from the official DreamerV2 defaults says why. A sweep uses it as an algorithm section:
#   algorithms: {dreamerv2: {extends: blocks/dreamerv2_cpu, training: {...overrides}}}
env_config:
  observation: {image: false, lidar: false, vector: true}   # dense + pooled rangefinder
# Training episodes end after 300 steps (evaluation keeps the task's 2000): 11 starts per 3000
# prefill steps instead of 3, 36 % instead of 22 % of the states facing the path. Without them
# the ablation's seed 0 reached 95 % but with a slow, low-return policy (+23 against +211).
training_episode_limits: {max_episode_steps: 300}
env_runners: {num_env_runners: 0, num_envs_per_env_runner: 1, rollout_fragment_length: 10}
training:
  model_size: small
  batch_size_B: 16
  batch_length_L: 32          # official 50; shorter windows halve the CPU cost of an update
  horizon_H: 15
  gamma: 0.99                 # official 0.99; the thesis's 0.995 circled at full rudder (0 %)
  reward_transform: tanh      # official clip_rewards: tanh (thesis eq. 3.14)
  # official 2e-3 (DMC 1e-4). With 3e-3, 1 of 3 seeds idled at zero thrust on PathFollowing-v0;
  # with 1e-2 that seed left the idling between 9 k and 11 k env steps and all 3 reached 100 %.
  actor_entropy: 1.0e-2
  return_normalization: true  # DreamerV3 eq. 7, off in V2: returns on one scale for the entropy
  world_model_lr: 3.0e-4      # DMC learning rates (official dmc_proprio)
  actor_lr: 8.0e-5
  critic_lr: 8.0e-5
  prefill_steps: 3000         # official 10000; 5000 left 202 updates by 6 k steps (0 %)
  train_every: 5              # official 5; every 10 (the old setting) was at 0 % by 6 k
  replay_capacity: 200000     # 148 B/row, 30 MB per trial (checked at setup)
  # precision: bfloat16       # ~30 % less wall time where the CPU has AMX or AVX-512 BF16
  #                           # (docs/update_speed.md); emulated, slower, elsewhere
reporting: {min_sample_timesteps_per_iteration: 1000}
