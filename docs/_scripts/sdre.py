"""Writes the ``sdre`` block of ``docs/sdre.md`` (cases 1-4, the sensitivity, the reading of
them): ``python docs/_scripts/sdre.py``, from ``docs/data/sdre_cases.json``
(``python -m studies.sdre_cases --out results/sdre --docs``, minutes). The page's ``sdre-speed``
block is another script's.
"""
from __future__ import annotations

import json
import math
import sys
from pathlib import Path

from blocks import ROOT, relative_link, write_blocks

DATA = Path("docs") / "data" / "sdre_cases.json"  # relative to the repository
COMMAND = "python -m studies.sdre_cases --out results/sdre --docs"


def fmt_orbits(v, horizon):
    return f"> {horizon:g}" if v is None or not math.isfinite(v) else f"{v:.1f}"


def build_tables(data):
    """The cases table and the sensitivity table (Markdown) from ``docs/data/sdre_cases.json``."""
    orbits = data["orbits"]
    ALPHA, THETA0, THETA0_SMALL = data["alpha"], tuple(data["theta0"]), tuple(data["theta0_small"])
    CASE_NO = {tuple(k.split("/")): n for k, n in data["case_no"].items()}
    PAPER = {tuple(k.split("/")): tuple(v) for k, v in data["paper"].items()}
    main = ["| case | formulation | theta0 (deg) | alpha | settled (orbits) | paper | transient period (s) "
            "| paper | peak torque (MN*m) | paper | mean abs(a), 1st orbit | cost J |",
            "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
    sens = ["| formulation | variation (others: theta0 = +-2 deg, alpha = 0.05 omega0, Q = I, R = I) "
            "| settled (orbits) | transient period (s) | peak torque (MN*m) | mean abs(a), 1st orbit "
            "| cost J |",
            "| --- | --- | --- | --- | --- | --- | --- |"]

    def th(c):
        return f"{c[0]:g}, {c[1]:g}"

    for f, res in data["formulations"].items():
        ms = {m["label"]: m for m in res["metrics"]}
        cfg = {c[0]: c for c in res["configs"]}
        rows = [("zero torque", THETA0, "-", "no control", ("-", "-", "-"))]
        for suffix, th0 in (("", THETA0), ("/small-angle", THETA0_SMALL)):
            for key in ("zero", "small", "large"):
                if key in ("small", "large") and not suffix:
                    case, p = str(CASE_NO[(f, key)]), PAPER[(f, key)]
                else:
                    case, p = "-", ("-", "-", "-")
                alpha = "0 (plain SDRE)" if key == "zero" else f"{ALPHA[key]:g} omega0"
                rows.append((key + suffix, th0, case, alpha, p))
        for key, th0, case, alpha, p in rows:
            m = ms[key]
            main.append(f"| {case} | {f} | {th(th0)} | {alpha} | {fmt_orbits(m['settle_orbits'], orbits)} "
                        f"| {p[0]} | {m['period']:,.0f} | {p[1]} | {m['peak']:.3f} | {p[2]} "
                        f"| {m['effort']:.2f} | {m['cost']:.1f} |")
        for key in ["small"] + [k for k in cfg if "=" in k]:
            if key == "small":
                label = "none (case %d)" % CASE_NO[(f, "small")]
            elif key.startswith("alpha="):
                label = f"alpha = {key[6:]} omega0"
            elif key.startswith("q="):
                label = f"Q = {key[2:]} * I"
            elif key.startswith("r="):
                label = f"R = {key[2:]} * I"
            else:
                label = f"theta0 = {th(cfg[key][4])} deg"
            m = ms[key]
            sens.append(f"| {f} | {label} | {fmt_orbits(m['settle_orbits'], orbits)} | {m['period']:,.0f} "
                        f"| {m['peak']:.3f} | {m['effort']:.2f} | {m['cost']:.1f} |")
    return "\n".join(main), "\n".join(sens)


def doc_facts(data):
    """The numbers the page's explanation quotes, from the run's data."""
    orbits = data["orbits"]
    mA = {m["label"]: m for m in data["formulations"]["A"]["metrics"]}
    mC = {m["label"]: m for m in data["formulations"]["C"]["metrics"]}

    def so(m):
        return fmt_orbits(m["settle_orbits"], orbits)

    pC01 = mC["small/small-angle"]["period"]
    return dict(effA=mA["small"]["effort"], effC=mC["small"]["effort"],
                sA0=so(mA["zero"]), sA1=so(mA["small"]), sA2=so(mA["large"]),
                sC0=so(mC["zero"]), sC1=so(mC["small"]), sC2=so(mC["large"]),
                det5=data["det5"], pA01=mA["small/small-angle"]["period"],
                pA2=mA["small"]["period"], pA5=mA["theta0=5"]["period"], pC01=pC01,
                dC=100 * abs(pC01 - 3954.8) / 3954.8)


def doc_block(main, sens, modes, orbits, figs, cmd, facts):
    mA, mC = modes["A"], modes["C"]
    return f"""
`agents/` holds the paper's controller (section 3) as the baseline every learned agent is scored
against: `from agents import SDREPolicy; SDREPolicy(env, alpha=...)` (alpha in 1/s) with SB3's
`predict(obs, state, episode_start, deterministic)`, on every registered ID, acting on the decoded
observation only.

- **Cost and units.** The controller minimises the env's own cost `int (e'Qe + a'Ra) dtau`
  (`TaskSpec`: `e = (x - reference)/scale`, angles / 0.1 rad, rates / 0.1 omega0, climber / 1,000 km,
  action `a = Q_phys/force_limit`, `tau = omega0 t`). The Riccati data are scaled the same way
  (`A_s = D^-1 A D / omega0`, `B_s = D^-1 B diag(force_limits) / omega0`, `alpha_s = alpha/omega0`);
  in SI the entries span ~1e-16 (B) to ~1e-9 (A), and the solver's residual and eigenvalue checks
  would have no meaningful tolerance.
- **Factorization.** `f(x) - f(x_ref) = A(x)(x - x_ref)` built numerically from the env's own
  `model.derivative` (never retyped): the Jacobian averaged over 2 Gauss points on the segment
  `x_ref -> x` plus a rank-one correction that makes the identity exact to rounding; `B(x) = df/dQ`
  (exact, the equations are affine in Q). All probes of a batch of decisions go through one batched
  `derivative` call. Near the target it is the LQR of the linearization. States with zero weight
  (the full model's `r, nu, r_dot, nu_dot`) are not regulated: they enter as parameters. The known
  drift `d = f(x_ref) - dx_ref/dt` (moving climber, holding force, non-circular orbit; zero on the
  libration tasks) gets a feedforward: the frozen problem's LQ-optimal steady state `(e*, a*)`
  (minimise `e'Qe + a'Ra` on `A e + B a + d = 0`), `a = a* - K(e - e*)`, or the least-squares
  cancellation `-B^+ d` where that steady state leaves the cost's scale or the actuator box
  (`feedforward='optimal' | 'cancel' | 'none'`). `agents/sdre.py` documents the details.
- **Riccati.** `agents/riccati.py`: from scratch at every decision, the matrix sign function of the
  Hamiltonian of `(A + alpha I, B, Q, R)` (determinant scaling, compiled), `P` by least squares, one
  or two Newton-Kleinman polish steps; accepted only with a small backward residual and a certified
  Hurwitz closed loop `A + alpha I - BK`; otherwise Newton-Kleinman from the previous decision's `P`
  or Bass's gain, then scipy's `solve_continuous_are` (polished by Newton steps), otherwise (PBH test
  reports why) the previous gain, the gain at the reference, or zero feedback. Speed:
  `python benchmarks/sdre_speed.py` ([below](#speed)).

**Cases 1-4** (`{cmd}`; this block: `python docs/_scripts/sdre.py` from
`docs/data/sdre_cases.json`): Libration-A/C tasks (circular orbit, climber fixed at mid-tether),
env cost Q = I, R = I, torque limit 1 MN*m, control interval 240 s, the env's RK4 (2 steps per interval),
`theta1 = 2 deg, theta2 = -2 deg` at rest (also +-0.1 deg: no saturation), {orbits:g} orbits of
2 pi / omega0 = 86,164 s, all runs of a formulation in one batch (`studies/sdre_cases.py`). The paper's
Q, R, alpha and initial angles were lost, so the alphas are round fractions of omega0 chosen to show
the effect (not fitted to the paper). *Settled*: both angles stay below 1 % of the run's initial
largest angle. *Transient period*: dominant frequency of theta1 over the first orbit. *Cost J*: the
env's cost over the run. Linearized open-loop periods about theta = 0:
A {mA[0]:,.0f} s (fast) and {mA[1]:,.0f} s (pitch); C {mC[0]:,.0f} s and {mC[1]:,.0f} s.

{main}

Sensitivity (one parameter at a time about case 1/3):

{sens}

Reading the numbers. (1) *The torque limit binds.* The transient is the anti-phase ("kink")
mode, whose rate is ~30 omega0 times its angle; with the env's weights the SDRE gain on the rates
is ~1 per 0.1 omega0, so from +-2 deg every alpha saturates at the 1 MN*m limit during the first
orbit (mean abs(a) {facts['effA']:.2f} / {facts['effC']:.2f} for case 1 / 3): the peak torque is the limit for every alpha, and alpha shows in the
settling instead (A: {facts['sA0']} orbits for alpha = 0, {facts['sA1']} / {facts['sA2']} for cases 1 / 2; C: {facts['sC0']}, {facts['sC1']}, {facts['sC2']}). In the
unsaturated regime (+-0.1 deg rows) the paper's claim appears in both metrics: larger alpha settles
faster *and* peaks higher. The paper's peaks (0.16-0.35 MN*m, no saturation) and slower settling
(~10 orbits) point to a weaker controller (larger R or smaller initial angles; lost), which we do not
fit. (2) *The period depends on the amplitude.* The kink mode's inertia grows as the V opens: the
theta block of the mass matrix has determinant m_D l^4 (m_B + m_D sin^2(theta1 - theta2)) (formulation
A, l1 = l2 = l), i.e. x{facts['det5']:.1f} at +-5 deg relative to theta = 0, since the end mass D must move along the
tether; the natural angle scale is sqrt(m_B/m_D) = 5.7 deg. So the period grows from the linear value
(A {facts['pA01']:,.0f} s at +-0.1 deg) to {facts['pA2']:,.0f} s at +-2 deg and {facts['pA5']:,.0f} s at +-5 deg. Formulation C at small angles
({facts['pC01']:,.0f} s) is within {facts['dC']:.0f} % of the paper's 3,954.8 s; for A our model has no oscillation near the paper's
1,930 s at any amplitude, so the paper's case-1 parameters (lost) must differ from ours ([MODEL.md](MODEL.md)).
(3) Only the ratio of Q to R matters for the gain (the rows Q = 10 I and R = 0.1 I coincide); a
cheaper state weight settles slower with less effort. Zero torque does not settle at all: the
free librations are undamped.

{figs}
"""


def render(root=ROOT) -> dict:
    """{(page, block): content} from the committed data under ``root``."""
    root = Path(root)
    data = json.loads((root / DATA).read_text())
    main_t, sens_t = build_tables(data)
    modes = {f: v["modes"] for f, v in data["formulations"].items()}
    figs = "\n".join(f"![{Path(name).stem}]({relative_link(Path('docs/figures') / name, 'sdre.md', root)})"
                     for name in data["figures"])
    return {("sdre.md", "sdre"): doc_block(main_t, sens_t, modes, data["orbits"], figs, COMMAND,
                                           doc_facts(data))}


def main(root=ROOT) -> int:
    return write_blocks(render(root), root)


if __name__ == "__main__":
    sys.exit(main())
