"""The speed benchmark: the working tree against earlier revisions, interleaved on one machine in
one session, every figure a ratio.

    python -m studies.benchmarks.run [--against REV ...] [--rounds 5] [--quick]   (make bench)

Each *round* runs one subprocess per checkout -- the working tree, then every ``--against``
revision, checked out into a temporary ``git worktree`` -- each with ``PYTHONPATH`` at its
checkout, so a revision is measured by its own code beside ours, alternating, under the same
load. A subprocess times

1. ``Pendulum-v1`` (``gym.make``, default wrappers): the yardstick, in every process;
2. the single env (``gym.make(ID)``, default wrappers; uniform random actions, reset at episode
   ends) of :data:`SINGLE_IDS`;
3. the native vector env (``gym.make_vec(ID, num_envs=N, vectorization_mode="vector_entry_point",
   info_kinematics=False)``, the trainer's configuration) of :data:`VECTOR_IDS` at
   :data:`VECTOR_N`.

Rates are CPU time of the process (``time.process_time``; the kernels run serially), best of
several timings in a process, the figures timed in turn (one timing of each, then again: a slow
spell of the machine falls on all of them alike, :func:`_interleaved_rates`): on a machine whose
cores other processes share, wall-clock time counts the time the process waits for a core, CPU
time does not (cache and core contention still show, in both sides of a ratio alike). The goals
use **paired** figures (:func:`paired`): per round, the working tree's rate over a revision's
(processes back to back) and a single env over Pendulum-v1 in the same process, as the median
and range over the rounds; the rate tables show the best over the rounds of each checkout.

Then, in this process, the SDRE goals (``studies.benchmarks.sdre_speed``): ``SDREPolicy.predict``
against the compiled call it makes (decoding, decision kernel, float32 action) on the same
observation (the decision kernel alone beside it), and ``solve_care`` against scipy's
``solve_continuous_are`` on the 4-state problem, interleaved, best of five.

Writes ``studies/benchmarks/results.json``; ``python docs/_scripts/speed.py`` renders
``docs/speed.md`` from it.
"""
from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]
RESULTS = HERE / "results.json"
#: the revisions of the goals: the release before the last step, and the last step
DEFAULT_AGAINST = ("3e92d42", "df03284")
SINGLE_IDS = ("tss_gym/Libration-A-v0", "tss_gym/Libration-C-v0", "tss_gym/ClimberTransfer-A-v0",
              "tss_gym/FullOrbit-A-v0")
VECTOR_IDS = ("tss_gym/Libration-A-v0", "tss_gym/Libration-C-v0", "tss_gym/FullOrbit-A-v0")
VECTOR_N = 1024
#: the goals, same machine and session: (what, env, threshold)
GOAL_VECTOR = 1.0  # vector env at N = 1024 / the reference revision's, Libration-A and FullOrbit-A
GOAL_VECTOR_IDS = ("tss_gym/Libration-A-v0", "tss_gym/FullOrbit-A-v0")
GOAL_SINGLE = 1.5  # single env / Pendulum-v1, Libration-A
GOAL_PREDICT = 1.3  # SDREPolicy.predict / the compiled call it makes (its decision kernel), at most
GOAL_CARE = 12.0  # scipy's solve_continuous_are / solve_care on the 4-state problem, at least


# ---- the worker: one process, one checkout --------------------------------------------------
def _timing(fn, min_time: float) -> float:
    """Calls per CPU second of ``fn``, called until at least ``min_time`` CPU seconds passed."""
    n, t0 = 0, time.process_time()
    while True:
        fn()
        n += 1
        dt = time.process_time() - t0
        if dt >= min_time:
            return n / dt


def _interleaved_rates(fns: dict, min_time: float, repeat: int) -> dict:
    """Best calls per CPU second of each of ``fns`` (name -> callable) over ``repeat`` timings,
    taken in turn (one timing of each, then the next turn): a slow spell of the machine, which
    lasts about as long as a few timings, falls on every figure alike instead of on the one
    being timed when it came, and each figure's best comes from the spells it shares with the
    others."""
    for fn in fns.values():
        fn()
    best = dict.fromkeys(fns, 0.0)
    for _ in range(repeat):
        for name, fn in fns.items():
            best[name] = max(best[name], _timing(fn, min_time))
    return best


def worker(min_time: float, repeat: int, single_ids, vector_ids, n_vec: int) -> dict:
    """Rates of the checkout on ``PYTHONPATH`` (module doc): steps/s of Pendulum-v1 and the single
    envs, env-steps/s of the vector envs, all timed in turn (:func:`_interleaved_rates`)."""
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    import gymnasium as gym
    import tss_gym

    def single(env_id, n_steps=200):
        env = gym.make(env_id)
        env.reset(seed=0)
        env.action_space.seed(0)
        acts = [env.action_space.sample() for _ in range(n_steps)]

        def run():
            for a in acts:
                _, _, term, trunc, _ = env.step(a)
                if term or trunc:
                    env.reset()
        return run, n_steps

    def vector(env_id, n_steps=5):
        env = gym.make_vec(env_id, num_envs=n_vec, vectorization_mode="vector_entry_point",
                           info_kinematics=False)
        env.reset(seed=0)
        env.action_space.seed(0)
        acts = [env.action_space.sample() for _ in range(8)]

        def run():
            for k in range(n_steps):
                env.step(acts[k % 8])
        return run, n_steps * n_vec

    items = {("pendulum", "Pendulum-v1"): single("Pendulum-v1")}
    items.update({("single", env_id): single(env_id) for env_id in single_ids})
    items.update({("vector", env_id): vector(env_id) for env_id in vector_ids})
    rates = _interleaved_rates({key: fn for key, (fn, _) in items.items()}, min_time, repeat)
    out = {"tss_gym": str(Path(tss_gym.__file__).parent), "load": os.getloadavg()[0],
           "single": {}, "vector": {}}
    for (kind, env_id), (_, per_call) in items.items():
        if kind == "pendulum":
            out["pendulum"] = rates[kind, env_id] * per_call
        else:
            out[kind][env_id] = rates[kind, env_id] * per_call
    return out


# ---- the driver -----------------------------------------------------------------------------
def _git(*args, cwd=ROOT) -> str:
    return subprocess.run(["git", *args], cwd=cwd, check=True, capture_output=True,
                          text=True).stdout.strip()


def machine() -> dict:
    import numba
    import numpy as np

    import gymnasium as gym
    from tss_gym import _jit
    cpu = platform.processor() or "?"
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    usable = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
    return {"cpu": cpu, "logical_cpus": os.cpu_count(), "usable_cpus": usable,
            "python": platform.python_version(), "numpy": np.__version__,
            "numba": numba.__version__, "gymnasium": gym.__version__,
            "fastmath": bool(_jit.FASTMATH),
            "fastmath_flags": sorted(_jit.FASTMATH_FLAGS) if _jit.FASTMATH else [],
            "platform": platform.platform()}


def run_worker(checkout: Path, args) -> dict:
    """One worker subprocess on ``checkout`` (its own code on PYTHONPATH, its directory as cwd)."""
    env = dict(os.environ, PYTHONPATH=str(checkout), OMP_NUM_THREADS="1")
    for key in ("TSS_GYM_NUMBA", "TSS_GYM_FASTMATH", "TSS_GYM_NUMBA_PARALLEL"):
        env.pop(key, None)  # every checkout with its own defaults
    cmd = [sys.executable, str(Path(__file__).resolve()), "--worker",
           "--min-time", str(args.min_time), "--repeat", str(args.repeat),
           "--vector-n", str(args.vector_n), "--single-ids", *args.single_ids,
           "--vector-ids", *args.vector_ids]
    proc = subprocess.run(cmd, cwd=checkout, env=env, capture_output=True, text=True,
                          timeout=3600)
    if proc.returncode != 0:
        raise RuntimeError(f"worker on {checkout} failed:\n{proc.stderr[-3000:]}")
    out = json.loads(proc.stdout.strip().splitlines()[-1])
    if Path(out["tss_gym"]).resolve() != (checkout / "tss_gym").resolve():
        raise RuntimeError(f"worker on {checkout} imported {out['tss_gym']}")
    return out


def summarize(rounds: dict, labels: list) -> dict:
    """Best over rounds per checkout, and the ratios of the working tree to each revision."""
    best = {}
    for label in labels:
        rs = rounds[label]
        b = {"pendulum": max(r["pendulum"] for r in rs), "single": {}, "single_per_pendulum": {},
             "vector": {}, "vector_per_pendulum": {}}
        for kind in ("single", "vector"):
            for env_id in rs[0][kind]:
                b[kind][env_id] = max(r[kind][env_id] for r in rs)
                b[kind + "_per_pendulum"][env_id] = max(r[kind][env_id] / r["pendulum"]
                                                        for r in rs)
        best[label] = b
    ours = best["working tree"]
    vs = {}
    for label in labels[1:]:
        ref = best[label]
        vs[label] = {kind: {env_id: ours[kind][env_id] / ref[kind][env_id]
                            for env_id in ours[kind] if env_id in ref[kind]}
                     for kind in ("single", "single_per_pendulum", "vector",
                                  "vector_per_pendulum")}
    return {"best": best, "vs": vs, "paired": paired(rounds, labels)}


def paired(rounds: dict, labels: list) -> dict:
    """Per-round ratios, the figures the goals use: in round k, the working tree's vector rate
    over each revision's (processes run back to back, so a slow spell of the machine lands on
    both or on a neighbour), and each single env over Pendulum-v1 in the same process; their
    median and range over the rounds. A best over rounds would let one quiet spell decide."""
    from studies.benchmarks.sdre_speed import spread  # not at the top: workers run this file

    ours = rounds["working tree"]
    out = {"single_per_pendulum": {
        env_id: spread(r["single"][env_id] / r["pendulum"] for r in ours)
        for env_id in ours[0]["single"]}, "vector": {}}
    for label in labels[1:]:
        out["vector"][label] = {
            env_id: spread(o["vector"][env_id] / t["vector"][env_id]
                           for o, t in zip(ours, rounds[label]))
            for env_id in ours[0]["vector"] if env_id in rounds[label][0]["vector"]}
    return out


def goals(summary: dict, sdre: dict, reference: str | None) -> list:
    """The goals (module constants) with their figures and whether they hold."""
    pairs = summary["paired"]
    out = []

    def goal(what, figure, threshold, at_least):
        v = figure["median"]
        out.append({"goal": what, "value": v, "low": figure["low"], "high": figure["high"],
                    "n": figure["n"], "threshold": threshold, "at_least": at_least,
                    "met": v >= threshold if at_least else v <= threshold})
    if reference is not None and reference in pairs["vector"]:
        for env_id in GOAL_VECTOR_IDS:
            if env_id in pairs["vector"][reference]:
                goal(f"vector env, N = {VECTOR_N}, {env_id} / {reference}",
                     pairs["vector"][reference][env_id], GOAL_VECTOR, True)
    lib = "tss_gym/Libration-A-v0"
    if lib in pairs["single_per_pendulum"]:
        goal(f"single env, {lib} / Pendulum-v1", pairs["single_per_pendulum"][lib], GOAL_SINGLE,
             True)
    if sdre.get("predict"):
        goal("SDREPolicy.predict / the compiled call it makes, Libration-A",
             sdre["predict"]["paired"], GOAL_PREDICT, False)
    if sdre.get("care"):
        goal("scipy solve_continuous_are / solve_care, 4 states", sdre["care"]["paired"],
             GOAL_CARE, True)
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--against", nargs="*", default=list(DEFAULT_AGAINST), metavar="REV",
                    help="revisions to compare with (default: %(default)s; none: only ours)")
    ap.add_argument("--rounds", type=int, default=5, help="alternating rounds (default 5)")
    ap.add_argument("--quick", action="store_true", help="smoke test: 1 round, short timings")
    ap.add_argument("--no-sdre", action="store_true", help="skip the SDRE goals")
    ap.add_argument("--out", default=str(RESULTS), help="JSON output (default: %(default)s)")
    ap.add_argument("--worker", action="store_true", help=argparse.SUPPRESS)
    ap.add_argument("--min-time", type=float, default=0.2, help=argparse.SUPPRESS)
    ap.add_argument("--repeat", type=int, default=5, help=argparse.SUPPRESS)
    ap.add_argument("--vector-n", type=int, default=VECTOR_N, help=argparse.SUPPRESS)
    ap.add_argument("--single-ids", nargs="*", default=list(SINGLE_IDS), help=argparse.SUPPRESS)
    ap.add_argument("--vector-ids", nargs="*", default=list(VECTOR_IDS), help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.worker:
        print(json.dumps(worker(args.min_time, args.repeat, args.single_ids, args.vector_ids,
                                args.vector_n)))
        return
    if args.rounds < 1:
        ap.error("--rounds must be >= 1")
    if args.quick:
        args.rounds, args.min_time, args.repeat = 1, 0.05, 1
        args.single_ids, args.vector_ids = list(SINGLE_IDS[:1]), list(VECTOR_IDS[:1])
    t_start = time.perf_counter()
    head = _git("rev-parse", "--short", "HEAD")
    dirty = bool(_git("status", "--porcelain", "--untracked-files=no"))
    res = {"command": "python -m studies.benchmarks.run" + (" --quick" if args.quick else "")
           + ("" if args.against == list(DEFAULT_AGAINST)
              else " --against " + " ".join(args.against)),
           "date": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()),
           "head": head, "dirty": dirty, "load_before": list(os.getloadavg()),
           "machine": machine(), "rounds": args.rounds, "min_time_s": args.min_time,
           "timings_per_process": args.repeat, "vector_n": args.vector_n,
           "against": {}, "clock": "process_time"}
    with tempfile.TemporaryDirectory(prefix="tss-gym-bench-") as tmp:
        checkouts = {"working tree": ROOT}
        labels = ["working tree"]
        try:
            for rev in args.against:
                full = _git("rev-parse", "--verify", f"{rev}^{{commit}}")
                path = Path(tmp) / rev
                _git("worktree", "add", "--detach", str(path), full)
                checkouts[rev] = path
                labels.append(rev)
                res["against"][rev] = {"commit": full,
                                       "subject": _git("log", "-1", "--format=%s", full)}
            rounds = {label: [] for label in labels}
            for k in range(args.rounds):  # alternating: a round runs every checkout once
                for label in labels:
                    r = run_worker(checkouts[label], args)
                    rounds[label].append(r)
                    print(f"round {k + 1}/{args.rounds} {label:<12} pendulum {r['pendulum']:8.0f}  "
                          + "  ".join(f"{e.split('/')[-1]} {v:9.0f}" for e, v in r["single"].items())
                          + "  vec " + "  ".join(f"{e.split('/')[-1]} {v / 1e6:.3f}M"
                                                 for e, v in r["vector"].items()), flush=True)
        finally:
            for label in labels[1:]:
                subprocess.run(["git", "worktree", "remove", "--force", str(checkouts[label])],
                               cwd=ROOT, capture_output=True)
    res["per_round"] = rounds
    res["summary"] = summarize(rounds, labels)
    sdre = {}
    if not args.no_sdre:
        from studies.benchmarks import sdre_speed
        sdre = sdre_speed.goal_figures(repeat=3 if args.quick else 15)
        print(f"SDRE: predict {sdre['predict']['predict_us']:.1f} us, its compiled call "
              f"{sdre['predict']['kernel_us']:.1f} us ({sdre['predict']['ratio']:.2f}x), the "
              f"decision kernel alone {sdre['predict']['decide_us']:.1f} us "
              f"({sdre['predict']['ratio_decide']:.2f}x); "
              f"solve_care {sdre['care']['ours_us']:.1f} us, scipy {sdre['care']['scipy_us']:.1f} us "
              f"({sdre['care']['speedup']:.1f}x)", flush=True)
    res["sdre"] = sdre
    res["goals"] = goals(res["summary"], sdre, args.against[0] if args.against else None)
    res["load_after"] = list(os.getloadavg())
    res["wall_s"] = time.perf_counter() - t_start
    Path(args.out).write_text(json.dumps(res, indent=1) + "\n")
    for g in res["goals"]:
        print(f"  {'met   ' if g['met'] else 'MISSED'} {g['goal']}: {g['value']:.2f} "
              f"({'>=' if g['at_least'] else '<='} {g['threshold']})")
    print(f"wrote {args.out} ({res['wall_s']:.0f} s); render: python docs/_scripts/speed.py")


if __name__ == "__main__":
    main()
