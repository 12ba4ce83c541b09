"""Energy / angular-momentum drift of the integrators: RK4 at the environments' step
(dt = 240 s, 2 RK4 substeps) against the DOP853 reference (rtol 1e-12).

    .venv/bin/python -m studies.benchmarks.integrator_accuracy

Cases (free motion, Q = 0):
- full model, the paper's section 4.1 state (climber at mid-tether), to the climber-limit event
  (~9 h; with RK4 the run ends at the step that would cross l_min);
- full model, the same rigid radial rotation with the climber at l1 = 4,610 km, one orbit
  (it stays clear of the ends, see tests/dynamics/test_conservation.py);
- reduced model (fixed climber at mid-tether), 0.1 rad libration, one orbit: the Jacobi integral
  E - omega0 H, the quantity it conserves (also relative to the libration's own energy, the
  Jacobi integral above that of the equilibrium theta = 0).
Drifts are max |I(t) - I(0)| / |I(0)| over the samples (every dt).
"""
from __future__ import annotations

import time

import numpy as np

from tss_gym.dynamics import (CircularModel, FullModel, angular_momentum, convert_state, energy,
                              simulate)

DT, SUBSTEPS = 240.0, 2


def drift(v):
    return float(np.max(np.abs(v - v[0])) / abs(v[0]))


def full_case(formulation, l1, method):
    a = FullModel(formulation="A")
    x0 = a.initial_state(l1)
    if formulation == "C":
        x0 = convert_state(x0, "A", "C", a.params)
    m = FullModel(formulation=formulation)
    t = time.perf_counter()
    res = simulate(m, x0, 2 * np.pi / m.params.orbit_rate, DT, method=method, substeps=SUBSTEPS)
    wall = time.perf_counter() - t
    E = energy(formulation, res.x, m.params)
    H = angular_momentum(formulation, res.x, m.params)
    return res, drift(E), drift(H), wall


def reduced_case(formulation, method):
    m = CircularModel(formulation=formulation, climber="fixed")
    p = m.params
    x0 = m.initial_state(0.1, -0.05)
    t = time.perf_counter()
    res = simulate(m, x0, 2 * np.pi / p.orbit_rate, DT, method=method, substeps=SUBSTEPS)
    wall = time.perf_counter() - t
    xf = m.to_full_state(res.t, res.x)
    def jacobi(x):
        return energy(formulation, x, p) - p.orbit_rate * angular_momentum(formulation, x, p)
    jac = jacobi(xf)
    # the libration's own energy: the Jacobi integral above that of the equilibrium theta = 0
    lib = jac[0] - jacobi(m.to_full_state(0.0, np.zeros(4)))
    return res, drift(jac), float(np.max(np.abs(jac - jac[0])) / abs(lib)), wall


def main():
    print(f"RK4: dt = {DT:g} s, {SUBSTEPS} substeps; reference DOP853 rtol 1e-12\n")
    print(f"{'case':<44} {'method':<7} {'end, h':>7} {'status':>9} {'energy':>9} {'ang.mom.':>9} {'wall s':>7}")
    for f in ("A", "C"):
        for label, l1 in (("paper state (l1 = L/2) to the event", None),
                          ("l1 = 4,610 km, one orbit", 4_610e3)):
            for method in ("DOP853", "rk4"):
                res, dE, dH, wall = full_case(f, l1, method)
                print(f"{f}: full, {label:<39} {method:<7} {res.t[-1] / 3600:7.2f} {res.status:>9} "
                      f"{dE:9.1e} {dH:9.1e} {wall:7.2f}")
        for method in ("DOP853", "rk4"):
            res, dJ, dlib, wall = reduced_case(f, method)
            print(f"{f}: reduced fixed, 0.1 rad, one orbit (Jacobi)     {method:<7} "
                  f"{res.t[-1] / 3600:7.2f} {res.status:>9} {dJ:9.1e} {'':>9} {wall:7.2f}"
                  f"   ({dlib:.1e} of the libration energy)")


if __name__ == "__main__":
    main()
