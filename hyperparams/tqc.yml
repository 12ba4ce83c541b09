# rl-baselines3-zoo hyperparameters (tqc: TQC) for the tss-gym IDs whose sac entry names algo_class TQC.
# GENERATED from agents/rl/hyperparams.yaml by `python -m agents.rl write-zoo`:
# edit that file, not this one. The zoo runs the single envs in its own DummyVecEnv
# (train.py's vec: native is the same env batched: same episodes, faster).
tss_gym/Libration-C-v0:
  batch_size: 512
  buffer_size: 300000
  ent_coef: auto
  env_kwargs:
    episode_steps: 180
  gamma: 0.99411
  gradient_steps: 2
  learning_rate: 0.0028115
  learning_starts: 5000
  n_envs: 8
  n_steps: 3
  n_timesteps: 60000.0
  policy: MlpPolicy
  policy_kwargs: dict(net_arch=[64, 64], n_quantiles=10)
  target_entropy: -6.0
  tau: 0.011767
  train_freq: 1
