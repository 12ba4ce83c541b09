# rl-baselines3-zoo hyperparameters (sac: SAC) for the tss-gym IDs.
# GENERATED from agents/rl/hyperparams.yaml by `python -m agents.rl write-zoo`:
# edit that file, not this one. The zoo runs the single envs in its own DummyVecEnv
# (train.py's vec: native is the same env batched: same episodes, faster).
tss_gym/Libration-A-v0:
  batch_size: 512
  buffer_size: 300000
  ent_coef: auto
  env_kwargs:
    episode_steps: 180
  gamma: 0.98877
  gradient_steps: 2
  learning_rate: 0.001411
  learning_starts: 5000
  n_envs: 8
  n_steps: 3
  n_timesteps: 150000.0
  policy: MlpPolicy
  policy_kwargs: dict(net_arch=[64, 64])
  target_entropy: -6.0
  tau: 0.021188
  train_freq: 1
tss_gym/ClimberTransit-A-v0:
  batch_size: 256
  buffer_size: 300000
  ent_coef: auto
  env_kwargs:
    episode_steps: 180
  gamma: 0.995
  gradient_steps: 2
  learning_rate: 0.001
  learning_starts: 5000
  n_envs: 8
  n_steps: 3
  n_timesteps: 150000.0
  policy: MlpPolicy
  policy_kwargs: dict(net_arch=[64, 64])
  target_entropy: -6.0
  tau: 0.01
  train_freq: 1
tss_gym/ClimberTransit-C-v0:
  batch_size: 256
  buffer_size: 300000
  ent_coef: auto
  env_kwargs:
    episode_steps: 180
  gamma: 0.995
  gradient_steps: 2
  learning_rate: 0.001
  learning_starts: 5000
  n_envs: 8
  n_steps: 3
  n_timesteps: 150000.0
  policy: MlpPolicy
  policy_kwargs: dict(net_arch=[64, 64])
  target_entropy: -6.0
  tau: 0.01
  train_freq: 1
tss_gym/ClimberTransfer-A-v0:
  batch_size: 256
  buffer_size: 300000
  ent_coef: auto
  env_kwargs:
    episode_steps: 180
  gamma: 0.995
  gradient_steps: 2
  learning_rate: 0.001
  learning_starts: 5000
  n_envs: 8
  n_steps: 3
  n_timesteps: 150000.0
  policy: MlpPolicy
  policy_kwargs: dict(net_arch=[64, 64])
  target_entropy: -6.0
  tau: 0.01
  train_freq: 1
tss_gym/ClimberTransfer-C-v0:
  batch_size: 256
  buffer_size: 300000
  ent_coef: auto
  env_kwargs:
    episode_steps: 180
  gamma: 0.995
  gradient_steps: 2
  learning_rate: 0.001
  learning_starts: 5000
  n_envs: 8
  n_steps: 3
  n_timesteps: 150000.0
  policy: MlpPolicy
  policy_kwargs: dict(net_arch=[64, 64])
  target_entropy: -6.0
  tau: 0.01
  train_freq: 1
tss_gym/FullOrbit-A-v0:
  batch_size: 256
  buffer_size: 300000
  ent_coef: auto
  env_kwargs:
    episode_steps: 180
  gamma: 0.995
  gradient_steps: 2
  learning_rate: 0.001
  learning_starts: 5000
  n_envs: 8
  n_steps: 3
  n_timesteps: 150000.0
  policy: MlpPolicy
  policy_kwargs: dict(net_arch=[64, 64])
  target_entropy: -6.0
  tau: 0.01
  train_freq: 1
tss_gym/FullOrbit-C-v0:
  batch_size: 256
  buffer_size: 300000
  ent_coef: auto
  env_kwargs:
    episode_steps: 180
  gamma: 0.995
  gradient_steps: 2
  learning_rate: 0.001
  learning_starts: 5000
  n_envs: 8
  n_steps: 3
  n_timesteps: 150000.0
  policy: MlpPolicy
  policy_kwargs: dict(net_arch=[64, 64])
  target_entropy: -6.0
  tau: 0.01
  train_freq: 1
tss_gym/Suppression-A-v0:
  batch_size: 256
  buffer_size: 300000
  ent_coef: auto
  env_kwargs:
    episode_steps: 180
  gamma: 0.995
  gradient_steps: 2
  learning_rate: 0.001
  learning_starts: 5000
  n_envs: 8
  n_steps: 3
  n_timesteps: 150000.0
  policy: MlpPolicy
  policy_kwargs: dict(net_arch=[64, 64])
  target_entropy: -6.0
  tau: 0.01
  train_freq: 1
tss_gym/Suppression-C-v0:
  batch_size: 256
  buffer_size: 300000
  ent_coef: auto
  env_kwargs:
    episode_steps: 180
  gamma: 0.995
  gradient_steps: 2
  learning_rate: 0.001
  learning_starts: 5000
  n_envs: 8
  n_steps: 3
  n_timesteps: 150000.0
  policy: MlpPolicy
  policy_kwargs: dict(net_arch=[64, 64])
  target_entropy: -6.0
  tau: 0.01
  train_freq: 1
tss_gym/FullOrbit-A-v1:
  batch_size: 256
  buffer_size: 300000
  ent_coef: auto
  env_kwargs:
    episode_steps: 180
  gamma: 0.995
  gradient_steps: 2
  learning_rate: 0.001
  learning_starts: 5000
  n_envs: 8
  n_steps: 3
  n_timesteps: 150000.0
  policy: MlpPolicy
  policy_kwargs: dict(net_arch=[64, 64])
  target_entropy: -6.0
  tau: 0.01
  train_freq: 1
tss_gym/FullOrbit-C-v1:
  batch_size: 256
  buffer_size: 300000
  ent_coef: auto
  env_kwargs:
    episode_steps: 180
  gamma: 0.995
  gradient_steps: 2
  learning_rate: 0.001
  learning_starts: 5000
  n_envs: 8
  n_steps: 3
  n_timesteps: 150000.0
  policy: MlpPolicy
  policy_kwargs: dict(net_arch=[64, 64])
  target_entropy: -6.0
  tau: 0.01
  train_freq: 1
tss_gym/Suppression-A-v1:
  batch_size: 256
  buffer_size: 300000
  ent_coef: auto
  env_kwargs:
    episode_steps: null
  gamma: 0.995
  gradient_steps: 2
  learning_rate: 0.001
  learning_starts: 5000
  n_envs: 8
  n_steps: 3
  n_timesteps: 300000.0
  policy: MlpPolicy
  policy_kwargs: dict(net_arch=[64, 64])
  target_entropy: -6.0
  tau: 0.01
  train_freq: 1
tss_gym/Suppression-C-v1:
  batch_size: 256
  buffer_size: 300000
  ent_coef: auto
  env_kwargs:
    episode_steps: null
  gamma: 0.995
  gradient_steps: 2
  learning_rate: 0.001
  learning_starts: 5000
  n_envs: 8
  n_steps: 3
  n_timesteps: 150000.0
  policy: MlpPolicy
  policy_kwargs: dict(net_arch=[64, 64])
  target_entropy: -6.0
  tau: 0.01
  train_freq: 1
tss_gym/ClimberTransfer-A-v1:
  batch_size: 1024
  buffer_size: 300000
  ent_coef: auto
  env_kwargs:
    episode_steps: 180
  gamma: 0.984
  gradient_steps: 2
  learning_rate: 0.001073
  learning_starts: 5000
  n_envs: 8
  n_steps: 3
  n_timesteps: 150000.0
  policy: MlpPolicy
  policy_kwargs: dict(net_arch=[64, 64])
  target_entropy: -6.0
  tau: 0.001656
  train_freq: 1
tss_gym/ClimberTransfer-C-v1:
  batch_size: 256
  buffer_size: 300000
  ent_coef: auto
  env_kwargs:
    episode_steps: 180
  gamma: 0.995
  gradient_steps: 2
  learning_rate: 0.001
  learning_starts: 5000
  n_envs: 8
  n_steps: 3
  n_timesteps: 150000.0
  policy: MlpPolicy
  policy_kwargs: dict(net_arch=[64, 64])
  target_entropy: -6.0
  tau: 0.01
  train_freq: 1
tss_gym/FullOrbit-A-v2:
  batch_size: 1024
  buffer_size: 300000
  ent_coef: auto
  env_kwargs:
    episode_steps: 180
  gamma: 0.99461
  gradient_steps: 2
  learning_rate: 0.0007235
  learning_starts: 5000
  n_envs: 8
  n_steps: 3
  n_timesteps: 150000.0
  policy: MlpPolicy
  policy_kwargs: dict(net_arch=[64, 64])
  target_entropy: -6.0
  tau: 0.002666
  train_freq: 1
tss_gym/FullOrbit-C-v2:
  batch_size: 256
  buffer_size: 300000
  ent_coef: auto
  env_kwargs:
    episode_steps: 180
  gamma: 0.995
  gradient_steps: 2
  learning_rate: 0.001
  learning_starts: 5000
  n_envs: 8
  n_steps: 3
  n_timesteps: 150000.0
  policy: MlpPolicy
  policy_kwargs: dict(net_arch=[64, 64])
  target_entropy: -6.0
  tau: 0.01
  train_freq: 1
tss_gym/RobustLibration-A-v0:
  batch_size: 256
  buffer_size: 300000
  ent_coef: auto
  env_kwargs:
    episode_steps: 180
  gamma: 0.995
  gradient_steps: 2
  learning_rate: 0.001
  learning_starts: 5000
  n_envs: 8
  n_steps: 3
  n_timesteps: 150000.0
  policy: MlpPolicy
  policy_kwargs: dict(net_arch=[64, 64])
  target_entropy: -6.0
  tau: 0.01
  train_freq: 1
tss_gym/RobustLibration-C-v0:
  batch_size: 256
  buffer_size: 300000
  ent_coef: auto
  env_kwargs:
    episode_steps: 180
  gamma: 0.995
  gradient_steps: 2
  learning_rate: 0.001
  learning_starts: 5000
  n_envs: 8
  n_steps: 3
  n_timesteps: 150000.0
  policy: MlpPolicy
  policy_kwargs: dict(net_arch=[64, 64])
  target_entropy: -6.0
  tau: 0.01
  train_freq: 1
tss_gym/RobustClimberTransit-A-v0:
  batch_size: 256
  buffer_size: 300000
  ent_coef: auto
  env_kwargs:
    episode_steps: 180
  gamma: 0.995
  gradient_steps: 2
  learning_rate: 0.001
  learning_starts: 5000
  n_envs: 8
  n_steps: 3
  n_timesteps: 150000.0
  policy: MlpPolicy
  policy_kwargs: dict(net_arch=[64, 64])
  target_entropy: -6.0
  tau: 0.01
  train_freq: 1
tss_gym/RobustClimberTransit-C-v0:
  batch_size: 256
  buffer_size: 300000
  ent_coef: auto
  env_kwargs:
    episode_steps: 180
  gamma: 0.995
  gradient_steps: 2
  learning_rate: 0.001
  learning_starts: 5000
  n_envs: 8
  n_steps: 3
  n_timesteps: 150000.0
  policy: MlpPolicy
  policy_kwargs: dict(net_arch=[64, 64])
  target_entropy: -6.0
  tau: 0.01
  train_freq: 1
tss_gym/RobustClimberTransfer-A-v0:
  batch_size: 256
  buffer_size: 300000
  ent_coef: auto
  env_kwargs:
    episode_steps: 180
  gamma: 0.995
  gradient_steps: 2
  learning_rate: 0.001
  learning_starts: 5000
  n_envs: 8
  n_steps: 3
  n_timesteps: 150000.0
  policy: MlpPolicy
  policy_kwargs: dict(net_arch=[64, 64])
  target_entropy: -6.0
  tau: 0.01
  train_freq: 1
tss_gym/RobustClimberTransfer-C-v0:
  batch_size: 256
  buffer_size: 300000
  ent_coef: auto
  env_kwargs:
    episode_steps: 180
  gamma: 0.995
  gradient_steps: 2
  learning_rate: 0.001
  learning_starts: 5000
  n_envs: 8
  n_steps: 3
  n_timesteps: 150000.0
  policy: MlpPolicy
  policy_kwargs: dict(net_arch=[64, 64])
  target_entropy: -6.0
  tau: 0.01
  train_freq: 1
tss_gym/RobustFullOrbit-A-v0:
  batch_size: 256
  buffer_size: 300000
  ent_coef: auto
  env_kwargs:
    episode_steps: 180
  gamma: 0.995
  gradient_steps: 2
  learning_rate: 0.001
  learning_starts: 5000
  n_envs: 8
  n_steps: 3
  n_timesteps: 150000.0
  policy: MlpPolicy
  policy_kwargs: dict(net_arch=[64, 64])
  target_entropy: -6.0
  tau: 0.01
  train_freq: 1
tss_gym/RobustFullOrbit-C-v0:
  batch_size: 256
  buffer_size: 300000
  ent_coef: auto
  env_kwargs:
    episode_steps: 180
  gamma: 0.995
  gradient_steps: 2
  learning_rate: 0.001
  learning_starts: 5000
  n_envs: 8
  n_steps: 3
  n_timesteps: 150000.0
  policy: MlpPolicy
  policy_kwargs: dict(net_arch=[64, 64])
  target_entropy: -6.0
  tau: 0.01
  train_freq: 1
tss_gym/RobustSuppression-A-v0:
  batch_size: 256
  buffer_size: 300000
  ent_coef: auto
  env_kwargs:
    episode_steps: 180
  gamma: 0.995
  gradient_steps: 2
  learning_rate: 0.001
  learning_starts: 5000
  n_envs: 8
  n_steps: 3
  n_timesteps: 150000.0
  policy: MlpPolicy
  policy_kwargs: dict(net_arch=[64, 64])
  target_entropy: -6.0
  tau: 0.01
  train_freq: 1
tss_gym/RobustSuppression-C-v0:
  batch_size: 256
  buffer_size: 300000
  ent_coef: auto
  env_kwargs:
    episode_steps: 180
  gamma: 0.995
  gradient_steps: 2
  learning_rate: 0.001
  learning_starts: 5000
  n_envs: 8
  n_steps: 3
  n_timesteps: 150000.0
  policy: MlpPolicy
  policy_kwargs: dict(net_arch=[64, 64])
  target_entropy: -6.0
  tau: 0.01
  train_freq: 1
tss_gym/RobustFullOrbit-A-v1:
  batch_size: 256
  buffer_size: 300000
  ent_coef: auto
  env_kwargs:
    episode_steps: 180
  gamma: 0.995
  gradient_steps: 2
  learning_rate: 0.001
  learning_starts: 5000
  n_envs: 8
  n_steps: 3
  n_timesteps: 150000.0
  policy: MlpPolicy
  policy_kwargs: dict(net_arch=[64, 64])
  target_entropy: -6.0
  tau: 0.01
  train_freq: 1
tss_gym/RobustFullOrbit-C-v1:
  batch_size: 256
  buffer_size: 300000
  ent_coef: auto
  env_kwargs:
    episode_steps: 180
  gamma: 0.995
  gradient_steps: 2
  learning_rate: 0.001
  learning_starts: 5000
  n_envs: 8
  n_steps: 3
  n_timesteps: 150000.0
  policy: MlpPolicy
  policy_kwargs: dict(net_arch=[64, 64])
  target_entropy: -6.0
  tau: 0.01
  train_freq: 1
tss_gym/RobustSuppression-A-v1:
  batch_size: 256
  buffer_size: 300000
  ent_coef: auto
  env_kwargs:
    episode_steps: 180
  gamma: 0.995
  gradient_steps: 2
  learning_rate: 0.001
  learning_starts: 5000
  n_envs: 8
  n_steps: 3
  n_timesteps: 150000.0
  policy: MlpPolicy
  policy_kwargs: dict(net_arch=[64, 64])
  target_entropy: -6.0
  tau: 0.01
  train_freq: 1
tss_gym/RobustSuppression-C-v1:
  batch_size: 256
  buffer_size: 300000
  ent_coef: auto
  env_kwargs:
    episode_steps: 180
  gamma: 0.995
  gradient_steps: 2
  learning_rate: 0.001
  learning_starts: 5000
  n_envs: 8
  n_steps: 3
  n_timesteps: 150000.0
  policy: MlpPolicy
  policy_kwargs: dict(net_arch=[64, 64])
  target_entropy: -6.0
  tau: 0.01
  train_freq: 1
tss_gym/RobustClimberTransfer-A-v1:
  batch_size: 256
  buffer_size: 300000
  ent_coef: auto
  env_kwargs:
    episode_steps: 180
  gamma: 0.995
  gradient_steps: 2
  learning_rate: 0.001
  learning_starts: 5000
  n_envs: 8
  n_steps: 3
  n_timesteps: 150000.0
  policy: MlpPolicy
  policy_kwargs: dict(net_arch=[64, 64])
  target_entropy: -6.0
  tau: 0.01
  train_freq: 1
tss_gym/RobustClimberTransfer-C-v1:
  batch_size: 256
  buffer_size: 300000
  ent_coef: auto
  env_kwargs:
    episode_steps: 180
  gamma: 0.995
  gradient_steps: 2
  learning_rate: 0.001
  learning_starts: 5000
  n_envs: 8
  n_steps: 3
  n_timesteps: 150000.0
  policy: MlpPolicy
  policy_kwargs: dict(net_arch=[64, 64])
  target_entropy: -6.0
  tau: 0.01
  train_freq: 1
tss_gym/RobustFullOrbit-A-v2:
  batch_size: 256
  buffer_size: 300000
  ent_coef: auto
  env_kwargs:
    episode_steps: 180
  gamma: 0.995
  gradient_steps: 2
  learning_rate: 0.001
  learning_starts: 5000
  n_envs: 8
  n_steps: 3
  n_timesteps: 150000.0
  policy: MlpPolicy
  policy_kwargs: dict(net_arch=[64, 64])
  target_entropy: -6.0
  tau: 0.01
  train_freq: 1
tss_gym/RobustFullOrbit-C-v2:
  batch_size: 256
  buffer_size: 300000
  ent_coef: auto
  env_kwargs:
    episode_steps: 180
  gamma: 0.995
  gradient_steps: 2
  learning_rate: 0.001
  learning_starts: 5000
  n_envs: 8
  n_steps: 3
  n_timesteps: 150000.0
  policy: MlpPolicy
  policy_kwargs: dict(net_arch=[64, 64])
  target_entropy: -6.0
  tau: 0.01
  train_freq: 1
