# The main job: DreamerV2 and PPO over five seeds on the thesis training task. The quick (CPU)
# budget gives both the flat vector observation; the full budget trains DreamerV2 on the image +
# dense thesis configuration at thesis scale with the settings that learn here, the thesis
# budget with the thesis's own Table 3.7 settings (the top level below).
# Run it with:  python -m auv_ray.tune --sweep seeds --budget quick
description: DreamerV2 and PPO x 5 seeds on auv_ray/MovingObstacles-v0 (thesis training task)
env: auv_ray/MovingObstacles-v0
seeds: 5
checkpoint:
  frequency: 10        # iterations between checkpoints (plus one at the end)
  num_to_keep: 3       # the best 3 by success rate are kept, and always the latest
  at_end: true
max_failures: 3        # a failed trial restarts from its latest checkpoint up to 3 times
evaluation_episodes: 0 # seeded episodes per trial's best checkpoint after training (0 = none)

algorithms:
  dreamerv2:
    env_config:
      observation: {image: true, lidar: false, vector: false}   # 64x64 RGB ego image + 7 dense
    env_runners: {num_env_runners: 0, num_envs_per_env_runner: 1}
    # Thesis Table 3.7: one lr 1e-5 for all three networks, B = L = 50,
    # H 15, prefill 50 000, gamma 0.995, lambda 0.95, free nats 1.0, KL scale 1.0, an update
    # every 10 env steps. Rewards squashed with tanh (thesis eq. 3.14).
    training:
      gamma: 0.995
      lambda_: 0.95
      horizon_H: 15
      kl_balance: 0.8
      kl_free_nats: 1.0
      kl_scale: 1.0
      reward_transform: tanh
    reporting: {min_sample_timesteps_per_iteration: 1000}
  ppo:
    env_config:
      observation: {image: false, lidar: false, vector: true}   # dense + pooled rangefinder
    env_runners: {num_env_runners: 0}
    # Meyer et al. (stable-baselines PPO2, gym-auv run.py): n_steps 1024 x 8 workers = 8192
    # steps per update, 32 minibatches (256 steps), 4 epochs, GAE lambda 0.98, gamma 0.999,
    # entropy 0.01, lr 2e-4, clip 0.2, value coefficient 0.5, gradient norm 0.5.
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
    model:
      fcnet_hiddens: [256, 128, 64]   # separate policy and value MLPs, as in Meyer's MlpPolicy
      fcnet_activation: tanh
      vf_share_layers: false

budgets:
  quick:
    # ~45 minutes on a 2-core laptop: two seeds per algorithm, trials of one algorithm run
    # side by side (one CPU each), DreamerV2 first (15 k env steps, 29 min), then PPO (8 min).
    seeds: 2
    stop: {time_total_s: 480, num_env_steps_sampled_lifetime: 500000}
    checkpoint: {frequency: 5}
    # Then each trial's best checkpoint on 50 held-out seeds (the task as defined, 2000-step
    # limit), which python -m auv_ray.compare reports. Measured on 2 cores: one 2000-step
    # episode costs ~5 s of CPU for this DreamerV2, ~2 s for PPO; two workers in parallel, so
    # at most ~5 min more (idle agents run the full 2000 steps), less when they reach the goal.
    evaluation_episodes: 50
    algorithms:
      dreamerv2:
        # The CPU settings that learn PathFollowing-v0 (tune_configs/path_following.yaml, found
        # by benchmarks/dreamer_ablation.py), with the flat vector observation PPO gets: the
        # image needs a GPU-sized budget. Each line that differs from the official DreamerV2
        # defaults says why.
        env_config:
          observation: {image: false, lidar: false, vector: true}  # dense + pooled rangefinder
        # DreamerV2 stops on env steps, not on the clock: 8 minutes are ~7 k env steps here, where
        # it is still at 24 % and 0 %; its MovingObstacles curves reach 90 % on both seeds at 15 k
        # (benchmarks/results/dreamer_vs_ppo_moving_obstacles). The time limit only guards slow
        # machines; PPO keeps 8 minutes (~290 k env steps). Measured with this file: 78 % and 86 %
        # over 50 held-out episodes, PPO 90 % and 88 % (benchmarks/results/seeds_quick).
        stop: {num_env_steps_sampled_lifetime: 15000, time_total_s: 3600}
        # 300-step training episodes: 11 starts per 3000 prefill steps instead of 3; without them
        # 95 % but a slow, low-return policy (+23). Evaluation keeps the task's 2000 steps.
        training_episode_limits: {max_episode_steps: 300}
        env_runners: {rollout_fragment_length: 10}
        training:
          model_size: small
          batch_size_B: 16
          batch_length_L: 32          # official 50; shorter windows halve an update's CPU cost
          gamma: 0.99                 # official 0.99; the thesis's 0.995 circled at full rudder (0 %)
          actor_entropy: 1.0e-2       # official 2e-3; 3e-3 idles on some seeds (1 of 3 on PF)
          return_normalization: true  # DreamerV3 eq. 7, off in V2: 2 of 3 seeds at 100 %, 1 without
          world_model_lr: 3.0e-4      # DMC learning rates (official dmc_proprio)
          actor_lr: 8.0e-5
          critic_lr: 8.0e-5
          prefill_steps: 3000         # official 10000; 5000 left 202 updates by 6 k steps (0 %)
          train_every: 5              # official 5; every 10 (the old setting) was at 0 % by 6 k
          replay_capacity: 200000     # 148 B/row, 30 MB per trial (checked at setup)
          # precision: bfloat16       # ~30 % less wall time where the CPU has AMX or AVX-512 BF16
          #                           # (docs/update_speed.md); emulated, slower, elsewhere
        reporting: {min_sample_timesteps_per_iteration: 1000}
      ppo:
        env_runners: {num_envs_per_env_runner: 4}
        training: {train_batch_size_per_learner: 4096, minibatch_size: 256}
  full:
    # Thesis scale with the settings that learn here: the thesis model (~18 M parameters,
    # thesis Table 6.1) on the image + dense observation for 1.3 M env steps (thesis Table 3.7),
    # a GPU per trial; Meyer's PPO with 8 runners. Each DreamerV2 line says where it comes from.
    # Scaled down (small model, B 16 x L 32, bfloat16) the same settings run on a CPU as the
    # image arm of benchmarks/dreamer_ablation.py (docs: DreamerV2 against PPO).
    stop: {num_env_steps_sampled_lifetime: 1300000}
    checkpoint: {frequency: 50}
    evaluation_episodes: 500   # as in the thesis
    algorithms:
      dreamerv2:
        learners: {num_gpus_per_learner: 1}   # one GPU per trial; drop this line for CPU nodes
        # 300-step training episodes (the CPU runs: 11 starts per 3000 prefill steps instead of
        # 3); evaluation keeps the task's 2000 steps
        training_episode_limits: {max_episode_steps: 300}
        env_runners: {rollout_fragment_length: 10}
        training:
          model_size: thesis          # ~18 M parameters (thesis Table 6.1)
          batch_size_B: 16            # official DreamerV2
          batch_length_L: 50          # official DreamerV2 (the CPU runs use 32 to halve the cost)
          gamma: 0.99                 # official; the thesis's 0.995 circled at full rudder (0 %)
          actor_entropy: 1.0e-2       # official 2e-3; 3e-3 idles on some seeds (1 of 3 on PF)
          return_normalization: true  # DreamerV3 eq. 7, off in V2: 2 of 3 seeds at 100 %, 1 without
          world_model_lr: 3.0e-4      # official dmc_vision/dmc_proprio (thesis: 1e-5 for all)
          actor_lr: 8.0e-5
          critic_lr: 8.0e-5
          kl_scale: 0.1               # official Atari (DMC 1.0): an obstacle is worth a few nats
          #                           # of reconstruction, about what encoding it costs at 1.0;
          #                           # at 1.0 the CPU image model drew no obstacle by 12 k steps
          prefill_steps: 3000         # the CPU runs (official 10000)
          train_every: 5              # official
          replay_capacity: 500000     # 12328 B/row, 6.2 GB per trial (checked at setup)
      ppo:
        env_runners: {num_env_runners: 8, num_envs_per_env_runner: 1}
        training: {train_batch_size_per_learner: 8192, minibatch_size: 256}
  thesis:
    # Thesis Table 3.7 as written, for reproducing the thesis: the thesis model, one learning
    # rate 1e-5 for all three networks, B = L = 50, prefill 50 000, an update every 10 env
    # steps, gamma 0.995 (the top level), 1.3 M env steps. On the CPU these settings circled or
    # idled (docs: DreamerV2 ablation); the thesis reports 76.8 % success after 1.3 M env steps.
    stop: {num_env_steps_sampled_lifetime: 1300000}
    checkpoint: {frequency: 50}
    evaluation_episodes: 500   # as in the thesis
    algorithms:
      dreamerv2:
        learners: {num_gpus_per_learner: 1}   # one GPU per trial; drop this line for CPU nodes
        training:
          model_size: thesis        # ~18 M parameters (thesis Table 6.1)
          batch_size_B: 50
          batch_length_L: 50
          prefill_steps: 50000
          train_every: 10
          world_model_lr: 1.0e-5
          actor_lr: 1.0e-5
          critic_lr: 1.0e-5
          replay_capacity: 500000   # 12328 B/row, 6.2 GB per trial (checked at setup)
      ppo:
        env_runners: {num_env_runners: 8, num_envs_per_env_runner: 1}
        training: {train_batch_size_per_learner: 8192, minibatch_size: 256}
