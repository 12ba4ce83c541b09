"""The speed benchmark: one process, one run, every figure a ratio against a yardstick measured
right beside it.

    .venv/bin/python benchmarks/run.py [--quick] [--docs]      (make bench)

Measures
1. single-env ``env.step`` (``gym.make`` with its default wrappers; uniform random actions,
   reset at episode ends) of every registered ID, against ``Pendulum-v1`` timed just before and
   just after it (the ratio uses their mean);
2. the raw RK4 kernel (``rk4_step`` on a batch of 1,024 states, serial and threaded): the
   ceiling of the vector env;
3. the native vector env (``gym.make_vec(..., vectorization_mode="vector_entry_point")``) at
   N = 1, 64, 1024 env-steps/s against ``CartPole-v1``'s vector entry point at the same N;
4. PPO training timesteps/s (``model.learn``, the project's PPO hyperparameters) on the native
   vector env (``make_sb3_vec_env`` + ``VecMonitor``, what ``train.py --vec native`` uses) against
   SB3's ``DummyVecEnv`` of single envs (``train.py --vec dummy``), same n_envs;
5. SDRE decisions/s, single and batched (``benchmarks/sdre_speed.py``'s ``bench``);
6. the integrator's accuracy at the chosen step beside its cost: energy drift of the full model with
   zero action (FullOrbit's dynamics), RK4 at dt = 240 s with 2 substeps against DOP853 (rtol 1e-12)
   (``benchmarks/integrator_accuracy.py``'s ``full_case``).

Writes ``benchmarks/results.md`` and ``benchmarks/results.json``; ``--docs`` (alias ``--readme``)
also puts the tables into ``docs/speed.md`` (its ``speed`` block). The machine (CPU, cores, load,
versions) is stated with the numbers: other processes slow both sides of a ratio alike only
roughly -- compare runs by the ratios.
"""
from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import time
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")
ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import gymnasium as gym  # noqa: E402
import numpy as np  # noqa: E402

import tss_gym  # noqa: E402
from tss_gym import _jit  # noqa: E402
from tss_gym.dynamics import CircularModel, FullModel, _fast, rk4_step  # noqa: E402
from tss_gym.readme_blocks import update_doc  # noqa: E402

TARGET_SINGLE = {"circular": 0.5, "full": 0.2}
TARGET_VEC = 1_000_000  # env-steps/s at N = 1024, circular envs
TARGET_PPO = 2.0
#: (n_envs, n_steps, batch_size, n_epochs) of the PPO rows; None: the project's hyperparameters
#: (agents/hyperparams.yaml: 4 envs x 512 steps, batch 256, 10 epochs). The last row is a
#: many-env configuration (the regime a vectorized env is for): 256 envs x 8 steps = 2,048 steps
#: per update, as the project's, with batch 2,048 and 5 epochs.
PPO_CONFIGS = [(4, 512, None, None), (64, 32, None, None), (256, 8, 2048, 5)]


# ---- timing ----------------------------------------------------------------------------------
def rate(fn, min_time: float, repeat: int = 3) -> float:
    """Best calls/s of ``fn`` over ``repeat`` runs of at least ``min_time`` seconds each."""
    fn()
    best = 0.0
    for _ in range(repeat):
        n, t0 = 0, time.perf_counter()
        while True:
            fn()
            n += 1
            dt = time.perf_counter() - t0
            if dt >= min_time:
                break
        best = max(best, n / dt)
    return best


def single_env_stepper(env_id: str, n_steps: int = 200, seed: int = 0):
    env = gym.make(env_id)
    env.reset(seed=seed)
    env.action_space.seed(seed)
    acts = [env.action_space.sample() for _ in range(n_steps)]

    def run():
        for a in acts:
            _, _, term, trunc, _ = env.step(a)
            if term or trunc:
                env.reset()
    return run, n_steps


def vector_stepper(env_id: str, n: int, seed: int = 0, n_steps: int = 20, **kwargs):
    env = gym.make_vec(env_id, num_envs=n, vectorization_mode="vector_entry_point", **kwargs)
    env.reset(seed=seed)
    env.action_space.seed(seed)
    acts = [env.action_space.sample() for _ in range(8)]

    def run():
        for k in range(n_steps):
            env.step(acts[k % 8])
    run.env = env
    return run, n_steps * n


def kernel_stepper(venv, n_steps: int):
    """The bare ``rk4_step`` of the vector env's own batch (its states, times and forces)."""
    u = venv.unwrapped
    task = u.task
    x, t = u._x.copy(), u._t.copy()
    Qf = task.forces(np.clip(venv.action_space.sample(), -1, 1))

    def run():
        for _ in range(n_steps):
            rk4_step(task.model, t, x, Qf, task.dt, task.substeps, None, "nan")
    return run, n_steps * len(x)


# ---- sections --------------------------------------------------------------------------------
def machine() -> dict:
    cpu = platform.processor() or "?"
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    import numba
    import stable_baselines3
    import torch
    try:
        affinity = len(os.sched_getaffinity(0))
    except AttributeError:
        affinity = os.cpu_count()
    return {"cpu": cpu, "logical_cpus": os.cpu_count(), "usable_cpus": affinity,
            "python": platform.python_version(), "numpy": np.__version__,
            "numba": numba.__version__, "gymnasium": gym.__version__,
            "stable_baselines3": stable_baselines3.__version__, "torch": torch.__version__,
            "numba_threads": numba.get_num_threads(), "fastmath": bool(_jit.FASTMATH),
            "parallel_min_rows": _jit.PARALLEL_MIN_ROWS, "platform": platform.platform()}


def kind(env_id: str) -> str:
    return "full" if "FullOrbit" in env_id else "circular"


def bench_single(ids, min_time):
    rows = []
    pend, pn = single_env_stepper("Pendulum-v1")
    for env_id in ids:
        run, n = single_env_stepper(env_id)
        p0 = rate(pend, min_time) * pn
        r = rate(run, min_time) * n
        p1 = rate(pend, min_time) * pn
        ratio = r / ((p0 + p1) / 2)
        target = TARGET_SINGLE[kind(env_id)]
        rows.append({"env": env_id, "steps_per_s": r, "pendulum_steps_per_s": (p0 + p1) / 2,
                     "ratio": ratio, "target": target, "met": ratio >= target})
        print(f"  single {env_id:<30} {r:9.0f} steps/s  {ratio:5.2f} x Pendulum ({(p0 + p1) / 2:.0f})",
              flush=True)
    return rows


def bench_kernel(min_time):
    """rk4_step on 1,024 states: serial (PARALLEL_MIN_ROWS raised) and threaded."""
    rows = []
    models = []
    for f in ("A", "C"):
        models += [(f"Libration-{f} (fixed climber)", CircularModel(formulation=f, climber="fixed")),
                   (f"ClimberTransit-{f} (prescribed)", CircularModel(formulation=f, climber="prescribed")),
                   (f"ClimberTransfer-{f} (free)", CircularModel(formulation=f, climber="free")),
                   (f"FullOrbit-{f} (full model)", FullModel(formulation=f))]
    N = 1024
    rng = np.random.default_rng(0)
    saved = _jit.PARALLEL_MIN_ROWS
    for label, m in models:
        x = np.tile(m.initial_state(), (N, 1))
        idx = [2, 3, 7, 8] if m.state_dim == 10 else [0, 1, 2, 3]
        x[:, idx] += rng.uniform(-0.05, 0.05, (N, 4)) * np.array([1, 1, 7e-5, 7e-5])
        Q = np.zeros((N, m.force_dim))
        t = rng.uniform(0, 5000, N)
        out = {}
        for mode, thr in (("serial", None), ("threaded", 1)):
            _jit.PARALLEL_MIN_ROWS = thr
            out[mode] = rate(lambda: rk4_step(m, t, x, Q, 240.0, 2), min_time) * N
        _jit.PARALLEL_MIN_ROWS = saved
        rows.append({"model": label, "serial": out["serial"], "threaded": out["threaded"]})
        print(f"  kernel {label:<32} serial {out['serial']:10.0f}  threaded {out['threaded']:10.0f} rows/s",
              flush=True)
    _jit.PARALLEL_MIN_ROWS = saved
    return rows


def bench_vector(ids, sizes, min_time):
    rows = []
    for n in sizes:
        cart, cn = vector_stepper("CartPole-v1", n, n_steps=50 if n < 1024 else 20)
        for env_id in ids:
            # the trainer's configuration (agents/sb3_vec.py): no kinematics/tensions in the info
            run, k = vector_stepper(env_id, n, n_steps=50 if n < 1024 else 10,
                                    info_kinematics=False)
            c0 = rate(cart, min_time) * cn
            r = rate(run, min_time) * k
            c1 = rate(cart, min_time) * cn
            c = (c0 + c1) / 2
            row = {"env": env_id, "N": n, "env_steps_per_s": r, "cartpole_env_steps_per_s": c,
                   "ratio": r / c}
            if n >= 256:  # its bare kernel, timed beside it: the ceiling
                kr, kn = kernel_stepper(run.env, 10)
                row["kernel_steps_per_s"] = rate(kr, min_time) * kn
            if n >= 256:  # the same env with the kernel on numba's threads (TSS_GYM_NUMBA_PARALLEL=1)
                saved, _jit.PARALLEL_MIN_ROWS = _jit.PARALLEL_MIN_ROWS, 256
                row["threaded_env_steps_per_s"] = rate(run, min_time) * k
                _jit.PARALLEL_MIN_ROWS = saved
                r = max(r, row["threaded_env_steps_per_s"])
                row["best_env_steps_per_s"] = r
            if n == 1024 and kind(env_id) == "circular":
                row["target"], row["met"] = TARGET_VEC, r >= TARGET_VEC
            rows.append(row)
            print(f"  vector N={n:<5} {env_id:<30} {row['env_steps_per_s']:11.0f} env-steps/s  "
                  f"{row['ratio']:5.2f} x CartPole ({c:.0f})"
                  + (f"; threaded {row['threaded_env_steps_per_s']:.0f}" if n >= 256 else ""), flush=True)
    return rows


def bench_ppo(env_id, configs, updates):
    import torch
    from stable_baselines3 import PPO

    from agents.training import get_hyperparams, make_vec, sb3_kwargs
    torch.set_num_threads(1)
    rows = []
    hp = get_hyperparams(env_id, "ppo")
    for n_envs, n_steps, batch_size, n_epochs in configs:
        res = {"dummy": 0.0, "native": 0.0}
        models = {}
        for vec in ("dummy", "native"):
            kw = sb3_kwargs(hp)
            kw.update(n_steps=n_steps, device="cpu", seed=0, verbose=0)
            if batch_size is not None:
                kw["batch_size"] = batch_size
            if n_epochs is not None:
                kw["n_epochs"] = n_epochs
            kw.setdefault("batch_size", 256)
            kw.setdefault("n_epochs", 10)
            kw["batch_size"] = min(kw["batch_size"], n_steps * n_envs)
            venv = make_vec(env_id, n_envs, 0, {}, vec=vec)
            models[vec] = PPO(hp.get("policy", "MlpPolicy"), venv, **kw)
            models[vec].learn(total_timesteps=n_steps * n_envs)  # warm-up update (compiles, caches)
        total = updates * n_steps * n_envs
        for _ in range(2):  # interleaved, best of two: the load of the machine varies
            for vec, model in models.items():
                t0 = time.perf_counter()
                model.learn(total_timesteps=total, reset_num_timesteps=False)
                res[vec] = max(res[vec], total / (time.perf_counter() - t0))
        for model in models.values():
            model.get_env().close()
        ratio = res["native"] / res["dummy"]
        rows.append({"env": env_id, "n_envs": n_envs, "n_steps": n_steps,
                     "batch_size": kw["batch_size"], "n_epochs": kw["n_epochs"],
                     "project_hyperparameters": batch_size is None and n_epochs is None,
                     "dummy": res["dummy"], "native": res["native"],
                     "ratio": ratio, "target": TARGET_PPO, "met": ratio >= TARGET_PPO})
        print(f"  PPO {env_id} n_envs={n_envs}: dummy {res['dummy']:.0f}, native {res['native']:.0f} "
              f"timesteps/s ({ratio:.2f}x)", flush=True)
    return rows


def bench_sdre(tasks, steps, batch):
    sys.path.insert(0, str(ROOT / "benchmarks"))
    import sdre_speed

    rows = []
    for task in tasks:
        try:  # a failing task is reported in the table ("skipped"), the other sections still run
            out, _, _ = sdre_speed.bench(task, steps, batch, steps, check=False)
        except Exception as e:
            print(f"  SDRE {task} skipped: {e}")
            return {"skipped": f"sdre_speed.bench failed: {e}"}
        for env_id, m, label, sc, single, batched in out:
            if label == "whole decision":
                rows.append({"env": env_id, "state_dim": m, "scipy_single": sc, "single": single,
                             "batched": batched, "batch": batch})
                print(f"  SDRE {env_id}: {single:.0f} decisions/s single, {batched:.0f} batched "
                      f"(scipy CARE per decision: {sc:.0f}/s)", flush=True)
    return {"rows": rows}


def bench_integrator(quick):
    sys.path.insert(0, str(ROOT / "benchmarks"))
    try:
        import integrator_accuracy as ia
    except Exception as e:
        return {"skipped": f"benchmarks/integrator_accuracy.py not usable: {e}"}
    rows = []
    cases = [("A", 4_610e3, "one orbit, l1 = 4,610 km")]
    if not quick:
        cases += [("C", 4_610e3, "one orbit, l1 = 4,610 km"),
                  ("A", None, "FullOrbit's start (l1 = L/2) to the climber-limit event")]
    for f, l1, label in cases:
        row = {"formulation": f, "case": label}
        for method in ("rk4", "DOP853"):
            res, dE, dH, wall = ia.full_case(f, l1, method)
            row[method] = {"energy_drift": dE, "angmom_drift": dH, "wall_s": wall,
                           "hours": float(res.t[-1] / 3600), "status": res.status,
                           "steps": len(res.t) - 1}
        rows.append(row)
        r, d = row["rk4"], row["DOP853"]
        print(f"  integrator {f} {label}: RK4 dE/E {r['energy_drift']:.1e} in {r['wall_s']:.3f} s, "
              f"DOP853 {d['energy_drift']:.1e} in {d['wall_s']:.2f} s", flush=True)
    return {"rows": rows, "dt": ia.DT, "substeps": ia.SUBSTEPS}


# ---- report ----------------------------------------------------------------------------------
def fmt(v: float) -> str:
    return f"{v:,.0f}"


def short(env_id: str) -> str:
    return env_id.replace("tss_gym/", "").replace("-v0", "")


def markdown(res: dict) -> str:
    m = res["machine"]
    out = [f"Measured by `{res['command']}` on {res['date']} (one process, {res['wall_s']:.0f} s).",
           "",
           f"Machine: {m['cpu']}, {m['usable_cpus']} usable CPUs; load average "
           f"{res['load_before'][0]:.1f} before / {res['load_after'][0]:.1f} after (1 min); "
           f"Python {m['python']}, numpy {m['numpy']}, numba {m['numba']} "
           f"({m['numba_threads']} threads, fast-math {'on' if m['fastmath'] else 'off'}), "
           f"gymnasium {m['gymnasium']}, SB3 {m['stable_baselines3']}, torch {m['torch']}.",
           ""]
    out += ["**Single env** (`gym.make(ID)`, default wrappers, random actions) vs `Pendulum-v1`:",
            "", "| env | steps/s | Pendulum-v1 steps/s | ratio | target | met |",
            "| --- | ---: | ---: | ---: | ---: | :---: |"]
    for r in res["single"]:
        out.append(f"| {short(r['env'])} | {fmt(r['steps_per_s'])} | {fmt(r['pendulum_steps_per_s'])} | "
                   f"{r['ratio']:.2f} | {r['target']:.1f} | {'yes' if r['met'] else 'no'} |")
    if res.get("kernel"):
        out += ["", "**Raw RK4 kernel** (`rk4_step`, 1,024 states, 2 substeps; the vector env's "
                "ceiling), states/s:", "", "| model | serial | threaded |", "| --- | ---: | ---: |"]
        for r in res["kernel"]:
            out.append(f"| {r['model']} | {fmt(r['serial'])} | {fmt(r['threaded'])} |")
    sizes = sorted({r["N"] for r in res["vector"]})
    out += ["", "**Native vector env** (`gym.make_vec(ID, N, vectorization_mode='vector_entry_point')`, "
            "`info_kinematics=False` as the trainer's adapter makes it, random actions, autoreset) "
            "env-steps/s, and the ratio to `CartPole-v1`'s vector entry "
            "point at the same N; the default kernel is serial, the threaded column is the same env "
            "with `TSS_GYM_NUMBA_PARALLEL=1` (numba's workqueue threads, opt-in):", "",
            "| env | " + " | ".join(f"N = {n}" for n in sizes) + f" | bare kernel, N = {max(sizes)} "
            f"| N = {max(sizes)}, threaded kernel | target (N = 1024, best) |",
            "| --- | " + " | ".join("---:" for _ in sizes) + " | ---: | ---: | :---: |"]
    by = {}
    for r in res["vector"]:
        by.setdefault(r["env"], {})[r["N"]] = r
    for env_id, d in by.items():
        cells = [f"{fmt(d[n]['env_steps_per_s'])} ({d[n]['ratio']:.2f}x)" if n in d else "" for n in sizes]
        big = d.get(max(sizes), {})
        tgt = (("met" if big["met"] else f"missed ({big['best_env_steps_per_s'] / TARGET_VEC:.0%})")
               if "target" in big else "-")
        thr = fmt(big["threaded_env_steps_per_s"]) if "threaded_env_steps_per_s" in big else ""
        ker = fmt(big["kernel_steps_per_s"]) if "kernel_steps_per_s" in big else ""
        out.append(f"| {short(env_id)} | " + " | ".join(cells) + f" | {ker} | {thr} | {tgt} |")
    cart = {}
    for r in res["vector"]:
        cart.setdefault(r["N"], r["cartpole_env_steps_per_s"])
    out.append("| *CartPole-v1 (yardstick)* | " + " | ".join(fmt(cart[n]) for n in sizes) + " | | | |")
    if res.get("ppo"):
        out += ["", "**PPO** (`model.learn` timesteps/s, the project's PPO hyperparameters "
                "(`agents/hyperparams.yaml`) except where the row says; every row 2,048 steps per "
                "update; torch 1 thread; 2 updates, best of 2 interleaved runs; DummyVecEnv of "
                "`gym.make` envs with SB3's `Monitor`, as `train.py --vec dummy`):", "",
                "| env | n_envs x n_steps | batch, epochs | DummyVecEnv | native | ratio | target 2x |",
                "| --- | --- | --- | ---: | ---: | ---: | :---: |"]
        for r in res["ppo"]:
            hp = "project's" if r.get("project_hyperparameters") else "many-env"
            out.append(f"| {short(r['env'])} | {r['n_envs']} x {r['n_steps']} | {r['batch_size']}, "
                       f"{r['n_epochs']} ({hp}) | {fmt(r['dummy'])} | "
                       f"{fmt(r['native'])} | {r['ratio']:.2f} | {'yes' if r['met'] else 'no'} |")
    sd = res.get("sdre", {})
    if sd.get("rows"):
        out += ["", "**SDRE decisions/s** (`benchmarks/sdre_speed.py`'s `bench`: SDC factorization + "
                "Riccati + gain, against the same factorization + scipy's `solve_continuous_are` from "
                "scratch; target 10x on the circular-orbit tasks; docs/sdre.md has the "
                "longer run):", "",
                "| env | single | batched | batch | scipy, single | speed-up single | speed-up batched |",
                "| --- | ---: | ---: | ---: | ---: | ---: | ---: |"]
        for r in sd["rows"]:
            out.append(f"| {r['env']} | {fmt(r['single'])} | {fmt(r['batched'])} | {r['batch']} | "
                       f"{fmt(r['scipy_single'])} | {r['single'] / r['scipy_single']:.1f}x | "
                       f"{r['batched'] / r['scipy_single']:.1f}x |")
    elif sd.get("skipped"):
        out += ["", f"SDRE: skipped ({sd['skipped']})."]
    it = res.get("integrator", {})
    if it.get("rows"):
        out += ["", f"**Integrator at the chosen step** (full model, zero action; RK4 dt = {it['dt']:g} s, "
                f"{it['substeps']} substeps vs DOP853 rtol 1e-12): max relative energy drift and cost:", "",
                "| case | span, h | RK4 dE/E | RK4 wall, s | DOP853 dE/E | DOP853 wall, s |",
                "| --- | ---: | ---: | ---: | ---: | ---: |"]
        for r in it["rows"]:
            a, d = r["rk4"], r["DOP853"]
            out.append(f"| {r['formulation']}: {r['case']} | {a['hours']:.1f} | {a['energy_drift']:.1e} | "
                       f"{a['wall_s']:.3f} | {d['energy_drift']:.1e} | {d['wall_s']:.2f} |")
    out += ["", res.get("notes", "")]
    return "\n".join(out).rstrip() + "\n"


def notes(res: dict) -> str:
    """Why a target is missed, from the numbers themselves."""
    lines = []
    miss_single = [r for r in res["single"] if not r["met"]]
    if miss_single:
        lines.append("Single env, targets missed: " + ", ".join(
            f"{short(r['env'])} {r['ratio']:.2f}x of {r['target']:.1f}x" for r in miss_single)
            + ". A tss-gym step is one compiled call (RK4 with 2 substeps = 8 evaluations of the "
            "generated equations, then the termination, cost, observation and info kinematics) "
            "plus the Python of the info dict and the wrappers; Pendulum-v1 is a handful of float "
            "operations.")
    miss_vec = [r for r in res["vector"] if r.get("target") and not r["met"]]
    if miss_vec:
        import inspect

        from tss_gym.dynamics import _generated as gen
        ratio_c = (len(inspect.getsource(gen.reduced_terms_c).splitlines())
                   / len(inspect.getsource(gen.reduced_terms_a).splitlines()))
        lib_a = next((r.get("kernel_steps_per_s", 0.0) for r in res["vector"]
                      if r["env"] == "tss_gym/Libration-A-v0" and r["N"] == 1024), 0.0)
        parts = []
        for r in miss_vec:
            parts.append(f"{short(r['env'])} {r['best_env_steps_per_s'] / 1e6:.2f}M (its bare serial "
                         f"kernel beside it: {r['kernel_steps_per_s'] / 1e6:.2f}M, the env's share "
                         f"{r['env_steps_per_s'] / r['kernel_steps_per_s']:.0%})")
        lines.append("Vector env at N = 1024, 1M env-steps/s missed: " + "; ".join(parts)
                     + ". The RK4 kernel is most of a batched step (the rest -- cost, termination, "
                     "observation, info over 1,024 rows -- is a few dozen numpy calls): per state and "
                     "step 8 evaluations of the generated equations with their sines, cosines and "
                     f"r^-3 terms (formulation C's reduced terms are {ratio_c:.1f}x the source lines of "
                     "A's; the free climber adds a 3x3 solve, the full model a 5x5 one). "
                     f"The formulation-A libration kernel ran at {lib_a / 1e6:.2f}M states/s beside its "
                     "env on one core: beyond that, the target needs the threaded kernel and free "
                     f"cores ({res['machine']['usable_cpus']} usable, 1-minute load average "
                     f"{res['load_before'][0]:.1f} before the run).")
    slower = [r for r in res["vector"] if r.get("threaded_env_steps_per_s", np.inf) < r["env_steps_per_s"]]
    if slower:
        lines.append("Threaded slower than serial at N = 1024 in: " + ", ".join(
            f"{short(r['env'])} ({r['threaded_env_steps_per_s'] / 1e6:.2f}M vs "
            f"{r['env_steps_per_s'] / 1e6:.2f}M)" for r in slower)
            + f". A threaded call ends with its slowest chunk: when one of the "
            f"{res['machine']['usable_cpus']} usable CPUs is busy during the call (a load average "
            "does not show short contention, nor a hyperthread sibling), the split saves nothing "
            "and the hand-off to the threads costs. Hence the threads are opt-in.")
    la, lb = res["load_before"][0], res["load_after"][0]
    cpus = res["machine"]["usable_cpus"]
    if la < 0.5:
        lines.append(f"Load: the machine was otherwise idle when the run started (1-minute load "
                     f"average {la:.1f} on {cpus} CPUs; {lb:.1f} after, this run included).")
    else:
        lines.append(f"Load: the machine's 1-minute load average was {la:.1f} before and {lb:.1f} "
                     f"after the run on {cpus} CPUs (other processes running): every figure is a "
                     "share of contended cores, and the threaded kernel gains only what the other "
                     "processes leave of the second core.")
    miss_ppo = [r for r in res.get("ppo", []) if not r["met"]]
    if miss_ppo:
        lines.append("PPO 2x not reached in: " + ", ".join(
            f"{r['n_envs']} envs, batch {r['batch_size']}, {r['n_epochs']} epochs: {r['ratio']:.2f}x"
            for r in miss_ppo)
            + ". The ratio is (PPO's own work + the env's) / (PPO's own work + the native env's): "
            "PPO's own work (a policy forward per vector step, n_epochs passes of minibatch "
            "updates per rollout) is the same on both sides, and with few envs or many small "
            "minibatches it is most of the time; the single env is itself a compiled step, so "
            "what DummyVecEnv adds per env-step is its Python loop and the deep copy of each "
            "step's info dict. With many envs and larger minibatches (the last row) the env part "
            "is large enough for the native env's gain to show.")
    return "\n\n".join(lines)


def write_docs(md: str, command: str):
    usage = ("The native vector env: `gym.make_vec(ID, num_envs=N, vectorization_mode=\"vector_entry_point\")` "
             "for every ID (`tss_gym/envs/vector.py`: one batched `rk4_step` per step, the single env's "
             "`TaskSpec` and rules; autoreset `SAME_STEP` by default, `autoreset_mode=\"NextStep\"` "
             "available; per-copy generators seeded `seed + i` as `SyncVectorEnv`; "
             "`info_kinematics=True` adds positions/velocities). `train.py --vec native` trains on it "
             "through the SB3 adapter `make_sb3_vec_env` (`agents/sb3_vec.py`). "
             "`TSS_GYM_NUMBA_PARALLEL=1` runs batches of 256+ rows on numba's threads; "
             "`TSS_GYM_FASTMATH=1` compiles the kernels with fast-math (off by default: it makes "
             "the last bits depend on the compile route); `compiled=False` (or "
             "`TSS_GYM_NUMBA=0`) is the pure-numpy path (same numbers to rounding, "
             "`tests/envs/test_vector.py`).\n\n")
    block = (usage + f"Generated by `{command}` (`make bench`; writes "
             "`benchmarks/results.md`); do not edit by hand.\n\n" + md)
    update_doc("speed.md", "speed", block)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true", help="smoke test: few IDs, short timings")
    ap.add_argument("--docs", "--readme", dest="docs", action="store_true",
                    help="write the tables into docs/speed.md (--readme: the same)")
    ap.add_argument("--out", default=str(ROOT / "benchmarks" / "results"),
                    help="output stem (.md and .json)")
    args = ap.parse_args(argv)
    command = "python benchmarks/run.py" + (" --quick" if args.quick else "") + (" --docs" if args.docs else "")
    ids = list(tss_gym.ENV_IDS)
    t_start = time.perf_counter()
    res = {"command": command, "date": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()),
           "load_before": os.getloadavg(), "machine": machine()}
    print(f"machine: {res['machine']['cpu']}, load {res['load_before'][0]:.1f}", flush=True)
    min_time = 0.05 if args.quick else 0.25
    sel = ids[::3] if args.quick else ids
    res["single"] = bench_single(sel, min_time)
    res["kernel"] = bench_kernel(min_time) if not args.quick else []
    res["vector"] = bench_vector(sel, (1, 64, 1024), min_time)
    res["ppo"] = bench_ppo("tss_gym/Libration-A-v0",
                           PPO_CONFIGS if not args.quick else [(4, 64, None, None)],
                           updates=1 if args.quick else 2)
    res["sdre"] = bench_sdre(["Libration-A-v0"] if args.quick else
                             [f"{t}-{f}-v0" for t in ("Libration", "ClimberTransit", "ClimberTransfer")
                              for f in ("A", "C")],
                             steps=5 if args.quick else 20, batch=64)
    res["integrator"] = bench_integrator(args.quick)
    res["load_after"] = os.getloadavg()
    res["wall_s"] = time.perf_counter() - t_start
    res["notes"] = notes(res)
    md = markdown(res)
    out = Path(args.out)
    out.with_suffix(".md").write_text("# Speed benchmark\n\n" + md)
    out.with_suffix(".json").write_text(json.dumps(res, indent=1, default=float))
    if args.docs:
        write_docs(md, command)
    print(f"\nwrote {out.with_suffix('.md')} and .json ({res['wall_s']:.0f} s)")


if __name__ == "__main__":
    main()
