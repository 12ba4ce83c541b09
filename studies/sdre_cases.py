"""The paper's SDRE cases 1-4 (sections 5.1 and 5.2, Figures 16-23), reproduced.

    python -m studies.sdre_cases --out results/sdre [--docs] [--orbits 12]

writes the runs' metrics to ``results/sdre/cases.json`` and the figures beside it; ``--docs``
(alias ``--readme``) also writes them to ``docs/data/sdre_cases.json`` and copies two figures to
``docs/figures/``, from which ``python docs/_scripts/sdre.py`` writes the tables and the reading
of them into ``docs/sdre.md``.

Setting (the paper's Q, R, alpha and initial angles were lost; docs/MODEL.md): the circular-orbit
reduced models with the climber fixed at mid-tether, i.e. the ``tss_gym/Libration-{A,C}-v0`` tasks,
with their cost (``Q = I4``, ``R = I2`` in the scaled units of ``TaskSpec``: angles / 0.1 rad,
rates / 0.1 omega0, torques / 1 MN*m, time tau = omega0 t), control interval (240 s), integrator
(``tss_gym.dynamics.rk4_step``, 2 RK4 steps per interval, zero-order hold) and torque limit
(1 MN*m). Initial state ``theta1 = 2 deg, theta2 = -2 deg`` (mainly the fast anti-phase mode, the
paper's "high-frequency oscillation"), rates 0; the same alphas also from +-0.1 deg (no saturation).
Degrees of stability: ``alpha = 0`` (plain SDRE), ``0.05 omega0`` (cases 1, 3: "smaller") and ``0.2 omega0`` (cases 2, 4:
"larger"); a sensitivity sweep varies alpha, the Q weight, the R weight and the initial angle one
at a time. One orbit is 2 pi / omega0 = 86,164 s.

Metrics: *settled* = the time after which both ``|theta_k|`` stay below 1 % of the run's initial
largest angle (0.02 deg from +-2 deg); *transient period* = period of the dominant frequency of
``theta1`` over the first orbit (Hann window, zero padding, the mean removed); *peak torque* = max ``|Q_theta|`` in MN*m;
*cost* = the env's cost ``int (e'Qe + a'Ra) dtau`` (trapezoid per interval, as the env's reward).
All configurations of one formulation run as one batch (a batched SDC, one batched Riccati solve).
"""
from __future__ import annotations

import argparse
import json
import math
import shutil
import time
from pathlib import Path

import numpy as np

from agents.control.sdre.riccati import solve_care
from agents.control.sdre.controller import SDREController
from tss_gym.dynamics import reduced_terms, rk4_step
from tss_gym.envs.libration import LibrationEnv
from tss_gym.params import TSSParams

DATA = Path(__file__).resolve().parents[1] / "docs" / "data" / "sdre_cases.json"

PAPER = {  # sections 5.1, 5.2: (orbits to suppress, transient period s, peak torque MN*m)
    ("A", "small"): ("~10", "~1,930", "~0.16"),
    ("A", "large"): ("~8", "~1,930", "~0.28"),
    ("C", "small"): ("~10", "~3,954.8", "~0.35"),
    ("C", "large"): ("faster (~8)", "~3,954.8", "similar, converges faster"),
}
CASE_NO = {("A", "small"): 1, ("A", "large"): 2, ("C", "small"): 3, ("C", "large"): 4}
ALPHA = {"zero": 0.0, "small": 0.05, "large": 0.2}  # times omega0
THETA0 = (2.0, -2.0)  # deg: cases 1-4 and the sensitivity sweep
THETA0_SMALL = (0.1, -0.1)  # deg: the unsaturated (linear) regime
SETTLE_FRACTION = 0.01


def make_task(formulation: str):
    """The Libration task's TaskSpec (the env is built only for its task)."""
    return LibrationEnv(formulation=formulation).task


def configurations():
    """[(key, alpha/omega0, q, r, theta0 deg)]: the three main runs at THETA0 and at
    THETA0_SMALL, then the sensitivity sweep (one parameter at a time about case 1/3)."""
    out = [(name, a, 1.0, 1.0, THETA0) for name, a in ALPHA.items()]
    out += [(name + "/small-angle", a, 1.0, 1.0, THETA0_SMALL) for name, a in ALPHA.items()]
    out += [(f"alpha={a:g}", a, 1.0, 1.0, THETA0) for a in (0.02, 0.1, 0.5)]
    out += [(f"q={q:g}", ALPHA["small"], q, 1.0, THETA0) for q in (0.1, 10.0)]
    out += [(f"r={r:g}", ALPHA["small"], 1.0, r, THETA0) for r in (0.1, 10.0)]
    out += [(f"theta0={th[0]:g}", ALPHA["small"], 1.0, 1.0, th) for th in ((1.0, -1.0), (5.0, -5.0))]
    return out


def run_formulation(formulation: str, orbits: float, configs=None):
    """Simulate every configuration (key, alpha/omega0, q, r, theta0 deg) and zero torque (from the
    first configuration's theta0); returns a dict of arrays."""
    task = make_task(formulation)
    w = task.omega0
    configs = configurations() if configs is None else configs
    ctrls = [SDREController(task, alpha=a * w, Q=q * task.Q, R=r * task.R)
             for _, a, q, r, _ in configs]
    nc = len(configs)
    N = nc + 1  # the last row: zero torque
    m = task.state_dim
    Aalpha = np.array([c.alpha_s for c in ctrls])[:, None, None] * np.eye(m)
    Qs = np.stack([c.Q for c in ctrls])
    Rs = np.stack([c.R for c in ctrls])
    P = np.stack([c.P_ref for c in ctrls])
    x = np.zeros((N, m))
    x[:nc, :2] = np.radians([c[4] for c in configs])
    x[nc, :2] = np.radians(configs[0][4])  # zero torque from the first configuration's start
    dt, sub = task.dt, task.substeps
    steps = int(round(orbits * 2 * math.pi / w / dt))
    ts = np.arange(steps + 1) * dt
    X = np.empty((steps + 1, N, m))
    A_act = np.zeros((steps, N, task.n_act))
    X[0] = x
    n_fail = 0
    n_scipy = 0
    t_solve = 0.0
    for k in range(steps):
        t = ts[k]
        fac = ctrls[0].factorize(np.full(nc, t), x[:nc])  # the SDC does not depend on Q, R, alpha
        t0 = time.perf_counter()
        P_new, info = solve_care(fac.A + Aalpha, fac.B, Qs, Rs, P)
        t_solve += time.perf_counter() - t0
        n_scipy += info.n_scipy
        ok = info.ok
        n_fail += int((~ok).sum())
        P = np.where(ok[:, None, None], P_new, P)  # fallback: previous solution
        K = np.linalg.solve(Rs, np.swapaxes(fac.B, 1, 2) @ P)
        a = np.zeros((N, task.n_act))
        a[:nc] = np.clip(-np.einsum("nij,nj->ni", K, fac.e), -1.0, 1.0)
        A_act[k] = a
        x = rk4_step(task.model, t, x, task.forces(a), dt, sub)
        X[k + 1] = x
    # the env's cost: trapezoid of the cost rate per interval, action held
    c_state = task.state_cost(ts[:, None], X)  # (steps+1, N)
    c_act = task.action_cost(A_act)  # (steps, N)
    cost = (w * dt) * (0.5 * (c_state[:-1] + c_state[1:]) + c_act).sum(axis=0)
    return dict(task=task, configs=configs, t=ts, x=X, a=A_act, cost=cost, n_fail=n_fail,
                n_scipy=n_scipy, t_solve=t_solve, steps=steps)


def settle_time(t, theta, fraction=SETTLE_FRACTION):
    """First time after which every |theta_k| stays below ``fraction`` * initial max (nan: never)."""
    bound = fraction * np.abs(theta[0]).max()
    above = np.nonzero(np.any(np.abs(theta) > bound, axis=1))[0]
    if len(above) == 0:
        return 0.0
    if above[-1] == len(t) - 1:
        return math.nan
    return t[above[-1] + 1]


def dominant_period(t, y, t_window):
    """Period, s, of the largest spectral peak of ``y`` over ``[0, t_window]``."""
    sel = t <= t_window
    y = y[sel] - y[sel].mean()
    n = len(y)
    dt = t[1] - t[0]
    nfft = 16 * int(2 ** math.ceil(math.log2(n)))
    spec = np.abs(np.fft.rfft(y * np.hanning(n), nfft))
    f = np.fft.rfftfreq(nfft, dt)
    spec[0] = 0.0
    return 1.0 / f[np.argmax(spec)]


def linear_modes(task):
    """Open-loop periods, s, of the linearization about theta = 0 (fast, slow)."""
    ctrl = SDREController(task, alpha=0.0)
    fac = ctrl.factorize(np.zeros(1), task.reference(0.0)[None])
    ev = np.linalg.eigvals(fac.A[0]) * task.omega0
    per = sorted({round(2 * math.pi / abs(z.imag), 3) for z in ev if abs(z.imag) > 0})
    return per


def metrics(res):
    task, t = res["task"], res["t"]
    w = task.omega0
    orbit = 2 * math.pi / w
    out = []
    labels = [c[0] for c in res["configs"]] + ["zero torque"]
    for j, label in enumerate(labels):
        th = res["x"][:, j, :2]
        ts = settle_time(t, th)
        out.append(dict(label=label, settle_orbits=ts / orbit,
                        period=dominant_period(t, th[:, 0], orbit),
                        peak=np.abs(res["a"][:, j] * task.force_limits).max() / 1e6,
                        effort=np.abs(res["a"][res["t"][:-1] < orbit, j]).mean(),
                        cost=res["cost"][j]))
    return out


def plot_case(res, j, path, title):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    task = res["task"]
    w = task.omega0
    orb = res["t"] * w / (2 * math.pi)
    th = np.degrees(res["x"][:, j, :2])
    tq = res["a"][:, j] * task.force_limits / 1e6
    fig, ax = plt.subplots(3, 1, figsize=(6.4, 6.4), dpi=80)
    for k in range(2):
        ax[0].plot(orb, th[:, k], lw=0.8, label=f"theta{k + 1}")
    ax[0].set_ylabel("angle, deg")
    ax[0].legend(loc="upper right")
    ax[0].set_title(title, fontsize=10)
    zoom = orb <= 0.25
    for k in range(2):
        ax[1].plot(res["t"][zoom], th[zoom, k], lw=0.8)
    ax[1].set_xlabel("time, s (first quarter orbit)")
    ax[1].set_ylabel("angle, deg")
    for k in range(2):
        ax[2].step(orb[:-1], tq[:, k], where="post", lw=0.8, label=f"Q_theta{k + 1}")
    ax[2].set_ylabel("torque, MN*m")
    ax[2].set_xlabel("time, orbits")
    ax[2].legend(loc="upper right")
    for a in ax:
        a.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def det_ratio(deg=5.0):
    """det of the theta mass block at +-deg over its value at theta = 0 (formulation A)."""
    p = TSSParams.for_formulation("A")
    d = []
    for a in (0.0, deg):
        M, _ = reduced_terms("A", np.radians([a, -a]), np.zeros(2), p.tether_length / 2, 0.0, p)
        d.append(np.linalg.det(M[:2, :2]))
    return d[1] / d[0]


def docs_data(results: dict, modes: dict, orbits: float, figures) -> dict:
    """The JSON of ``docs/data/sdre_cases.json``: per formulation the configurations, every
    run's metrics (settled: None if never) and the linear modes; the run length and the mass
    matrix's determinant ratio the page quotes; the embedded figures' file names."""
    def clean(v):
        v = float(v)
        return None if math.isnan(v) else v

    out = {"orbits": orbits, "det5": float(det_ratio(5.0)), "figures": list(figures),
           "alpha": ALPHA, "theta0": list(THETA0), "theta0_small": list(THETA0_SMALL),
           "case_no": {f"{f}/{k}": n for (f, k), n in CASE_NO.items()},
           "paper": {f"{f}/{k}": list(v) for (f, k), v in PAPER.items()},
           "formulations": {}}
    for f, res in results.items():
        out["formulations"][f] = {
            "configs": [[key, a, q, r, list(th)] for key, a, q, r, th in res["configs"]],
            "metrics": [{k: (v if k == "label" else clean(v)) for k, v in m.items()}
                        for m in metrics(res)],
            "modes": [float(p) for p in modes[f]],
            "steps": res["steps"], "n_fail": res["n_fail"], "n_scipy": res["n_scipy"]}
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", default="results/sdre", help="output folder (PNGs, tables)")
    ap.add_argument("--orbits", type=float, default=12.0, help="simulated time, orbits")
    ap.add_argument("--docs", "--readme", dest="docs", action="store_true",
                    help="write the tables and figures into docs/sdre.md (--readme: the same)")
    args = ap.parse_args(argv)
    if not (math.isfinite(args.orbits) and 0 < args.orbits <= 100):
        ap.error("--orbits must lie in (0, 100]")
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    results, modes, figs = {}, {}, []
    for f in ("A", "C"):
        res = run_formulation(f, args.orbits)
        results[f] = res
        modes[f] = sorted(linear_modes(res["task"]))
        labels = [c[0] for c in res["configs"]]
        for key in ("small", "large"):
            j = labels.index(key)
            n = CASE_NO[(f, key)]
            path = out / f"case{n}_{f}_alpha{ALPHA[key]:g}.png"
            plot_case(res, j, path, f"Case {n}: formulation {f}, alpha = {ALPHA[key]:g} omega0")
            figs.append(path)
        j = labels.index("zero")
        plot_case(res, j, out / f"plain_{f}_alpha0.png", f"Formulation {f}, alpha = 0 (plain SDRE)")
        print(f"formulation {f}: {res['steps']} steps x {len(labels)} configurations, "
              f"Riccati failures {res['n_fail']}, scipy fallbacks {res['n_scipy']}, "
              f"Riccati time {res['t_solve']:.1f} s")
    shown = [figs[0], figs[2]]  # case 1 (A) and case 3 (C)
    data = docs_data(results, modes, args.orbits, [p.name for p in shown])
    (out / "cases.json").write_text(json.dumps(data, indent=1) + "\n")
    print(f"total {time.perf_counter() - t0:.1f} s; figures and cases.json in {out}")
    if args.docs:
        root = Path(__file__).resolve().parents[1]
        figdir = root / "docs" / "figures"
        figdir.mkdir(parents=True, exist_ok=True)
        for p in shown:
            shutil.copy(p, figdir / p.name)
        DATA.parent.mkdir(parents=True, exist_ok=True)
        DATA.write_text(json.dumps(data, indent=1) + "\n")
        print(f"{DATA} and {figdir} updated; python docs/_scripts/sdre.py rewrites docs/sdre.md")


if __name__ == "__main__":
    main()
