# PPO and SAC hyperparameters for tss-gym tasks (read by train.py / agents/training.py).
#
# Resolution: defaults[algo]  <-  tasks[<Task>][algo]  <-  train.py --hyperparams key=value.
# Keys that are not SB3 constructor arguments: n_envs, n_timesteps, normalize, policy,
# vec (dummy | subproc | native: the vector env), eval_freq (env steps between the held-out
# evaluations printed during training; 0 = none), eval_episodes, keep_best (the run's agent is
# the policy of its lowest held-out evaluation, not the last; needs eval_freq), keep_best_rule
# (cost, the default, or success: the highest held-out success rate, ties by the cost), algo_class (for sac: SAC, or
# sb3-contrib's CrossQ / TQC), checkpoint_freq, env_kwargs (training-only gym.make kwargs, e.g. shorter training episodes; the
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

default_run:            # `python train.py` with no arguments (make run): the PPO defaults below
  env: tss_gym/Libration-A-v0
  algo: ppo
  eval_episodes: 20
  timesteps: 900000       # the main job's short run (the searches' trial budget); the benchmark's
                          # runs of the task train its entry's n_timesteps

# Every setting below was chosen by measurement (python benchmarks/time_to_sdre.py; runs of
# 600k steps on Libration-A-v0 with held-out evaluations, seed 0 unless said): what each run
# reached is noted beside the value. Learning time is dominated by the gradient steps, not the
# envs: the native vector env steps 128-256 copies for the cost of a few single steps.
defaults:
  ppo:
    policy: MlpPolicy
    vec: native               # tss_gym's batched vector env (same episodes as DummyVecEnv; at
                              # 128 copies ~20x faster per env step)
    n_envs: 128
    n_timesteps: 900000       # SDRE's held-out cost (482.0) was reached at 720k-786k steps, 26-28 s
                              # of learning CPU time, with these settings; 900k (~32 s) leaves room
    learning_rate: 1.0e-3     # 1e-3 vs 5e-4 (same settings otherwise): 518 vs 538 at 393k,
                              # 472 vs 479 at 606k steps
    n_steps: 64               # x 128 copies = 8,192 steps per update. 128 x 64 beat 256 x 32 at the
                              # same batch/epochs (479 vs 487-515 at 600k): a longer stretch per copy
                              # gives GAE fewer bootstrapped ends
    batch_size: 2048          # 4 minibatches per epoch; batch 1024 (8 per epoch) learnt no more per
                              # step at twice the gradient steps
    n_epochs: 5               # per CPU second 5 beats 10: SDRE reached after 26 s (720k steps) vs
                              # 38 s (655k steps) of learning CPU time (lr 1e-3 both)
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
      net_arch: [64, 64]      # the cost of a gradient step grows with the width; 64 suffices
      activation_fn: relu     # the value is ~quadratic in the rates (up to ~30 in obs units):
                              # tanh saturates (explained variance 0.65 vs 0.93 with relu)
      log_std_init: -0.5      # initial exploration std 0.6 of the torque limit
    checkpoint_freq: 200000   # a checkpoint costs ~0.1 s; every ~25 updates
    eval_freq: 65536          # the held-out cost (20 validation starts) every 8 updates: a
                              # progress line and a candidate for keep_best
    keep_best: true           # the agent is the curve's best policy (rl-zoo's best_model; SDRE's
                              # alpha is a validation choice too): the curves rise after their
                              # dip on some tasks (FullOrbit-A-v2's PPO: 965 at 131k steps, 1,784
                              # at 901k)
  sac:
    policy: MlpPolicy
    vec: native               # env steps are cheap next to gradient steps: 8 batched copies
    n_envs: 8                 # collect 8 transitions per vector step for the cost of ~1
    n_timesteps: 150000       # with target_entropy -6 the held-out cost reached SDRE's (565.2) at
                              # ~100k steps (565.7; 564.4 at 120k); 300k steps of the SB3 default
                              # entropy target plateaued at 590-620
    n_steps: 3                # 3-step returns: 498 (1.034 x SDRE) at 80k env steps = 20k gradient
                              # steps, where 1-step SAC (16 copies, UTD 0.25) had 509 at 150k.
                              # In effect (tests/agents/test_guided.py): the SAC (and TQC) that
                              # training builds holds SB3's NStepReplayBuffer (n_steps 3, gamma
                              # 0.995); its samples are r_t + g r_t+1 + g^2 r_t+2, bootstrapped
                              # with g^3 and cut at an episode's end. SB3 2.9's warning
                              # "n_steps=3 is ignored because a custom replay_buffer_class
                              # (NStepReplayBuffer) was passed" comes from loading a saved model
                              # (its saved class is that buffer; its saved buffer kwargs keep the
                              # 3 steps and gamma), not from training
    learning_rate: 1.0e-3
    buffer_size: 300000       # every transition of the run
    learning_starts: 5000
    batch_size: 256
    tau: 0.01
    gamma: 0.995
    train_freq: 1             # one vector step (8 transitions) ...
    gradient_steps: 2         # ... then 2 gradient steps: update-to-data ratio 0.25. A gradient
                              # step costs the same whatever the number of copies (~5 ms on one
                              # core), so the ratio sets the env steps per second
    ent_coef: auto
    target_entropy: -6.0      # 3x SB3's default -dim(A) (-2 on the 2-torque tasks): a less random
                              # policy settles the librations more precisely. Libration-A, seed 0,
                              # held-out cost at 40k / 60k / 80k / 100k steps: 586 / 577 / 571 /
                              # 566 against 620 / 607 / 597 / 606 with the default (SDRE 565.2).
                              # Libration-C at 150k: 221 (1.08x SDRE) against 224 with the
                              # default; that default reached 214 (1.046x) only at 300k
    env_kwargs:               # training only, as for PPO: more initial states per sample
      episode_steps: 180
    policy_kwargs:
      net_arch: [64, 64]
    checkpoint_freq: 50000    # the replay buffer is pickled with each checkpoint
    eval_freq: 10000
    keep_best: true           # as for PPO (SAC's ClimberTransfer-A-v1 seeds: best 212-4,017,
                              # last 721-15,834)
  # The learners guided by SDRE-alpha (agents/rl/guided.py), at the task's sdre_alpha below. Each
  # starts from its base algorithm's settings: defaults[ppo] <- defaults[ppo_residual] <-
  # tasks[T][ppo] <- tasks[T][ppo_residual] <- --hyperparams (so a task's vec or algo_class
  # applies to its guided learners too). Their own keys: residual_scale (the residual's bound in
  # action units; the action box is [-1, 1]), warmup_steps (env steps with the actor frozen
  # while the critic learns), bc_steps (teacher steps per env copy), bc_epochs, bc_batch_size,
  # bc_learning_rate (the clone's fit). The values below are starting points, not yet searched:
  # the residual's 0.3 and its small exploration keep the first policies near SDRE.
  # rl-zoo3 cannot express a base controller: these learners have no hyperparams/*.yml entry.
  ppo_residual:               # action = clip(SDRE-alpha(obs) + 0.3 x clip(PPO(obs)), -1, 1)
    residual_scale: 0.3
    warmup_steps: 65536       # the actor frozen until 65,536 steps are collected: the first 7
                              # updates of 128 x 64 steps (the 8th, on steps 57k-66k, moves it)
    policy_kwargs:
      log_std_init: -1.5      # exploration std 0.22 of the residual bound = 0.067 of the torque
  sac_residual:
    residual_scale: 0.3
    warmup_steps: 10000       # the actor moves 5,000 steps after the critic starts learning
  ppo_bc:                     # SDRE-alpha's rollouts cloned, then PPO
    bc_steps: 360             # per copy: 2 training episodes of 180 steps (128 x 360 = 46,080);
                              # at least one whole training episode (else a ValueError)
    bc_epochs: 20
    bc_batch_size: 2048
    bc_learning_rate: 1.0e-3
    warmup_steps: 0
    policy_kwargs:
      log_std_init: -1.5      # the clone's mean explored with a small std (0.22 of the limit)
  sac_bc:                     # SDRE-alpha's rollouts cloned and in the replay buffer, then SAC
    bc_steps: 360             # 8 copies x 360 = 2,880 teacher transitions
    bc_epochs: 20
    bc_batch_size: 256
    bc_learning_rate: 1.0e-3
    learning_starts: 0        # the buffer holds the teacher's transitions: learn from the start
    warmup_steps: 0
  ppo_shaped:                 # reward + gamma Phi(s') - Phi(s), Phi = -w(t) e'P e of SDRE-alpha's
    shaping_scale: 1.0        # LQR (agents/rl/shaping.py): the same optimal policies, with the
                              # credit of a damping torque given at its step
  sac_shaped:
    shaping_scale: 1.0
  ppo_imitation:              # a residual on SDRE-alpha (as ppo_residual) whose actor first clones
    residual_scale: 0.3       # the trajectory optimum's corrections (agents/rl/imitation.py)
    bc_episodes: 8            # optimum episodes on the run's own first training starts
    bc_success_fraction: null # tasks with a success criterion: the optimum that succeeds with
                              # this margin (last orbit's angles <= fraction x success_angle)
    bc_epochs: 60
    bc_batch_size: 256
    bc_learning_rate: 1.0e-3
    warmup_steps: 65536       # the clone frozen while the critic learns, as ppo_residual's
    policy_kwargs:
      log_std_init: -1.5

tasks:
  Libration-A-v0:
    sdre_alpha: 0.0
    ppo:                      # the Optuna search's choice (docs/tuning.md, docs/data/tuning/
      # ppo_Libration-A-v0.json: 12 trials, 10 pruned): validation cost 531.9 against
      # SDRE-alpha's 565.2 and PD's 543.5 on the same 20 starts (the other finished trial: 538.9)
      n_timesteps: 3000000    # the benchmark runs' budget, 3.3x the search's trials (docs/tuning.md:
                              # the training-budget block)
      learning_rate: 3.488e-4
      n_epochs: 14
      gamma: 0.99164
      gae_lambda: 0.93700
      clip_range: 0.26432
      ent_coef: 2.052e-4
    sac:                      # the Optuna search's choice (docs/tuning.md, docs/data/tuning/
      # sac_Libration-A-v0.json: 12 trials, 9 pruned): validation cost 573.5 against SDRE-alpha's
      # 565.2 and PD's 543.5 on the same 20 starts; the defaults' own run under the same trial
      # (seed 0, 150k steps, `run_trial` with no overrides): 581.5
      learning_rate: 1.411e-3
      batch_size: 512
      gamma: 0.98877
      tau: 0.021188
  Libration-C-v0:
    sdre_alpha: 0.0
    ppo:                      # the Optuna search's choice (docs/tuning.md, docs/data/tuning/
      # ppo_Libration-C-v0.json: 12 trials, 9 pruned): validation cost 198.8 against
      # SDRE-alpha's 204.9 and PD's 206.4 on the same 20 starts (the other finished: 200.2, 200.9)
      n_timesteps: 3000000    # the benchmark runs' budget, 3.3x the search's trials (docs/tuning.md:
                              # the training-budget block)
      learning_rate: 4.430e-4
      n_epochs: 14
      gamma: 0.99879
      gae_lambda: 0.93451
      clip_range: 0.25835
      ent_coef: 1.305e-4
    sac:                      # SAC plateaus at ~1.08 x SDRE here (seed 0, held-out cost at
                              # 150k steps: 221 with these defaults; target_entropy -10: 229;
                              # gamma 0.99: 223; learning_rate 5e-4: 225; SDRE 204.9).
      algo_class: TQC         # sb3-contrib's TQC (truncated quantile critics) learns this task:
                              # 204.3 at 30k steps with 25 quantiles, 205.8 at 30k / 203.2 at 40k /
                              # 204.1 at 60k with 10
      policy_kwargs:
        n_quantiles: 10       # a gradient step costs 6.6 ms CPU against 21 ms with TQC's default
                              # 25 quantiles (SAC: 5.0 ms), for the same cost per sample here
      n_timesteps: 60000      # within 2% of SDRE from 30k steps on
      # The Optuna search's choice (docs/tuning.md, docs/data/tuning/sac_Libration-C-v0.json:
      # 12 trials of 60k env steps, 9 pruned, trial seed 100): validation cost 203.1 against
      # SDRE-alpha's 204.9 and PD's 206.4 on the same 20 starts (these settings' first point:
      # 205.7)
      learning_rate: 2.8115e-3
      batch_size: 512
      gamma: 0.99411
      tau: 1.1767e-2
  ClimberTransit-A-v0:
    sdre_alpha: 0.0
    ppo:                      # the Optuna search's choice (docs/tuning.md, docs/data/tuning/
      # ppo_ClimberTransit-A-v0.json: 12 trials, 8 pruned): validation cost 125.0 against
      # SDRE-alpha's 124.9 and PD's 123.2 on the same 20 starts
      n_timesteps: 3000000    # the benchmark runs' budget, 3.3x the search's trials (docs/tuning.md:
                              # the training-budget block)
      learning_rate: 3.607e-4
      n_epochs: 13
      gamma: 0.99019
      gae_lambda: 0.93239
      clip_range: 0.22968
      ent_coef: 1.766e-3
    sac: {}
  ClimberTransit-C-v0:
    sdre_alpha: 0.0
    ppo:                      # the Optuna search's choice (docs/tuning.md, docs/data/tuning/
      # ppo_ClimberTransit-C-v0.json: 12 trials, 10 pruned; one errored trial rerun): validation
      # cost 65.6 against SDRE-alpha's 66.5 and PD's 63.1 on the same 20 starts
      n_timesteps: 3000000    # the benchmark runs' budget, 3.3x the search's trials (docs/tuning.md:
                              # the training-budget block)
      learning_rate: 0.000443
      n_epochs: 14
      gamma: 0.99879
      gae_lambda: 0.93451
      clip_range: 0.25835
      ent_coef: 0.0001305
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
  Suppression-A-v0:
    sdre_alpha: 3.646e-6      # 1/s = 0.05 omega0: the task's own stability_alpha, the exponentially
                              # weighted cost SDRE-alpha is the local optimum of (alpha = 0 settles
                              # in 0/3 starts, docs/envs.md)
    ppo: {}                   # the defaults; measured (seed 0, held-out cost on the validation
                              # starts, SDRE-alpha ~400 on seeds 0-2): 900k steps of 180-step
                              # episodes 2,320; 2M steps of 718-step episodes with gamma 0.995 /
                              # lambda 0.98: 2,627, gamma 0.999: 2,051; log_std_init -2: 3,134.
                              # No tried setting damps the slow mode within the ten orbits
    sac: {}
  Suppression-C-v0:
    sdre_alpha: 3.646e-6
    ppo: {}
    sac: {}
  FullOrbit-A-v1:               # the -v0 dynamics with the 60 deg angle bound
    sdre_alpha: 0.0
    ppo: {}
    sac: {}
  FullOrbit-C-v1:
    sdre_alpha: 0.0
    ppo: {}
    sac: {}
  Suppression-A-v1:             # the -v0 task with the episode clock observed
    sdre_alpha: 3.646e-6
    ppo:                      # full 3,590-step episodes: the observed clock is the time
      env_kwargs:             # over the episode's horizon, which a shortened training episode
        episode_steps: null   # would rescale
      # the long-horizon Optuna search's choice (docs/tuning.md, docs/data/tuning/
      # ppo_long_Suppression-A-v1.json: 12 trials of 6M env steps with n_steps 256 and batch
      # 8,192, 9 pruned): validation cost 1,600 against SDRE-alpha's 299 on the same 20 starts,
      # success on 14 of them (SDRE-alpha 20): the search did not reach SDRE; the earlier
      # search at 1.5M steps
      # (ppo_Suppression-A-v1.json, the yaml's defaults otherwise): 2,817. Suppression-C-v1's
      # decaying rate tried here (`--seeds 100 --timesteps 12000000 --hyperparams
      # learning_rate=lin_2.854e-4 keep_best_rule=success`, docs/data/tuning/
      # ppo_grid_lin12m_Suppression-A-v1.json): validation cost 1,368, success 1 of 20: not taken
      n_timesteps: 6000000
      n_steps: 256
      batch_size: 8192
      learning_rate: 2.854e-4
      n_epochs: 14
      gamma: 0.999755         # the sampled 1-gamma 2.448e-4
      gae_lambda: 0.965906    # the sampled 1-gae_lambda 3.4094e-2
      clip_range: 0.12509
      ent_coef: 6.873e-3
    ppo_residual:             # the Optuna search's choice (docs/data/tuning/ppo_residual_
      # Suppression-A-v1.json: 12 trials, 6 pruned): validation cost 365.3 against SDRE-alpha's
      # 299.2 on the same 20 starts; every trial's cost rose from SDRE's at step 0
      n_timesteps: 1500000
      n_steps: 64             # the search's rollout and batch (the task's ppo entry differs)
      batch_size: 2048
      learning_rate: 1.411e-3
      n_epochs: 14
      gamma: 0.99908
      gae_lambda: 0.97192
      clip_range: 0.19230
      ent_coef: 1.325e-3
    ppo_bc:                   # the Optuna search's choice (docs/data/tuning/ppo_bc_
      # Suppression-A-v1.json: 12 trials of 1.5M env steps, trial seed 100, ppo_bc's own space):
      # validation cost 300.17 against SDRE-alpha's 299.21 and the clone's 301.90 at step 0 on
      # the same 20 starts, at 65,536 steps (after the first update that moves the clone);
      # every trial's cost rose with the next ones (no point of the 12 curves after 65,536
      # steps below 306.7)
      n_timesteps: 1500000
      n_steps: 64             # the search's rollout and batch (the task's ppo entry differs)
      batch_size: 2048
      learning_rate: 1.694e-5
      n_epochs: 5
      gamma: 0.999850         # the sampled 1-gamma 1.5014e-4
      gae_lambda: 0.998361    # the sampled 1-gae_lambda 1.6394e-3
      clip_range: 0.24325
      ent_coef: 5.181e-7
      bc_steps: 3590          # one whole 3,590-step episode per copy (128 x 3,590 = 459,520
                              # teacher steps): the clone's held-out cost 301.7 at step 0 against
                              # SDRE-alpha's 299.2 on the 20 validation starts (seed 0); 360 steps
                              # fitted the critic to no return and the actor to the first 10%
                              # of the episode only
      warmup_steps: 65536     # the clone frozen for 7 updates while the critic adapts
    ppo_shaped:               # the reward shaped by SDRE-alpha's LQR value, a long horizon:
      # one run of these settings (`python train.py --env tss_gym/Suppression-A-v1 --algo
      # ppo_shaped --seed 0`, its held-out cost on the 20 validation starts; not yet a search's
      # choice, docs/tuning.md): validation cost 2,088 / 858 / 416 / 345 / 330 / 339 at 1.5M / 3M /
      # 4.5M / 6M / 10.5M / 15M steps against SDRE-alpha's 299.2, success 20 of 20 (SDRE-alpha
      # 20 of 20); plain PPO with the same settings: 2,835 / 2,071 / 1,219 / 1,188 at 1.5M-6M,
      # with the search's gamma 0.992 (above): 2,817. The run's CPU time: 413 core-s of
      # learning, 258 of held-out evaluations
      n_timesteps: 15000000
      gamma: 0.9995
      gae_lambda: 0.99
      n_steps: 256
      batch_size: 8192
      learning_rate: 3.0e-4
      n_epochs: 5
      ent_coef: 0.0
      clip_range: 0.18473     # the run's (then the task's ppo entry's); the rest: the task's
    sac:                      # the Optuna search (docs/tuning.md, docs/data/tuning/
      # sac_Suppression-A-v1.json: 12 trials of 300k env steps, 11 pruned) chose its first point,
      # the defaults: validation cost 2,940 against SDRE-alpha's 299.2 and PD's 1,460 on the same
      # 20 starts; the search did not reach SDRE
      n_timesteps: 300000     # 300k: the search's; 3,590-step episodes, ~10 per copy
      env_kwargs:
        episode_steps: null
    sac_bc:                   # whole episodes, as the task's sac entry trains on
      bc_steps: 3590          # one whole 3,590-step episode per copy (8 x 3,590 = 28,720)
    ppo_imitation:            # ppo_residual's searched settings (not searched for this learner);
      # the teacher: `python train.py --env tss_gym/Suppression-A-v1 --algo ppo_imitation
      # --timesteps 8192 --seed 900 --eval-freq 8192 --hyperparams bc_episodes=8`: the clone's
      # validation cost 295.9 at step 0 against SDRE-alpha's 299.2 on the 20 validation starts
      # (its 8 teacher episodes 4.6% below SDRE-alpha on their starts, 316 core-s of IPOPT).
      # The benchmark's 5 seeds with 16 teacher episodes, the teacher's margin chosen on
      # validation cost and success (docs/tuning.md, docs/data/imitation_margin.json:
      # `python -m studies.imitation_margin`): margin 0.75 cost 291.7, success 97.0%; margin 0.5
      # cost 296.3, success 100.0% (SDRE-alpha 299.2, 100%), each run's pick at step 0 (after
      # it PPO raised every curve); 620-790 core-s of IPOPT per run. With 32 teacher episodes
      # (`python -m agents.sweep --env tss_gym/Suppression-A-v1 --algo ppo_imitation --seeds 900
      # --timesteps 8192 --hyperparams bc_episodes=32 bc_success_fraction=0.5`): the
      # teacher 1.1% below SDRE-alpha on its 32 starts (365.1 against 369.3; 1,376 core-s of
      # IPOPT, no fallback), the clone's validation cost 295.2, success 20 of 20: no better than
      # 16 (the runs' 294.5-298.5). The clone lies as far below SDRE-alpha as its teacher: more
      # demonstrations do not lower it, the margin-0.5 optimum's own cost bounds it
      n_timesteps: 1500000
      n_steps: 64
      batch_size: 2048
      learning_rate: 1.411e-3
      n_epochs: 14
      gamma: 0.99908
      gae_lambda: 0.97192
      clip_range: 0.19230
      ent_coef: 1.325e-3
      bc_episodes: 16         # 16 x 3,590 = 57,440 demonstrated steps, ~40 s of IPOPT each
      bc_success_fraction: 0.5
  Suppression-C-v1:
    sdre_alpha: 3.646e-6
    ppo:                      # full 3,590-step episodes: the observed clock is the time
      env_kwargs:             # over the episode's horizon, which a shortened training episode
        episode_steps: null   # would rescale
      # the long-horizon Optuna search's choice (docs/tuning.md, docs/data/tuning/
      # ppo_long_Suppression-C-v1.json: 12 trials of 6M env steps with n_steps 256 and batch
      # 8,192, 9 pruned): validation cost 180.8 against SDRE-alpha's 58.7 on the same 20 starts:
      # the search did not reach SDRE's cost. Its constant learning rate left the benchmark's
      # 5 seeds' success on the 20 validation starts oscillating between 30% and 60% from 3M
      # steps on; decayed linearly to 0 over twice the steps (the probe `python -m agents.sweep
      # --env tss_gym/Suppression-C-v1 --algo ppo --seeds 100 --timesteps 12000000
      # --hyperparams learning_rate=lin_6.904e-4`, docs/data/tuning/
      # ppo_grid_lin12m_Suppression-C-v1.json; 958 core-s): success rising to 80% at 11.1M
      # steps, validation cost 161.3. The benchmark's 5 seeds with it: validation success
      # 75 / 70 / 80 / 85 / 90%, cost 159.9 / 154.7 / 150.6 / 118.7 / 136.3
      n_timesteps: 12000000
      keep_best_rule: success # the goal counts success: the run ships its evaluation of the
                              # highest validation success rate, ties by the cost
      n_steps: 256
      batch_size: 8192
      learning_rate: lin_6.904e-4
      n_epochs: 15
      gamma: 0.999854         # the sampled 1-gamma 1.457e-4
      gae_lambda: 0.998506    # the sampled 1-gae_lambda 1.494e-3
      clip_range: 0.10404
      ent_coef: 2.140e-3
    ppo_shaped:               # Suppression-A-v1's settings; one run (`python train.py --env
      # tss_gym/Suppression-C-v1 --algo ppo_shaped --seed 0`, held-out cost on the 20 validation
      # starts): 380 / 190 / 132 / 97 / 87 / 96 / 85 / 92 / 99 / 79 every 1.5M steps to 15M
      # against SDRE-alpha's 58.7 (PD 585); at 15M success 20 of 20 (SDRE-alpha 20 of 20), its
      # cost above SDRE-alpha's on every start (median ratio 1.38)
      n_timesteps: 15000000
      gamma: 0.9995
      gae_lambda: 0.99
      n_steps: 256
      batch_size: 8192
      learning_rate: 3.0e-4
      n_epochs: 5
      ent_coef: 0.0
      clip_range: 0.2         # the run's (then the task's ppo entry's, SB3's default)
    ppo_bc:                   # the Optuna search (docs/data/tuning/ppo_bc_Suppression-C-v1.json:
      # 12 trials of 1.5M env steps, trial seed 100): every trial's lowest validation cost is
      # the clone's at step 0, 58.90 against SDRE-alpha's 58.69 on the same 20 starts; the tie
      # keeps the search's first point, these values (Suppression-A-v1's first search's, the
      # learning rate there clipped into the space's 1e-3)
      keep_best_rule: cost    # what its rows trained with (the task's ppo selects by success)
      n_timesteps: 1500000
      n_steps: 64
      batch_size: 2048
      learning_rate: 1.073e-3
      n_epochs: 3
      gamma: 0.99300
      gae_lambda: 0.96036
      clip_range: 0.14208
      ent_coef: 3.279e-6
      bc_steps: 3590          # one whole episode per copy
      warmup_steps: 65536
    sac:                      # the Optuna search (docs/tuning.md, docs/data/tuning/
      # sac_Suppression-C-v1.json: 12 trials of 150k env steps with keep_best, 10 pruned, trial
      # seed 100) chose its first point, the defaults: validation cost 1,401 against SDRE-alpha's
      # 58.7 on the same 20 starts; the search did not reach SDRE
      env_kwargs:
        episode_steps: null
    sac_bc:                   # whole episodes, as the task's sac entry trains on
      bc_steps: 3590          # one whole 3,590-step episode per copy (8 x 3,590 = 28,720)
    ppo_imitation:            # Suppression-A-v1's entry (ppo_residual's settings searched there;
      # not searched on this task). The probe `python -m agents.sweep --env
      # tss_gym/Suppression-C-v1 --algo ppo_imitation --seeds 900 --timesteps 8192 --hyperparams
      # bc_episodes=8`: its 8 teacher episodes 1.3% below SDRE-alpha on their starts (46.01
      # against 46.62; 372 core-s of IPOPT, no fallback), the clone's validation cost 59.62
      # against SDRE-alpha's 58.69 on the 20 validation starts, success 20 of 20 (SDRE-alpha
      # 20): the clone's error exceeded the optimum's margin. With 16 teacher episodes and
      # Suppression-A-v1's chosen margin 0.5 (`... --hyperparams bc_episodes=16
      # bc_success_fraction=0.5`): teacher 1.8% below SDRE-alpha on its starts (72.01 against
      # 73.31; 717 core-s of IPOPT, no fallback), the clone's validation cost 58.30, success 20
      # of 20: below SDRE-alpha, so the benchmark's 5 seeds run with these settings. Their
      # teachers 1.0-1.8% below SDRE-alpha on their starts (630-796 core-s of IPOPT each, no
      # fallback); validation costs 58.28-58.97, every pick the clone at step 0 (each curve's
      # lowest after it: 59.98-61.09); test IQM 1.003 [0.997, 1.010] x tuned SDRE. At the margin
      # 0.6 (the second probe with bc_success_fraction=0.6; 636 core-s of IPOPT): the teacher's
      # cost as at 0.5 (72.01 against 73.31: the margin bounds none of its 16 starts), the
      # clone's validation cost 58.26, success 20 of 20: not rerun. With 32 teacher episodes
      # (bc_episodes=32 at 0.5; 1,219 core-s of IPOPT, no fallback, 458 of 114,880 targets
      # clipped): teacher 1.7% below SDRE-alpha on its starts (62.89 against 63.98), the clone's
      # validation cost 58.42, success 20 of 20: more demonstrations do not lower it
      n_timesteps: 1500000
      n_steps: 64
      batch_size: 2048
      learning_rate: 1.411e-3
      n_epochs: 14
      gamma: 0.99908
      gae_lambda: 0.97192
      clip_range: 0.19230
      ent_coef: 1.325e-3
      bc_episodes: 16
      bc_success_fraction: 0.5
  ClimberTransfer-A-v1:         # the -v0 task with the climber checked at every RK4 stage: -v0's entry
    sdre_alpha: 0.0
    ppo:                      # the Optuna search's choice (docs/tuning.md, docs/data/tuning/
      # ppo_ClimberTransfer-A-v1.json: 12 trials, 8 pruned; its 2 errored trials rerun): validation cost 98.8
      # against SDRE-alpha's 321.9 and PD's 451.8 on the same 20 starts. The search over 3
      # seeds with keep_best (ppo_seeds3_ClimberTransfer-A-v1.json: 12 trials, 10 pruned,
      # trial seeds 100-102) chose it again: mean 112.2 (100.5 / 107.2 / 128.9) against
      # SDRE-alpha's 307.7 and PD's 452.0
      n_timesteps: 3000000    # the benchmark runs' budget, 3.3x the search's trials (docs/tuning.md:
                              # the training-budget block)
      learning_rate: 1.632e-3
      n_epochs: 4
      gamma: 0.991525         # the sampled 1-gamma 8.475e-3
      gae_lambda: 0.998443    # the sampled 1-gae_lambda 1.557e-3
      clip_range: 0.29529
      ent_coef: 7.492e-5
    sac:                      # the Optuna search's choice (docs/tuning.md, docs/data/tuning/
      # sac_ClimberTransfer-A-v1.json: 12 trials, 9 pruned): validation cost 234.0 against
      # SDRE-alpha's 321.9 and PD's 451.8 on the same 20 starts; the defaults' own run under
      # the same trial (seed 0, 150k steps, `run_trial` with no overrides): 4,162
      learning_rate: 1.073e-3
      batch_size: 1024
      gamma: 0.98400
      tau: 1.656e-3
  ClimberTransfer-C-v1:         # -v0's entry
    sdre_alpha: 0.0
    ppo:                      # the Optuna search's choice (docs/tuning.md, docs/data/tuning/
      # ppo_ClimberTransfer-C-v1.json: 12 trials, 7 pruned): validation cost 50.6 against
      # SDRE-alpha's 73.0 and PD's 159.2 on the same 20 starts
      n_timesteps: 3000000    # the benchmark runs' budget, 3.3x the search's trials (docs/tuning.md:
                              # the training-budget block)
      learning_rate: 6.540e-4
      n_epochs: 14
      gamma: 0.986041         # the sampled 1-gamma 1.3959e-2
      gae_lambda: 0.975086    # the sampled 1-gae_lambda 2.4914e-2
      clip_range: 0.15144
      ent_coef: 4.436e-3
    sac: {}
  FullOrbit-A-v2:               # the -v1 task with the climber checked at every RK4 stage: -v1's entry
    sdre_alpha: 0.0
    ppo:                      # the choice of the Optuna search over 3 seeds with keep_best
      # (docs/tuning.md, docs/data/tuning/ppo_seeds3_FullOrbit-A-v2.json: 12 trials, 9 pruned,
      # trial seeds 100-102, apart from the benchmark's 0-4): mean validation cost 1,785.8
      # (1,102 / 2,932 / 1,323 by seed) against SDRE-alpha's 1,073 and PD's 969 on the same 20
      # starts; the search did not reach SDRE. The earlier single-seed search's choice
      # (ppo_FullOrbit-A-v2.json: 1,374 on seed 0; learning rate 8.019e-4, 11 epochs, gamma
      # 0.99840, GAE lambda 0.96136, clip 0.17190, entropy 5.599e-5) scored 2,851.2 there
      # Two grids on trial seeds 100-104 at 900k steps (docs/tuning.md,
      # docs/data/tuning/ppo_grid_*_FullOrbit-A-v2.json) replaced the 180-step training episodes
      # by the task's whole 718 and capped a step's cost: mean validation cost 1,483 (3 of 5
      # seeds above SDRE-alpha's 1,073) -> 1,300 with whole episodes (1 of 5) -> 902.9 with the
      # cap too (none; worst 948) (seed 101's first rollout holds a diverged step near the
      # tether's end, cost 1.13e11,
      # after which VecNormalize scaled every reward to ~0 and the run never learnt; capped, it
      # learns). Whole episodes: the free orbit is not time-invariant (its second orbit's states
      # were never trained on); the curves no longer jump between ~900 and ~2,000
      n_timesteps: 3000000    # the benchmark runs' budget, 3.3x the search's trials (docs/tuning.md:
                              # the training-budget block)
      env_kwargs:
        episode_steps: null   # the task's own 718 (two orbits)
      step_cost_cap: 1.0e+5   # training only (agents/rl/cost_cap.py): far above an early-end
                              # penalty (~1e3), far below the diverged step's 1.1e11
                              # (tests/agents/test_cost_cap.py trains into it)
      learning_rate: 2.6443e-4
      n_epochs: 14
      gamma: 0.982481         # the sampled 1-gamma 1.75194e-2
      gae_lambda: 0.941155    # the sampled 1-gae_lambda 5.88446e-2
      clip_range: 0.17190
      ent_coef: 2.4856e-4
    ppo_bc:
      bc_steps: 718           # one whole training episode per copy (the task's ppo trains on
                              # whole episodes)
    ppo_residual:             # the Optuna search (docs/tuning.md, docs/data/tuning/
      # ppo_residual_FullOrbit-A-v2.json: 12 trials, 10 pruned) chose its first point, the
      # task's ppo settings of then (these values, which the benchmark's rows trained with):
      # validation cost 1,143.6 against SDRE-alpha's 1,073 (the residual's own cost at step 0)
      # and PD's 969; every trial's cost rose from SDRE's
      n_timesteps: 900000
      env_kwargs:
        episode_steps: 180
      step_cost_cap: null
      eval_freq: 131072
      keep_best: false
      learning_rate: 8.019e-4
      n_epochs: 11
      gamma: 0.9984
      gae_lambda: 0.96136
      clip_range: 0.1719
      ent_coef: 5.599e-5
    sac:                      # the Optuna search's choice (docs/tuning.md, docs/data/tuning/
      # sac_FullOrbit-A-v2.json: 12 trials of 150k env steps, 8 pruned, trial seed 100, apart
      # from the benchmark's 0-4): validation cost 939.2 against SDRE-alpha's 1,073.1 and PD's
      # 969.4 on the same 20 starts (the defaults' trial: 985.0). On the benchmark's seeds 0-4
      # (150k steps each) these settings cost 1,403 / 2,041 / 1,683 / 1,174 / 1,113 on validation,
      # every held-out curve above SDRE-alpha's throughout and no outlying step cost: the
      # one-seed search's winner does not carry over to other seeds
      learning_rate: 7.235e-4
      batch_size: 1024
      gamma: 0.99461
      tau: 2.666e-3
  FullOrbit-C-v2:               # -v1's entry
    sdre_alpha: 0.0
    ppo:                      # the choice of the Optuna search over 3 seeds with keep_best
      # (docs/tuning.md, docs/data/tuning/ppo_seeds3_FullOrbit-C-v2.json: 12 trials, 6 pruned,
      # trial seeds 100-102): mean validation cost 901.8 (878.5 / 865.2 / 961.5 by seed)
      # against SDRE-alpha's 1,038.7 and PD's 960.5 on the same 20 starts. The earlier
      # single-seed search's choice (ppo_FullOrbit-C-v2.json: 1,059 on seed 0; learning rate
      # 4.430e-4, 14 epochs, gamma 0.983503, GAE lambda 0.994154, clip 0.25835, entropy
      # 1.305e-4) scored 1,128.2 there
      n_timesteps: 3000000    # the benchmark runs' budget, 3.3x the search's trials (docs/tuning.md:
                              # the training-budget block)
      learning_rate: 2.8115e-3
      n_epochs: 3
      gamma: 0.988801         # the sampled 1-gamma 1.11988e-2
      gae_lambda: 0.985750    # the sampled 1-gae_lambda 1.42496e-2
      clip_range: 0.24850
      ent_coef: 3.3169e-4
    ppo_residual:             # the Optuna search's choice (docs/tuning.md, docs/data/tuning/
      # ppo_residual_FullOrbit-C-v2.json: 12 trials, 10 pruned): validation cost 1,046.3 against
      # SDRE-alpha's 1,037.7 (the residual's own cost at step 0) and PD's 960.5 (1,032.1 at its
      # 300k-step milestone); the lowest last evaluation of any trial: 1,037.6, SDRE's. Its
      # budget and selection as the benchmark's rows trained (the task's ppo entry moved on)
      n_timesteps: 900000
      eval_freq: 131072
      keep_best: false
      learning_rate: 1.073e-3
      n_epochs: 3
      gamma: 0.996578         # the sampled 1-gamma 3.4218e-3
      gae_lambda: 0.978058    # the sampled 1-gae_lambda 2.1942e-2
      clip_range: 0.14208
      ent_coef: 3.279e-6
    sac: {}
  RobustLibration-A-v0:          # single envs only (per-episode truth, sensing): SB3's DummyVecEnv
    sdre_alpha: 0.0
    ppo: {vec: dummy}
    sac: {vec: dummy}
  RobustLibration-C-v0:          # single envs only (per-episode truth, sensing): SB3's DummyVecEnv
    sdre_alpha: 0.0
    ppo: {vec: dummy}
    sac: {vec: dummy}
  RobustClimberTransit-A-v0:          # single envs only (per-episode truth, sensing): SB3's DummyVecEnv
    sdre_alpha: 0.0
    ppo: {vec: dummy}
    sac: {vec: dummy}
  RobustClimberTransit-C-v0:          # single envs only (per-episode truth, sensing): SB3's DummyVecEnv
    sdre_alpha: 0.0
    ppo: {vec: dummy}
    sac: {vec: dummy}
  RobustClimberTransfer-A-v0:          # single envs only (per-episode truth, sensing): SB3's DummyVecEnv
    sdre_alpha: 0.0
    ppo: {vec: dummy}
    sac: {vec: dummy}
  RobustClimberTransfer-C-v0:          # single envs only (per-episode truth, sensing): SB3's DummyVecEnv
    sdre_alpha: 0.0
    ppo: {vec: dummy}
    sac: {vec: dummy}
  RobustFullOrbit-A-v0:          # single envs only (per-episode truth, sensing): SB3's DummyVecEnv
    sdre_alpha: 0.0
    ppo: {vec: dummy}
    sac: {vec: dummy}
  RobustFullOrbit-C-v0:          # single envs only (per-episode truth, sensing): SB3's DummyVecEnv
    sdre_alpha: 0.0
    ppo: {vec: dummy}
    sac: {vec: dummy}
  RobustSuppression-A-v0:          # single envs only (per-episode truth, sensing): SB3's DummyVecEnv
    sdre_alpha: 3.646e-6
    ppo: {vec: dummy}
    sac: {vec: dummy}
  RobustSuppression-C-v0:          # single envs only (per-episode truth, sensing): SB3's DummyVecEnv
    sdre_alpha: 3.646e-6
    ppo: {vec: dummy}
    sac: {vec: dummy}
  RobustFullOrbit-A-v1:          # single envs only (per-episode truth, sensing): SB3's DummyVecEnv
    sdre_alpha: 0.0
    ppo: {vec: dummy}
    sac: {vec: dummy}
  RobustFullOrbit-C-v1:          # single envs only (per-episode truth, sensing): SB3's DummyVecEnv
    sdre_alpha: 0.0
    ppo: {vec: dummy}
    sac: {vec: dummy}
  RobustSuppression-A-v1:          # single envs only (per-episode truth, sensing): SB3's DummyVecEnv
    sdre_alpha: 3.646e-6
    ppo: {vec: dummy}
    sac: {vec: dummy}
  RobustSuppression-C-v1:          # single envs only (per-episode truth, sensing): SB3's DummyVecEnv
    sdre_alpha: 3.646e-6
    ppo: {vec: dummy}
    sac: {vec: dummy}
  RobustClimberTransfer-A-v1:          # RobustClimberTransfer-A-v0's entry (single envs only: SB3's DummyVecEnv)
    sdre_alpha: 0.0
    ppo: {vec: dummy}
    sac: {vec: dummy}
  RobustClimberTransfer-C-v1:          # RobustClimberTransfer-C-v0's entry (single envs only: SB3's DummyVecEnv)
    sdre_alpha: 0.0
    ppo: {vec: dummy}
    sac: {vec: dummy}
  RobustFullOrbit-A-v2:          # RobustFullOrbit-A-v1's entry (single envs only: SB3's DummyVecEnv)
    sdre_alpha: 0.0
    ppo: {vec: dummy}
    sac: {vec: dummy}
  RobustFullOrbit-C-v2:          # RobustFullOrbit-C-v1's entry (single envs only: SB3's DummyVecEnv)
    sdre_alpha: 0.0
    ppo: {vec: dummy}
    sac: {vec: dummy}
