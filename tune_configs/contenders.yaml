# DreamerV2, PPO and RLlib's DreamerV3 (thesis §7.2.2) on the thesis training task: the seeds
# sweep with DreamerV3 added, on the flat vector observation (RLlib's DreamerV3 takes no image +
# dense Dict). DreamerV3 keeps RLlib's hyperparameters ("the same hyperparameters" is its claim)
# except where a CPU cannot pay for them, each line saying why.
#   python -m auv_ray.tune --sweep contenders --budget quick --algo dreamerv3
extends: seeds
description: DreamerV2, PPO and RLlib's DreamerV3 on auv_ray/MovingObstacles-v0 (thesis §7.2.2)

algorithms:
  dreamerv3:
    env_config:
      observation: {image: false, lidar: false, vector: true}   # dense + pooled rangefinder
    env_runners: {num_env_runners: 0, num_envs_per_env_runner: 1}
    # the training episodes DreamerV2 learns with (evaluation keeps the task's 2000 steps)
    training_episode_limits: {max_episode_steps: 300}
    training:
      model_size: XS          # RLlib's default: 2.4 M world-model parameters
      batch_size_B: 16        # RLlib's default
      batch_length_T: 64      # RLlib's default
    reporting: {min_sample_timesteps_per_iteration: 1000}

budgets:
  quick:
    algorithms:
      dreamerv3:
        # RLlib's training_ratio 1024 replays 1024 steps per env step, one B 16 x T 64 update
        # per env step: 15 k updates for 15 k env steps, ~15 h at the ~3.7 s an XS update took
        # on one core, two trials side by side (docs: DreamerV2 against PPO). 32: ~470 updates,
        # about 30 min plus evaluation (384 updates and 50 episodes took 49 min), where DreamerV2's
        # train_every 5 at B 16 x L 32 replays ~100 steps per env step.
        training: {training_ratio: 32}
        # RLlib 2.60's DreamerV3 does at least one update after each sampled fragment (its
        # measured ratio stays 0), so the ratio holds only with 1024 / 32 = 32-step fragments;
        # with RLlib's 1-step fragments it trains at 1024 (refused at setup).
        env_runners: {rollout_fragment_length: 32}
        stop: {num_env_steps_sampled_lifetime: 15000, time_total_s: 7200}
  full:
    algorithms:
      dreamerv3:
        learners: {num_gpus_per_learner: 1}   # RLlib's training_ratio 1024 on a GPU per trial
  thesis: null               # the thesis's settings are DreamerV2's
