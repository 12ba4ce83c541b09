"""Writes the ``robustness`` block of ``docs/robustness.md``: ``python docs/_scripts/robustness.py``.

Renders ``docs/data/robustness.json``, the rows written by ``python -m studies.robustness --docs``
(about 45 min; it also draws ``docs/figures/robustness.png``): per task, axis, condition and
policy the mean cost with its bootstrap interval and the episodes that ended early.
"""
from __future__ import annotations

import json
import sys
from pathlib import Path

from agents.evaluation.seeds import TEST

from blocks import ROOT, write_blocks

DATA = Path("docs") / "data" / "robustness.json"  # relative to the repository
COMMAND = "python docs/_scripts/robustness.py"
STUDY = "python -m studies.robustness --docs"


def break_even(rows: list[dict]) -> dict:
    """{(task, axis): text}: per side of the nominal model (factors below 1, above 1), walking
    outwards from 1, the first factor at which a learned agent's mean cost is at or below SDRE's
    with the nominal model; or that a learned agent is already there without mismatch."""
    agents = ("PPO", "PPO (robust-trained)")
    out = {}
    for (task, axis) in sorted({(r["task"], r["axis"]) for r in rows if r["axis"] != "realism"}):
        cells = {(r["condition"], r["policy"]): r["mean"] for r in rows
                 if r["task"] == task and r["axis"] == axis}

        def winner(f):
            sdre = cells.get((f"{f:g}", "SDRE (nominal model)"))
            for agent in agents:
                c = cells.get((f"{f:g}", agent))
                if sdre is not None and c is not None and c <= sdre:
                    return agent
            return None

        factors = sorted({float(r["condition"]) for r in rows
                          if r["task"] == task and r["axis"] == axis})
        if 1.0 in factors and winner(1.0):
            out[(task, axis)] = f"{winner(1.0)} at or below SDRE already without mismatch"
            continue
        parts = []
        for side, fs in (("below", sorted((f for f in factors if f < 1), reverse=True)),
                         ("above", sorted(f for f in factors if f > 1))):
            if not fs:
                continue
            hit = next(((f, winner(f)) for f in fs if winner(f)), None)
            parts.append(f"x{hit[0]:g} ({hit[1]})" if hit else
                         f"none {side} 1 in the grid ({', '.join(f'x{f:g}' for f in fs)})")
        out[(task, axis)] = "; ".join(parts)
    return out


def degradation(rows: list[dict], names: list[str]) -> list[str]:
    """Markdown lines: per task, every condition's mean cost over the same policy's without
    mismatch or option (the nominal model's); how much each policy loses, whatever its level."""
    lines = []
    for task in dict.fromkeys(r["task"] for r in rows):
        mine = [r for r in rows if r["task"] == task]
        base = {r["policy"]: r["mean"] for r in mine
                if r["axis"] == "realism" and r["condition"] == "nominal"}
        if not base:
            continue
        lines += [f"**{task}: cost relative to the same policy on the nominal task**", "",
                  "| condition | " + " | ".join(names) + " |", "|---|" + "---:|" * len(names)]
        for axis, cond in dict.fromkeys((r["axis"], r["condition"]) for r in mine):
            if (axis == "realism" and cond == "nominal") or (axis != "realism" and cond == "1"):
                continue
            cells = []
            for n in names:
                m = [r["mean"] for r in mine if r["axis"] == axis and r["condition"] == cond
                     and r["policy"] == n]
                cells.append(f"{m[0] / base[n]:.2f}x" if m and base.get(n) else "")
            label = cond if axis == "realism" else f"{axis} x {cond}"
            lines.append(f"| {label} | " + " | ".join(cells) + " |")
        lines.append("")
    return lines


def findings(rows: list[dict]) -> list[str]:
    """Markdown bullet lines read off the table: per task the best policy on the nominal task,
    the realism option that costs SDRE (nominal model) the most and what it costs PPO, and the
    full robust variant's SDRE / PPO cost ratio, and there the robust-trained PPO against the
    nominal-trained one and the SDRE oracle."""
    out = []
    for task in dict.fromkeys(r["task"] for r in rows):
        cell = {(r["axis"], r["condition"], r["policy"]): r["mean"] for r in rows
                if r["task"] == task}
        nom = {p: c for (a, k, p), c in cell.items() if a == "realism" and k == "nominal"}
        if not nom or "SDRE (nominal model)" not in nom:
            continue
        best = min(nom, key=nom.get)
        out.append(f"- {task}: on the nominal task {best} has the lowest mean cost "
                   f"({nom[best]:.4g} against SDRE's {nom['SDRE (nominal model)']:.4g}).")
        opts = [k for (a, k, p) in cell if a == "realism" and p == "SDRE (nominal model)"
                and k not in ("nominal", "robust variant (all)")]
        if opts and "PPO" in nom:
            worst = max(opts, key=lambda k: cell[("realism", k, "SDRE (nominal model)")])
            r_s = cell[("realism", worst, "SDRE (nominal model)")] / nom["SDRE (nominal model)"]
            r_p = cell[("realism", worst, "PPO")] / nom["PPO"]
            out.append(f"  The option that costs SDRE the most is `{worst}`: x{r_s:.2f} for "
                       f"SDRE (nominal model), x{r_p:.2f} for PPO.")
        full = ("realism", "robust variant (all)")
        if (*full, "PPO") in cell and (*full, "SDRE (nominal model)") in cell:
            out.append(f"  On the full robust variant SDRE (nominal model) costs "
                       f"{cell[(*full, 'SDRE (nominal model)')]:.4g}, PPO "
                       f"{cell[(*full, 'PPO')]:.4g} (ratio "
                       f"{cell[(*full, 'SDRE (nominal model)')] / cell[(*full, 'PPO')]:.2f}).")
        robust = (*full, "PPO (robust-trained)")
        if robust in cell and (*full, "PPO") in cell and (*full, "SDRE (true model)") in cell:
            out.append(f"  There the robust-trained PPO costs {cell[robust]:.4g} against the "
                       f"nominal-trained PPO's {cell[(*full, 'PPO')]:.4g} and the SDRE "
                       f"oracle's (true model) {cell[(*full, 'SDRE (true model)')]:.4g}.")
    return out


def markdown(rows: list[dict], n_episodes: int) -> str:
    """The generated tables: per task and axis, conditions x policies."""
    names = list(dict.fromkeys(r["policy"] for r in rows))
    lines = [f"Mean cost (minus the return) over the first {n_episodes} test starts "
             f"(reset seeds {TEST.start:,}..), 95% bootstrap interval in brackets; "
             "`(k ended)`: episodes that ended early. Generated by "
             f"`{COMMAND}` from `{DATA.as_posix()}` (the runs: `{STUDY}`).", ""]
    lines += ["**Findings** (read off the tables below by the same command):", ""]
    lines += findings(rows) + [""]
    for task in dict.fromkeys(r["task"] for r in rows):
        for axis in dict.fromkeys(r["axis"] for r in rows if r["task"] == task):
            head = "truth / nominal" if axis != "realism" else "condition"
            lines += [f"**{task}, {axis}**", "",
                      f"| {head} | " + " | ".join(names) + " |",
                      "|---|" + "---:|" * len(names)]
            for cond in dict.fromkeys(r["condition"] for r in rows
                                      if r["task"] == task and r["axis"] == axis):
                cells = []
                for n in names:
                    (r,) = [r for r in rows if r["task"] == task and r["axis"] == axis
                            and r["condition"] == cond and r["policy"] == n]
                    why = ", ".join(f"{k} {v}" for k, v in sorted(r.get("terminations", {}).items()))
                    ended = (f" ({r['ended_early']} ended{': ' + why if why else ''})"
                             if r["ended_early"] else "")
                    cells.append(f"{r['mean']:.4g} [{r['low']:.4g}, {r['high']:.4g}]{ended}")
                label = f"{axis} x {cond}" if axis != "realism" else cond
                lines.append(f"| {label} | " + " | ".join(cells) + " |")
            lines.append("")
    lines += degradation(rows, names)
    lines += ["**Break-even** (per side of the nominal model, the first factor outwards from 1 at "
              "which a learned agent's mean cost is at or below SDRE's with the nominal model):", ""]
    for (task, axis), text in break_even(rows).items():
        lines.append(f"- {task}, {axis}: {text}")
    return "\n".join(lines) + "\n"


def render(root=ROOT) -> dict:
    """{(page, block): content} from the committed data under ``root``."""
    rows = json.loads((Path(root) / DATA).read_text())
    body = (markdown(rows, rows[0]["episodes"])
            + "\n![cost against the climber-mass mismatch](figures/robustness.png)\n")
    return {("robustness.md", "robustness"): body}


def main(root=ROOT) -> int:
    if not (Path(root) / DATA).is_file():
        print(f"robustness block of docs/robustness.md LEFT AS COMMITTED: {DATA} is missing "
              f"(`{STUDY}` writes it, about 45 min)")
        return 0
    return write_blocks(render(root), root)


if __name__ == "__main__":
    sys.exit(main())
