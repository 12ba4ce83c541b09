"""Probes of residual PPO on Suppression-A-v1: does any setting keep SDRE-alpha's cost, or lower it?

The residual learner (``--algo ppo_residual``: action = SDRE-alpha + 0.3 x a bounded residual,
the residual's last layer zero and the critic warmed up with the actor frozen, so step 0 is SDRE
exactly) rose from SDRE-alpha's validation cost in every trial of its search
(``docs/data/tuning/ppo_residual_Suppression-A-v1.json``). Each probe here changes one suspected
cause against the same base settings (seed 0, 800,000 env steps, the critic alone for the first
300,000, the held-out cost on the 20 validation starts every evaluation):

- the learning rate (3e-5, 1e-4, 3e-4);
- the residual's bound (0.1 instead of 0.3 of the torque limit);
- the discount: gamma = 1, the task's own undiscounted, exponentially weighted cost (SDRE-alpha
  is the local optimum of that cost, not of a discounted one);
- rollouts of whole episodes on 8 copies (3,590 steps each), so an update sees every phase of the
  ten-orbit episode, not a 64-step window that every copy shares;
- a smaller exploration noise (log std -3 instead of -1.5).

It also measures what exploring costs: the untrained residual's stochastic policy (SDRE-alpha plus
the Gaussian residual the learner samples from) against SDRE-alpha on the first validation
starts. Resumable: a probe whose run directory holds a finished ``run.json`` is read, not
trained again::

    python -m studies.residual_probes             # every probe, then docs/data/residual_probes.json
    python docs/_scripts/residual_probes.py       # the block of docs/tuning.md
"""
from __future__ import annotations

import argparse
import json
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT / "docs" / "data" / "residual_probes.json"
RUNS = ROOT / "runs" / "residual_probes"
ENV_ID = "tss_gym/Suppression-A-v1"
ALGO = "ppo_residual"
STEPS = 800_000
WARMUP = 300_000
#: probe name -> (what it changes, train.py arguments beyond the common ones)
PROBES = {
    "lr3e-5": ("learning rate 3e-5", ["--hyperparams", "learning_rate=3e-5"]),
    "lr1e-4_scale0.1": ("learning rate 1e-4, residual bound 0.1",
                        ["--hyperparams", "learning_rate=1e-4", "residual_scale=0.1"]),
    "gamma1_lr1e-4": ("gamma 1, GAE lambda 0.95, learning rate 1e-4",
                      ["--hyperparams", "learning_rate=1e-4", "gamma=1.0", "gae_lambda=0.95"]),
    "gamma1_lr3e-4": ("gamma 1, GAE lambda 0.95, learning rate 3e-4",
                      ["--hyperparams", "learning_rate=3e-4", "gamma=1.0", "gae_lambda=0.95"]),
    "whole_episodes": ("8 copies x 3,590-step rollouts (whole episodes), batch 3,590, "
                       "learning rate 1e-4",
                       ["--n-envs", "8", "--eval-freq", "57440", "--hyperparams", "n_steps=3590",
                        "batch_size=3590", "learning_rate=1e-4"]),
    "log_std-3": ("exploration log std -3, learning rate 1e-4",
                  ["--hyperparams", "learning_rate=1e-4", "policy_kwargs.log_std_init=-3.0"]),
}
#: validation starts of the exploration-cost measurement
NOISE_EPISODES = 8


def probe_command(name: str) -> list[str]:
    """The ``train.py`` arguments of probe ``name`` (its run directory under :data:`RUNS`)."""
    extra = list(PROBES[name][1])
    common = ["--env", ENV_ID, "--algo", ALGO, "--seed", "0", "--timesteps", str(STEPS),
              "--no-compare", "--no-progress", "--out", str(RUNS / name)]
    if "--eval-freq" not in extra:
        common += ["--eval-freq", "65536"]
    if "--hyperparams" in extra:  # the warm-up joins the probe's own overrides
        i = extra.index("--hyperparams") + 1
        extra[i:i] = [f"warmup_steps={WARMUP}"]
    else:
        extra += ["--hyperparams", f"warmup_steps={WARMUP}"]
    return common + extra


def run_probe(name: str) -> dict:
    """Probe ``name``'s record: trained by ``train.py`` unless its run finished before."""
    run = RUNS / name / "run.json"
    if not (run.is_file() and json.loads(run.read_text()).get("num_timesteps", 0) >= STEPS):
        cmd = [sys.executable, str(ROOT / "train.py")] + probe_command(name)
        print("$ python train.py " + " ".join(cmd[2:]), flush=True)
        subprocess.run(cmd, cwd=ROOT, check=True)
    info = json.loads(run.read_text())
    return {"changes": PROBES[name][0], "command": "python train.py " + " ".join(
                str(a) for a in probe_command(name)).replace(str(ROOT) + "/", ""),
            "curve": [[int(p["steps"]), float(p["cost"])] for p in info["curve"]],
            "num_timesteps": int(info["num_timesteps"]), "cpu_s": info.get("cpu_s"),
            "eval_cpu_s": info.get("eval_cpu_s"), "git_commit": info.get("git_commit")}


def exploration_cost(n_episodes: int = NOISE_EPISODES, seed: int = 0) -> dict:
    """SDRE-alpha against SDRE-alpha plus the untrained residual's exploration (the learner's
    residual ``clip(N(0, exp(log_std_init)))`` times its bound, the sum clipped to the action box)
    on the first ``n_episodes`` validation starts: mean costs."""
    import gymnasium as gym

    import tss_gym  # noqa: F401
    from agents.control.residual import DEFAULT_SCALE, combine
    from agents.control.sdre.policy import SDREPolicy
    from agents.evaluation.rollout import evaluate_policy_on
    from agents.evaluation.seeds import VALIDATION
    from agents.rl.hyperparams import get_hyperparams, sdre_alpha_for

    hp = get_hyperparams(ENV_ID, ALGO)
    std = float(np.exp(hp["policy_kwargs"]["log_std_init"]))
    scale = float(hp.get("residual_scale", DEFAULT_SCALE))
    base = SDREPolicy(gym.make(ENV_ID), alpha=sdre_alpha_for(ENV_ID))
    rng = np.random.default_rng(seed)

    class Exploring:
        def predict(self, obs, state=None, episode_start=None, deterministic=True):
            a, _ = base.predict(obs)
            r = np.clip(rng.normal(0.0, std, size=np.shape(a)), -1.0, 1.0)
            return combine(a, r, scale), None

    costs = {name: evaluate_policy_on(p, ENV_ID, n_episodes, VALIDATION.start)["cost"]["mean"]
             for name, p in (("sdre_alpha", base), ("exploring", Exploring()))}
    return {"episodes": n_episodes, "first_seed": VALIDATION.start, "residual_std": std,
            "residual_scale": scale, "noise_seed": seed, **costs}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--only", nargs="*", choices=sorted(PROBES), default=sorted(PROBES))
    a = ap.parse_args(argv)
    data = json.loads(DATA.read_text()) if DATA.is_file() else {}
    t = time.time()
    probes = dict(data.get("probes", {}))
    for name in a.only:
        probes[name] = run_probe(name)
        print(f"{name}: held-out cost {probes[name]['curve'][0][1]:.1f} at step 0, "
              f"{probes[name]['curve'][-1][1]:.1f} at {probes[name]['num_timesteps']:,}")
    data = {"env_id": ENV_ID, "algo": ALGO, "timesteps": STEPS, "warmup_steps": WARMUP,
            "seed": 0, "probes": {k: probes[k] for k in sorted(probes)},
            "exploration": exploration_cost()}
    DATA.write_text(json.dumps(data, indent=1) + "\n")
    print(f"wrote {DATA.relative_to(ROOT)} ({time.time() - t:.0f} s); "
          "python docs/_scripts/residual_probes.py writes its block of docs/tuning.md")
    return 0


if __name__ == "__main__":
    sys.exit(main())
