"""Decisions per second of the SDRE baseline against scipy's from-scratch Riccati solve.

    python -m studies.benchmarks.sdre_speed [--steps 60] [--batch 256] [--repeat 2]
                                            [--tasks Libration-A-v0 ...]

For each task: a closed-loop trajectory batch (``--batch`` random start states of the env, the
SDRE acting, ``--steps`` decisions) is recorded first; then, on exactly those states and in this
process, we time

- *Riccati only*: ``scipy.linalg.solve_continuous_are`` from scratch, one state at a time, against
  ``agents.riccati.solve_care`` (compiled sign function of the Hamiltonian + Newton polish, given
  the previous decision's ``P`` as the fallback's warm start; single: one state at a time along a
  trajectory; batched: all trajectories' states of a step in one call);
- *whole decision* (SDC factorization + Riccati + gain, and the drift feedforward where the task
  has a drift): ``SDREController.decide`` single and batched, against the same factorization
  followed by scipy's solve and the gain.

Accuracy: every batched Riccati solve of the recorded states (``--steps`` x ``--batch`` per
task) is compared with scipy's ``solve_continuous_are`` on the same ``(A, B, Q, R)``; the report
gives the largest and the median of ``max|P - P_scipy| / max|P_scipy|`` over them, and counts the
states where scipy itself failed (those are left out of the comparison, and said so).

Times are wall-clock; both sides run interleaved in the same process, so the ratios are the
meaningful numbers. The output states the CPU count and the load average beside them. Then
:func:`goal_figures`: ``SDREPolicy.predict`` against its decision kernel, and ``solve_care``
against scipy, one state at a time. Writes ``studies/benchmarks/sdre_speed.json``;
``python docs/_scripts/speed.py`` renders the ``sdre-speed`` block of ``docs/sdre.md`` from it.
"""
from __future__ import annotations

import argparse
import json
import os
import time
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")

import gymnasium as gym  # noqa: E402
import numpy as np  # noqa: E402
import scipy.linalg  # noqa: E402

import tss_gym  # noqa: E402,F401
from agents.control.sdre.riccati import solve_care  # noqa: E402
from agents.control.sdre.controller import SDREController  # noqa: E402
from tss_gym.dynamics import rk4_step  # noqa: E402

#: every circular-orbit task, formulations A and C
DEFAULT_TASKS = ("Libration-A-v0", "Libration-C-v0", "ClimberTransit-A-v0", "ClimberTransit-C-v0",
                 "ClimberTransfer-A-v0", "ClimberTransfer-C-v0")


def record(env_id, steps, batch, seed=0):
    env = gym.make("tss_gym/" + env_id)
    task = env.unwrapped.task
    ctrl = SDREController(task, alpha=0.05 * task.omega0)
    x0, targets = [], []
    for i in range(batch):
        env.reset(seed=seed + i)
        x0.append(env.unwrapped._x.copy())
        targets.append(task.target)
    x = np.array(x0)
    target = None if targets[0] is None else np.array(targets)
    ts, xs = [], []
    for k in range(steps):
        t = k * task.dt
        ts.append(t)
        xs.append(x.copy())
        a = ctrl.decide(np.full(batch, t), x, target)
        x = rk4_step(task.model, t, x, task.forces(a), task.dt, task.substeps)
    return task, np.array(ts), np.array(xs), target


def usable_cpus() -> int:
    return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()


def best_of(fn, repeat=3):
    best = np.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def bench(env_id, steps, batch, n_single, stats=None, check=True):
    """Rows (task, states, what, scipy 1/s, ours single 1/s, ours batched 1/s), the comparison of
    our P with scipy's over every batched solve (a dict: ``max``, ``median``, ``n_compared``,
    ``n_scipy_failed``; None with ``check=False``), and the number of batched solves that went to
    scipy; ``stats`` (a dict), if given, also gets the solve counts."""
    task, ts, xs, target = record(env_id, steps, batch)
    ctrl = SDREController(task, alpha=0.05 * task.omega0)
    m = ctrl.m
    Aa_shift = ctrl.alpha_s * np.eye(m)
    tg = None if target is None else target[:1]
    # factorizations of every recorded state (batched; used by the Riccati-only timings)
    facs = [ctrl.factorize(np.full(batch, t), x, target) for t, x in zip(ts, xs)]
    A = np.stack([f.A for f in facs]) + Aa_shift  # (steps, batch, m, m)
    B = np.stack([f.B for f in facs])
    nsing = min(n_single, steps)

    def scipy_single():
        for k in range(nsing):
            scipy.linalg.solve_continuous_are(A[k, 0], B[k, 0], ctrl.Q, ctrl.R)

    def ours_single():
        P = ctrl.P_ref[None]
        for k in range(nsing):
            P, _ = solve_care(A[k, :1], B[k, :1], ctrl.Q, ctrl.R, P)

    def ours_batched():
        P = np.broadcast_to(ctrl.P_ref, (batch, m, m))
        for k in range(steps):
            P, _ = solve_care(A[k], B[k], ctrl.Q, ctrl.R, P)

    def dec_scipy_single():
        for k in range(nsing):
            f = ctrl.factorize(ts[k:k + 1], xs[k, :1], tg)
            P = scipy.linalg.solve_continuous_are(f.A[0] + Aa_shift, f.B[0], ctrl.Q, ctrl.R)
            np.clip(-np.linalg.solve(ctrl.R, f.B[0].T @ P) @ f.e[0], -1, 1)

    def dec_ours_single():
        ctrl.reset()
        for k in range(nsing):
            ctrl.decide(ts[k:k + 1], xs[k, :1], tg)

    def dec_ours_batched():
        ctrl.reset()
        for k in range(steps):
            ctrl.decide(np.full(batch, ts[k]), xs[k], target)

    # check: every batched answer against scipy's on the same data; and what solved them
    P_ours = np.broadcast_to(ctrl.P_ref, (batch, m, m))
    rel, n_failed = [], 0
    n_scipy, methods = 0, np.zeros(5, int)
    for k in range(steps):
        P_ours, info = solve_care(A[k], B[k], ctrl.Q, ctrl.R, P_ours)
        n_scipy += info.n_scipy
        methods += np.bincount(np.asarray(info.method) + 1, minlength=5)
        if not check:
            continue
        for i in range(batch):
            try:
                Ps = scipy.linalg.solve_continuous_are(A[k, i], B[k, i], ctrl.Q, ctrl.R)
            except (np.linalg.LinAlgError, ValueError):
                n_failed += 1
                continue
            rel.append(np.abs(P_ours[i] - Ps).max() / np.abs(Ps).max())
    accuracy = None
    if check:
        accuracy = dict(max=float(np.max(rel)) if rel else float("nan"),
                        median=float(np.median(rel)) if rel else float("nan"),
                        n_compared=len(rel), n_scipy_failed=n_failed)
    if stats is not None:
        stats.update(n_solves=steps * batch, n_sign=int(methods[1]), n_scipy=n_scipy)
    ours_single()  # compile / warm caches
    rows = []
    t_sc = best_of(scipy_single) / nsing
    t_os = best_of(ours_single) / nsing
    t_ob = best_of(ours_batched, 2) / (steps * batch)
    rows.append((env_id, m, "Riccati only", 1 / t_sc, 1 / t_os, 1 / t_ob))
    t_dsc = best_of(dec_scipy_single) / nsing
    t_dos = best_of(dec_ours_single) / nsing
    t_dob = best_of(dec_ours_batched, 2) / (steps * batch)
    rows.append((env_id, m, "whole decision", 1 / t_dsc, 1 / t_dos, 1 / t_dob))
    return rows, accuracy, n_scipy


def goal_figures(env_id="Libration-A-v0", repeat=5, n_obs=50, seed=0) -> dict:
    """The SDRE goals' figures on ``env_id`` (a closed loop of ``n_obs`` decisions from the
    env's start), interleaved, best of ``repeat`` (CPU time, ``time.process_time``):

    Each figure's ``paired``: the ratio of the two timings of each repeat (back to back), its
    median and range over the repeats (what the goals use).

    - ``predict``: ``SDREPolicy.predict(obs)`` against the compiled call it makes alone
      (``agents.control.sdre._sdc_fast._observe_decide_kernel``: the observation's decoding,
      the decision ``_decide_kernel`` and the float32 action, through its overload's entry
      point, with the very arguments ``predict`` passed it; ``kernel_us``, ``ratio``,
      ``paired``), per decision, us; and against ``_decide_kernel`` alone on the same
      arguments, through its entry point (``decide_us``, ``ratio_decide``, ``paired_decide``)
      and through numba's dispatcher, which types all 37 arguments at every call
      (``decide_dispatch_us``);
    - ``care``: ``solve_care`` on one state (warm start: the previous solution) against scipy's
      ``solve_continuous_are`` from scratch, on the same Riccati problems, per solve, us."""
    from agents import SDREPolicy
    from agents.control.sdre import _sdc_fast
    from tss_gym import _jit
    env = gym.make("tss_gym/" + env_id)
    obs, _ = env.reset(seed=seed)
    policy = SDREPolicy(env, alpha=0.05 * env.unwrapped.task.omega0)
    observations = []
    for _ in range(n_obs):
        observations.append(obs)
        action, _ = policy.predict(obs)
        obs, _, term, trunc, _ = env.step(action)
        if term or trunc:
            obs, _ = env.reset()
    observe_kernel, decide_kernel = _sdc_fast._observe_decide_kernel, _sdc_fast._decide_kernel
    calls = []

    def copied(a):  # an input's copy of the same numba type (dtype, layout, write flag)
        if not isinstance(a, np.ndarray):
            return a
        c = a.copy()
        c.setflags(write=a.flags.writeable)
        return c
    policy.controller.reset()
    for o in observations:  # the compiled call of each decision, its arguments copied
        policy.predict(o)
        one = policy.controller.one_state_decision
        if one is None or one.last_call is None or one.last_call[0] is not observe_kernel:
            raise RuntimeError("the decision did not take the one-call compiled path (a fallback "
                               "or another path): the comparison needs it")
        calls.append(tuple(copied(a) for a in one.last_call[1]))
    entries = {}
    for name, fn, args in (("observe", observe_kernel, calls[0]),
                           ("decide", decide_kernel, calls[0][5:])):
        fn(*args)  # the dispatcher compiles or loads the overload of these types
        entries[name] = _jit.overload_entry(fn, args)
        if entries[name] is None:
            raise RuntimeError(f"no compiled overload of {fn.__name__} for predict's arguments")

    def run_predict():
        for o in observations:
            policy.predict(o)

    def run_kernel():  # the compiled call predict makes, through its overload's entry point
        entry = entries["observe"]
        for args in calls:
            entry(*args)

    def run_decide():  # the decision alone (no decoding), through its entry point
        entry = entries["decide"]
        for args in calls:
            entry(*args[5:])

    def run_dispatch():  # the decision alone through numba's dispatcher (typing every argument)
        for args in calls:
            decide_kernel(*args[5:])
    # the Riccati problems of the same decisions (Libration: 4 regulated states)
    ctrl = policy.controller
    xs = np.array([policy.task.decode(o[None])[1][0] for o in observations])
    fac = ctrl.factorize(np.zeros(len(xs)), xs)
    A = fac.A + ctrl.alpha_s * np.eye(ctrl.m)
    B = fac.B

    def run_ours():
        P = ctrl.P_ref[None]
        for k in range(len(A)):
            P, _ = solve_care(A[k:k + 1], B[k:k + 1], ctrl.Q, ctrl.R, P)

    def run_scipy():
        for k in range(len(A)):
            scipy.linalg.solve_continuous_are(A[k], B[k], ctrl.Q, ctrl.R)
    fns = {"predict": run_predict, "kernel": run_kernel, "decide": run_decide,
           "dispatch": run_dispatch, "ours": run_ours, "scipy": run_scipy}
    times = {name: [] for name in fns}
    for fn in fns.values():
        fn()  # warm-up
    for _ in range(repeat):  # interleaved
        for name, fn in fns.items():
            t0 = time.process_time()
            fn()
            times[name].append(time.process_time() - t0)
    n = len(observations)
    us = {k: min(v) / n * 1e6 for k, v in times.items()}
    # the goals' figures: per repeat, the ratio of two timings taken back to back
    predict_pairs = spread(p / k for p, k in zip(times["predict"], times["kernel"]))
    decide_pairs = spread(p / k for p, k in zip(times["predict"], times["decide"]))
    care_pairs = spread(s / o for s, o in zip(times["scipy"], times["ours"]))
    return {"env": env_id, "decisions": n, "repeat": repeat, "clock": "process_time",
            "state_dim": int(ctrl.m),
            "predict": {"predict_us": us["predict"], "kernel_us": us["kernel"],
                        "ratio": us["predict"] / us["kernel"], "paired": predict_pairs,
                        "decide_us": us["decide"], "decide_dispatch_us": us["dispatch"],
                        "ratio_decide": us["predict"] / us["decide"],
                        "paired_decide": decide_pairs},
            "care": {"ours_us": us["ours"], "scipy_us": us["scipy"],
                     "speedup": us["scipy"] / us["ours"], "paired": care_pairs}}


def spread(values) -> dict:
    """Median, low and high of ``values`` (per-repeat ratios)."""
    v = sorted(float(x) for x in values)
    n = len(v)
    median = v[n // 2] if n % 2 else 0.5 * (v[n // 2 - 1] + v[n // 2])
    return {"median": median, "low": v[0], "high": v[-1], "n": n}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--steps", type=int, default=60, help="decisions per trajectory")
    ap.add_argument("--batch", type=int, default=256, help="trajectories (batch size)")
    ap.add_argument("--single", type=int, default=60, help="decisions timed one at a time")
    ap.add_argument("--tasks", nargs="*", default=list(DEFAULT_TASKS))
    ap.add_argument("--repeat", type=int, default=1,
                    help="run the whole benchmark this many times and keep each number's best")
    ap.add_argument("--out", default=str(Path(__file__).resolve().parent / "sdre_speed.json"),
                    help="JSON output (default: %(default)s)")
    args = ap.parse_args(argv)
    for name, v in (("steps", args.steps), ("batch", args.batch), ("single", args.single)):
        if v < 1:
            ap.error(f"--{name} must be >= 1")
    load_before = os.getloadavg()[0]
    date = time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime())
    rows_out, notes = [], []
    for env_id in args.tasks:
        best, stats, acc = None, {}, None
        for rep in range(args.repeat):  # best of repeated runs, each number separately
            rows, a, nsc = bench(env_id, args.steps, args.batch, args.single, stats,
                                 check=rep == 0)  # the answers are the same in every repeat
            acc = acc or a
            if best is None:
                best = [list(r) for r in rows]
            else:
                for b, r in zip(best, rows):
                    b[3:] = [max(u, v) for u, v in zip(b[3:], r[3:])]
        for tid, m, what, sc, os_, ob in best:
            rows_out.append([tid, int(m), what, float(sc), float(os_), float(ob)])
            print(f"{tid} {what}: scipy {sc:,.0f}/s, ours single {os_:,.0f}/s "
                  f"({os_ / sc:.1f}x), batched {ob:,.0f}/s ({ob / sc:.1f}x)", flush=True)
        notes.append({"env": env_id, **{k: int(v) for k, v in stats.items()}, **acc})
    goal = goal_figures(repeat=5)
    cmd = "python -m studies.benchmarks.sdre_speed"
    for name, default in (("steps", 60), ("batch", 256), ("single", 60), ("repeat", 1)):
        if getattr(args, name) != default:
            cmd += f" --{name} {getattr(args, name)}"
    if list(args.tasks) != list(DEFAULT_TASKS):
        cmd += " --tasks " + " ".join(args.tasks)
    data = {"command": cmd, "date": date, "usable_cpus": usable_cpus(),
            "load_before": load_before, "load_after": os.getloadavg()[0],
            "args": {k: getattr(args, k) for k in ("steps", "batch", "single", "repeat")},
            "rows": rows_out, "notes": notes, "goal_figures": goal}
    Path(args.out).write_text(json.dumps(data, indent=1) + "\n")
    print(f"wrote {args.out}; render: python docs/_scripts/speed.py")


if __name__ == "__main__":
    main()
