# PPO with Meyer et al.'s hyperparameters (stable-baselines PPO2, gym-auv run.py) on the flat
# vector observation: n_steps 1024 x 8 workers = 8192 steps per update, 32 minibatches (256
# steps), 4 epochs, GAE lambda 0.98, gamma 0.999, entropy 0.01, lr 2e-4, clip 0.2, value
# coefficient 0.5, gradient norm 0.5, separate policy and value MLPs (MlpPolicy).
env_config:
  observation: {image: false, lidar: false, vector: true}   # dense + pooled rangefinder
env_runners: {num_env_runners: 8, num_envs_per_env_runner: 1}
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
  train_batch_size_per_learner: 8192
  minibatch_size: 256
model:
  fcnet_hiddens: [256, 128, 64]
  fcnet_activation: tanh
  vf_share_layers: false
