# DreamerV2 and PPO on auv_ray/PathFollowing-v0 (no obstacles), the same flat vector observation
# for both (7 dense features + the rangefinder pooled into 9 sectors, constant here: there is
# nothing to see). The DreamerV2 settings are the ones benchmarks/dreamer_ablation.py found to
# learn this task on a CPU budget (blocks/dreamerv2_cpu.yaml, where every line that differs from
# the official DreamerV2 defaults says why). Evaluation always runs the task as defined (2000
# steps, -2000 return threshold).
#   python -m auv_ray.tune --sweep path_following --budget quick
description: DreamerV2 and PPO on auv_ray/PathFollowing-v0 (vector observation for both)
env: auv_ray/PathFollowing-v0
seeds: 3
checkpoint: {frequency: 5, num_to_keep: 3, at_end: true}
max_failures: 3
evaluation_episodes: 50   # held-out seeds, best checkpoint of each trial, after training

algorithms:
  dreamerv2:
    extends: blocks/dreamerv2_cpu   # the settings that learn on a CPU, each line says why
  ppo:
    extends: blocks/ppo_cpu         # Meyer et al.'s PPO, 4 envs, 4096 steps per update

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
