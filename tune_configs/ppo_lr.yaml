# PPO learning-rate grid on the thesis training task (Meyer's other settings).
description: PPO learning rate grid on auv_ray/MovingObstacles-v0
env: auv_ray/MovingObstacles-v0
seeds: 3
checkpoint: {frequency: 10, num_to_keep: 2, at_end: true}
max_failures: 3

algorithms:
  ppo:
    env_config:
      observation: {image: false, lidar: false, vector: true}
    env_runners: {num_env_runners: 0}
    training:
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
      fcnet_hiddens: [256, 128, 64]
      fcnet_activation: tanh
      vf_share_layers: false
    search_space:
      lr: [5.0e-5, 2.0e-4, 8.0e-4]

budgets:
  quick:
    # 3 learning rates x 1 seed, two at a time, ~20 minutes on 2 cores.
    seeds: 1
    stop: {time_total_s: 360, num_env_steps_sampled_lifetime: 300000}
    checkpoint: {frequency: 5}
    algorithms:
      ppo:
        env_runners: {num_envs_per_env_runner: 4}
        training: {train_batch_size_per_learner: 4096, minibatch_size: 256}
  full:
    stop: {num_env_steps_sampled_lifetime: 3000000}
    checkpoint: {frequency: 25}
    algorithms:
      ppo:
        env_runners: {num_env_runners: 8, num_envs_per_env_runner: 1}
        training: {train_batch_size_per_learner: 8192, minibatch_size: 256}
