"""The paper's section-4 simulations (4.1-4.3) in both formulations: figures 4-15 and a table.

Run ``python -m studies.paper --out results/paper`` from the repository root (what ``make run`` /
``make paper`` call). ``--docs`` (alias ``--readme``) also writes the run's data,
``docs/data/paper.json``, and copies the embedded figures to ``docs/figures/``;
``python docs/_scripts/paper.py`` then rewrites ``docs/paper.md`` and the parameter table of
``docs/MODEL.md`` from it. ``--quick`` runs shortened versions (the test suite).

Every run uses the reference integrator ``simulate(..., method='DOP853')``:

- 4.1 free libration from the section 4.1 state (formulation C's start is the *same physical state*,
  obtained with ``convert_state``; checked against ``FullModel(C).initial_state()``). The climber is
  free and drifts to a tether end within hours; the run ends at the event ``l1 = L - l_min`` (or
  ``l_min``), where the mass matrix approaches its singularity. The paper's plots go on through
  ``l1 = 0`` / ``10,000 km`` with 360-degree jumps of a libration angle; ours stop there.
- 4.2 the same start with the climber moved by the prescribed profile (``ClimberProfile()``).
- 4.3 the circular-orbit reduced models with the prescribed climber, zero initial angles and then
  ``theta1 = theta2 = THETA0_DEG`` (the paper's value was lost). Formulation C uses the 42,522 km
  circle of section 4.3, not the 47,522 km of ``TSSParams.for_formulation('C')``.

Nothing here is tuned to the paper's numbers: every parameter is the package default (docs/MODEL.md)
unless this module says otherwise.
"""
from __future__ import annotations

import argparse
import dataclasses
import json
import shutil
import sys
import time
from pathlib import Path

import numpy as np

from tss_gym.dynamics import (CircularModel, ClimberProfile, FullModel, SimResult, convert_state,
                       inertial_kinematics, mass_center, simulate, state_scale)
from tss_gym.params import TSSParams

HOUR = 3600.0
THETA0_DEG = 1.0  # section 4.3 second case: initial angles (paper's value lost), deg
THETA0_EXTRA_DEG = 0.1  # an extra 4.3 case for the table only (see the notes), deg
ORBIT_RADIUS_43 = 42_522e3  # section 4.3 uses this circle for both formulations, m
DOC_FIGURES = ("fig06_librations_A.png", "fig10_librations_climber_A.png",
                  "fig12_circular_A_zero.png")


@dataclasses.dataclass(frozen=True)
class Settings:
    """Run lengths, s; sampling intervals, s (the figures' resolution); integrator tolerance."""

    t41: float = 2 * 86400.0  # an upper bound: the run ends at the l1 event after ~9 h
    t42: float = 3 * 86400.0  # > one period of the orbital radii (~66 h)
    t43: float = 2 * 86400.0  # ~2 orbits of the reference circle
    dt41: float = 120.0
    dt42: float = 300.0
    dt43: float = 200.0
    rtol: float = 1e-10
    extra_case: bool = True  # also run 4.3 with THETA0_EXTRA_DEG (table only)
    sensitivity: bool = True  # 4.3 zero-angle amplitude for other (lost) climber profiles


QUICK = Settings(t41=1 * HOUR, t42=3 * HOUR, t43=3 * HOUR, dt41=300.0, dt42=300.0, dt43=300.0,
                 extra_case=False, sensitivity=False)

#: Other values of the climber's lost start and ramp time, for the 4.3 sensitivity row.
SENSITIVITY_PROFILES = ((1_000e3, 300.0), (1_000e3, 3_000.0), (3_000e3, 1_000.0),
                        (4_000e3, 300.0))


@dataclasses.dataclass
class FullRun:
    """One full-model scenario simulated in both formulations.

    ``res[f]`` is formulation f's own run; ``coords[f][g]`` that run's samples expressed in
    formulation g's coordinates (same physical state), so the runs can be overlaid.
    """

    res: dict
    params: dict
    coords: dict
    max_position_difference: float  # largest |R_i^A - R_i^C| over common samples, m
    start_difference: float  # |FullModel(C).initial_state() - convert_state| / state scale (4.1)


def _both_coordinates(res: dict, params: dict) -> dict:
    coords = {}
    for f, g in (("A", "C"), ("C", "A")):
        x = res[f].x
        coords[f] = {f: x, g: convert_state(x, f, g, params[f])}
    return coords


def _position_difference(res: dict, params: dict) -> float:
    """Largest distance, m, between the A and C runs' inertial positions of A, B, D at the same
    sample times (the final event samples, at slightly different times, excluded)."""
    n = min(len(res["A"].t), len(res["C"].t))
    if res["A"].status != "ok" or res["C"].status != "ok":
        n -= 1
    if not np.allclose(res["A"].t[:n], res["C"].t[:n], rtol=0, atol=1e-6):
        raise RuntimeError("the A and C runs were not sampled at the same times")
    RA, _ = inertial_kinematics("A", res["A"].x[:n], params["A"])
    RC, _ = inertial_kinematics("C", res["C"].x[:n], params["C"])
    return float(np.max(np.linalg.norm(RA - RC, axis=-1)))


def run_full(climber: ClimberProfile | None, t_end: float, dt: float, rtol: float) -> FullRun:
    """Section 4.1 (``climber=None``) or 4.2 (a profile) in both formulations."""
    params = {"A": TSSParams.for_formulation("A"), "C": TSSParams.for_formulation("C")}
    models = {f: FullModel(params[f], f, climber=climber) for f in "AC"}
    x0 = {"A": models["A"].initial_state()}
    x0["C"] = convert_state(x0["A"], "A", "C", params["A"])
    start_diff = float("nan")
    if climber is None:
        # the paper's C start (rc = 47,522 km, ...) must be the same physical state
        own = models["C"].initial_state()
        start_diff = float(np.max(np.abs(own - x0["C"]) / state_scale(models["C"])))
        if not np.allclose(own, x0["C"], rtol=1e-12, atol=1e-15):
            raise RuntimeError(f"formulation C's section 4.1 state {own} differs from the "
                               f"converted A state {x0['C']}")
    res = {f: simulate(models[f], x0[f], t_end, dt, method="DOP853", rtol=rtol) for f in "AC"}
    return FullRun(res, params, _both_coordinates(res, params), _position_difference(res, params),
                   start_diff)


def circular_params(formulation: str) -> TSSParams:
    """Section 4.3's reference circle: 42,522 km for both formulations."""
    return TSSParams.for_formulation(formulation, orbit_radius=ORBIT_RADIUS_43)


def run_circular(formulation: str, theta0_deg: float, t_end: float, dt: float,
                 rtol: float, profile: ClimberProfile | None = None
                 ) -> tuple[CircularModel, SimResult]:
    """Section 4.3: reduced model on the circle, prescribed climber, both angles ``theta0_deg``."""
    model = CircularModel(circular_params(formulation), formulation, climber="prescribed",
                          profile=profile)
    th = np.radians(theta0_deg)
    x0 = model.initial_state(th, th)
    return model, simulate(model, x0, t_end, dt, method="DOP853", rtol=rtol)


# ----------------------------------------------------------------------------- metrics

def orbit_metrics(t, r):
    """Period, mean and amplitude of an orbital radius that starts at perigee (r_dot = 0).

    Period: time of the first return to perigee (the smallest r after the largest), refined by a
    parabola through the three samples around it; ``None`` if the run ends before it.
    Mean ``(max + min) / 2`` and amplitude ``(max - min) / 2`` over ``[0, period]`` (over the
    whole run if no period was found).
    """
    t, r = np.asarray(t), np.asarray(r)
    i_max = int(np.argmax(r))
    period = None
    if 0 < i_max < len(r) - 1:
        j = i_max + int(np.argmin(r[i_max:]))
        if j < len(r) - 1:
            y0, y1, y2 = r[j - 1], r[j], r[j + 1]
            den = y0 - 2 * y1 + y2
            shift = 0.5 * (y0 - y2) / den if den > 0 else 0.0
            period = float(t[j] + shift * (t[j + 1] - t[j]))
    sel = slice(None) if period is None else (t <= period)
    lo, hi = float(np.min(r[sel])), float(np.max(r[sel]))
    return {"period": period, "mean": 0.5 * (hi + lo), "amplitude": 0.5 * (hi - lo),
            "min": lo, "max": hi}


def osculating_period(formulation: str, x, params: TSSParams) -> dict:
    """Kepler orbit of the mass centre from a full state: period, s; perigee, apogee, a, m.
    (An estimate: the tether system is not a point mass.)"""
    Rc, Vc = mass_center(*inertial_kinematics(formulation, x, params), params)
    rc = float(np.linalg.norm(Rc))
    energy = 0.5 * float(Vc @ Vc) - params.mu / rc
    a = -params.mu / (2 * energy)
    h = float(Rc[0] * Vc[1] - Rc[1] * Vc[0])
    e = float(np.sqrt(max(0.0, 1 + 2 * energy * h * h / params.mu**2)))
    return {"period": 2 * np.pi * np.sqrt(a**3 / params.mu), "a": a, "e": e,
            "perigee": a * (1 - e), "apogee": a * (1 + e)}


def _deg_range(x):
    d = np.degrees(x)
    return float(np.min(d)), float(np.max(d))


# ----------------------------------------------------------------------------- formatting

def _km(v):
    return f"{v / 1e3:,.0f} km"


def _h(v):
    return f"{v / HOUR:.2f} h ({v:,.0f} s)"


def _rng(lo, hi, unit="deg", fmt="{:+.1f}"):
    return f"{fmt.format(lo)} to {fmt.format(hi)} {unit}"


def _row(section, quantity, paper, ours, notes=""):
    return {"section": section, "quantity": quantity, "paper": paper, "ours": ours,
            "notes": notes}


def markdown_table(rows) -> str:
    head = "| section | quantity | paper | ours | notes |\n| --- | --- | --- | --- | --- |\n"
    def cell(v):
        return str(v).replace("|", "\\|")
    body = "".join("| " + " | ".join(cell(r[k]) for k in ("section", "quantity", "paper", "ours",
                                                            "notes")) + " |\n" for r in rows)
    return head + body


# ----------------------------------------------------------------------------- figures

_STYLE = {"A": dict(color="tab:blue", lw=1.4), "C": dict(color="tab:red", lw=1.0, ls="--")}


def _mark_end(ax, run: FullRun):
    for f in "AC":
        if run.res[f].status == "l1_limit":
            ax.axvline(run.res[f].t[-1] / HOUR, color="k", lw=0.6, ls=":")


def _end_note(run: FullRun) -> str:
    r = run.res["A"]
    if r.status != "l1_limit":
        return ""
    return (f"\nrun ends at t = {r.t[-1] / HOUR:.2f} h: climber within l_min = "
            f"{run.params['A'].l_min / 1e3:.0f} km of a tether end (singular mass matrix)")


def _save(fig, path):
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    import matplotlib.pyplot as plt
    plt.close(fig)


def fig_radii(path, run: FullRun, title):
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(2, 1, sharex=True, figsize=(7, 5))
    for ax, g, name in ((axes[0], "A", "r (O to A)"), (axes[1], "C", "r_c (O to C)")):
        for f in ("A", "C"):
            t = run.res[f].t / HOUR
            lab = f"formulation {f} run" + ("" if f == g else f", converted to {g}")
            ax.plot(t, run.coords[f][g][:, 0] / 1e3, label=lab, **_STYLE[f])
        ax.set_ylabel(f"{name}, km")
        ax.legend(fontsize=8)
        _mark_end(ax, run)
    axes[-1].set_xlabel("time, h")
    axes[0].set_title(title + _end_note(run), fontsize=9)
    _save(fig, path)


def fig_anomalies(path, run: FullRun, title):
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(2, 1, sharex=True, figsize=(7, 5))
    w = run.params["A"].orbit_rate
    for g, sym in (("A", "nu"), ("C", "nu_c")):
        for f in ("A", "C"):
            t = run.res[f].t
            nu = run.coords[f][g][:, 1]
            lab = f"{sym} (formulation {f} run)"
            st = dict(_STYLE[f], color="tab:blue" if g == "A" else "tab:green",
                      ls="-" if f == g else "--")
            axes[0].plot(t / HOUR, np.degrees(nu), label=lab, **st)
            axes[1].plot(t / HOUR, np.degrees(nu - w * t), label=lab, **st)
    axes[0].set_ylabel("true anomaly, deg")
    axes[1].set_ylabel("anomaly - omega0 t, deg")
    for ax in axes:
        ax.legend(fontsize=7)
        _mark_end(ax, run)
    axes[-1].set_xlabel("time, h")
    axes[0].set_title(title + _end_note(run), fontsize=9)
    _save(fig, path)


def fig_librations(path, run: FullRun, g, title):
    """theta1, theta2, l1 in formulation g's coordinates, from both runs."""
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(3, 1, sharex=True, figsize=(7, 6.5))
    other = "C" if g == "A" else "A"
    for f in (g, other):
        t = run.res[f].t / HOUR
        x = run.coords[f][g]
        lab = f"formulation {f} run" + ("" if f == g else f", converted to {g}")
        axes[0].plot(t, np.degrees(x[:, 2]), label=lab, **_STYLE[f])
        axes[1].plot(t, np.degrees(x[:, 3]), label=lab, **_STYLE[f])
        axes[2].plot(t, x[:, 4] / 1e3, label=lab, **_STYLE[f])
    axes[0].set_ylabel("theta1, deg")
    axes[1].set_ylabel("theta2, deg")
    axes[2].set_ylabel("l1, km")
    L, lmin = run.params[g].tether_length, run.params[g].l_min
    for v in (lmin, L - lmin):
        axes[2].axhline(v / 1e3, color="gray", lw=0.6, ls=":")
    for ax in axes:
        _mark_end(ax, run)
    axes[0].legend(fontsize=8)
    axes[-1].set_xlabel("time, h")
    axes[0].set_title(f"{title}, formulation {g} coordinates" + _end_note(run), fontsize=9)
    _save(fig, path)


def fig_circular(path, model: CircularModel, res: SimResult, title):
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(3, 1, sharex=True, figsize=(7, 6.5),
                             gridspec_kw={"height_ratios": [2, 2, 1]})
    t = res.t / HOUR
    axes[0].plot(t, np.degrees(res.x[:, 0]), color="tab:blue", lw=0.8)
    axes[1].plot(t, np.degrees(res.x[:, 1]), color="tab:red", lw=0.8)
    axes[2].plot(t, model.l1(res.t, res.x) / 1e3, color="k", lw=1.0)
    axes[0].set_ylabel("theta1, deg")
    axes[1].set_ylabel("theta2, deg")
    axes[2].set_ylabel("l1, km")
    for ax in axes:
        ax.axvline(model.profile.duration / HOUR, color="gray", lw=0.6, ls=":")
    axes[-1].set_xlabel(f"time, h (one orbit = {2 * np.pi / model.params.orbit_rate / HOUR:.2f} h;"
                        " dotted: climber arrives)")
    axes[0].set_title(f"{title}: formulation {model.formulation}, circle r0 = "
                      f"{model.params.orbit_radius / 1e3:,.0f} km", fontsize=9)
    _save(fig, path)


# ----------------------------------------------------------------------------- the whole job

def run_all(out, settings: Settings = Settings(), make_figures: bool = True,
            log=print) -> dict:
    """Run sections 4.1-4.3, write figures and ``table.md`` / ``table.json`` into ``out``.

    Returns a dict with the runs, the table rows and the markdown table.
    """
    import matplotlib
    matplotlib.use("Agg")
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    s = settings
    t_start, cpu_start = time.perf_counter(), time.process_time()
    timings = {}

    t0 = time.perf_counter()
    r41 = run_full(None, s.t41, s.dt41, s.rtol)
    timings["4.1"] = time.perf_counter() - t0
    log(f"4.1 done in {timings['4.1']:.1f} s: status {r41.res['A'].status} / "
        f"{r41.res['C'].status} at t = {r41.res['A'].t[-1] / HOUR:.3f} h / "
        f"{r41.res['C'].t[-1] / HOUR:.3f} h")

    t0 = time.perf_counter()
    profile = ClimberProfile()
    r42 = run_full(profile, s.t42, s.dt42, s.rtol)
    timings["4.2"] = time.perf_counter() - t0
    log(f"4.2 done in {timings['4.2']:.1f} s: status {r42.res['A'].status} / "
        f"{r42.res['C'].status}")

    t0 = time.perf_counter()
    cases = [("zero", 0.0), ("init", THETA0_DEG)] + ([("extra", THETA0_EXTRA_DEG)]
                                                   if s.extra_case else [])
    r43 = {(f, name): run_circular(f, th, s.t43, s.dt43, s.rtol)
           for name, th in cases for f in "AC"}
    sens = []
    if s.sensitivity:
        for l_start, t_accel in SENSITIVITY_PROFILES:
            prof = ClimberProfile(l_start=l_start, t_accel=t_accel)
            model, res = run_circular("A", 0.0, prof.duration + 86400.0, s.dt43, s.rtol, prof)
            ss = res.t >= prof.duration
            sens.append((prof, np.max(np.abs(np.degrees(res.x[ss, :2])), axis=0)))
    timings["4.3"] = time.perf_counter() - t0
    log(f"4.3 done in {timings['4.3']:.1f} s")

    rows = table_rows(r41, r42, r43, profile, s, sens)
    table = markdown_table(rows)

    t0 = time.perf_counter()
    figures = []
    if make_figures:
        specs = [
            ("fig04_radii.png", lambda p: fig_radii(p, r41, "4.1 free libration: orbital radii")),
            ("fig05_anomalies.png",
             lambda p: fig_anomalies(p, r41, "4.1 free libration: true anomalies")),
            ("fig06_librations_A.png",
             lambda p: fig_librations(p, r41, "A", "4.1 free libration")),
            ("fig07_librations_C.png",
             lambda p: fig_librations(p, r41, "C", "4.1 free libration")),
            ("fig08_radii_climber.png",
             lambda p: fig_radii(p, r42, "4.2 prescribed climber: orbital radii")),
            ("fig09_anomalies_climber.png",
             lambda p: fig_anomalies(p, r42, "4.2 prescribed climber: true anomalies")),
            ("fig10_librations_climber_A.png",
             lambda p: fig_librations(p, r42, "A", "4.2 prescribed climber")),
            ("fig11_librations_climber_C.png",
             lambda p: fig_librations(p, r42, "C", "4.2 prescribed climber")),
        ]
        for num, (f, name, lab) in zip((12, 13, 14, 15),
                                        (("A", "zero", "zero initial angles"),
                                         ("C", "zero", "zero initial angles"),
                                         ("A", "init", f"initial angles {THETA0_DEG:g} deg"),
                                         ("C", "init", f"initial angles {THETA0_DEG:g} deg"))):
            model, res = r43[(f, name)]
            specs.append((f"fig{num}_circular_{f}_{name}.png",
                          lambda p, m=model, r=res, lab=lab: fig_circular(
                              p, m, r, f"4.3 circular orbit, prescribed climber, {lab}")))
        for fname, make in specs:
            make(out / fname)
            figures.append(fname)
    timings["figures"] = time.perf_counter() - t0
    timings["total"] = time.perf_counter() - t_start
    timings["total_cpu"] = time.process_time() - cpu_start

    (out / "table.md").write_text(table)
    meta = {"settings": dataclasses.asdict(s), "timings_s": timings,
            "theta0_deg": THETA0_DEG, "theta0_extra_deg": THETA0_EXTRA_DEG,
            "orbit_radius_43_m": ORBIT_RADIUS_43, "climber_profile": dataclasses.asdict(profile),
            "figures": figures}
    (out / "table.json").write_text(json.dumps({"rows": rows, "meta": meta}, indent=2))
    return {"r41": r41, "r42": r42, "r43": r43, "rows": rows, "table": table, "meta": meta,
            "figures": figures, "out": out}


def table_rows(r41: FullRun, r42: FullRun, r43: dict, profile: ClimberProfile,
               s: Settings, sensitivity=()) -> list:
    rows = []
    pA = r41.params["A"]
    L, lmin = pA.tether_length, pA.l_min

    # ---- 4.1
    a, c = r41.res["A"], r41.res["C"]
    stopped = a.status == "l1_limit"
    t_stop = a.t[-1]
    kep = osculating_period("A", a.x[0], pA)
    which = "L - l_min" if a.x[-1, 4] > L / 2 else "l_min"
    if stopped:
        rows.append(_row("4.1", "end of the run", "plots continue through l1 = 0 and 10,000 km",
                         f"t = {t_stop / HOUR:.3f} h (A), {c.t[-1] / HOUR:.3f} h (C): l1 = {which}",
                         f"our run stops at the event l1 = {which} (l_min = {lmin / 1e3:.0f} km): "
                         "the mass matrix is singular at the tether ends and the short segment "
                         "whips round; integrating through it is not meaningful"))
    else:
        rows.append(_row("4.1", "end of the run", "plots continue through l1 = 0 and 10,000 km",
                         f"no event before t = {_h(t_stop)}", "shortened run"))
    orbA = orbit_metrics(a.t, a.x[:, 0])
    orbC = orbit_metrics(c.t, c.x[:, 0])
    per = [orbA["period"], orbC["period"]]
    ours = ("not reached before the stop" if per[0] is None else _h(per[0]))
    rows.append(_row("4.1", "period of r and r_c", "lost ('around ... seconds')",
                     f"{ours}; Kepler orbit of C from the start: {_h(kep['period'])}",
                     "the run ends long before one period; the osculating Kepler period of the "
                     "mass centre at t = 0 is an estimate (the 10,000 km tether is not a point "
                     "mass). Compare 4.2, which runs a full period"))
    rows.append(_row("4.1", "mean / amplitude of r", "lost / lost",
                     f"r rises {_km(orbA['min'])} to {_km(orbA['max'])} before the stop",
                     "no full period simulated, so no mean or amplitude"))
    rows.append(_row("4.1", "mean / amplitude of r_c", "lost / lost",
                     f"r_c rises {_km(orbC['min'])} to {_km(orbC['max'])} before the stop; "
                     f"Kepler orbit of C: mean (a) {_km(kep['a'])}, amplitude (a e) "
                     f"{_km(kep['a'] * kep['e'])}",
                     "the initial state is super-circular for C (rate omega0 at 47,522 km): "
                     f"perigee {_km(kep['perigee'])}, apogee {_km(kep['apogee'])} (estimate)"))
    for f in "AC":
        x = r41.res[f].x
        rows.append(_row("4.1", f"theta1 / theta2 range, formulation {f}",
                         "lost (figure only; 360 deg jumps when l1 reaches 0 or 10,000 km)",
                         f"{_rng(*_deg_range(x[:, 2]))} / {_rng(*_deg_range(x[:, 3]))}",
                         "up to our stop; no 360 deg jump because we stop before the end"))
    rows.append(_row("4.1", "l1 range", "0 to 10,000 km",
                     f"{_km(a.x[:, 4].min())} to {_km(a.x[:, 4].max())}",
                     f"the climber drifts from mid-tether to {which}, where the run stops"))
    rows.append(_row("4.1", "A vs C, same physical start", "'must be identical'",
                     f"max position difference {r41.max_position_difference:.2g} m; "
                     f"event times differ by {abs(a.t[-1] - c.t[-1]):.2g} s",
                     "C's start from convert_state equals FullModel(C).initial_state() "
                     f"(rc = {_km(c.x[0, 0])}, largest difference {r41.start_difference:.1g})"))

    # ---- 4.2
    a, c = r42.res["A"], r42.res["C"]
    orbA = orbit_metrics(a.t, a.x[:, 0])
    orbC = orbit_metrics(c.t, c.x[:, 0])

    def per_txt(o, t_end):
        return _h(o["period"]) if o["period"] is not None else f"> {t_end / HOUR:.1f} h"
    rows.append(_row("4.2", "period of r / r_c", "lost ('around ... seconds')",
                     f"{per_txt(orbA, a.t[-1])} / {per_txt(orbC, c.t[-1])}",
                     "time of the first return to perigee; the system starts at perigee"))
    rows.append(_row("4.2", "mean / amplitude of r", "lost / lost",
                     f"{_km(orbA['mean'])} / {_km(orbA['amplitude'])}",
                     "(max + min)/2 and (max - min)/2 over one period"
                     + ("" if orbA["period"] else " (run shorter than a period)")))
    rows.append(_row("4.2", "mean / amplitude of r_c", "lost / lost",
                     f"{_km(orbC['mean'])} / {_km(orbC['amplitude'])}",
                     "paper: 'similar' to 4.1; 4.1 has no full period here"))
    for f in "AC":
        x = r42.res[f].x
        rows.append(_row("4.2", f"theta1 / theta2 range, formulation {f}",
                         "'between ±50°'",
                         f"{_rng(*_deg_range(x[:, 2]))} / {_rng(*_deg_range(x[:, 3]))}",
                         f"over {a.t[-1] / HOUR:.0f} h; the A and C angles differ because they "
                         "are measured from different local radials"))
    rows.append(_row("4.2", "l1 range", "lost start ('initially located at ... km') to 4,628 km",
                     f"{_km(a.x[:, 4].min())} to {_km(a.x[:, 4].max())}",
                     f"our start {_km(profile.l_start)} and ramps of {profile.t_accel:g} s "
                     f"are our choices (docs/MODEL.md); cruise {profile.v_cruise / 1e3:g} km/s; "
                     f"arrives at {_h(profile.duration)}"))
    rows.append(_row("4.2", "A vs C, same physical start", "'must be identical'",
                     f"max position difference {r42.max_position_difference:.2g} m",
                     f"C starts at rc = {_km(c.x[0, 0])} (converted from A with l1 = "
                     f"{_km(profile.l_start)}), not the 47,522 km of 4.1"))

    # ---- 4.3
    T = profile.duration
    for f in "AC":
        model, res = r43[(f, "zero")]
        ss = res.t >= T
        tr = ~ss
        if tr.any():
            peak = np.max(np.abs(np.degrees(res.x[tr, :2])), axis=0)
            ours = (f"forcing ends at {_h(T)} (climber arrives); peak |theta1|, |theta2| "
                    f"before: {peak[0]:.3g}, {peak[1]:.3g} deg")
        else:
            ours = "-"
        rows.append(_row("4.3", f"transient duration, formulation {f}",
                         "lost ('during the first ... seconds')", ours,
                         "our transient is the climber's motion, set by the chosen l_start and "
                         "ramp time; no damping, so a free oscillation remains"))
    for name, th, paper in (("zero", 0.0, "'0.01 degrees'"),
                            ("init", THETA0_DEG, "'0.1 degrees'"),
                            ("extra", THETA0_EXTRA_DEG,
                             "'0.1 degrees' (if the lost value was 0.1)")):
        for f in "AC":
            if (f, name) not in r43:
                continue
            model, res = r43[(f, name)]
            ss = res.t >= T
            if ss.sum() > 1:
                amp = np.max(np.abs(np.degrees(res.x[ss, :2])), axis=0)
                ours = f"{amp[0]:.3g} / {amp[1]:.3g} deg"
            else:
                ours = "run shorter than the climber motion"
            note = {"zero": "excited by the climber alone (Coriolis force of the moving climber)",
                    "init": f"our choice of initial angles: theta1 = theta2 = {th:g} deg (paper's "
                            "value lost); undamped, so the amplitude stays near the initial "
                            "angle plus the climber's excitation",
                    "extra": f"table only: theta1 = theta2 = {th:g} deg, the value the paper's "
                             "0.1 deg amplitude suggests"}[name]
            if f == "C":
                note = (f"circle r0 = {model.params.orbit_radius / 1e3:,.0f} km for C as in "
                        "the paper's 4.3 (not 47,522 km); " + note)
            rows.append(_row("4.3", f"steady amplitude theta1 / theta2, {f}, initial "
                                    f"{th:g} deg", paper, ours, note))
    if sensitivity:
        parts = [f"{p.l_start / 1e3:,.0f} km, {p.t_accel:,.0f} s: {a[0]:.2g} / {a[1]:.2g} deg"
                 for p, a in sensitivity]
        rows.append(_row("4.3", "steady amplitude theta1 / theta2, A, initial 0 deg, other "
                                "climber starts and ramp times", "'0.01 degrees'",
                         "; ".join(parts),
                         "the climber's start and ramp time were lost; none of these plausible "
                         "choices (cruise 0.5 km/s as in the paper) comes near 0.01 deg; each "
                         "run ends one day after the climber arrives"))
    return rows


# ----------------------------------------------------------------------------- docs data

def docs_data(result: dict) -> dict:
    """What ``docs/_scripts/paper.py`` renders: the table rows, the run's settings and timings,
    and the facts the page quotes (4.1's stop time, ``l_min``, the embedded figures)."""
    r41 = result["r41"]
    return {"rows": result["rows"],
            "meta": {**result["meta"], "t41_stop_s": float(r41.res["A"].t[-1]),
                     "l_min_m": float(r41.params["A"].l_min), "doc_figures": list(DOC_FIGURES)}}


def write_docs_data(result: dict, repo_root: Path) -> Path:
    """Copy the embedded figures to ``docs/figures/`` and write ``docs/data/paper.json`` under
    ``repo_root``; returns the JSON's path."""
    fig_dir = repo_root / "docs" / "figures"
    fig_dir.mkdir(parents=True, exist_ok=True)
    for f in DOC_FIGURES:
        shutil.copyfile(result["out"] / f, fig_dir / f)
    path = repo_root / "docs" / "data" / "paper.json"
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(docs_data(result), indent=1) + "\n")
    return path


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m studies.paper",
                                 description=__doc__.split("\n")[0])
    ap.add_argument("--out", default="results/paper", help="output folder (figures and table)")
    ap.add_argument("--quick", action="store_true", help="short runs (tests); not for the docs")
    ap.add_argument("--docs", "--readme", dest="docs", action="store_true",
                    help="also write docs/data/paper.json and copy the embedded figures to "
                         "docs/figures/ (python docs/_scripts/paper.py then rewrites the pages; "
                         "--readme: the same)")
    args = ap.parse_args(argv)
    if args.quick and args.docs:
        ap.error("--docs needs the full runs: drop --quick")
    result = run_all(args.out, QUICK if args.quick else Settings())
    print()
    print(result["table"])
    tm = result["meta"]["timings_s"]
    print(f"figures and table written to {result['out']}/ "
          f"({tm['total']:.1f} s wall, {tm['total_cpu']:.1f} s CPU)")
    if args.docs:
        root = Path(__file__).resolve().parent.parent
        path = write_docs_data(result, root)
        print(f"{path} written, figures copied to {root / 'docs' / 'figures'}; "
              "python docs/_scripts/paper.py rewrites docs/paper.md and docs/MODEL.md")
    return 0


if __name__ == "__main__":
    sys.exit(main())
