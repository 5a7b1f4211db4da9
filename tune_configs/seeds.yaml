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
    extends: blocks/ppo_meyer   # Meyer et al.'s PPO, 8 env runners (the full and thesis budgets)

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
        # The CPU settings that learn (blocks/dreamerv2_cpu.yaml, found by
        # benchmarks/dreamer_ablation.py) with the flat vector observation PPO gets: the image
        # needs a GPU-sized budget.
        extends: blocks/dreamerv2_cpu
        # DreamerV2 stops on env steps, not on the clock: 8 minutes are ~7 k env steps here, where
        # it is still at 24 % and 0 %; its MovingObstacles curves reach 90 % on both seeds at 15 k
        # (benchmarks/results/dreamer_vs_ppo_moving_obstacles). The time limit only guards slow
        # machines; PPO keeps 8 minutes (~290 k env steps). Measured with this file: 78 % and 86 %
        # over 50 held-out episodes, PPO 90 % and 88 % (benchmarks/results/seeds_quick).
        stop: {num_env_steps_sampled_lifetime: 15000, time_total_s: 3600}
      ppo:
        extends: blocks/ppo_cpu     # 4 envs in the trial's process, 4096 steps per update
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
        # The CPU settings that learn (blocks/dreamerv2_cpu.yaml) at thesis scale, on the image.
        extends: blocks/dreamerv2_cpu
        env_config:
          observation: {image: true, lidar: false, vector: false}   # 64x64 RGB ego image + 7 dense
        learners: {num_gpus_per_learner: 1}   # one GPU per trial; drop this line for CPU nodes
        training:
          model_size: thesis          # ~18 M parameters (thesis Table 6.1)
          batch_length_L: 50          # official DreamerV2 (the CPU runs use 32 to halve the cost)
          kl_scale: 0.1               # official Atari (DMC 1.0): an obstacle is worth a few nats
          #                           # of reconstruction, about what encoding it costs at 1.0;
          #                           # at 1.0 the CPU image model drew no obstacle by 12 k steps
          replay_capacity: 500000     # 12328 B/row, 6.2 GB per trial (checked at setup)
      # PPO: Meyer's 8 env runners (the top level)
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
      # PPO: Meyer's 8 env runners (the top level)
