"""The optimum of Suppression among the episodes that succeed, against the env's own optimum.

Suppression scores a cost and, separately, a success criterion (the last orbit's angles below
``success_angle``, 0.1 deg). The env's own optimum (``solve_optimal``, the benchmark's ``optimal``
rows) minimises the cost alone and may end the episode above that angle; the benchmark's goal on
Suppression asks for both. Per test episode of the optimum's (the first ``--episodes`` test
starts), this study solves

- ``free``: the env's optimum (``solve_optimal(env, seed)``);
- ``success``: the optimum whose last orbit stays inside the success window
  (``success_fraction=1``);
- ``margin``: the same with the window at ``--fraction`` of the success angle (the imitation
  learner's teacher, ``bc_success_fraction`` of ``ppo_imitation``),

and plays SDRE-alpha at the yaml's ``sdre_alpha`` (the residual learners' base) on the same start.
Resumable per episode (the JSON is rewritten after each)::

    python -m studies.success_optimum                 # docs/data/success_optimum.json
    python docs/_scripts/optimal.py                   # the block of docs/optimal.md
"""
from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT / "docs" / "data" / "success_optimum.json"
TASKS = ("tss_gym/Suppression-A-v1", "tss_gym/Suppression-C-v1")


def _episode(env, seed: int, alpha: float, fraction: float) -> dict:
    from agents.control.mpc.optimal import replay, solve_optimal
    from agents.control.sdre.policy import SDREPolicy

    u = env.unwrapped
    nodes = u.rules.success_steps

    def angle(states) -> float:  # the success rule's last-orbit angle, deg
        s = np.asarray(states)[-nodes:][:, list(u.task.angle_index)]
        return float(np.degrees(np.abs(s).max()))

    out = {"reset_seed": int(seed)}
    _, info = env.reset(seed=seed)
    cost, _, states, term = replay(env, np.array(info["state"]), info.get("target"),
                                   policy=SDREPolicy(env, alpha=alpha))
    out["sdre_alpha"] = {"cost": float(cost), "last_orbit_deg": angle(states),
                         "terminated": bool(term)}
    for name, f in (("free", None), ("success", 1.0), ("margin", fraction)):
        t0 = time.process_time()
        r = solve_optimal(env, seed=seed, use_ppo=False, success_fraction=f)
        out[name] = {"success_fraction": f, "cost": float(r.cost), "status": r.status,
                     "fallback": bool(r.fallback), "last_orbit_deg": angle(r.states),
                     "cpu_s": round(time.process_time() - t0, 2)}
    return out


def main(argv=None) -> int:
    import gymnasium as gym

    import tss_gym  # noqa: F401
    from agents.evaluation.seeds import TEST
    from agents.rl.hyperparams import sdre_alpha_for

    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--env", nargs="+", default=list(TASKS))
    ap.add_argument("--episodes", type=int, default=5, help="the first test starts (default 5, "
                    "the benchmark's optimum episodes)")
    ap.add_argument("--fraction", type=float, default=0.75,
                    help="the margin solve's success_fraction (default 0.75)")
    ap.add_argument("--out", type=Path, default=DATA)
    a = ap.parse_args(argv)
    data = json.loads(a.out.read_text()) if a.out.exists() else {}
    data.setdefault("command", "python -m studies.success_optimum")
    data.setdefault("tasks", {})
    for env_id in a.env:
        env = gym.make(env_id)
        alpha = sdre_alpha_for(env_id)
        rec = data["tasks"].setdefault(env_id, {"sdre_alpha": alpha, "episodes": []})
        if rec["sdre_alpha"] != alpha or any(e["margin"]["success_fraction"] != a.fraction
                                             for e in rec["episodes"]):
            raise SystemExit(f"{a.out}: {env_id}'s episodes were solved with another alpha or "
                             "fraction; remove them or pass the same")
        done = {e["reset_seed"] for e in rec["episodes"]}
        for seed in TEST.seeds(a.episodes):
            if seed in done:
                continue
            rec["episodes"].append(_episode(env, seed, alpha, a.fraction))
            e = rec["episodes"][-1]
            print(env_id, seed, {k: round(e[k]["cost"], 2) for k in ("sdre_alpha", "free",
                                                                       "success", "margin")},
                  flush=True)
            a.out.parent.mkdir(parents=True, exist_ok=True)
            a.out.write_text(json.dumps(data, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
