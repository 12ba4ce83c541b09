"""Score saved agents against SDRE, zero torque, PD, MPC and the optimum on held-out starts:
``python -m agents.evaluate``.

Command line::

    python -m agents.evaluate --env tss_gym/Libration-A-v0 \\
        --agents agents/pretrained/ppo_Libration-A-v0.zip agents/pretrained/sac_Libration-A-v0.zip \\
        --sdre --zero --pd --episodes 20 --out results/eval

writes ``OUT/<task>.md`` (the table), ``OUT/<task>.json`` (every result and the command) and
``OUT/<task>.png`` (libration angles and torques of every policy on held-out case 0).
``python docs/_scripts/agents_page.py`` puts the tables of ``agents/pretrained/eval/*.json`` into
docs/agents.md and the README. The functions are in :mod:`agents.evaluation` (metrics:
:mod:`agents.evaluation.rollout`).
"""
from __future__ import annotations

import argparse
import math
import shlex
import sys
from pathlib import Path

from agents.evaluation.compare import compare
from agents.evaluation.envs import make_env
from agents.evaluation.loading import load_agent
from agents.evaluation.references import reference_policies
from agents.evaluation.rollout import EVAL_SEED
from agents.rl.hyperparams import parse_kv, sdre_alpha_for


def build_parser():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--env", required=True, help="Gymnasium ID, e.g. tss_gym/Libration-A-v0")
    ap.add_argument("--agents", nargs="*", default=[], help="SB3 zip files (ppo_*/sac_*)")
    ap.add_argument("--sdre", action="store_true", help="include SDREPolicy")
    ap.add_argument("--alpha", type=float, nargs="+", default=None,
                    help="SDRE alpha(s), 1/s, one SDRE row each (default: agents/rl/hyperparams."
                         "yaml's sdre_alpha, else 0)")
    ap.add_argument("--zero", action="store_true", help="include zero torque")
    ap.add_argument("--pd", action="store_true",
                    help="include the PD law at its default gains (agents.PDPolicy)")
    ap.add_argument("--pd-scales", type=float, nargs=2, default=None, metavar=("KP", "KD"),
                    help="a PD row with the default gains scaled (proportional x KP, derivative "
                         "x KD; both > 0), e.g. the benchmark's tuned PD "
                         "(agents/pretrained/rerun/pd_tuning.json)")
    ap.add_argument("--mpc", type=int, nargs="*", default=[], metavar="HORIZON",
                    help="MPCPolicy rows, one per horizon (control intervals); needs casadi")
    ap.add_argument("--mpc-episodes", type=int, default=None, metavar="N",
                    help="evaluate the MPC rows on the first N episodes only (default: all)")
    ap.add_argument("--optimal", type=int, default=0, metavar="N",
                    help="add the open-loop optimum (agents.control.mpc.optimal) on the first N "
                         "episodes and the gap-to-optimal column; needs casadi (slow: see "
                         "docs/optimal.md)")
    ap.add_argument("--episodes", type=int, default=20)
    ap.add_argument("--seed", type=int, default=EVAL_SEED, help="first held-out reset seed")
    ap.add_argument("--env-kwargs", nargs="*", default=[], metavar="KEY=VALUE")
    ap.add_argument("--out", default="results/eval")
    ap.add_argument("--threads", type=int, default=1, help="torch threads (default 1)")
    return ap


def main(argv=None):
    argv = sys.argv[1:] if argv is None else list(argv)
    ap = build_parser()
    args = ap.parse_args(argv)
    import torch
    torch.set_num_threads(args.threads)
    env_kwargs = parse_kv(args.env_kwargs)
    policies = []
    for path in args.agents:
        if not Path(path).exists():
            ap.error(f"--agents: {path} does not exist")
        policies.append((Path(path).stem.split("_")[0].upper(), load_agent(path)))
    alphas = [sdre_alpha_for(args.env)] if args.alpha is None else args.alpha
    if args.pd_scales is not None and not all(math.isfinite(v) and v > 0 for v in args.pd_scales):
        ap.error(f"--pd-scales {' '.join(map(str, args.pd_scales))}: both scales must be real "
                 "numbers > 0")
    policies += reference_policies(args.env, env_kwargs, sdre=args.sdre, zero=args.zero,
                                   alpha=alphas, pd=args.pd, pd_scales=args.pd_scales)
    if args.mpc:
        from agents.control.mpc.mpc import MPCPolicy  # casadi: the optional 'control' extra
        menv = make_env(args.env, env_kwargs)
        a = float(alphas[0])
        w = menv.unwrapped.params.orbit_rate
        for h in args.mpc:
            lab = f"{a / w:.3g} omega0" if a else "0"
            policies.append((f"MPC (horizon {h}, alpha={lab})", MPCPolicy(menv, horizon=h, alpha=a)))
    if not policies:
        ap.error("nothing to evaluate: give --agents and/or --sdre/--zero/--pd/--mpc")
    slow = ({lab: args.mpc_episodes for lab, _ in policies if lab.startswith("MPC")}
            if args.mpc_episodes else None)
    command = "python -m agents.evaluate " + " ".join(shlex.quote(a) for a in argv)
    results, table, png = compare(policies, args.env, args.out, args.episodes, args.seed,
                                  env_kwargs, optimal_episodes=args.optimal, episodes_for=slow,
                                  command=command)
    for label, pol in policies:
        if hasattr(pol, "stats"):
            print(f"{label}: {dict(pol.stats)}, IPOPT {pol.solve_time:.1f} s")
    print(table)
    return results


if __name__ == "__main__":
    main()
