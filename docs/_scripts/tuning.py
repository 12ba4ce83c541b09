"""Writes the ``tuning`` block of ``docs/tuning.md``: ``python docs/_scripts/tuning.py``.

Renders the committed summaries of hyperparameter searches, ``docs/data/tuning/*.json`` (each
written by ``python -m agents.sweep --out DIR --export docs/data/tuning/<name>.json`` from a
sweep directory): per search its space, pruning and validation settings, every trial's sampled
values, status, env steps, CPU core-seconds and validation cost at each milestone, and the chosen
trial. With no summary committed the block says so.

The ``tuning-budget`` block puts every task's tuning side by side, from the committed records:
the searches' trials, env steps and CPU core-hours (``docs/data/tuning/*.json``), SDRE-alpha's
alpha grid (``agents/pretrained/rerun/sdre_tuning.json``, and the -v0 benchmark's in
``agents/pretrained/``), the PD gain grid (``pd_tuning.json``) and MPC's horizons
(``mpc_tuning.json``: IPOPT time), each with what its record holds; a budget the record does not
hold is written "not recorded".

The ``imitation-margin`` block: the imitation learner's teacher margins compared on validation
cost and success (``docs/data/imitation_margin.json``, ``python -m studies.imitation_margin``).

The ``training-budget`` block: the benchmark runs' env steps against their searches' trial
budget, per seed the best validation cost within that budget and over the whole run, read from
the runs' validation curves (``agents/pretrained/rerun/sweep/runs/*/run.json``).
"""
from __future__ import annotations

import json
import sys
from pathlib import Path

from blocks import ROOT, page_arguments, repository_root, write_blocks

DATA = Path("docs") / "data" / "tuning"  # relative to the repository
PAGE, BLOCK, BUDGET_BLOCK = "tuning.md", "tuning", "tuning-budget"
MARGIN_BLOCK, MARGIN_DATA = "imitation-margin", Path("docs") / "data" / "imitation_margin.json"
TRAINING_BLOCK, RUNS = "training-budget", Path("agents") / "pretrained" / "rerun" / "sweep" / "runs"
PRETRAINED = Path("agents") / "pretrained"
#: the benchmarks' tuning records (folder, the label's suffix): the current one, then the -v0 one
BENCHMARKS = ((PRETRAINED / "rerun", ""), (PRETRAINED, " (the -v0 benchmark)"))
FORMAT = "tss-gym tuning summary 1"  # agents.rl.sweep_records.SUMMARY_FORMAT
EMPTY = ("No searches committed yet: `docs/data/tuning/` holds no summary. Run a search "
         "(`python -m agents.sweep --search optuna --env ID --algo ALGO --out DIR`), export it "
         "(`python -m agents.sweep --out DIR --export docs/data/tuning/<name>.json`), commit the "
         "file and rerun `python docs/_scripts/tuning.py`.")


def _count(n: int, noun: str) -> str:
    """'1 trial', '12 trials'."""
    return f"{n} {noun}" if n == 1 else f"{n} {noun}s"


def _num(x, digits: int = 4) -> str:
    if x is None:
        return "-"
    if isinstance(x, bool) or not isinstance(x, (int, float)):
        return str(x)
    if isinstance(x, int) or float(x).is_integer() and abs(x) >= 1:
        return f"{int(x):,}"
    return f"{x:.{digits}g}"


def _space_rows(space: dict) -> list[str]:
    rows = ["| hyperparameter | distribution | range |", "| --- | --- | --- |"]
    for key, (kind, *args) in sorted(space.items()):
        what = {"log": "log-uniform", "uniform": "uniform", "int": "integer",
                "choice": "choice"}.get(kind, kind)
        rng = (", ".join(_num(v) for v in args[0]) if kind == "choice"
               else f"[{_num(args[0])}, {_num(args[1])}]")
        rows.append(f"| `{key}` | {what} | {rng} |")
    return rows


def experiment_text(exp: dict) -> str:
    """The section of one experiment of a summary."""
    space = exp.get("space") or {}
    keys = sorted(space) or sorted({k for t in exp["trials"] for k in (t.get("sampled") or {})})
    milestones = list(exp.get("milestones") or [])
    envs, algos = exp.get("env_ids") or ["?"], exp.get("algos") or ["?"]
    head = [f"**{', '.join(e.split('/')[-1] for e in envs)}, {', '.join(algos)}** "
            f"(experiment `{exp['name']}`, {exp.get('mode', 'unrecorded mode')})", ""]
    facts = []
    if exp.get("mode") == "search":
        facts.append(f"{exp.get('searcher')} searcher (seed {exp.get('searcher_seed')}), "
                     f"{exp.get('samples')} samples of {_num(exp.get('timesteps'))} env steps")
        prune = exp.get("pruning")
        facts.append("pruning: none" if not prune else
                     f"pruning: {prune['scheduler']} on `{prune['time_attr']}`, reduction factor "
                     f"{_num(prune['reduction_factor'])}, milestones "
                     f"{', '.join(_num(m) for m in milestones)} steps")
    if exp.get("mode") == "grid":
        seeds = exp.get("seeds") or []
        facts.append(f"grid: one setting on {'seed' if len(seeds) == 1 else 'each of seeds'} "
                     f"{', '.join(str(x) for x in seeds)}"
                     + (f", {_num(exp['timesteps'])} env steps each" if exp.get("timesteps")
                        else " (the entry's own env steps)"))
    if len(exp.get("trial_seeds") or ()) > 1:
        facts.append(f"seeds {', '.join(str(x) for x in exp['trial_seeds'])} for every trial not "
                     "pruned (pruned on the first seed's milestones), its final cost their mean")
    if exp.get("validation_episodes"):
        facts.append(f"validation: {exp['validation_episodes']} episodes from reset seed "
                     f"{_num(exp.get('validation_first_seed'))}")
    if exp.get("hyperparams"):
        facts.append("overrides of every trial: " + ", ".join(
            f"`{k}={v}`" for k, v in sorted(exp["hyperparams"].items())))
    if exp.get("env_kwargs"):
        facts.append("task settings: " + ", ".join(
            f"`{k}={v}`" for k, v in sorted(exp["env_kwargs"].items())))
    lines = head + ([("; ".join(facts)) + ".", ""] if facts else [])
    if space:
        lines += _space_rows(space) + [""]
    grid = exp.get("mode") == "grid"
    cols = (["trial"] + (["seed"] if grid else []) + [f"`{k}`" for k in keys]
            + ["status", "env steps", "CPU core-s"]
            + [f"cost at {_num(m)}" for m in milestones] + ["final cost"])
    lines += ["| " + " | ".join(cols) + " |",
              "| --- | " + " | ".join("---:" for _ in cols[1:]) + " |"]
    for i, t in enumerate(exp["trials"], 1):
        points = t.get("milestones") or []
        # a keep_best trial is scored at a milestone as the policy it would ship there
        at = {int(p["milestone"]): (_num(p["validation_cost"]) + (
            f" (ships {_num(p['shipped_cost'])})" if p.get("shipped_cost") is not None else ""))
              for p in points if not p.get("final")}
        final = [p["validation_cost"] for p in points if p.get("final")]
        costs = [at.get(int(m), "-") for m in milestones] + [_num(final[0] if final else None)]
        mark = " (chosen)" if exp.get("chosen") and t.get("run") == exp["chosen"] else ""
        sampled = t.get("sampled") or {}
        lines.append("| " + " | ".join([f"{i}{mark}"] + ([str(t.get("seed"))] if grid else [])
                                       + [_num(sampled.get(k)) for k in keys]
                                       + [t["status"], _num(t.get("steps")), _num(t.get("cpu_s"), 3)]
                                       + costs) + " |")
    if any(p.get("shipped_cost") is not None for t in exp["trials"]
           for p in t.get("milestones") or []):
        lines += ["", "The runs keep their best policy (`keep_best`): a milestone's cost is the "
                  "current policy's, and the pruning compared the policy the trial would ship "
                  "there (in parentheses: its curve's best so far); the final cost is the "
                  "selected policy's."]
    counts = ", ".join(f"{n} {s}" for s, n in sorted(exp.get("status_counts", {}).items()))
    lines += ["", f"{_count(len(exp['trials']), 'trial')} ({counts}); "
              f"{_num(exp.get('total_steps'))} env "
              f"steps and {_num(exp.get('total_cpu_s'), 4)} CPU core-seconds in all."]
    errors = [(i, str(t.get("error") or "no error recorded").split("\n")[0].split(", b'")[0])
              for i, t in enumerate(exp["trials"], 1) if t["status"] == "error"]
    if errors:  # shown, never dropped: the search resumes them (resume_errored)
        lines += ["", "Errored trials (the search's command, run again, restarts them, each "
                  "from its last checkpoint if it has one): "
                  + "; ".join(f"{i}: `{e[:160]}`" for i, e in errors) + "."]
    refs = exp.get("references")
    finals = _finished_costs(exp)
    if grid and finals:  # the grid's settings over its seeds: their mean and each seed's
        above = (f"; {sum(c > refs['sdre_alpha']['mean_cost'] for c in finals)} of {len(finals)} "
                 "above SDRE-alpha's cost" if refs else "")
        lines += ["", f"The grid's settings over its {_count(len(finals), 'finished seed')}: "
                  "mean final cost "
                  f"{_num(sum(finals) / len(finals))}, worst {_num(max(finals))}{above}."]
    if refs:
        sd, pd = refs["sdre_alpha"], refs["pd"]
        chosen = [t for t in exp["trials"] if t.get("run") == exp.get("chosen")]
        best = (f" The chosen trial's final cost is {chosen[0]['validation_cost'] / sd['mean_cost']:.2f}x "
                "SDRE-alpha's." if chosen and chosen[0].get("validation_cost") is not None else "")
        lines += ["", f"The baselines on the same {len(sd['costs'])} validation episodes: "
                  f"SDRE-alpha (alpha = {_num(sd['alpha'])} 1/s) {_num(sd['mean_cost'])}, the PD "
                  f"law at its default gains {_num(pd['mean_cost'])} (mean cost).{best}"]
    chosen = [t for t in exp["trials"] if t.get("run") == exp.get("chosen")]
    if chosen and chosen[0].get("seed_costs"):
        lines += ["", "The chosen trial's seeds (seed: validation cost): " + ", ".join(
            f"{c['seed']}: {_num(c['validation_cost'])}" for c in chosen[0]["seed_costs"]) + "."]
    if chosen and chosen[0].get("curve"):  # the search's best run over its training
        lines += ["", "The chosen trial's held-out cost during its training (env steps: cost): "
                  + ", ".join(f"{_num(steps)}: {_num(cost)}" for steps, cost in chosen[0]["curve"])
                  + "."]
    return "\n".join(lines)


def render(root=ROOT) -> dict:
    """{(page, block): content} from the committed summaries under ``root``."""
    root = Path(root)
    files = sorted((root / DATA).glob("*.json"))
    parts = ["Generated by `python docs/_scripts/tuning.py` from `docs/data/tuning/*.json`."]
    others = {(PAGE, BUDGET_BLOCK): budget_text(root), (PAGE, MARGIN_BLOCK): margin_text(root),
              (PAGE, TRAINING_BLOCK): training_budget_text(root)}
    if not files:
        return {(PAGE, BLOCK): "\n\n".join(parts + [EMPTY]) + "\n", **others}
    for f in files:
        data = json.loads(f.read_text())
        if data.get("format") != FORMAT:
            raise ValueError(f"{f}: format {data.get('format')!r}, expected {FORMAT!r}")
        parts.append(f"### `{f.relative_to(root).as_posix()}`")
        parts += [experiment_text(exp) for exp in data["experiments"]]
    parts.append("Cost: the mean over the validation episodes of the deterministic policy (the "
                 "trial's `validation_cost`); a milestone's cost is measured at the first "
                 "rollout start at or past that step count. CPU core-s: the trial's process CPU time (training, "
                 "its evaluations, the final validation; not wall time). A pruned trial stopped "
                 "at its env steps; the chosen trial is the finished one of lowest final cost.")
    return {(PAGE, BLOCK): "\n\n".join(parts) + "\n", **others}


def _load(path: Path) -> dict:
    return json.loads(path.read_text()) if path.is_file() else {}


def _hours(cpu_s) -> str:
    return "not recorded" if cpu_s is None else f"{float(cpu_s) / 3600:.3g}"


def _flat(d: dict, prefix: str = "") -> dict:
    """{"a": {"b": 1}} -> {"a.b": 1} (``--hyperparams``' dotted keys)."""
    out = {}
    for k, v in d.items():
        if isinstance(v, dict) and v:
            out.update(_flat(v, f"{prefix}{k}."))
        else:
            out[f"{prefix}{k}"] = v
    return out


def _finished_costs(exp: dict) -> list[float]:
    """The final validation costs of an experiment's finished trials."""
    return [float(t["validation_cost"]) for t in exp["trials"]
            if t["status"] == "finished" and t.get("validation_cost") is not None]


def _per_trial(exp: dict) -> str:
    """A budget label's tail: the env steps per trial and, for a grid, its overrides (what tells
    a task's grids apart)."""
    text = f"; {_num(exp['timesteps'])} env steps per trial" if exp.get("timesteps") else ""
    if exp.get("mode") == "grid" and exp.get("hyperparams"):
        text += "; " + ", ".join(f"`{k}={v}`" for k, v in sorted(_flat(exp["hyperparams"]).items()))
    return text


def budget_rows(root=ROOT) -> list[tuple]:
    """``(task, tuning, points, validation episodes per point, env steps, CPU core-hours, what
    it chose)`` of every committed tuning record under ``root`` (None: not recorded)."""
    root = Path(root)
    rows = []
    for f in sorted((root / DATA).glob("*.json")):
        for exp in json.loads(f.read_text())["experiments"]:
            counts = ", ".join(f"{n} {k}" for k, n in sorted(exp.get("status_counts", {}).items()))
            chosen = next((t for t in exp["trials"] if t.get("run") == exp.get("chosen")), None)
            grid = exp.get("mode") == "grid"
            label = (f"{', '.join(exp.get('algos') or [])} {'grid' if grid else 'search'} "
                     f"({counts}{_per_trial(exp)})")
            finals = _finished_costs(exp)
            if chosen is not None:
                choice = f"validation cost {_num(chosen.get('validation_cost'))}"
            elif grid and finals:
                choice = (f"mean validation cost {_num(sum(finals) / len(finals))} over "
                          f"{len(finals)} seeds")
            else:
                choice = None
            steps = sum(int(t.get("steps") or 0) for t in exp["trials"])
            cpu_s = sum(float(t.get("cpu_s") or 0.0) for t in exp["trials"])
            for env_id in exp.get("env_ids") or []:
                rows.append((env_id.split("/")[-1], label, len(exp["trials"]),
                             exp.get("validation_episodes"), steps, cpu_s, choice))
    for folder, whose in BENCHMARKS:
        for task, t in sorted(_load(root / folder / "sdre_tuning.json").items()):
            rows.append((task, f"SDRE-alpha: alpha grid{whose}", len(t.get("points", [])),
                         t.get("validation_episodes"), t.get("env_steps"), t.get("cpu_s"),
                         f"alpha = {_num(t.get('chosen_alpha_per_s'))} 1/s"))
        for task, t in sorted(_load(root / folder / "pd_tuning.json").items()):
            rows.append((task, f"PD: gain grid{whose}", len(t.get("points", [])),
                         t.get("validation_episodes"), t.get("env_steps"), t.get("cpu_s"),
                         f"scales ({_num(t.get('chosen_kp_scale'))}, "
                         f"{_num(t.get('chosen_kd_scale'))})"))
        for task, t in sorted(_load(root / folder / "mpc_tuning.json").items()):
            pts = t.get("points", [])
            solve = sum(float(p.get("solve_s", 0.0)) for p in pts) if pts else None
            decisions = (sum(int(p["decisions"]) for p in pts)
                         if pts and all("decisions" in p for p in pts) else None)
            rows.append((task, f"MPC: horizons (IPOPT time){whose}", len(pts),
                         t.get("validation_episodes"), decisions, solve,
                         f"horizon {t.get('chosen_horizon')}"))
    return sorted(rows, key=lambda r: (r[0], r[1]))


def margin_text(root=ROOT) -> str:
    """The ``imitation-margin`` block: per teacher fraction, each seed's validation cost and
    success, the grid's mean and pooled rate, SDRE-alpha on the same starts, the choice."""
    head = (f"Generated by `python docs/_scripts/tuning.py` from `{MARGIN_DATA.as_posix()}` "
            "(`python -m studies.imitation_margin`).")
    data = _load(Path(root) / MARGIN_DATA)
    if not data:
        return head + "\n\nNot measured yet: `" + MARGIN_DATA.as_posix() + "` is not committed.\n"
    grids = data["grids"]
    seeds = sorted({r["seed"] for g in grids for r in g["runs"]})
    lines = [head, "", f"{data['env_id'].split('/')[-1]}, `{data['algo']}`, "
             f"{len(grids[0]['runs'][0]['successes'])} validation starts from reset seed "
             f"{grids[0]['runs'][0]['first_seed']:,} (cost; success):", "",
             "| bc_success_fraction | " + " | ".join(f"seed {s}" for s in seeds)
             + " | mean cost | success | chosen |",
             "| --- | " + " | ".join("---:" for _ in seeds) + " | ---: | ---: | --- |"]
    for g in grids:
        by_seed = {r["seed"]: r for r in g["runs"]}
        cells = [f"{by_seed[s]['validation_cost']:.1f}; "
                 f"{100 * by_seed[s]['validation_success']:.0f}%" if s in by_seed else "-"
                 for s in seeds]
        lines.append(f"| {g['bc_success_fraction']} | " + " | ".join(cells)
                     + f" | {g['validation_cost']:.1f} | {100 * g['validation_success']:.1f}% | "
                     + ("**yes**" if data.get("chosen") == g["label"] else "") + " |")
    ref = data["reference"]
    lines += ["", f"SDRE-alpha (alpha = {ref['alpha_per_s']:.4g} 1/s, the residuals' base) on the "
              f"same starts: cost {ref['validation_cost']:.1f}, success "
              f"{100 * ref['validation_success']:.1f}%. Each run: the policy it ships (its "
              "kept-best model on its base), replayed to its recorded validation costs. The rule: "
              f"{data['rule']}."
              + ("" if data.get("chosen") else " No choice: the grids' seeds differ.")]
    return "\n".join(lines) + "\n"


def search_trial_steps(root=ROOT) -> dict:
    """{(task, algorithm): the most env steps a trial of its committed searches trained (the
    per-trial budget rounded up to the learner's rollouts)}."""
    out = {}
    for f in sorted((Path(root) / DATA).glob("*.json")):
        for exp in json.loads(f.read_text())["experiments"]:
            if exp.get("mode") != "search" or not exp.get("timesteps"):
                continue
            for env_id in exp.get("env_ids") or []:
                for algo in exp.get("algos") or []:
                    key = (env_id.split("/")[-1], algo)
                    per_seed = max(1, len(exp.get("trial_seeds") or ()))  # steps: all seeds'
                    trained = max([int(t.get("steps") or 0) // per_seed for t in exp["trials"]]
                                  + [int(exp["timesteps"])])
                    out[key] = max(out.get(key, 0), trained)
    return out


def best_within(curve: list[dict], steps: int | None = None) -> dict | None:
    """The curve's point of lowest validation cost among those at or before ``steps`` (None:
    the whole curve); ties keep the earlier point, as keep_best does."""
    points = [p for p in curve if steps is None or int(p["steps"]) <= steps]
    return min(points, key=lambda p: float(p["cost"])) if points else None


def training_budget_text(root=ROOT) -> str:
    """The ``training-budget`` block: per (task, algorithm) of the committed keep_best runs whose
    task had a search of that algorithm, each seed's best validation cost within the search's
    env steps per trial and over the whole run."""
    root = Path(root)
    head = (f"Generated by `python docs/_scripts/tuning.py` from `{RUNS.as_posix()}/*/run.json` "
            "(the runs' validation curves) and `docs/data/tuning/*.json` (the searches' env steps "
            "per trial).")
    budgets = search_trial_steps(root)
    groups = {}
    for f in sorted((root / RUNS).glob("*/run.json")):
        run = json.loads(f.read_text())
        key = (run["env_id"].split("/")[-1], run["algo"])
        if run.get("keep_best") and run.get("curve") and key in budgets:
            groups.setdefault(key, []).append(run)
    if not groups:
        return head + "\n\nNo committed keep_best run of a searched (task, algorithm).\n"
    lines = [head, "", "| task | algorithm | seeds | search's env steps per trial | run's env "
             "steps | best validation cost within the search's steps, by seed | over the whole "
             "run (at steps), by seed | mean: within / whole |",
             "| --- | --- | --- | ---: | ---: | --- | --- | --- |"]
    for (task, algo), runs in sorted(groups.items()):
        runs.sort(key=lambda r: int(r["seed"]))
        budget = budgets[(task, algo)]
        within = [best_within(r["curve"], budget) for r in runs]
        whole = [best_within(r["curve"]) for r in runs]
        steps = sorted({int(r["num_timesteps"]) for r in runs})
        mean_in = sum(float(p["cost"]) for p in within) / len(within)
        mean_all = sum(float(p["cost"]) for p in whole) / len(whole)
        lines.append(
            f"| {task} | {algo} | {', '.join(str(r['seed']) for r in runs)} | {_num(budget)} | "
            f"{' / '.join(_num(s) for s in steps)} | "
            + " / ".join(f"{_num(p['cost'])}" for p in within) + " | "
            + " / ".join(f"{_num(p['cost'])} ({_num(int(p['steps']))})" for p in whole)
            + f" | {_num(mean_in)} / {_num(mean_all)} |")
    lines += ["", "The run's agent is its best checkpoint over the whole run (keep_best, scored "
              "on the validation starts). Where the two means differ, training past the "
              "searches' budget found policies that the validation starts score lower; the test "
              "costs are the benchmark's."]
    return "\n".join(lines) + "\n"


def budget_text(root=ROOT) -> str:
    """The ``tuning-budget`` block."""
    rows = budget_rows(root)
    lines = ["Generated by `python docs/_scripts/tuning.py` from `docs/data/tuning/*.json` and "
             "`agents/pretrained/rerun/{sdre,pd,mpc}_tuning.json` (the -v0 benchmark's: "
             "`agents/pretrained/`). Every choice on validation episodes; "
             "CPU core-hours are process CPU time (MPC: IPOPT's solve time); a search's sums "
             "cover the trials that recorded them (an errored trial may record none).", ""]
    if not rows:
        return "\n".join(lines + ["No tuning records committed yet."]) + "\n"
    lines += ["| task | tuning | points / trials | validation episodes each | env steps | "
              "CPU core-hours | choice |", "| --- | --- | ---: | ---: | ---: | ---: | --- |"]
    for task, what, n, eps, steps, cpu, choice in rows:
        lines.append(f"| {task} | {what} | {n} | {_num(eps)} | "
                     f"{'not recorded' if steps is None else _num(steps)} | {_hours(cpu)} | "
                     f"{choice or '-'} |")
    return "\n".join(lines) + "\n"


def main(argv=None) -> int:
    args = page_arguments(__doc__.split("\n")[0]).parse_args(argv)
    root = repository_root(args)
    return write_blocks(render(root), root)


if __name__ == "__main__":
    sys.exit(main())
