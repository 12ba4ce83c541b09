"""The measurements behind the reference tables of ``docs/envs.md``.

Run ``.venv/bin/python -m studies.env_measurements`` from the repository root (about a minute on
one core). It prints

- env.step throughput (steps/s, one env, zero action, no rendering) of every ID (machine-dependent:
  printed only, never written to a page; ``--no-throughput`` skips it);
- the RK4 energy and angular-momentum drift of FullOrbit-A/C from the paper's section 4.1 state
  with zero action (substeps 1, 2, 4), until the climber reaches a tether end;
- the episode cost (minus the return) of zero torque and of the PD law
  (:class:`agents.baselines.PDPolicy` with its default gains) on the default start distribution
  (seeds 0-4), for every ID.

``--docs`` also writes the drift and the costs to ``docs/data/env_measurements.json``, from which
``python docs/_scripts/envs.py`` writes the ``envs-measured`` block of ``docs/envs.md`` (that
script reads the task tables from the registered envs themselves).
"""
from __future__ import annotations

import argparse
import inspect
import json
import time
from pathlib import Path

import gymnasium as gym
import numpy as np

import tss_gym
from agents.control.baselines import PDPolicy
from tss_gym.dynamics.kinematics import angular_momentum_of, energy_of

DATA = Path(__file__).resolve().parents[1] / "docs" / "data" / "env_measurements.json"


def episode_cost(env_id: str, make_policy, seed: int, **kwargs) -> tuple[float, str | None]:
    """(minus the return, termination reason) of one episode; ``make_policy(env)`` builds a policy
    with SB3's ``predict`` (e.g. :class:`~agents.baselines.PDPolicy`), None: zero action."""
    env = gym.make(env_id, **kwargs)
    policy = None if make_policy is None else make_policy(env)
    obs, _ = env.reset(seed=seed)
    total = 0.0
    while True:
        a = np.zeros(env.action_space.shape) if policy is None else policy.predict(obs)[0]
        obs, r, terminated, truncated, info = env.step(a)
        total -= r
        if terminated or truncated:
            env.close()
            return total, info["termination"]


def steps_per_second(env_id: str, n: int = 2000, **kwargs) -> float:
    env = gym.make(env_id, **kwargs).unwrapped  # the env itself, no checker wrappers
    env.reset(seed=0)
    zero = np.zeros(env.action_space.shape)
    for _ in range(20):  # compile / warm up
        env.step(zero)
    env.reset(seed=0)
    done, t = 0, time.perf_counter()
    while done < n:
        _, _, te, tr, _ = env.step(zero)
        done += 1
        if te or tr:
            env.reset()
    return n / (time.perf_counter() - t)


def free_flight_drift(formulation: str, substeps: int = 2):
    """Zero action from the section 4.1 state: (steps, termination, max |E - E0| / |E0|,
    max |H - H0| / |H0|) over the episode, from ``info['positions']``/``['velocities']``."""
    env = gym.make(f"tss_gym/FullOrbit-{formulation}-v0", substeps=substeps).unwrapped
    _, info = env.reset(options={"state": env.model.initial_state()})
    p = env.params
    E0 = energy_of(info["positions"], info["velocities"], p)
    H0 = angular_momentum_of(info["positions"], info["velocities"], p)
    dE = dH = 0.0
    n = 0
    while True:
        _, _, te, tr, info = env.step(np.zeros(3))
        n += 1
        if te or tr:
            break
        dE = max(dE, abs(energy_of(info["positions"], info["velocities"], p) - E0) / abs(E0))
        dH = max(dH, abs(angular_momentum_of(info["positions"], info["velocities"], p) - H0) / abs(H0))
    return n, info["termination"], dE, dH


SEEDS = range(5)
SUBSTEPS = (1, 2, 4)


def measure_costs() -> dict:
    """{env_id: {"zero" | "pd": (mean cost, episodes that ended early)}} over :data:`SEEDS`."""
    res = {}
    for env_id in tss_gym.ENV_IDS:
        res[env_id] = {}
        for who, pol in (("zero", None), ("pd", PDPolicy)):
            runs = [episode_cost(env_id, pol, s) for s in SEEDS]
            res[env_id][who] = (float(np.mean([c for c, _ in runs])),
                                sum(w is not None for _, w in runs))
    return res


def measure_drift() -> dict:
    """{formulation: {substeps: (steps, termination, max dE/E0, max dH/H0)}}."""
    return {f: {sub: free_flight_drift(f, sub) for sub in SUBSTEPS} for f in "AC"}


def pd_gains() -> dict:
    """The PD law's default gains (``PDPolicy``'s keyword defaults), as the page quotes them."""
    sig = inspect.signature(PDPolicy.__init__).parameters
    return {k: sig[k].default for k in ("kp", "kd", "kp_l", "kd_l")}


def docs_data(costs: dict, drift: dict) -> dict:
    """The JSON of ``docs/data/env_measurements.json``."""
    return {"seeds": list(SEEDS), "substeps": list(SUBSTEPS), "pd_gains": pd_gains(),
            "costs": {e: {w: list(v) for w, v in c.items()} for e, c in costs.items()},
            "drift": {f: {str(sub): list(v) for sub, v in d.items()} for f, d in drift.items()}}


def main(argv=None):
    ap = argparse.ArgumentParser(prog="python -m studies.env_measurements",
                                 description=__doc__.split("\n")[0])
    ap.add_argument("--docs", action="store_true",
                    help=f"write the measurements to {DATA.relative_to(DATA.parents[2])} "
                         "(python docs/_scripts/envs.py writes the pages)")
    ap.add_argument("--no-throughput", action="store_true", help="skip the env.step timing")
    args = ap.parse_args(argv)
    if not args.no_throughput:
        print("env.step throughput (zero action, unwrapped env, one core):")
        for env_id in tss_gym.ENV_IDS:
            print(f"  {env_id:32s} {steps_per_second(env_id):8.0f} steps/s")
    drift = measure_drift()
    print("FullOrbit, zero action from the section 4.1 state (until the climber limit):")
    for f in "AC":
        for sub in SUBSTEPS:
            n, why, dE, dH = drift[f][sub]
            print(f"  {f} substeps={sub}: {n} steps ({why}), max|dE|/|E0| = {dE:.2e}, "
                  f"max|dH|/|H0| = {dH:.2e}")
    costs = measure_costs()
    print(f"Episode cost (minus the return), seeds {SEEDS[0]}-{SEEDS[-1]}, default kwargs: "
          "zero torque vs PD:")
    for env_id, c in costs.items():
        (zc, ends), (dc, _) = c["zero"], c["pd"]
        print(f"  {env_id:32s} zero {zc:9.1f} ({ends}/{len(SEEDS)} ended early)   PD {dc:8.1f}   "
              f"ratio {zc / dc:5.1f}")
    if args.docs:
        DATA.parent.mkdir(parents=True, exist_ok=True)
        DATA.write_text(json.dumps(docs_data(costs, drift), indent=1) + "\n")
        print(f"{DATA} written; python docs/_scripts/envs.py rewrites the pages")


if __name__ == "__main__":
    main()
