"""docs/benchmark.md's tables of the benchmark's training runs (its ``run.json`` records): their
compute and selected policies (block ``benchmark-runs``) and the settings they trained with
that ``agents/rl/hyperparams.yaml`` no longer gives (block ``benchmark-settings``). Written by
``docs/_scripts/benchmark.py``."""
from __future__ import annotations

import json
from pathlib import Path

from agents.rl.hyperparams import KEEP_BEST_RULES, get_hyperparams


def _runs_by_pair(sweep_dir: Path) -> dict:
    """{(env_id, algo): its runs' ``run.json`` records by seed}, pairs in sorted order."""
    groups: dict = {}
    for rj in sorted(Path(sweep_dir).glob("runs/*/run.json")):
        r = json.loads(rj.read_text())
        groups.setdefault((r["env_id"], r["algo"]), []).append(r)
    return {k: sorted(v, key=lambda r: int(r["seed"])) for k, v in sorted(groups.items())}


#: keep_best's default rule as run.json names it
COST_RULE = KEEP_BEST_RULES["cost"]


def runs_compute_table(sweep_dir: Path) -> str:
    """Per (task, algo) of the benchmark's compact runs: runs, env steps per run and the CPU
    core-hours of learning and held-out evaluation (their ``run.json``), and the step of the
    policy each run ships (``keep_best``'s selection on validation starts, by seed; "last" for a
    run that ships its last policy; a selection rule other than the lowest cost is named), and
    the training steps whose cost the run capped (``step_cost_cap``), by seed."""
    groups = _runs_by_pair(sweep_dir)
    lines = ["| task | algo | runs | env steps per run | agent's policy at (steps, by seed) | "
             "training steps of a capped cost (by seed) | CPU core-h (learning + evaluation) |",
             "|---|---|---:|---:|---|---|---:|"]
    total = 0.0
    for (env_id, algo), runs in groups.items():
        task = env_id.split("/")[-1]
        steps = sorted({int(r["num_timesteps"]) for r in runs})
        hours = sum(float(r["cpu_s"]) + float(r.get("eval_cpu_s") or 0.0) for r in runs) / 3600
        total += hours
        chosen = " / ".join(_steps_k(r["selected"]["steps"]) if r.get("selected") else "last"
                            for r in runs)
        rules = sorted({r["selected"]["rule"] for r in runs if r.get("selected")} - {COST_RULE})
        if rules:  # a selection other than the lowest validation cost is named
            chosen += " (" + "; ".join(rules) + ")"
        lines.append(f"| {task} | {algo} | {len(runs)} | "
                     + " / ".join(f"{n:,}" for n in steps) + f" | {chosen} | "
                     f"{_capped(runs)} | {hours:.2f} |")
    return "\n".join(lines) + f"\n\nTotal: {total:.2f} core-h of training."


#: a setting's default where a run.json or the yaml leaves it out (the same training)
SETTING_DEFAULTS = {"keep_best": False, "keep_best_rule": "cost", "step_cost_cap": None}


def _training_settings(hp: dict, timesteps=None) -> dict:
    """A run's training-defining settings: its hyperparameters with the defaults of
    :data:`SETTING_DEFAULTS` filled in and, for a run, the env steps it was asked for as
    ``n_timesteps`` (its record keeps the entry's value beside a ``--timesteps`` override)."""
    out = {**SETTING_DEFAULTS, **{k: v for k, v in hp.items() if v is not None}}
    if timesteps is not None:
        out["n_timesteps"] = int(timesteps)
    return out


def settings_drift_table(sweep_dir: Path) -> str:
    """Per (task, algo) of the benchmark's runs, the settings their ``run.json`` records that
    differ from what ``agents/rl/hyperparams.yaml`` gives that pair now: what ``python train.py``
    would train differently from the rows."""
    groups = _runs_by_pair(sweep_dir)
    lines = ["| task | algo | setting | the rows' (by seed) | the yaml's now |",
             "|---|---|---|---|---|"]
    drifting = 0
    for (env_id, algo), runs in groups.items():
        now = _training_settings(get_hyperparams(env_id, algo))
        rows = [_training_settings(r["hyperparams"], r.get("timesteps")) for r in runs]
        keys = sorted({k for h in rows for k in h} | set(now))
        diff = [k for k in keys if any(h.get(k) != now.get(k) for h in rows)]
        drifting += bool(diff)
        for k in diff:
            values = [json.dumps(h.get(k)) for h in rows]
            shown = values[0] if len(set(values)) == 1 else " / ".join(values)
            lines.append(f"| {env_id.split('/')[-1]} | {algo} | `{k}` | {shown} | "
                         f"{json.dumps(now.get(k))} |")
    if not drifting:
        return f"Every one of the {len(groups)} (task, algo) groups trained with the yaml's settings."
    return ("\n".join(lines) + f"\n\n{drifting} of {len(groups)} (task, algo) groups of rows were "
            "trained with settings the yaml no longer gives (`null`: not set); the others match it.")


def _capped(runs: list[dict]) -> str:
    """The runs' (by seed) capped training steps and the cap (``run.json``'s ``step_cost_cap``);
    "no cap" where none had one."""
    records = [r.get("step_cost_cap") for r in runs]
    if not any(records):
        return "no cap"
    caps = sorted({f"{rec['cap']:.3g}" for rec in records if rec})
    return (" / ".join(f"{rec['capped_steps']:,}" if rec else "no cap" for rec in records)
            + f" (cap {', '.join(caps)} per step)")


def _steps_k(n: int) -> str:
    return f"{n / 1e6:.2f}M" if n >= 1_000_000 else f"{n / 1e3:.0f}k"
