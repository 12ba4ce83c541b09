# rl-baselines3-zoo hyperparameters (ppo: PPO) for the tss-gym IDs.
# GENERATED from agents/rl/hyperparams.yaml by `python -m agents.rl write-zoo`:
# edit that file, not this one. The zoo runs the single envs in its own DummyVecEnv
# (train.py's vec: native is the same env batched: same episodes, faster).
tss_gym/Libration-A-v0:
  batch_size: 2048
  clip_range: 0.26432
  ent_coef: 0.0002052
  env_kwargs:
    episode_steps: 180
  gae_lambda: 0.937
  gamma: 0.99164
  learning_rate: 0.0003488
  max_grad_norm: 0.5
  n_envs: 128
  n_epochs: 14
  n_steps: 64
  n_timesteps: 3000000.0
  normalize: dict(norm_obs=False, norm_reward=True)
  policy: MlpPolicy
  policy_kwargs: dict(net_arch=[64, 64], log_std_init=-0.5, activation_fn=nn.ReLU)
  vf_coef: 0.5
tss_gym/Libration-C-v0:
  batch_size: 2048
  clip_range: 0.25835
  ent_coef: 0.0001305
  env_kwargs:
    episode_steps: 180
  gae_lambda: 0.93451
  gamma: 0.99879
  learning_rate: 0.000443
  max_grad_norm: 0.5
  n_envs: 128
  n_epochs: 14
  n_steps: 64
  n_timesteps: 3000000.0
  normalize: dict(norm_obs=False, norm_reward=True)
  policy: MlpPolicy
  policy_kwargs: dict(net_arch=[64, 64], log_std_init=-0.5, activation_fn=nn.ReLU)
  vf_coef: 0.5
tss_gym/ClimberTransit-A-v0:
  batch_size: 2048
  clip_range: 0.22968
  ent_coef: 0.001766
  env_kwargs:
    episode_steps: 180
  gae_lambda: 0.93239
  gamma: 0.99019
  learning_rate: 0.0003607
  max_grad_norm: 0.5
  n_envs: 128
  n_epochs: 13
  n_steps: 64
  n_timesteps: 3000000.0
  normalize: dict(norm_obs=False, norm_reward=True)
  policy: MlpPolicy
  policy_kwargs: dict(net_arch=[64, 64], log_std_init=-0.5, activation_fn=nn.ReLU)
  vf_coef: 0.5
tss_gym/ClimberTransit-C-v0:
  batch_size: 2048
  clip_range: 0.25835
  ent_coef: 0.0001305
  env_kwargs:
    episode_steps: 180
  gae_lambda: 0.93451
  gamma: 0.99879
  learning_rate: 0.000443
  max_grad_norm: 0.5
  n_envs: 128
  n_epochs: 14
  n_steps: 64
  n_timesteps: 3000000.0
  normalize: dict(norm_obs=False, norm_reward=True)
  policy: MlpPolicy
  policy_kwargs: dict(net_arch=[64, 64], log_std_init=-0.5, activation_fn=nn.ReLU)
  vf_coef: 0.5
tss_gym/ClimberTransfer-A-v0:
  batch_size: 2048
  clip_range: 0.2
  ent_coef: 0.0
  env_kwargs:
    episode_steps: 180
  gae_lambda: 0.95
  gamma: 0.99
  learning_rate: 0.001
  max_grad_norm: 0.5
  n_envs: 128
  n_epochs: 5
  n_steps: 64
  n_timesteps: 900000.0
  normalize: dict(norm_obs=False, norm_reward=True)
  policy: MlpPolicy
  policy_kwargs: dict(net_arch=[64, 64], log_std_init=-0.5, activation_fn=nn.ReLU)
  vf_coef: 0.5
tss_gym/ClimberTransfer-C-v0:
  batch_size: 2048
  clip_range: 0.2
  ent_coef: 0.0
  env_kwargs:
    episode_steps: 180
  gae_lambda: 0.95
  gamma: 0.99
  learning_rate: 0.001
  max_grad_norm: 0.5
  n_envs: 128
  n_epochs: 5
  n_steps: 64
  n_timesteps: 900000.0
  normalize: dict(norm_obs=False, norm_reward=True)
  policy: MlpPolicy
  policy_kwargs: dict(net_arch=[64, 64], log_std_init=-0.5, activation_fn=nn.ReLU)
  vf_coef: 0.5
tss_gym/FullOrbit-A-v0:
  batch_size: 2048
  clip_range: 0.2
  ent_coef: 0.0
  env_kwargs:
    episode_steps: 180
  gae_lambda: 0.95
  gamma: 0.99
  learning_rate: 0.001
  max_grad_norm: 0.5
  n_envs: 128
  n_epochs: 5
  n_steps: 64
  n_timesteps: 900000.0
  normalize: dict(norm_obs=False, norm_reward=True)
  policy: MlpPolicy
  policy_kwargs: dict(net_arch=[64, 64], log_std_init=-0.5, activation_fn=nn.ReLU)
  vf_coef: 0.5
tss_gym/FullOrbit-C-v0:
  batch_size: 2048
  clip_range: 0.2
  ent_coef: 0.0
  env_kwargs:
    episode_steps: 180
  gae_lambda: 0.95
  gamma: 0.99
  learning_rate: 0.001
  max_grad_norm: 0.5
  n_envs: 128
  n_epochs: 5
  n_steps: 64
  n_timesteps: 900000.0
  normalize: dict(norm_obs=False, norm_reward=True)
  policy: MlpPolicy
  policy_kwargs: dict(net_arch=[64, 64], log_std_init=-0.5, activation_fn=nn.ReLU)
  vf_coef: 0.5
tss_gym/Suppression-A-v0:
  batch_size: 2048
  clip_range: 0.2
  ent_coef: 0.0
  env_kwargs:
    episode_steps: 180
  gae_lambda: 0.95
  gamma: 0.99
  learning_rate: 0.001
  max_grad_norm: 0.5
  n_envs: 128
  n_epochs: 5
  n_steps: 64
  n_timesteps: 900000.0
  normalize: dict(norm_obs=False, norm_reward=True)
  policy: MlpPolicy
  policy_kwargs: dict(net_arch=[64, 64], log_std_init=-0.5, activation_fn=nn.ReLU)
  vf_coef: 0.5
tss_gym/Suppression-C-v0:
  batch_size: 2048
  clip_range: 0.2
  ent_coef: 0.0
  env_kwargs:
    episode_steps: 180
  gae_lambda: 0.95
  gamma: 0.99
  learning_rate: 0.001
  max_grad_norm: 0.5
  n_envs: 128
  n_epochs: 5
  n_steps: 64
  n_timesteps: 900000.0
  normalize: dict(norm_obs=False, norm_reward=True)
  policy: MlpPolicy
  policy_kwargs: dict(net_arch=[64, 64], log_std_init=-0.5, activation_fn=nn.ReLU)
  vf_coef: 0.5
tss_gym/FullOrbit-A-v1:
  batch_size: 2048
  clip_range: 0.2
  ent_coef: 0.0
  env_kwargs:
    episode_steps: 180
  gae_lambda: 0.95
  gamma: 0.99
  learning_rate: 0.001
  max_grad_norm: 0.5
  n_envs: 128
  n_epochs: 5
  n_steps: 64
  n_timesteps: 900000.0
  normalize: dict(norm_obs=False, norm_reward=True)
  policy: MlpPolicy
  policy_kwargs: dict(net_arch=[64, 64], log_std_init=-0.5, activation_fn=nn.ReLU)
  vf_coef: 0.5
tss_gym/FullOrbit-C-v1:
  batch_size: 2048
  clip_range: 0.2
  ent_coef: 0.0
  env_kwargs:
    episode_steps: 180
  gae_lambda: 0.95
  gamma: 0.99
  learning_rate: 0.001
  max_grad_norm: 0.5
  n_envs: 128
  n_epochs: 5
  n_steps: 64
  n_timesteps: 900000.0
  normalize: dict(norm_obs=False, norm_reward=True)
  policy: MlpPolicy
  policy_kwargs: dict(net_arch=[64, 64], log_std_init=-0.5, activation_fn=nn.ReLU)
  vf_coef: 0.5
tss_gym/Suppression-A-v1:
  batch_size: 8192
  clip_range: 0.12509
  ent_coef: 0.006873
  env_kwargs:
    episode_steps: null
  gae_lambda: 0.965906
  gamma: 0.999755
  learning_rate: 0.0002854
  max_grad_norm: 0.5
  n_envs: 128
  n_epochs: 14
  n_steps: 256
  n_timesteps: 6000000.0
  normalize: dict(norm_obs=False, norm_reward=True)
  policy: MlpPolicy
  policy_kwargs: dict(net_arch=[64, 64], log_std_init=-0.5, activation_fn=nn.ReLU)
  vf_coef: 0.5
tss_gym/Suppression-C-v1:
  batch_size: 8192
  clip_range: 0.10404
  ent_coef: 0.00214
  env_kwargs:
    episode_steps: null
  gae_lambda: 0.998506
  gamma: 0.999854
  learning_rate: lin_6.904e-4
  max_grad_norm: 0.5
  n_envs: 128
  n_epochs: 15
  n_steps: 256
  n_timesteps: 12000000.0
  normalize: dict(norm_obs=False, norm_reward=True)
  policy: MlpPolicy
  policy_kwargs: dict(net_arch=[64, 64], log_std_init=-0.5, activation_fn=nn.ReLU)
  vf_coef: 0.5
tss_gym/ClimberTransfer-A-v1:
  batch_size: 2048
  clip_range: 0.29529
  ent_coef: 7.492e-05
  env_kwargs:
    episode_steps: 180
  gae_lambda: 0.998443
  gamma: 0.991525
  learning_rate: 0.001632
  max_grad_norm: 0.5
  n_envs: 128
  n_epochs: 4
  n_steps: 64
  n_timesteps: 3000000.0
  normalize: dict(norm_obs=False, norm_reward=True)
  policy: MlpPolicy
  policy_kwargs: dict(net_arch=[64, 64], log_std_init=-0.5, activation_fn=nn.ReLU)
  vf_coef: 0.5
tss_gym/ClimberTransfer-C-v1:
  batch_size: 2048
  clip_range: 0.15144
  ent_coef: 0.004436
  env_kwargs:
    episode_steps: 180
  gae_lambda: 0.975086
  gamma: 0.986041
  learning_rate: 0.000654
  max_grad_norm: 0.5
  n_envs: 128
  n_epochs: 14
  n_steps: 64
  n_timesteps: 3000000.0
  normalize: dict(norm_obs=False, norm_reward=True)
  policy: MlpPolicy
  policy_kwargs: dict(net_arch=[64, 64], log_std_init=-0.5, activation_fn=nn.ReLU)
  vf_coef: 0.5
tss_gym/FullOrbit-A-v2:
  batch_size: 2048
  clip_range: 0.1719
  ent_coef: 0.00024856
  env_kwargs:
    episode_steps: null
  env_wrapper:
  - agents.rl.cost_cap.StepCostCapWrapper:
      cap: 100000.0
  gae_lambda: 0.941155
  gamma: 0.982481
  learning_rate: 0.00026443
  max_grad_norm: 0.5
  n_envs: 128
  n_epochs: 14
  n_steps: 64
  n_timesteps: 3000000.0
  normalize: dict(norm_obs=False, norm_reward=True)
  policy: MlpPolicy
  policy_kwargs: dict(net_arch=[64, 64], log_std_init=-0.5, activation_fn=nn.ReLU)
  vf_coef: 0.5
tss_gym/FullOrbit-C-v2:
  batch_size: 2048
  clip_range: 0.2485
  ent_coef: 0.00033169
  env_kwargs:
    episode_steps: 180
  gae_lambda: 0.98575
  gamma: 0.988801
  learning_rate: 0.0028115
  max_grad_norm: 0.5
  n_envs: 128
  n_epochs: 3
  n_steps: 64
  n_timesteps: 3000000.0
  normalize: dict(norm_obs=False, norm_reward=True)
  policy: MlpPolicy
  policy_kwargs: dict(net_arch=[64, 64], log_std_init=-0.5, activation_fn=nn.ReLU)
  vf_coef: 0.5
tss_gym/RobustLibration-A-v0:
  batch_size: 2048
  clip_range: 0.2
  ent_coef: 0.0
  env_kwargs:
    episode_steps: 180
  gae_lambda: 0.95
  gamma: 0.99
  learning_rate: 0.001
  max_grad_norm: 0.5
  n_envs: 128
  n_epochs: 5
  n_steps: 64
  n_timesteps: 900000.0
  normalize: dict(norm_obs=False, norm_reward=True)
  policy: MlpPolicy
  policy_kwargs: dict(net_arch=[64, 64], log_std_init=-0.5, activation_fn=nn.ReLU)
  vf_coef: 0.5
tss_gym/RobustLibration-C-v0:
  batch_size: 2048
  clip_range: 0.2
  ent_coef: 0.0
  env_kwargs:
    episode_steps: 180
  gae_lambda: 0.95
  gamma: 0.99
  learning_rate: 0.001
  max_grad_norm: 0.5
  n_envs: 128
  n_epochs: 5
  n_steps: 64
  n_timesteps: 900000.0
  normalize: dict(norm_obs=False, norm_reward=True)
  policy: MlpPolicy
  policy_kwargs: dict(net_arch=[64, 64], log_std_init=-0.5, activation_fn=nn.ReLU)
  vf_coef: 0.5
tss_gym/RobustClimberTransit-A-v0:
  batch_size: 2048
  clip_range: 0.2
  ent_coef: 0.0
  env_kwargs:
    episode_steps: 180
  gae_lambda: 0.95
  gamma: 0.99
  learning_rate: 0.001
  max_grad_norm: 0.5
  n_envs: 128
  n_epochs: 5
  n_steps: 64
  n_timesteps: 900000.0
  normalize: dict(norm_obs=False, norm_reward=True)
  policy: MlpPolicy
  policy_kwargs: dict(net_arch=[64, 64], log_std_init=-0.5, activation_fn=nn.ReLU)
  vf_coef: 0.5
tss_gym/RobustClimberTransit-C-v0:
  batch_size: 2048
  clip_range: 0.2
  ent_coef: 0.0
  env_kwargs:
    episode_steps: 180
  gae_lambda: 0.95
  gamma: 0.99
  learning_rate: 0.001
  max_grad_norm: 0.5
  n_envs: 128
  n_epochs: 5
  n_steps: 64
  n_timesteps: 900000.0
  normalize: dict(norm_obs=False, norm_reward=True)
  policy: MlpPolicy
  policy_kwargs: dict(net_arch=[64, 64], log_std_init=-0.5, activation_fn=nn.ReLU)
  vf_coef: 0.5
tss_gym/RobustClimberTransfer-A-v0:
  batch_size: 2048
  clip_range: 0.2
  ent_coef: 0.0
  env_kwargs:
    episode_steps: 180
  gae_lambda: 0.95
  gamma: 0.99
  learning_rate: 0.001
  max_grad_norm: 0.5
  n_envs: 128
  n_epochs: 5
  n_steps: 64
  n_timesteps: 900000.0
  normalize: dict(norm_obs=False, norm_reward=True)
  policy: MlpPolicy
  policy_kwargs: dict(net_arch=[64, 64], log_std_init=-0.5, activation_fn=nn.ReLU)
  vf_coef: 0.5
tss_gym/RobustClimberTransfer-C-v0:
  batch_size: 2048
  clip_range: 0.2
  ent_coef: 0.0
  env_kwargs:
    episode_steps: 180
  gae_lambda: 0.95
  gamma: 0.99
  learning_rate: 0.001
  max_grad_norm: 0.5
  n_envs: 128
  n_epochs: 5
  n_steps: 64
  n_timesteps: 900000.0
  normalize: dict(norm_obs=False, norm_reward=True)
  policy: MlpPolicy
  policy_kwargs: dict(net_arch=[64, 64], log_std_init=-0.5, activation_fn=nn.ReLU)
  vf_coef: 0.5
tss_gym/RobustFullOrbit-A-v0:
  batch_size: 2048
  clip_range: 0.2
  ent_coef: 0.0
  env_kwargs:
    episode_steps: 180
  gae_lambda: 0.95
  gamma: 0.99
  learning_rate: 0.001
  max_grad_norm: 0.5
  n_envs: 128
  n_epochs: 5
  n_steps: 64
  n_timesteps: 900000.0
  normalize: dict(norm_obs=False, norm_reward=True)
  policy: MlpPolicy
  policy_kwargs: dict(net_arch=[64, 64], log_std_init=-0.5, activation_fn=nn.ReLU)
  vf_coef: 0.5
tss_gym/RobustFullOrbit-C-v0:
  batch_size: 2048
  clip_range: 0.2
  ent_coef: 0.0
  env_kwargs:
    episode_steps: 180
  gae_lambda: 0.95
  gamma: 0.99
  learning_rate: 0.001
  max_grad_norm: 0.5
  n_envs: 128
  n_epochs: 5
  n_steps: 64
  n_timesteps: 900000.0
  normalize: dict(norm_obs=False, norm_reward=True)
  policy: MlpPolicy
  policy_kwargs: dict(net_arch=[64, 64], log_std_init=-0.5, activation_fn=nn.ReLU)
  vf_coef: 0.5
tss_gym/RobustSuppression-A-v0:
  batch_size: 2048
  clip_range: 0.2
  ent_coef: 0.0
  env_kwargs:
    episode_steps: 180
  gae_lambda: 0.95
  gamma: 0.99
  learning_rate: 0.001
  max_grad_norm: 0.5
  n_envs: 128
  n_epochs: 5
  n_steps: 64
  n_timesteps: 900000.0
  normalize: dict(norm_obs=False, norm_reward=True)
  policy: MlpPolicy
  policy_kwargs: dict(net_arch=[64, 64], log_std_init=-0.5, activation_fn=nn.ReLU)
  vf_coef: 0.5
tss_gym/RobustSuppression-C-v0:
  batch_size: 2048
  clip_range: 0.2
  ent_coef: 0.0
  env_kwargs:
    episode_steps: 180
  gae_lambda: 0.95
  gamma: 0.99
  learning_rate: 0.001
  max_grad_norm: 0.5
  n_envs: 128
  n_epochs: 5
  n_steps: 64
  n_timesteps: 900000.0
  normalize: dict(norm_obs=False, norm_reward=True)
  policy: MlpPolicy
  policy_kwargs: dict(net_arch=[64, 64], log_std_init=-0.5, activation_fn=nn.ReLU)
  vf_coef: 0.5
tss_gym/RobustFullOrbit-A-v1:
  batch_size: 2048
  clip_range: 0.2
  ent_coef: 0.0
  env_kwargs:
    episode_steps: 180
  gae_lambda: 0.95
  gamma: 0.99
  learning_rate: 0.001
  max_grad_norm: 0.5
  n_envs: 128
  n_epochs: 5
  n_steps: 64
  n_timesteps: 900000.0
  normalize: dict(norm_obs=False, norm_reward=True)
  policy: MlpPolicy
  policy_kwargs: dict(net_arch=[64, 64], log_std_init=-0.5, activation_fn=nn.ReLU)
  vf_coef: 0.5
tss_gym/RobustFullOrbit-C-v1:
  batch_size: 2048
  clip_range: 0.2
  ent_coef: 0.0
  env_kwargs:
    episode_steps: 180
  gae_lambda: 0.95
  gamma: 0.99
  learning_rate: 0.001
  max_grad_norm: 0.5
  n_envs: 128
  n_epochs: 5
  n_steps: 64
  n_timesteps: 900000.0
  normalize: dict(norm_obs=False, norm_reward=True)
  policy: MlpPolicy
  policy_kwargs: dict(net_arch=[64, 64], log_std_init=-0.5, activation_fn=nn.ReLU)
  vf_coef: 0.5
tss_gym/RobustSuppression-A-v1:
  batch_size: 2048
  clip_range: 0.2
  ent_coef: 0.0
  env_kwargs:
    episode_steps: 180
  gae_lambda: 0.95
  gamma: 0.99
  learning_rate: 0.001
  max_grad_norm: 0.5
  n_envs: 128
  n_epochs: 5
  n_steps: 64
  n_timesteps: 900000.0
  normalize: dict(norm_obs=False, norm_reward=True)
  policy: MlpPolicy
  policy_kwargs: dict(net_arch=[64, 64], log_std_init=-0.5, activation_fn=nn.ReLU)
  vf_coef: 0.5
tss_gym/RobustSuppression-C-v1:
  batch_size: 2048
  clip_range: 0.2
  ent_coef: 0.0
  env_kwargs:
    episode_steps: 180
  gae_lambda: 0.95
  gamma: 0.99
  learning_rate: 0.001
  max_grad_norm: 0.5
  n_envs: 128
  n_epochs: 5
  n_steps: 64
  n_timesteps: 900000.0
  normalize: dict(norm_obs=False, norm_reward=True)
  policy: MlpPolicy
  policy_kwargs: dict(net_arch=[64, 64], log_std_init=-0.5, activation_fn=nn.ReLU)
  vf_coef: 0.5
tss_gym/RobustClimberTransfer-A-v1:
  batch_size: 2048
  clip_range: 0.2
  ent_coef: 0.0
  env_kwargs:
    episode_steps: 180
  gae_lambda: 0.95
  gamma: 0.99
  learning_rate: 0.001
  max_grad_norm: 0.5
  n_envs: 128
  n_epochs: 5
  n_steps: 64
  n_timesteps: 900000.0
  normalize: dict(norm_obs=False, norm_reward=True)
  policy: MlpPolicy
  policy_kwargs: dict(net_arch=[64, 64], log_std_init=-0.5, activation_fn=nn.ReLU)
  vf_coef: 0.5
tss_gym/RobustClimberTransfer-C-v1:
  batch_size: 2048
  clip_range: 0.2
  ent_coef: 0.0
  env_kwargs:
    episode_steps: 180
  gae_lambda: 0.95
  gamma: 0.99
  learning_rate: 0.001
  max_grad_norm: 0.5
  n_envs: 128
  n_epochs: 5
  n_steps: 64
  n_timesteps: 900000.0
  normalize: dict(norm_obs=False, norm_reward=True)
  policy: MlpPolicy
  policy_kwargs: dict(net_arch=[64, 64], log_std_init=-0.5, activation_fn=nn.ReLU)
  vf_coef: 0.5
tss_gym/RobustFullOrbit-A-v2:
  batch_size: 2048
  clip_range: 0.2
  ent_coef: 0.0
  env_kwargs:
    episode_steps: 180
  gae_lambda: 0.95
  gamma: 0.99
  learning_rate: 0.001
  max_grad_norm: 0.5
  n_envs: 128
  n_epochs: 5
  n_steps: 64
  n_timesteps: 900000.0
  normalize: dict(norm_obs=False, norm_reward=True)
  policy: MlpPolicy
  policy_kwargs: dict(net_arch=[64, 64], log_std_init=-0.5, activation_fn=nn.ReLU)
  vf_coef: 0.5
tss_gym/RobustFullOrbit-C-v2:
  batch_size: 2048
  clip_range: 0.2
  ent_coef: 0.0
  env_kwargs:
    episode_steps: 180
  gae_lambda: 0.95
  gamma: 0.99
  learning_rate: 0.001
  max_grad_norm: 0.5
  n_envs: 128
  n_epochs: 5
  n_steps: 64
  n_timesteps: 900000.0
  normalize: dict(norm_obs=False, norm_reward=True)
  policy: MlpPolicy
  policy_kwargs: dict(net_arch=[64, 64], log_std_init=-0.5, activation_fn=nn.ReLU)
  vf_coef: 0.5
