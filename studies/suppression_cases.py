"""SDRE with a prescribed degree of stability on the suppression task: the table of
``docs/envs.md``'s block ``suppression``.

``python -m agents.suppression_cases --docs`` runs SDRE (``agents.SDREPolicy``) with alpha in ``ALPHAS`` (times omega0) on the reset
seeds ``SEEDS`` of both Suppression IDs (about a minute per formulation on one core) and writes
the block. A measurement at the end of the chain: it runs a policy on the envs.
"""
from __future__ import annotations

import argparse
import math

import numpy as np

from tss_gym.envs.suppression import SUCCESS_ANGLE, SUPPRESSION_ALPHA


ALPHAS = (0.0, 0.05, 0.1, 0.2)  #: SDRE's alpha, times omega0
SEEDS = (0, 1, 2)  #: reset seeds of the measured episodes


def sdre_episode(env_id: str, alpha_w: float, seed: int, **kwargs) -> dict:
    """One episode of SDRE with ``alpha = alpha_w omega0``: its cost (minus the return), success,
    last-orbit angle (deg), termination, how many steps used the full torque on an angle, and the
    settling time (orbits until both angles stay below ``SUCCESS_ANGLE``; NaN: not by the end)."""
    import gymnasium as gym

    from . import SDREPolicy

    env = gym.make(env_id, **kwargs)
    orbit_rate = env.unwrapped.params.orbit_rate
    policy = SDREPolicy(env, alpha=alpha_w * env.unwrapped.params.orbit_rate)
    obs, _ = env.reset(seed=seed)
    cost, saturated, start, last_above = 0.0, 0, True, 0
    while True:
        action, _ = policy.predict(obs, episode_start=np.array([start]))
        start = False
        saturated += int(np.any(np.abs(action) >= 1.0))
        obs, reward, terminated, truncated, info = env.step(action)
        cost -= reward
        if np.abs(info["state"][:2]).max() >= SUCCESS_ANGLE:
            last_above = info["step"]
        if terminated or truncated:
            env.close()
            return {"cost": cost, "success": info["success"],
                    "angle_deg": math.degrees(info["last_orbit_max_angle"]),
                    "termination": info["termination"], "saturated_steps": saturated,
                    "steps": info["step"],
                    "settle_orbits": (math.nan if last_above == info["step"] else
                                      last_above * env.unwrapped.dt * orbit_rate / (2 * math.pi))}


def sdre_table(formulations=("A", "C"), alphas=ALPHAS, seeds=SEEDS, **kwargs) -> str:
    """A markdown table: per formulation and SDRE alpha, the success rate, the mean cost (the
    task's weighted cost, and the unweighted one), and the last orbit's largest angle over
    ``seeds``."""
    rows = ["| ID | SDRE alpha | success | cost (mean) | unweighted cost (mean) | "
            "last-orbit max angle, deg (min-max) | settled below 0.1 deg after, orbits (min-max) | "
            "steps at full torque (mean) |",
            "|----|-----------:|--------:|------------:|-----------------------:|"
            "------------------------------------:|---------------------------------------------:|"
            "----------------------------:|"]
    for f in formulations:
        env_id = f"tss_gym/Suppression-{f}-v0"
        for a in alphas:
            eps = [sdre_episode(env_id, a, s, **kwargs) for s in seeds]
            flat = [sdre_episode(env_id, a, s, stability_alpha=0.0, **kwargs) for s in seeds]
            ang = [e["angle_deg"] for e in eps]
            settle = [e["settle_orbits"] for e in eps]
            ends = {e["termination"] for e in eps} - {None}
            note = f" (ended: {', '.join(sorted(ends))})" if ends else ""
            rows.append(f"| {env_id} | {a:g} omega0 | {sum(e['success'] for e in eps)}/{len(eps)}"
                        f"{note} | {np.mean([e['cost'] for e in eps]):.4g} | "
                        f"{np.mean([e['cost'] for e in flat]):.4g} | "
                        f"{min(ang):.3g}-{max(ang):.3g} | {_span(settle)} | "
                        f"{np.mean([e['saturated_steps'] for e in eps]):.0f} |")
    return "\n".join(rows)


def _span(values) -> str:
    """'min-max' of the finite values, with how many did not settle ('not settled' if none did)."""
    done = [v for v in values if not math.isnan(v)]
    if not done:
        return "not settled"
    text = f"{min(done):.2f}-{max(done):.2f}"
    return text if len(done) == len(values) else f"{text} ({len(values) - len(done)} not settled)"


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--docs", action="store_true",
                    help="write the table into docs/envs.md (block 'suppression')")
    args = ap.parse_args(argv)
    table = sdre_table()
    seeds = ", ".join(str(s) for s in SEEDS)
    text = (f"SDRE (`agents.SDREPolicy`, alpha in units of omega0) on the default task, reset seeds "
            f"{seeds}; cost: minus the return (weighted by the default `stability_alpha` = "
            f"{SUPPRESSION_ALPHA:g} omega0); unweighted cost: the same policy on "
            f"`stability_alpha=0`; success: the largest angle over the last orbit below "
            f"{math.degrees(SUCCESS_ANGLE):g} deg. Generated by "
            f"`python -m agents.suppression_cases --docs`.\n\n{table}\n")
    print(text)
    if args.docs:
        from tss_gym.readme_blocks import update_doc
        print("wrote", update_doc("envs.md", "suppression", text))



if __name__ == "__main__":
    main()
