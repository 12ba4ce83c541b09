"""docs/benchmark.md's tables and profile figure, and the README's headline, from the committed
benchmark results: ``python docs/_scripts/benchmark.py``.

Reads the benchmark on the current IDs, ``agents/pretrained/rerun/benchmark.csv`` (the rows of
``python -m agents.benchmark evaluate``), the tuning records beside it and its compact sweep
(``sweep/runs/*/run.json``), and the -v0 benchmark, ``agents/pretrained/benchmark.csv`` with its
records (block ``benchmark-v0``); the numbers come from ``agents.benchmark.report`` (MPC's
episodes against the protocol's: ``mpc_protocol_shortfall``), this script only writes them. The
block ``benchmark-curves`` of the same page is another command's (the runs' learning curves).
"""
from __future__ import annotations

import json
import math
import re
import sys
from pathlib import Path

if __package__ in (None, ""):  # run as a script: its sibling `blocks` is on sys.path[0]
    import blocks
    import run_tables
else:  # imported as docs._scripts.<page> (the tests)
    from . import blocks, run_tables

from agents.benchmark import report as bench_report
from agents.benchmark.config import MPC, OPTIMAL, REPORT_ORDER
from agents.benchmark.store import ROUTE_NAMES, read_rows
from agents.evaluation import seeds as seed_ranges
from agents.evaluation.envs import task_family
from agents.rl.hyperparams import guidance_of

PAGE = "benchmark.md"
PROFILE_PNG = "docs/figures/benchmark_profile.png"
BENCH = "agents/pretrained/rerun"  # the benchmark on the current IDs (the -v0 benchmark's rerun)
CSV = f"{BENCH}/benchmark.csv"
V0_CSV = "agents/pretrained/benchmark.csv"  # the -v0 benchmark, kept for the -v0 IDs
COMMAND = "python docs/_scripts/benchmark.py"


def _fmt_ci(p, lo, hi):
    if math.isnan(lo):
        return f"{p:.4g}"
    return f"{p:.4g} [{lo:.4g}, {hi:.4g}]"


def _episodes_text(counts) -> str:
    lo, hi = min(counts), max(counts)
    return str(lo) if lo == hi else f"{lo}-{hi}"


def _win_text(p) -> str:
    """A paired win rate and its interval: ``0.52 [0.48, 0.57]``."""
    point, lo, hi = p
    return f"{point:.2f}" if math.isnan(lo) else f"{point:.2f} [{lo:.2f}, {hi:.2f}]"


def per_task_table(rows) -> str:
    lines = ["| task | policy | runs | episodes | mean cost [95% CI] | IQM cost [95% CI] | success | "
             "P(better than tuned SDRE) | optimal cost | gap to optimal (episodes) |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        poi = "-" if r["p_better"] is None else _win_text(r["p_better"])
        opt_txt = "-" if r["optimal"] is None else f"{r['optimal']:.4g}"
        gap_txt = "-" if r["gap"] is None else f"{100 * r['gap']:.1f}% ({r['gap_episodes']})"
        lines.append(f"| {r['task']} | {r['policy']} | {r['runs']} | "
                     f"{_episodes_text(r['episodes'])} | "
                     f"{_fmt_ci(*r['mean'])} | {_fmt_ci(*r['iqm'])} | {r['success']:.0%} | {poi} | "
                     f"{opt_txt} | {gap_txt} |")
    return "\n".join(lines) + (
        "\n\nepisodes: test episodes per run (mpc and optimal: the first M and N test episodes, "
        "`--mpc-episodes`, `--optimal-episodes`). P(better than tuned SDRE): against tuned SDRE "
        "on the same episodes. optimal: the open-loop optimum of each start "
        "(`agents.control.mpc.optimal.solve_optimal`, perfect knowledge of the start and the "
        "model; a local "
        "optimum of a nonconvex problem, never worse than its warm start: a reference, not a "
        "bound). optimal cost: its "
        "mean over the episodes of the row's gap; gap to optimal: the mean over the row's "
        "(run, episode) pairs that have an optimum of (cost - optimal) / optimal, in "
        "parentheses the number of those episodes (per run); a negative gap would be a policy "
        "beating that local optimum. A class in parentheses: the task's yaml entry trains that "
        "sb3-contrib successor of the algorithm (`algo_class`).")


def aggregate_table(rows) -> str:
    lines = ["| policy | tasks | mean normalised score [95% CI] | IQM normalised score [95% CI] |",
             "|---|---|---|---|"]
    for r in rows:
        lines.append(f"| {r['policy']} | {r['tasks']} | {_fmt_ci(*r['mean'])} | "
                     f"{_fmt_ci(*r['iqm'])} |")
    return "\n".join(lines) + ("\n\nNormalised score: 0 = zero torque, 1 = SDRE with alpha "
                               "tuned on validation episodes (per task, mean test costs on "
                               "the policy's own episodes: mpc and optimal on their first "
                               "M / N); higher is better. Where zero torque diverges "
                               "(Suppression, FullOrbit) a run at many times tuned SDRE's cost "
                               "still scores near 1: the log ratio above shows it.")


def _gap_text(g) -> str:
    if g is None:
        return "-"
    pct = 100 * g
    return f"{pct:+.0f}%" if abs(pct) < 1e4 else f"{pct:+.2g}%"


def same_episodes_table(tasks, policies, on: str, horizons=None, compact=False) -> str:
    """Every policy on exactly the test episodes of ``on`` (``report.same_episodes``): per task
    its mean there and, where the optimum has every one of them, its gap to the optimum."""
    head = ["task", "episodes"] + ([f"horizon"] if on == MPC else []) + [
        _NAMES.get(a, a) for a in policies]
    lines = ["| " + " | ".join(head) + " |", "|---|---:|" + ("---:|" if on == MPC else "")
             + "---:|" * len(policies)]
    for t in tasks:
        cells = [t["task"], str(len(t["episodes"]))]
        if on == MPC:
            cells.append(", ".join(str(h) for h in (horizons or {}).get(t["task"], [])) or "?")
        for a in policies:
            p = t["policies"].get(a)
            if p is None:
                cells.append("-")
                continue
            text = f"{p['mean']:.4g}"
            if a != OPTIMAL and p["gap"] is not None:
                text += f" ({_gap_text(p['gap'])})"
            if p["incomplete"]:
                text += f" [{p['incomplete']} runs lack an episode]"
            cells.append(text)
        lines.append("| " + " | ".join(cells) + " |")
    first = ("the first test episodes of each task that MPC played (its validated horizon)"
             if on == MPC else "the test episodes of each task that have an optimum")
    return "\n".join(lines) + (
        f"\n\nMean episode cost on {first}: the same starts for every column (episodes: their "
        "number); learned agents: the mean over their training runs of each run's mean over "
        "those episodes; in parentheses the mean gap to the optimum on them, (cost - optimal) "
        "/ optimal over every (run, episode) pair. The optimum: open loop, perfect knowledge "
        "of the start and the model, a local optimum of a nonconvex problem (IPOPT, never worse "
        "than its warm start): a reference, not a bound; a policy may cost less.")


_NAMES = {"zero": "zero torque", "pd": "PD", "pd_tuned": "tuned PD", "sdre": "SDRE (alpha 0)",
          "sdre_tuned": "tuned SDRE",
          "mpc": "MPC", "ppo": "PPO", "sac": "SAC", "optimal": "optimum",
          "ppo_residual": "PPO residual on SDRE", "sac_residual": "SAC residual on SDRE",
          "ppo_bc": "PPO from SDRE's clone", "sac_bc": "SAC from SDRE's clone",
          "ppo_shaped": "PPO on SDRE-shaped reward", "sac_shaped": "SAC on SDRE-shaped reward",
          "ppo_imitation": "PPO imitating the optimum"}


def log_ratio_table(rows) -> str:
    """The IQM of log(cost / tuned SDRE) per (run, task), its interval, the worst ratio."""
    lines = ["| policy | tasks | (run, task) scores | IQM of log(cost / tuned SDRE) [95% CI] | "
             "as a cost ratio | worst ratio | scores above 2x |", "|---|---:|---:|---|---:|---:|---:|"]
    for r in rows:
        p, lo, hi = r["iqm"]
        ci = f"{p:+.3f}" if math.isnan(lo) else f"{p:+.3f} [{lo:+.3f}, {hi:+.3f}]"
        ratio = (f"{math.exp(p):.3g}" if math.isnan(lo)
                 else f"{math.exp(p):.3g} [{math.exp(lo):.3g}, {math.exp(hi):.3g}]")
        ci += " (tasks resampled)" if r["resampled"] == "tasks" else ""
        lines.append(f"| {r['policy']} | {r['tasks']} | {r['runs']} | {ci} | {ratio} | "
                     f"{r['worst']:.3g} | {r['above_2x']} |")
    return "\n".join(lines) + (
        "\n\nA (run, task) score: log(the run's mean cost / tuned SDRE's mean cost on the same "
        "episodes) (every test episode for the runs and the deterministic baselines; mpc and "
        "optimal: their first M / N test episodes); 0 = tuned SDRE's cost, below 0 cheaper; a "
        "diverging run counts with its full ratio, so it raises the IQM and the worst ratio "
        "instead of saturating. IQM over every (run, task) pooled; interval: 95% stratified "
        "bootstrap (the runs of each task resampled; a policy with one run per task: the tasks "
        "resampled). Lower is better. The profile below: the fraction of (run, task) scores "
        "with cost <= tau x tuned SDRE's (tasks weighted equally); a line that stays below 1 at "
        "large tau shows runs that fail.")


def route_table(rows) -> str:
    """Gain-route counts of the SDRE rows per (task, algo), summed over episodes."""
    lines = ["| task | policy | alpha (1/s) | " + " | ".join(ROUTE_NAMES) + " |",
             "|---|---|---|" + "---|" * len(ROUTE_NAMES)]
    for r in rows:
        lines.append(f"| {r['task']} | {r['policy']} | {r['alpha_per_s']:.3g} | "
                     + " | ".join(str(r["counts"][k]) for k in ROUTE_NAMES) + " |")
    return "\n".join(lines)


def _counts_text(counts: dict) -> str:
    return ", ".join(f"{k}: {n}" for k, n in counts.items())


def solver_table(rows) -> str:
    """Per task, the solver baselines' outcomes summed over their episodes."""
    if not rows:
        return "(no mpc or optimal rows)"
    lines = ["| task | policy | episodes | outcomes | warm starts | IPOPT iterations (mean per "
             "episode) | IPOPT time per episode (s, mean) |", "|---|---|---|---|---|---|---|"]
    for r in rows:
        if r["policy"] == OPTIMAL:
            outcomes, warm = _counts_text(r["status"]), _counts_text(r["warm_starts"])
        else:
            brake = ("; climber brake " + ", ".join(f"{b:.3g}" for b in r["brakes"])
                     + " m/s^2") if r["brakes"] else ""
            outcomes = f"horizon {', '.join(r['horizons'])}{brake}; decisions " + _counts_text(
                r["decisions"])
            warm = "-"
        lines.append(f"| {r['task']} | {r['policy']} | {r['episodes']} | {outcomes} | {warm} | "
                     f"{r['iterations_mean']:.1f} | {r['solve_s_mean']:.1f} |")
    return "\n".join(lines)


def profile_figure(rep: dict, figure) -> None:
    """The performance profile of the cost ratio to tuned SDRE (one line per policy, tau on a
    log axis)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(6.5, 4))
    for a, y in rep["ratio_profile"].items():
        ax.step(rep["ratio_taus"], y, where="post", label=_NAMES.get(a, a))
    ax.axvline(1.0, color="k", lw=0.8, ls=":")
    ax.set_xscale("log")
    ax.set_xlabel("tau (cost ratio to tuned SDRE on the same episodes)")
    ax.set_ylabel("fraction of (run, task): cost <= tau x SDRE")
    ax.set_ylim(-0.02, 1.02)
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    Path(figure).parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(figure, dpi=120)
    plt.close(fig)


def report(csv_path, n_boot: int = 2000, figure=None) -> dict:
    """``agents.benchmark.report.report``'s data with its tables written out: {"per_task",
    "aggregate", "routes", "solvers"} as Markdown (the data under the other keys); the profile
    figure written to ``figure`` when given."""
    data = bench_report.report(csv_path, n_boot)
    if figure is not None and data["ratio_profile"]:
        profile_figure(data, figure)
    same = data["same_episodes"]
    return {**data, "per_task": per_task_table(data["per_task"]),
            "aggregate": aggregate_table(data["aggregate"]), "routes": route_table(data["routes"]),
            "solvers": solver_table(data["solvers"]), "solver_rows": data["solvers"],
            "log_ratio": log_ratio_table(data["log_ratio"]),
            "same_episodes": {on: same_episodes_table(same[on], _policies_of(same[on]), on,
                                                      horizons=data["mpc_horizons"])
                              for on in (OPTIMAL, MPC)}}


def _policies_of(tasks) -> list:
    """The policies of a same-episodes table, in the report's order."""
    seen = {a for t in tasks for a in t["policies"]}
    order = list(REPORT_ORDER) + sorted(seen - set(REPORT_ORDER))
    return [a for a in order if a in seen]


def tuning_table(tuning: dict) -> str:
    """The SDRE alpha grid, each point's validation cost and the choice, per task."""
    lines = ["| task | alpha grid (omega0) | validation cost per grid point | chosen |",
             "|---|---|---|---|"]
    for t, tk in sorted(tuning.items()):
        lines.append(f"| {t} | {', '.join(f'{k:g}' for k in tk['grid_omega0'])} | "
                     + ", ".join(f"{p['validation_cost']:.4g}" for p in tk["points"])
                     + f" | {tk['chosen_alpha_omega0']:g} omega0 |")
    return "\n".join(lines)


def solver_compute(solvers, mpc_tuning: dict | None) -> str:
    """The solver baselines' IPOPT time, summed from the CSV's rows and the MPC tuning file."""
    def total(policy):
        rows = [r for r in solvers if r["policy"] == policy and not math.isnan(r["solve_s_mean"])]
        return sum(r["episodes"] * r["solve_s_mean"] for r in rows), sum(r["episodes"] for r in rows)
    parts = []
    for policy, name in ((OPTIMAL, "the optimum"), (MPC, "MPC")):
        sec, n = total(policy)
        if n:
            parts.append(f"{name} {sec / 3600:.2f} h over {n} test episodes")
    if mpc_tuning:
        pts = [p for mt in mpc_tuning.values() for p in mt["points"]]
        parts.append(f"MPC's horizon tuning {sum(p['solve_s'] for p in pts) / 3600:.2f} h over "
                     f"{sum(p['validation_episodes'] for p in pts)} validation episodes")
    return ("IPOPT time of the solver baselines (machine-dependent, one core each): "
            + "; ".join(parts) + ".") if parts else ""


def mpc_tuning_table(mpc_tuning: dict) -> str:
    """MPC's horizons, each one's validation cost (and SDRE's on the same episodes), decisions
    solved / failed and IPOPT time, and the choice, per task."""
    lines = ["| task | horizon | validation episodes | validation cost | SDRE (alpha 0) on them | "
             "decisions solved, acceptable, failed (retried cold) | IPOPT s | chosen |",
             "|---|---:|---:|---:|---:|---|---:|---|"]
    for t, mt in sorted(mpc_tuning.items()):
        sdre = mt.get("sdre_validation_cost")
        for p in mt["points"]:
            chosen = "yes" if mt.get("chosen_horizon") == p["horizon"] else ""
            lines.append(f"| {t} | {p['horizon']} | {p['validation_episodes']} | "
                         f"{p['validation_cost']:.4g} | "
                         f"{'-' if sdre is None else format(sdre, '.4g')} | "
                         f"{p['solved']}, {p['acceptable']}, "
                         f"{p['failed']} ({p['retry_cold']}) | {p['solve_s']:.0f} | {chosen} |")
    return "\n".join(lines)


def _hours(seconds) -> str:
    return "-" if seconds is None else f"{seconds / 3600:.2f}"


def mpc_protocol_table(short: dict) -> str:
    """MPC's validation and test episodes per task against the protocol's targets, the IPOPT
    time the missing ones would take, and why the rows fall short
    (``agents.benchmark.report.mpc_protocol_shortfall``)."""
    val_t, test_t = short["validation_target"], short["test_target"]
    lines = [f"| task | validation episodes per horizon (target {val_t} each) | chosen horizon | "
             f"test episodes (target {test_t}) | validation episodes missing | test episodes "
             "missing | IPOPT core-h to the targets (validation + test) |",
             "|---|---|---:|---:|---:|---:|---:|"]
    for r in short["tasks"]:
        per = ", ".join(f"{h}: {n}" for h, n in sorted(r["validation"].items())) or "-"
        both = (None if r["test_s"] is None or r["validation_s"] is None
                else r["validation_s"] + r["test_s"])
        lines.append(f"| {r['task']} | {per} | {r['chosen_horizon'] or '-'} | "
                     f"{r['test_episodes']} | {r['validation_missing']} | {r['test_missing']} | "
                     f"{_hours(both)} ({_hours(r['validation_s'])} + {_hours(r['test_s'])}) |")
    tasks = short["tasks"]
    behind = [r for r in tasks if r["validation_missing"] or r["test_missing"]]
    if not behind:
        return "\n".join(lines) + "\n\nMPC's rows meet the protocol's episode counts on every task."
    missing_v = sum(r["validation_missing"] for r in tasks)
    missing_t = sum(r["test_missing"] for r in tasks)
    total = short["validation_s"] + short["test_s"]
    return "\n".join(lines) + (
        f"\n\n**MPC's rows fall short of the protocol** (at least {val_t} validation episodes "
        f"per horizon, {test_t} test episodes per task) on {len(behind)} of {len(tasks)} tasks: "
        f"{missing_v} validation and {missing_t} test episodes are missing. Why: MPC solves one "
        "NLP per control step, minutes of IPOPT time per episode (the solver table above), and "
        "the missing episodes are compute not yet given to them. Running them would take about "
        f"{total / 3600:.1f} core-hours of IPOPT time ({short['validation_s'] / 3600:.1f} "
        f"validation + {short['test_s'] / 3600:.1f} test), on top of the "
        f"{short['done_s'] / 3600:.1f} h the committed MPC episodes took"
        + (f", plus the tasks MPC has not played yet ({', '.join(short['unknown'])}: no "
           "per-episode time to scale from, '-' above)" if short.get("unknown") else "")
        + ("; the tasks MPC has not played are costed at the -v0 benchmark's per-episode times "
           "on the same dynamics (" + ", ".join(f"{r['task']} from {r['estimated_from']}"
                                               for r in tasks if r.get("estimated_from")) + ")"
           if any(r.get("estimated_from") for r in tasks) else "")
        + ": estimated from the committed per-episode times, each horizon's validation IPOPT "
        "time per episode (`mpc_tuning.json`, `solve_s` / `validation_episodes`) and the mean "
        "`solver_s` of the task's MPC test rows (`benchmark.csv`); machine-dependent, one core "
        "per episode, IPOPT time only (the env steps beside it are not counted; a task "
        "without test rows yet: its chosen horizon's validation time per episode). The estimate "
        "keeps the chosen horizons: more validation episodes may choose another, whose test "
        "episodes would all run anew. Until then MPC's means are over fewer starts than the "
        "protocol asks, and the tables state each row's episode count.")


#: relative difference under which two means count as equal in the headline's counts (a policy
#: that acts as tuned SDRE does, in float32 actions, differs from it by ~1e-6 relative)
TIE = 1e-4


def _below_reference(tasks, policies, reference: str = "sdre_tuned") -> str:
    """``Mean below tuned SDRE's: PD on 6 of 10 tasks, ...``, counted from the rows; a mean within
    :data:`TIE` of SDRE's counts as equal, and those are counted apart."""
    parts = []
    for a in policies:
        both = [t["policies"] for t in tasks if a in t["policies"] and reference in t["policies"]]
        rel = [p[a]["mean"][0] / p[reference]["mean"][0] - 1 for p in both]
        below, equal = sum(r < -TIE for r in rel), sum(abs(r) <= TIE for r in rel)
        parts.append(f"{_NAMES.get(a, a)} on {below} of {len(both)} tasks"
                     + (f" ({equal} equal to it)" if equal else ""))
    return "Mean below tuned SDRE's: " + ", ".join(parts) + "."


def goals_table(goals: list[dict], searches: dict) -> str:
    """Per task, the best learned policy against tuned SDRE (``agents.benchmark.report.goals``)
    and the searches behind the task's learners (``searches``: {task: [(tuning label, trials,
    core-h, choice)]}, docs/tuning.md's budget rows)."""
    lines = ["| task | best learned (runs) | IQM cost [95% CI] / tuned SDRE | success (tuned SDRE's) "
             "| plain PPO/SAC's best success | goal | met | searches of the task (trials, core-h) |",
             "|---|---|---|---|---|---|---|---|"]
    for g in goals:
        b, top = g["best"], g["plain"]
        plain = ("-" if top is None
                 else f"{top['success']:.1%} ({_NAMES.get(top['algo'], top['algo'])})")
        if b is None:
            lines.append(f"| {g['task']} | - | - | - ({g['sdre_success']:.1%}) | {plain} | "
                         f"{g['goal'].describe()} | no | - |")
            continue
        p, lo, hi = b["ratio"]
        ratio = f"{p:.3g}" if math.isnan(lo) else f"{p:.3g} [{lo:.3g}, {hi:.3g}]"
        found = "; ".join(f"{lab} ({n}, {h:.2f})" for lab, n, h, _ in searches.get(g["task"], []))
        left = "".join(f"; not counted: {_NAMES.get(a, a)}, every run ships its policy at "
                       "step 0" + _STEP0.get(guidance_of(a), "") for a in g["untrained"])
        lines.append(f"| {g['task']} | {_NAMES.get(b['algo'], b['algo'])} ({b['runs']}){left} | {ratio} | "
                     f"{b['success']:.1%} ({g['sdre_success']:.1%}) | {plain} | {g['goal'].describe()} | "
                     f"{'yes' if g['met'] else '**no**'} | {found or 'none'} |")
    met = sum(g["met"] for g in goals)
    return "\n".join(lines) + (
        f"\n\nMet on {met} of {len(goals)} tasks. Best learned: the learned policy of the lowest "
        "IQM over its runs of their mean test costs (all 100 test episodes); its interval: 95% "
        "bootstrap over the runs, divided by tuned SDRE's mean cost on the same episodes; the "
        "goal: that interval's upper bound against a multiple of tuned SDRE's cost (<: strictly "
        "below), on Suppression a success rate at least tuned SDRE's too and, from a plain "
        "learner (PPO or SAC, no guidance), at least half the episodes a success "
        "(`agents.benchmark.report.TASK_GOALS`). Success: over every (run, episode). The "
        "searches: every committed hyperparameter search of the task's learners, whatever it "
        "chose ([tuning.md](tuning.md): each one's space, trials, budget and the chosen trial's "
        "curve).")


#: what a guided learner's policy at step 0 is, by guidance
_STEP0 = {"residual": " (SDRE-alpha itself)", "bc": " (SDRE-alpha's clone)"}


def _coverage(h: dict) -> str:
    """`` -: not trained on that task (SAC has rows on 2 of 10 tasks, ...).`` where a learned
    column has gaps, else ``""``."""
    n = len(h["tasks"])
    have = {a: sum(a in t["policies"] for t in h["tasks"]) for a in h["learned"]}
    gaps = [f"{_NAMES.get(a, a.upper())} on {k} of {n} tasks" for a, k in have.items() if k < n]
    return f" -: no rows on that task ({', '.join(gaps)})." if gaps else ""


def headline(csv_path, n_boot: int = 2000) -> str:
    """The README's headline (``agents.benchmark.report.headline``'s numbers): every policy's
    mean over all test episodes, then, apart, every policy on the optimum's and on MPC's
    episodes."""
    h = bench_report.headline(csv_path, n_boot)
    learned = h["learned"]
    cols = list(learned) + h["baselines"]
    head = ["task"] + [f"{_NAMES.get(a, a.upper())} (runs)" for a in learned] + [
        _NAMES.get(a, a) for a in h["baselines"]]
    lines = ["| " + " | ".join(head) + " |", "|---|" + "---:|" * (len(head) - 1)]

    def one(pols, a):
        if a not in pols:
            return "-"
        p = pols[a]
        if p["runs"] == 1:
            return f"{p['mean'][0]:.4g}"
        return f"{_fmt_ci(*p['mean'])} ({p['runs']})" + (f" {p['class']}" if p["class"] else "")

    for row in h["tasks"]:
        lines.append("| " + " | ".join([row["task"]] + [one(row["policies"], a) for a in cols])
                     + " |")
    text = "\n".join(lines) + (
        f"\n\nMean episode cost on all {h['test_episodes']} test episodes (reset seeds from "
        f"{h['first_test_seed']:,}), the same starts for every column, lower is better; learned "
        "agents: the mean over their training runs of each run's mean, 95% bootstrap interval, a "
        "class in parentheses: that task's runs trained it; tuned SDRE"
        + (" and tuned PD: alpha and gains chosen on validation episodes. "
           if h["baselines"][0] == "pd_tuned" else ": alpha chosen on validation episodes. ")
        + _below_reference(h["tasks"], learned + h["baselines"][:1]) + _coverage(h))
    same = h["same_episodes"]
    absent = [name for on, name in ((OPTIMAL, "the optimum"), (MPC, "MPC")) if not same[on]]
    text += (" MPC and the optimum play only the first test episodes: they are compared below on "
             "those episodes alone" + (f" ({' and '.join(absent)}: no rows yet)." if absent
                                       else "."))
    pd_col = h["baselines"][0]
    for on, title in ((OPTIMAL, "On the optimum's episodes"), (MPC, "On MPC's episodes")):
        if not same[on]:
            continue
        keep = ((pd_col, "sdre_tuned", MPC, "ppo", OPTIMAL) if on == OPTIMAL  # compact: the
                else ("sdre_tuned", MPC, "ppo", OPTIMAL))  # others in docs/benchmark.md
        pols = [a for a in _policies_of(same[on]) if a in keep]
        table = same_episodes_table(same[on], pols, on, horizons=h["mpc_horizons"])
        text += f"\n\n{title}:\n\n" + table.split("\n\n")[0]
    if len(absent) == 2:
        return text
    return text + (
        "\n\nMean cost on exactly those starts; in parentheses the mean gap to the optimum "
        "there, (cost - optimal) / optimal. The optimum: open loop, full knowledge, a local "
        "optimum: a reference, not a bound. MPC: at the horizon validated per task"
        + _mpc_shortfall_note(same[MPC], [t["task"] for t in h["tasks"]]) + ". Every "
        "policy on these episodes: [docs/benchmark.md](docs/benchmark.md).")


def _mpc_shortfall_note(mpc_tasks, every_task) -> str:
    """Where MPC has fewer test episodes than the protocol's, said beside its numbers."""
    from agents.benchmark.config import DEFAULT_MPC_EPISODES

    played = {t["task"]: len(t["episodes"]) for t in (mpc_tasks or [])}
    short = [f"{task} ({n})" for task, n in sorted(played.items()) if n < DEFAULT_MPC_EPISODES]
    none = [task for task in every_task if task not in played]
    parts = ([f"fewer than the protocol's {DEFAULT_MPC_EPISODES} test episodes on "
              + ", ".join(short)] if short else []) + (
        [f"no rows on {len(none)} of {len(every_task)} tasks"] if none else [])
    if not parts:
        return ""
    return ("; " + " and ".join(parts) + " (compute not yet spent: [docs/benchmark.md]"
            "(docs/benchmark.md#mpc-against-the-protocols-episode-counts))")


def v0_block(csv_path: Path, n_boot: int = 2000) -> str:
    """The ``benchmark-v0`` block: the -v0 benchmark (``csv_path`` and the tuning records beside
    it), per task and across tasks, every policy on the optimum's and on MPC's episodes, and the
    choices made on validation."""
    data = bench_report.report(csv_path, n_boot)
    tuning = _load_json(csv_path.parent / "sdre_tuning.json")
    mpc_tuning = _load_json(csv_path.parent / "mpc_tuning.json")
    same = data["same_episodes"]
    return ("Per task (every policy on the same test episodes):\n\n"
            + per_task_table(data["per_task"])
            + "\n\nAcross tasks:\n\n" + log_ratio_table(data["log_ratio"])
            + "\n\nOn the optimum's episodes:\n\n"
            + same_episodes_table(same[OPTIMAL], _policies_of(same[OPTIMAL]), OPTIMAL)
            + "\n\nOn MPC's episodes:\n\n"
            + same_episodes_table(same[MPC], _policies_of(same[MPC]), MPC,
                                  horizons=data["mpc_horizons"])
            + ("\n\nSDRE-alpha's alpha on validation episodes:\n\n" + tuning_table(tuning)
               if tuning else "")
            + ("\n\nMPC's horizon on validation episodes:\n\n" + mpc_tuning_table(mpc_tuning)
               if mpc_tuning else ""))


def write_docs(rep: dict, tuning: dict | None, command: str, root=None,
               csv_path=None, mpc_tuning: dict | None = None, mpc_fallback: dict | None = None) -> Path:
    """Rewrite the generated blocks of ``docs/benchmark.md`` (and, given the CSV, the README's
    ``benchmark-headline`` block and the MPC protocol table, ``benchmark-mpc-protocol``, its
    tasks without MPC records costed at ``mpc_fallback``'s times) under
    ``root`` (default: this repository)."""
    root = blocks.ROOT if root is None else Path(root)
    note = f"Generated by `{command}`."
    if csv_path is not None:
        blocks.update_doc("README.md", "benchmark-headline", f"{note}\n\n{headline(csv_path)}",
                          root=root)
    blocks.update_doc(PAGE, "benchmark-tasks", f"{note}\n\n{rep['per_task']}", root=root)
    same = rep["same_episodes"]
    blocks.update_doc(PAGE, "benchmark-same-episodes",
                      f"{note}\n\nOn the optimum's episodes:\n\n{same[OPTIMAL]}\n\n"
                      f"On MPC's episodes:\n\n{same[MPC]}", root=root)
    fig = blocks.relative_link(PROFILE_PNG, PAGE, root=root)
    blocks.update_doc(PAGE, "benchmark-aggregate",
                      f"{note}\n\n{rep['log_ratio']}\n\n![performance profile]({fig})\n\n"
                      "The SDRE-normalised score beside it (it saturates where zero torque "
                      f"diverges too: read it with the table above):\n\n{rep['aggregate']}",
                      root=root)
    tune = tuning_table(tuning) if tuning else "(no tuning file)"
    blocks.update_doc(PAGE, "benchmark-sdre",
                      f"{note}\n\n{tune}\n\nGain routes of the SDRE test episodes (decisions):\n\n"
                      f"{rep['routes']}", root=root)
    mpc_tune = ("\n\nMPC's horizon, chosen per task on validation episodes (reset seeds from "
                f"{seed_ranges.VALIDATION.start:,}; `mpc_tuning.json`):\n\n"
                + mpc_tuning_table(mpc_tuning)) if mpc_tuning else ""
    compute = solver_compute(rep["solver_rows"], mpc_tuning)
    blocks.update_doc(PAGE, "benchmark-solvers",
                      f"{note}\n\n{rep['solvers']}{mpc_tune}" + (f"\n\n{compute}" if compute else ""),
                      root=root)
    short = ("(no CSV given)" if csv_path is None else mpc_protocol_table(
        bench_report.mpc_protocol_shortfall(read_rows(csv_path), mpc_tuning, mpc_fallback)))
    blocks.update_doc(PAGE, "benchmark-mpc-protocol", f"{note}\n\n{short}", root=root)
    return root / "docs" / PAGE


def untrained_learners(sweep_dir: Path) -> set:
    """{(task, algo)} of the compact sweep whose every run ships the policy it started from
    (``keep_best`` selected step 0) when that policy is SDRE-alpha or its clone; an imitation
    learner's step 0 is its fit to the optimum's demonstrations, a learned policy (counted)."""
    steps: dict = {}
    for rj in Path(sweep_dir).glob("runs/*/run.json"):
        r = json.loads(rj.read_text())
        if guidance_of(r["algo"]) == "imitation":
            continue
        steps.setdefault((r["env_id"].split("/")[-1], r["algo"]), []).append(
            (r.get("selected") or {}).get("steps"))
    return {k for k, v in steps.items() if all(s == 0 for s in v)}


def same_family_mpc_times(tasks, other_csv: Path) -> dict:
    """{task: MPC's per-episode IPOPT times} of another benchmark (``other_csv`` and its
    ``mpc_tuning.json``) on the same task family (the name without its version: FullOrbit-A-v2
    <- FullOrbit-A-v0, the same dynamics), each with ``"from"``: the task measured."""
    times = bench_report.mpc_episode_times(read_rows(other_csv),
                                           _load_json(other_csv.parent / "mpc_tuning.json"))
    family = {task_family(t): (t, v) for t, v in times.items()}
    return {t: {**family[f][1], "from": family[f][0]} for t in tasks
            if (f := task_family(t)) in family and family[f][0] != t}


#: a budget row of a learner's search or grid ("ppo search (...)", "sac grid (...)"), not a
#: baseline's ("PD: gain grid (...)")
LEARNER_TUNING = re.compile(r"[a-z_]+(?:, [a-z_]+)* (?:search|grid) \(")


def _searches(root) -> dict:
    """{task: [(search label, trials, core-h, choice)]} of the committed search summaries
    (docs/tuning.md's budget rows, ``tuning.budget_rows``)."""
    if __package__ in (None, ""):
        import tuning
    else:
        from . import tuning
    out = {}
    for task, label, trials, _, _, cpu_s, choice in tuning.budget_rows(root):
        if LEARNER_TUNING.match(label):
            out.setdefault(task, []).append((label.split(" (")[0], trials,
                                             float(cpu_s or 0.0) / 3600, choice))
    return out


def _load_json(path: Path):
    return json.loads(path.read_text()) if path.exists() else None


def main(argv=None) -> int:
    ap = blocks.page_arguments(__doc__.split("\n")[0])
    ap.add_argument("--n-boot", type=int, default=2000)
    ap.add_argument("--no-figure", action="store_true", help="leave the profile figure alone")
    args = ap.parse_args(argv)
    root = blocks.repository_root(args)
    csv_path = root / CSV
    rep = report(csv_path, args.n_boot, figure=None if args.no_figure else root / PROFILE_PNG)
    rows = read_rows(csv_path)
    page = write_docs(rep, _load_json(csv_path.parent / "sdre_tuning.json"), COMMAND, root=root,
                      csv_path=csv_path, mpc_tuning=_load_json(csv_path.parent / "mpc_tuning.json"),
                      mpc_fallback=same_family_mpc_times({r["task"] for r in rows}, root / V0_CSV))
    note = f"Generated by `{COMMAND}`"
    blocks.update_doc(PAGE, "benchmark-goals", f"{note} from `{CSV}` and `docs/data/tuning/`."
                      "\n\n" + goals_table(bench_report.goals(
                          rows, args.n_boot,
                          untrained=untrained_learners(csv_path.parent / "sweep")),
                          _searches(root)), root=root)
    blocks.update_doc(PAGE, "benchmark-runs", f"{note} from `{BENCH}/sweep/runs/*/run.json`.\n\n"
                      + run_tables.runs_compute_table(csv_path.parent / "sweep"), root=root)
    blocks.update_doc(PAGE, "benchmark-settings", f"{note} from `{BENCH}/sweep/runs/*/run.json` "
                      "and `agents/rl/hyperparams.yaml`.\n\n"
                      + run_tables.settings_drift_table(csv_path.parent / "sweep"), root=root)
    blocks.update_doc(PAGE, "benchmark-v0", f"{note} from `{V0_CSV}`.\n\n"
                      + v0_block(root / V0_CSV, args.n_boot), root=root)
    print(f"wrote {page} and {root / 'README.md'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
