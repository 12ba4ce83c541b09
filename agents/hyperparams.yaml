# PPO and SAC hyperparameters for tss-gym tasks (read by train.py / agents/training.py).
#
# Resolution: defaults[algo]  <-  tasks[<Task>][algo]  <-  train.py --hyperparams key=value.
# Keys that are not SB3 constructor arguments: n_envs, n_timesteps, normalize, policy,
# checkpoint_freq, env_kwargs (training-only gym.make kwargs, e.g. shorter training episodes; the
# evaluation always uses the task as train.py's --env-kwargs define it), sdre_alpha (the SDRE baseline's alpha used in
# the comparison: SDREPolicy(env, alpha=sdre_alpha), 1/s). sdre_alpha = 0 everywhere: plain SDRE
# minimizes (locally, as the LQR of the linearization) the very cost the comparison ranks by, so
# it is the strongest SDRE on that metric; alpha > 0 buys faster settling with more torque and a
# higher quadratic cost (agents/sdre_cases.py). `python -m agents.evaluate --alpha 0 3.6e-6`
# scores several alphas side by side.
#
# Time scales that fix gamma, the control interval and the episode length
# ------------------------------------------------------------------------
# - Control interval dt = 240 s (the envs' default). The orbit is 2 pi / omega0 = 86,164 s,
#   i.e. 359 steps; an episode is 2 orbits = 718 steps (the envs' default).
# - The controlled libration has two modes: a fast relative ("scissor") mode of period about
#   2,700 s (~11 steps; the paper's transients are 1,930-3,955 s), and the slow in-plane
#   pendulum mode of the whole dumbbell, period ~ 86,164 / sqrt(3) ~ 50,000-60,000 s
#   (~210-250 steps).
# - 240 s resolves the fast mode with ~11 decisions per period (a zero-order hold at 1/11 of the
#   period costs little phase margin) while keeping an episode short enough to train on 2 cores.
# - Discount horizon 1 / (1 - gamma): 0.99 -> 100 steps = 24,000 s (~9 fast periods, ~0.4 slow
#   period); 0.995 -> 200 steps (~0.8 slow period, 0.55 orbit). A shorter horizon gives
#   lower-variance advantages but barely sees the slow mode: a libration left in the slow mode
#   costs a lot over 718 steps and little within 100. We use 0.99 for PPO (on-policy, high
#   variance, and GAE lambda 0.95 shortens the effective horizon further) and 0.995 for SAC
#   (off-policy critics bootstrap, so the longer horizon is affordable). Both are below the
#   episode length (718 steps), so truncation at the time limit matters little; SB3 bootstraps
#   through truncations (TimeLimit.truncated), so the agent does not learn that the world ends.
# - Observations of the envs are already order one (scaled errors), so no observation
#   normalization: every shipped agent acts directly on gym.make(ID)'s observations.
#   "normalize: reward" (VecNormalize with norm_reward only) is allowed for training; its
#   statistics are checkpointed and never needed at inference.

default_run:            # `python train.py` with no arguments (make run): a few minutes on 2 cores
  env: tss_gym/Libration-A-v0
  algo: ppo
  timesteps: 250000
  eval_episodes: 20

defaults:
  ppo:
    policy: MlpPolicy
    n_envs: 4
    n_timesteps: 500000
    learning_rate: 3.0e-4
    n_steps: 512              # x 4 envs = 2,048 steps per update (~3 episodes)
    batch_size: 256
    n_epochs: 10
    gamma: 0.99
    gae_lambda: 0.95
    clip_range: 0.2
    ent_coef: 0.0
    vf_coef: 0.5
    max_grad_norm: 0.5
    normalize: reward         # VecNormalize(norm_obs=False): returns of ~1e3 -> order one
    env_kwargs:               # training only: 180-step (0.5-orbit) episodes = 4x more initial
      episode_steps: 180      # states per sample; the policy is time-invariant, and SB3
                              # bootstraps the value at truncation
    policy_kwargs:
      net_arch: [64, 64]
      activation_fn: relu     # the value is ~quadratic in the rates (up to ~30 in obs units):
                              # tanh saturates (explained variance 0.65 vs 0.93 with relu)
      log_std_init: -0.5      # initial exploration std 0.6 of the torque limit
    checkpoint_freq: 20000
  sac:
    policy: MlpPolicy
    n_envs: 1
    n_timesteps: 100000
    learning_rate: 1.0e-3
    buffer_size: 200000
    learning_starts: 2000
    batch_size: 256
    tau: 0.01
    gamma: 0.995
    train_freq: 1
    gradient_steps: 1
    ent_coef: auto
    policy_kwargs:
      net_arch: [64, 64]
    checkpoint_freq: 10000

tasks:
  Libration-A-v0:
    sdre_alpha: 0.0
    ppo: {}
    sac: {}
  Libration-C-v0:
    sdre_alpha: 0.0
    ppo: {}
    sac: {}
  ClimberTransit-A-v0:
    sdre_alpha: 0.0
    ppo: {}
    sac: {}
  ClimberTransit-C-v0:
    sdre_alpha: 0.0
    ppo: {}
    sac: {}
  ClimberTransfer-A-v0:
    sdre_alpha: 0.0
    ppo: {}
    sac: {}
  ClimberTransfer-C-v0:
    sdre_alpha: 0.0
    ppo: {}
    sac: {}
  FullOrbit-A-v0:
    sdre_alpha: 0.0
    ppo: {}
    sac: {}
  FullOrbit-C-v0:
    sdre_alpha: 0.0
    ppo: {}
    sac: {}
  # development stand-in while the tss-gym envs were being written (not a tss-gym task)
  Pendulum-v1:
    ppo:
      n_envs: 4
      n_steps: 1024
      gae_lambda: 0.95
      gamma: 0.9
      n_epochs: 10
      learning_rate: 1.0e-3
      clip_range: 0.2
      policy_kwargs: {log_std_init: 0.0}
    sac:
      gamma: 0.98
      learning_starts: 1000
