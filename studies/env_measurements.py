"""The facts and measurements behind the task tables of the README and ``docs/envs.md``.

Run ``.venv/bin/python -m tss_gym.envs._measure`` (about a minute on one core). It prints

- env.step throughput (steps/s, one env, zero action, no rendering) of every ID;
- the RK4 energy and angular-momentum drift of FullOrbit-A/C from the paper's section 4.1 state
  with zero action (substeps 1, 2, 4), until the climber reaches a tether end;
- the episode cost (minus the return) of zero torque and of :func:`pd_policy` on the default start
  distribution (seeds 0-4), for every ID.

``--docs`` also writes, read from the registered envs themselves (spaces, ``TaskSpec``, the
constructors' defaults) and from the measurements above (throughput excepted: the speed tables
of ``docs/speed.md`` come from ``benchmarks/run.py``):

- the README's ``tasks`` block (one row per task: state, action, horizon, what is controlled);
- ``docs/envs.md``'s ``envs-tasks`` block (observation components and bounds, keyword defaults)
  and ``envs-measured`` block (zero torque vs PD cost, FullOrbit's RK4 drift).
"""
from __future__ import annotations

import argparse
import math
import time

import gymnasium as gym
import numpy as np

from ..dynamics.kinematics import angular_momentum_of, energy_of


def pd_policy(env, obs, kp: float = 0.5, kd: float = 0.5, kp_l: float = 1.0, kd_l: float = 2.0):
    """A simple PD law in the scaled error of the task (no tuning beyond order-one gains):
    ``a_k = -kp e_theta_k - kd e_theta_k_dot`` per angle and, where the climber is actuated,
    ``a_l = -kp_l e_l1 - kd_l e_l1_dot``; clipped to [-1, 1]. It uses only the observation."""
    task = env.unwrapped.task
    t, x = task.decode(obs)
    e = task.error(t, x, task.decode_target(obs))
    (i1, i2), (j1, j2) = task.angle_index, task.rate_index
    a = [-kp * e[i1] - kd * e[j1], -kp * e[i2] - kd * e[j2]]
    if task.n_act == 3:
        i, j = task.climber_index
        a.append(-kp_l * e[i] - kd_l * e[j])
    return np.clip(np.array(a), -1.0, 1.0)


def episode_cost(env_id: str, policy, seed: int, **kwargs) -> tuple[float, str | None]:
    """(minus the return, termination reason) of one episode; ``policy(env, obs)`` or None (zero)."""
    env = gym.make(env_id, **kwargs)
    obs, _ = env.reset(seed=seed)
    total = 0.0
    while True:
        a = np.zeros(env.action_space.shape) if policy is None else policy(env, obs)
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


def _tasks() -> list[str]:
    """The registered tasks in registration order (each has an -A- and a -C- ID)."""
    import tss_gym

    out = []
    for env_id in tss_gym.ENV_IDS:
        task = env_id.split("/")[1].rsplit("-", 2)[0]
        if task not in out:
            out.append(task)
    return out


def _ids(task: str) -> tuple[str, str]:
    return f"tss_gym/{task}-A-v0", f"tss_gym/{task}-C-v0"


def _controlled(task: str, env) -> str:
    """What a policy controls in ``task``, with the numbers read from the env."""
    u = env.unwrapped
    if task == "Libration":
        return (f"librations to zero, climber fixed at {u.model.l1(0.0, None) / 1e3:,.0f} km "
                "(the paper's section 5)")
    if task == "ClimberTransit":
        prof = u.model.profile
        return (f"librations to zero while the climber moves by the paper's profile, "
                f"{prof.l_start / 1e3:,.0f} -> {prof.l_end / 1e3:,.0f} km (section 4.3)")
    if task not in ("ClimberTransfer", "FullOrbit"):
        return (type(u).__doc__ or task).strip().splitlines()[0].rstrip(".")
    lo, hi = u.target_range
    where = (f"a random target in [{lo:g} L, {hi:g} L]" if lo != hi else f"{lo:g} L")
    if task == "ClimberTransfer":
        return f"librations to zero and the actuated climber to {where} (beyond the paper)"
    return (f"librations and the actuated climber (to {where}) on a free orbit; "
            "`r`, `nu` free, not regulated (sections 4.1-4.2)")


def _dynamics(env) -> str:
    m = env.unwrapped.model
    if getattr(m, "full_state", False):
        return "full 5-DOF model, free orbit"
    return f"circular orbit (reduced), climber {m.climber}"


def tasks_block() -> str:
    """README ``tasks`` block: one row per task (A and C share the row)."""
    rows = ["| IDs | dynamics | state | observation | action (`Box(-1, 1)`, scaled to) | horizon "
            "| what is controlled |",
            "| --- | --- | ---: | ---: | --- | --- | --- |"]
    for task in _tasks():
        ids = _ids(task)
        env = gym.make(ids[0])
        u, t = env.unwrapped, env.unwrapped.task
        names = ("Q_r", "Q_nu", "Q_theta1", "Q_theta2", "Q_l1")
        force_names = [names[i] if t.model.state_dim == 10 else names[2:][i] for i in t.force_index]
        acts = ", ".join(f"`{n}` ±{lim / 1e6:g} MN m" if "theta" in n else f"`{n}` ±{lim:g} N"
                         for n, lim in zip(force_names, t.force_limits))
        orbits = u.episode_steps * u.dt * t.omega0 / (2 * math.pi)
        horizon = f"{u.episode_steps} x {u.dt:g} s ({orbits:.1f} orbits)"
        rows.append(f"| `{ids[0]}`, `{ids[1]}` | {_dynamics(env)} | {t.model.state_dim} | "
                    f"{env.observation_space.shape[0]} | {acts} | {horizon} | "
                    f"{_controlled(task, env)} |")
        env.close()
    return ("Generated by `python -m tss_gym.envs._measure --docs` from the registered envs. "
            "`-A-` / `-C-`: the formulation (angles measured at satellite A or at the mass centre C).\n\n"
            + "\n".join(rows))


def _keyword_values(u) -> dict:
    """The effective value of each keyword argument in an env made with none (``u`` unwrapped),
    formatted with its unit; read from the env, not from its constructor's signature."""
    t = u.task
    lim = t.force_limits
    out = {"torque_limit": f"{lim[0] / 1e6:g} MN m per angle",
           "climber_force_limit": f"{lim[2]:g} N" if len(lim) == 3 else None,
           "dt": f"{u.dt:g} s",
           "substeps": f"{t.substeps} (RK4 step {u.dt / t.substeps:g} s)",
           "episode_steps": f"{u.episode_steps} "
                            f"({u.episode_steps * u.dt * t.omega0 / (2 * math.pi):.2g} orbits)",
           "init_angle": f"{math.degrees(u.init_angle):g} deg",
           "init_rate": f"{u.init_rate:g} (times omega0)",
           "angle_bound": "None" if u.angle_bound is None else f"{math.degrees(u.angle_bound):g} deg",
           "Q": "diag(" + ", ".join(f"{q:g}" for q in np.diag(t.Q)) + ")",
           "R": "diag(" + ", ".join(f"{r:g}" for r in np.diag(t.R)) + ")"}
    if getattr(u, "target_range", None) is not None:
        lo, hi = u.target_range
        out["target_range"] = f"({lo:g}, {hi:g}) L"
    if getattr(u.model, "climber", None) == "fixed":
        out["l1_fixed"] = f"{u.model.l1(0.0, None) / 1e3:,.0f} km"
    if getattr(u.model, "climber", None) == "prescribed":
        prof = u.model.profile
        out["profile"] = (f"`ClimberProfile()`: {prof.l_start / 1e3:,.0f} -> "
                          f"{prof.l_end / 1e3:,.0f} km")
    return {k: v for k, v in out.items() if v is not None}


def envs_tasks_block() -> str:
    """``docs/envs.md`` ``envs-tasks`` block: observations and keyword defaults."""
    out = ["Generated by `python -m tss_gym.envs._measure --docs` from the registered envs "
           "(`task.obs_names`, the observation `Box`, the values of an env made without keywords); "
           "the A and C envs of a task have the same layout.", ""]
    tasks = _tasks()
    envs = {task: gym.make(_ids(task)[0]) for task in tasks}
    out += ["**Observations** (float32; component: bounds of the `Box`, values are clipped to it):", ""]
    for task, env in envs.items():
        t = env.unwrapped.task
        lo, hi = env.observation_space.low, env.observation_space.high
        parts = [f"`{n}` [{a:g}, {b:g}]" for n, a, b in zip(t.obs_names, lo, hi)]
        out.append(f"- {task}: " + ", ".join(parts))
    values = {task: _keyword_values(env.unwrapped) for task, env in envs.items()}
    keys = []
    for v in values.values():
        keys += [k for k in v if k not in keys]
    out += ["", "**Keyword arguments and their defaults** (`gym.make(ID, **kwargs)`; also "
            "`params` = `TSSParams.for_formulation(formulation)` and `render_mode` = None, "
            "`\"rgb_array\"` or `\"human\"`; a blank: the task has no such keyword). `Q`, `R` "
            "take a scalar, a diagonal or a matrix:", "",
            "| keyword | " + " | ".join(tasks) + " |",
            "| --- |" + " --- |" * len(tasks)]
    for k in keys:
        out.append(f"| `{k}` | " + " | ".join(values[t].get(k, "") for t in tasks) + " |")
    for env in envs.values():
        env.close()
    return "\n".join(out)


def measured_block(costs: dict, drift: dict) -> str:
    """``docs/envs.md`` ``envs-measured`` block from :func:`measure_costs` and
    :func:`measure_drift`."""
    out = ["Generated by `python -m tss_gym.envs._measure --docs`.", "",
           f"Mean episode cost (minus the return) over reset seeds {SEEDS[0]}-{SEEDS[-1]}, default "
           "kwargs, zero action vs `tss_gym.envs._measure.pd_policy` (`a = -0.5 e_theta - 0.5 e_theta_dot` per angle "
           "on the scaled errors, `-e_l1 - 2 e_l1_dot` on an actuated climber, clipped; order-one "
           "gains, not tuned); in brackets the episodes that ended early:", "",
           "| task | A: zero | A: PD | C: zero | C: PD |", "| --- | ---: | ---: | ---: | ---: |"]
    for task in _tasks():
        cells = []
        for env_id in _ids(task):
            for who in ("zero", "pd"):
                c, ended = costs[env_id][who]
                cells.append(f"{c:,.0f}" + (f" ({ended}/{len(SEEDS)})" if ended else ""))
        out.append(f"| {task} | " + " | ".join(cells) + " |")
    out += ["", "FullOrbit's RK4 drift from the section 4.1 state with zero action, until the "
            "climber limit ends the episode (`dt` = 240 s; energy `E` and angular momentum `H` "
            "about O from `info['positions']`, `info['velocities']`):", "",
            "| formulation | RK4 substeps | steps | max abs(dE)/abs(E0) | max abs(dH)/abs(H0) |",
            "| --- | ---: | ---: | ---: | ---: |"]
    for f in "AC":
        for sub in SUBSTEPS:
            n, why, dE, dH = drift[f][sub]
            out.append(f"| {f} | {sub} | {n} ({why}) | {dE:.2g} | {dH:.2g} |")
    ratios = [drift[f][a][2] / drift[f][b][2] for f in "AC" for a, b in zip(SUBSTEPS, SUBSTEPS[1:])
              if drift[f][b][2] > 0]
    if ratios:
        out += ["", f"Halving the RK4 step divides the energy drift by {min(ratios):.0f} to "
                f"{max(ratios):.0f} (fourth order would be 16)."]
    return "\n".join(out)


def measure_costs() -> dict:
    import tss_gym

    res = {}
    for env_id in tss_gym.ENV_IDS:
        res[env_id] = {}
        for who, pol in (("zero", None), ("pd", pd_policy)):
            runs = [episode_cost(env_id, pol, s) for s in SEEDS]
            res[env_id][who] = (float(np.mean([c for c, _ in runs])),
                                sum(w is not None for _, w in runs))
    return res


def measure_drift() -> dict:
    return {f: {sub: free_flight_drift(f, sub) for sub in SUBSTEPS} for f in "AC"}


def main(argv=None):
    import tss_gym

    ap = argparse.ArgumentParser(prog="python -m tss_gym.envs._measure",
                                 description=__doc__.split("\n")[0])
    ap.add_argument("--docs", action="store_true",
                    help="write the README's tasks block and docs/envs.md's generated blocks")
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
        from ..readme_blocks import update_doc
        update_doc("README.md", "tasks", tasks_block())
        update_doc("envs.md", "envs-tasks", envs_tasks_block())
        update_doc("envs.md", "envs-measured", measured_block(costs, drift))
        print("README.md tasks block and docs/envs.md rewritten")


if __name__ == "__main__":
    main()
