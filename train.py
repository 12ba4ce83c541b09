#!/usr/bin/env python
"""Train a PPO or SAC agent (or one guided by SDRE) on a tss-gym task, then compare it with SDRE and zero torque.

rl-baselines3-zoo style::

    python train.py --env tss_gym/Libration-A-v0 --algo sac --timesteps 200000 --seed 0 \
        --n-envs 4 --out runs/sac_LA [--env-kwargs key=value ...] [--hyperparams key=value ...] \
        [--checkpoint-freq 10000] [--resume] [--vec dummy|subproc|native] [--eval-episodes 20] \
        [--eval-freq 65536] [--keep-best | --no-keep-best] [--no-compare]

``--algo``: ``ppo``, ``sac``, or a learner guided by SDRE-alpha at the task's ``sdre_alpha``:
``ppo_residual`` / ``sac_residual`` (action = SDRE + a bounded residual; step 0 is SDRE exactly),
``ppo_bc`` / ``sac_bc`` (behaviour cloning of SDRE's rollouts, then RL). A residual run's
``run.json`` holds its ``residual`` spec; ``load_agent`` of the shipped agent gives the combined
policy.

Hyperparameters: ``agents/rl/hyperparams.yaml`` (defaults per algorithm, then per task), overridden
by ``--hyperparams`` (``learning_rate=1e-3 policy_kwargs.net_arch=[64,64]``). Writes into DIR:
``<algo>_<task>.zip`` (the agent), ``run.json`` (command, seed, steps, wall time, git commit),
``checkpoints/`` (``--resume`` continues from there), ``tb/`` (TensorBoard), and unless
``--no-compare``: ``comparison.md``, ``comparison.json``, ``comparison.png`` (the agent, SDRE and
zero torque on the same held-out initial states; see ``agents/evaluation/``).

Progress: every ``--eval-freq`` env steps (yaml ``eval_freq``; 0 = off) one line with the steps,
the learning time, steps/s, the ETA and the held-out cost of the current deterministic policy on
the validation starts (``run.json``'s ``curve``); a progress bar on a terminal. With
``--keep-best`` (the yaml's default, ``keep_best``) the agent written is the curve's best policy
(rl-zoo's ``best_model``; ``run.json``'s ``selected``), not the last.

``python train.py`` with no arguments is the embedded default: a short PPO run on
tss_gym/Libration-A-v0 (``default_run`` in agents/rl/hyperparams.yaml) that prints the comparison
(the same defaults apply whenever ``--env`` is not given, e.g. ``python train.py --out DIR``).
"""
from __future__ import annotations

import argparse
import shlex
import sys
import time

from agents.evaluation.compare import compare
from agents.evaluation.references import reference_policies
from agents.evaluation.rollout import EVAL_SEED
from agents.rl.config import TrainConfig
from agents.rl.hyperparams import ALGOS, load_hyperparams_file, parse_kv, sdre_alpha_for
from agents.rl.training import Interrupted, acting_policy, train


def build_parser():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[1],
                                 formatter_class=argparse.RawDescriptionHelpFormatter,
                                 epilog=__doc__.split("\n", 2)[2])
    ap.add_argument("--env", default=None, help="Gymnasium ID (default tss_gym/Libration-A-v0)")
    ap.add_argument("--algo", choices=ALGOS, default=None,
                    help="default ppo; ppo_residual / sac_residual: a bounded residual on "
                         "SDRE-alpha; ppo_bc / sac_bc: a warm start from SDRE-alpha's rollouts; "
                         "ppo_shaped / sac_shaped: SDRE-alpha's value as a shaping potential; "
                         "ppo_imitation: a residual on SDRE-alpha cloned from the trajectory "
                         "optimum first")
    ap.add_argument("--timesteps", type=int, default=None,
                    help="total env steps (default: hyperparams.yaml n_timesteps, or the "
                         "default run's length when no argument is given)")
    ap.add_argument("--seed", type=int, default=0, help="training seed in [0, 999]; the run "
                    "resets from its own block of the training range: copy i of invocation k "
                    "from seed x 10^6 + k x n_envs + i (agents.evaluation.seeds); validation and "
                    "test seeds lie above it")
    ap.add_argument("--n-envs", type=int, default=None, help="parallel env copies (yaml n_envs)")
    ap.add_argument("--out", default=None, help="output directory (default runs/<algo>_<task>)")
    ap.add_argument("--env-kwargs", nargs="*", default=[], metavar="KEY=VALUE",
                    help="keyword arguments for gym.make")
    ap.add_argument("--hyperparams", nargs="*", default=[], metavar="KEY=VALUE",
                    help="override hyperparams.yaml entries (dots nest)")
    ap.add_argument("--resume", action="store_true",
                    help="continue from DIR/checkpoints (same step counter, replay buffer, "
                         "normalization statistics)")
    ap.add_argument("--checkpoint-freq", type=int, default=None,
                    help="env steps between checkpoints (default: yaml, else 10000; 0 = only at "
                         "the end)")
    ap.add_argument("--vec", choices=("dummy", "subproc", "native"), default=None,
                    help="vector env: DummyVecEnv, SubprocVecEnv, or tss_gym's batched env "
                         "(default: yaml vec)")
    ap.add_argument("--eval-episodes", type=int, default=None,
                    help="held-out episodes per policy in the final comparison (default 20)")
    ap.add_argument("--eval-freq", type=int, default=None,
                    help="env steps between held-out evaluations printed during training "
                         "(default: yaml eval_freq; 0 = none)")
    ap.add_argument("--keep-best", action=argparse.BooleanOptionalAction, default=None,
                    help="write the policy of the lowest held-out cost during training instead "
                         "of the last (the yaml's keep_best_rule success: of the highest held-out "
                         "success rate, ties by the cost; default: yaml keep_best; needs "
                         "--eval-freq > 0)")
    ap.add_argument("--init-from", default=None, metavar="ZIP",
                    help="start the policy from this agent's weights (same algo, spaces and "
                         "net_arch; e.g. a nominal task's shipped agent, trained further on its robust "
                         "variant); read without unpickling, recorded in run.json")
    ap.add_argument("--no-compare", action="store_true", help="skip the final comparison")
    ap.add_argument("--threads", type=int, default=1,
                    help="torch threads (default 1: on small shared machines more is slower)")
    ap.add_argument("--no-progress", action="store_true",
                    help="no progress bar (there is none when stdout is not a terminal)")
    ap.add_argument("--verbose", type=int, default=0, help="SB3 verbosity")
    return ap


def main(argv=None):
    argv = sys.argv[1:] if argv is None else list(argv)
    args = build_parser().parse_args(argv)
    import torch
    torch.set_num_threads(max(1, args.threads))

    table = load_hyperparams_file()
    # the embedded default run: no --env given (so `python train.py`, or with only --out etc.)
    default_run = args.env is None
    dflt = table.get("default_run", {}) if default_run else {}
    env_id = args.env or dflt.get("env", "tss_gym/Libration-A-v0")
    algo = args.algo or dflt.get("algo", "ppo")
    timesteps = args.timesteps  # None: the yaml's n_timesteps (default_run may set its own)
    if timesteps is None and default_run and dflt.get("timesteps") is not None:
        timesteps = int(dflt["timesteps"])
    eval_episodes = args.eval_episodes or int(dflt.get("eval_episodes", 20))
    task = env_id.split("/")[-1]
    out = args.out or f"runs/{algo}_{task}"
    env_kwargs = parse_kv(args.env_kwargs)
    hyper = {**(dflt.get("hyperparams") or {}), **parse_kv(args.hyperparams)}
    command = "python train.py " + " ".join(shlex.quote(a) for a in argv)

    print(f"training {algo.upper()} on {env_id} -> {out}  (torch threads {args.threads})",
          flush=True)
    t0 = time.time()
    config = TrainConfig(env_id, algo, timesteps, args.seed, out, n_envs=args.n_envs,
                         env_kwargs=env_kwargs, hyperparams=hyper, resume=args.resume,
                         checkpoint_freq=args.checkpoint_freq, vec=args.vec,
                         progress_bar=not args.no_progress and sys.stdout.isatty(),
                         verbose=args.verbose, command=command, eval_freq=args.eval_freq,
                         eval_episodes=eval_episodes, keep_best=args.keep_best,
                         init_from=args.init_from)
    try:
        model, info = train(config)
    except Interrupted as e:
        print(e, flush=True)
        raise SystemExit(130)
    print(f"trained to {info['num_timesteps']} steps: this invocation {time.time() - t0:.0f} s, "
          f"learning over all invocations {info['wall_s']:.0f} s -> {out}/{info['model']}",
          flush=True)
    if info.get("selected"):
        sel = info["selected"]
        success = f", success {sel['success']:.0%}" if "success" in sel else ""
        print(f"the agent is the policy at {sel['steps']:,} steps by the rule '{sel['rule']}' "
              f"({sel['cost']:.4g}{success} on its validation starts)", flush=True)
    if args.no_compare:
        return info
    # a residual run acts with its base plus the residual
    policies = [(algo.upper(), acting_policy(model, info))]
    # evaluated on the task as the command line defines it (not the yaml's training-only
    # env_kwargs such as shorter training episodes)
    eval_kwargs = info["task_env_kwargs"]
    policies += reference_policies(env_id, eval_kwargs, alpha=sdre_alpha_for(env_id))
    _, md, png = compare(policies, env_id, out, eval_episodes, EVAL_SEED, eval_kwargs,
                         stem="comparison", command=command)
    print()
    print(f"## {env_id}: {algo.upper()} ({info['num_timesteps']} steps, seed {args.seed}) vs "
          "SDRE vs zero torque")
    print(md)
    print(f"\nwritten: {out}/comparison.md, {out}/comparison.json, {png}")
    return info


if __name__ == "__main__":
    main()
