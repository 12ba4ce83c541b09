"""The text table of an evaluation (``[(label, evaluate_policy_on result)]``): what the
evaluation command prints and writes beside its JSON, and what the docs page of the agents shows."""
from __future__ import annotations

import math

from .rollout import SETTLE_BOUND_DEG


def _fmt(x, nd=3):
    if x is None or (isinstance(x, float) and math.isnan(x)):
        return "n/a"
    if isinstance(x, float) and math.isinf(x):
        return "never"
    if abs(x) >= 1e4 or (0 < abs(x) < 1e-3):
        return f"{x:.3e}"
    return f"{x:.{nd}g}" if abs(x) >= 1 else f"{x:.{nd}f}"


def markdown_table(results: list[tuple[str, dict]]) -> str:
    """Markdown table of [(label, evaluate_policy_on result)]."""
    gap = any("gap" in r for _, r in results)
    lines = ["| policy | cost mean | cost std | cost median | settled | settle (orbits, median) | "
             "final max abs theta (deg, median) | peak torque (MN*m, max) | "
             "effort ((MN*m)^2*orbit, mean) | terminated |" + (" gap to optimal (mean) |" if gap else ""),
             "| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |" + (" ---: |" if gap else "")]
    for label, r in results:
        fewer = r.get("n_episodes") != results[0][1].get("n_episodes") and "optimal" not in r
        label = f"{label} (first {r['n_episodes']} episodes)" if fewer else label
        lines.append(
            f"| {label} | {_fmt(r['cost']['mean'], 4)} | {_fmt(r['cost']['std'], 3)} | "
            f"{_fmt(r['cost']['median'], 3)} | {r['success_rate']:.0%} | "
            f"{_fmt(r['settle_orbits']['median'])} | {_fmt(r['final_angle_deg']['median'])} | "
            f"{_fmt(r['peak_torque']['max'])} | {_fmt(r['effort']['mean'])} | "
            f"{r['terminated_rate']:.0%} |" + (f" {_gap_text(r)} |" if gap else ""))
    first = results[0][1] if results else {}
    lines.append("")
    lines.append(f"{first.get('n_episodes', '?')} held-out episodes (reset seeds "
                 f"{first.get('seed', '?')}..{first.get('seed', 0) + first.get('n_episodes', 1) - 1})"
                 f", env kwargs {first.get('env_kwargs', {}) or 'default'}; settled = every "
                 f"libration angle within {SETTLE_BOUND_DEG} deg of the reference to the end of the "
                 "episode, not terminated.")
    for label, r in results:
        if hasattr(r, "get") and r.get("mpc_stats"):
            lines.append(f"{label}: IPOPT failures and fallbacks {r['mpc_stats']}.")
    opt = next((r for _, r in results if "optimal" in r), None)
    if opt is not None:
        o = opt["optimal"]
        lines.append(f"Optimal: the open-loop optimum of each episode with perfect knowledge "
                     f"(`agents.control.mpc.optimal.solve_optimal`: multiple shooting, IPOPT), a "
                     f"local optimum and so a reference, not a bound; computed on the first "
                     f"{o['episodes']} "
                     f"episode(s); gap = (cost - optimal) / optimal, mean over those episodes; "
                     f"IPOPT not better than its warm start (best rollout kept): {o['fallbacks']}; "
                     f"solve time {o['solve_s_mean']:.1f} s per episode (mean).")
    return "\n".join(lines)


def _gap_text(r) -> str:
    g = r.get("gap")
    if g is None:
        return "n/a"
    return f"{100 * g['mean']:.2f}%"
