# Meyer et al.'s PPO (blocks/ppo_meyer.yaml) sampled in the trial's own process on a CPU: 4 envs
# side by side, 4096 steps per update (half of Meyer's 8192), the same 256-step minibatches.
extends: blocks/ppo_meyer
env_runners: {num_env_runners: 0, num_envs_per_env_runner: 4}
training: {train_batch_size_per_learner: 4096, minibatch_size: 256}
