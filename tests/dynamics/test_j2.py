"""The Earth's J2 term (``TSSParams.j2``) in every generated model.

Per unit mass the potential is ``-mu/|R| - mu J2 Re^2 / (2 |R|^3)`` (the J2 field in the equatorial
plane, the model's orbit plane), so each mass feels ``-mu m R/|R|^3 (1 + 3/2 J2 Re^2/|R|^2)``.
Checks that do not go through the generated gravity:

- the free full model conserves the energy with the J2 potential (``kinematics.energy``, written
  by hand) and does not conserve the energy without it;
- at zero rates the bias h of Lagrange's equations is the gradient of that potential;
- a short dumbbell (nearly a point) on a circle needs the closed-form rate
  ``omega^2 = mu/r^3 (1 + 3/2 J2 Re^2/r^2)``: started with it, ``r`` stays put; with the
  J2-free rate the orbit is eccentric by ``e = 3/2 J2 Re^2/r^2``, so ``r`` ranges over ``2 e r``;
- the reduced models conserve their Jacobi integral with the J2 potential;
- the reduced models' rows are the full model's rows (J2 on), the compiled kernels agree with
  numpy, and ``j2 = 0`` is the central field whatever ``earth_radius``.

- the J2 acceleration of the mass centre (formulation C: ``r``, ``nu`` are its polar
  coordinates) in any state is Newton's: the sum over the masses of the closed-form J2 force
  ``-3/2 mu J2 Re^2 m_i R_i / |R_i|^5``, divided by the total mass;
- ``EARTH_J2`` and ``EARTH_RADIUS`` are the Earth's (the geodetic literature, not the code).

Two strengths: the Earth's (``EARTH_J2``, ``J2 (Re/r)^2 ~ 2e-5`` at these radii) and an
exaggerated one (``j2 = 0.05``, ``earth_radius = r0/2``: ``J2 (Re/r0)^2 = 0.0125``).
"""
import numpy as np
import pytest

from tss_gym import _jit
from tss_gym.dynamics import (CircularModel, ClimberProfile, FullModel, angular_momentum,
                              convert_state, energy, full_terms, inertial_kinematics, rk4_step,
                              simulate, state_scale)
from tss_gym.params import EARTH_J2, EARTH_RADIUS, TSSParams

from .test_reduced import _full_rows_accelerations, _random_reduced

DRIFT_TOL = 1e-9  # relative drift over one orbit with DOP853 at rtol 1e-12 (test_conservation.py)
L1_CLEAR = 4_610e3  # m: a free climber that stays clear of the tether ends for a day


def _j2_params(strength: str, formulation: str = "A", **kw) -> TSSParams:
    p = TSSParams.for_formulation(formulation, **kw)
    if strength == "earth":
        return p.replace(j2=EARTH_J2)
    return p.replace(j2=0.05, earth_radius=p.orbit_radius / 2)


STRENGTHS = ["earth", "exaggerated"]

#: The Earth's J2 from the geodetic literature: EGM2008's normalized C20 = -4.84165143790815e-4
#: (tide-free) gives J2 = -sqrt(5) C20 = 1.0826267e-3; the IERS Conventions (2010), table 1.1,
#: give 1.0826359e-3 (zero-tide). The two differ by 8.5e-6 relative; a constant within 1e-4 of
#: them is the Earth's, a mis-scaled one (2x, 0.5x, 3/2 J2 typed for J2) is not.
LITERATURE_J2 = 1.0826267e-3
#: The Earth's equatorial radius that J2 refers to: WGS 84's semi-major axis (EGM2008's reference
#: radius is 6,378,136.3 m: the 0.7 m between them is 1e-7 relative).
LITERATURE_EARTH_RADIUS = 6_378_137.0


def _gravity_ratio(p: TSSParams, r: float) -> float:
    """J2's part of the gravity at radius r relative to the central field's: 3/2 J2 (Re/r)^2."""
    return 1.5 * p.j2 * (p.earth_radius / r) ** 2


@pytest.mark.parametrize("strength", STRENGTHS)
@pytest.mark.parametrize("formulation", ["A", "C"])
def test_free_motion_conserves_the_energy_with_the_j2_potential(formulation, strength):
    """One orbit from the rigid radial rotation with the climber at l1 = 4,610 km: the energy
    with the J2 potential is conserved to the reference integrator's accuracy (and the angular
    momentum: the field is axisymmetric); the J2-free energy changes by the work of the J2 force,
    far beyond that accuracy (measured: 3.3e-5 of |E| with the Earth's J2, 1.7e-2 exaggerated)."""
    p = _j2_params(strength)
    x0 = FullModel(p, "A").initial_state(L1_CLEAR)
    if formulation == "C":
        x0 = convert_state(x0, "A", "C", p)
    res = simulate(FullModel(p, formulation), x0, 2 * np.pi / p.orbit_rate, 600.0,
                   method="DOP853")
    assert res.status == "ok"
    E = energy(formulation, res.x, p)
    E_central = energy(formulation, res.x, p.replace(j2=0.0))
    H = angular_momentum(formulation, res.x, p)
    drift = np.max(np.abs(E - E[0])) / abs(E[0])
    drift_central = np.max(np.abs(E_central - E_central[0])) / abs(E_central[0])
    drift_H = np.max(np.abs(H - H[0])) / abs(H[0])
    print(f"{formulation} {strength}: energy drift with the J2 potential {drift:.2e}, without "
          f"{drift_central:.2e}; angular momentum {drift_H:.2e}")
    assert drift < DRIFT_TOL and drift_H < DRIFT_TOL
    # the J2 force does work of order J2 (Re/r)^2 of |E| over the eccentric orbit
    assert drift_central > 1e3 * DRIFT_TOL


@pytest.mark.parametrize("strength", STRENGTHS)
@pytest.mark.parametrize("formulation", ["A", "C"])
def test_bias_at_rest_is_the_gradient_of_the_j2_potential(formulation, strength):
    """At zero rates Lagrange's bias is h = dV/dq; V from the hand-written potential of
    ``kinematics.energy`` (zero velocities), differentiated by Richardson-extrapolated central
    differences. Error budget: rounding eps |V| / step (|V| ~ 2e11 J: 4e-9 N on r and l1 with
    10 km steps, 0.4 N m on the angles with 1e-4 rad), truncation (step / length)^4 smaller
    still; the J2 part of each component (~J2 (Re/r)^2 ~ 2e-5 of it or more: ~0.1 N, ~1e5 N m)
    is required to 1e-4 of its size, so a missing, doubled or misplaced J2 term fails by far."""
    p = _j2_params(strength, formulation)
    rng = np.random.default_rng(4 + (formulation == "C"))
    steps = np.array([1e4, 1.0, 1e-4, 1e-4, 1e4])  # m, rad, rad, rad, m
    for _ in range(5):
        x = np.zeros(10)
        x[0] = p.orbit_radius * rng.uniform(0.95, 1.05)
        x[1:4] = rng.uniform(-1, 1, 3)
        x[4] = rng.uniform(0.2, 0.8) * p.tether_length
        _, h = full_terms(formulation, x, p)
        _, h_central = full_terms(formulation, x, p.replace(j2=0.0))

        def V(y):
            return energy(formulation, y, p)

        grad = np.empty(5)
        for i in range(5):
            def diff(s):
                e = np.zeros(10)
                e[i] = s
                return (V(x + e) - V(x - e)) / (2 * s)
            grad[i] = (4 * diff(steps[i]) - diff(2 * steps[i])) / 3
        j2_part = h - h_central
        for i in (0, 2, 3, 4):  # nu is cyclic: h_nu = 0 at rest
            assert abs(j2_part[i]) > 1e-7 * abs(h[i])  # J2 does enter this row
            assert abs(grad[i] - h[i]) < 1e-4 * abs(j2_part[i]), (i, grad[i], h[i], j2_part[i])
        assert h[1] == 0.0 and abs(grad[1]) < 1e-6 * abs(h[0]) * p.orbit_radius


@pytest.mark.parametrize("strength", STRENGTHS)
def test_short_dumbbell_needs_the_j2_circular_rate(strength):
    """A 1 km tether (so nearly a point mass: its tidal terms are 3 <delta^2>/r^2 ~ 3e-10 of
    gravity) with its mass centre (formulation C) on a circle of r0 = 47,522 km. With the J2 rate
    omega^2 = mu/r0^3 (1 + 3/2 J2 Re^2/r0^2) r_ddot vanishes to those tidal terms and r stays
    within 1 m over an orbit (measured 0.03 m); with the J2-free rate r_ddot is the J2 force
    -3/2 mu J2 Re^2/r0^4 and r spans 2 e r0 = 3 J2 Re^2/r0 (2,780 m with the Earth's J2)."""
    p = _j2_params(strength, "C", tether_length=1e3, l_min=10.0)
    r0, mu = p.orbit_radius, p.mu
    model = FullModel(p, "C")
    eps = _gravity_ratio(p, r0)

    def start(rate):
        x = np.zeros(10)
        x[0], x[4], x[6] = r0, p.tether_length / 2, rate
        return x

    w_j2 = np.sqrt(mu / r0**3 * (1 + eps))
    w_kepler = np.sqrt(mu / r0**3)
    g0 = mu / r0**2
    rdd_j2 = model.derivative(0.0, start(w_j2))[5]
    rdd_kepler = model.derivative(0.0, start(w_kepler))[5]
    # the radial dumbbell's tidal term: -3 <delta^2> / r0^2 of gravity, delta = +-L/2 at A, D
    tidal = 3 * (p.m_A + p.m_D) * (p.tether_length / 2) ** 2 / p.total_mass / r0**2
    assert abs(rdd_j2) < 2 * tidal * g0
    assert rdd_kepler == pytest.approx(-eps * g0, rel=1e-4)
    spans = {}
    for name, w in (("J2", w_j2), ("Kepler", w_kepler)):
        period = 2 * np.pi / w
        res = simulate(model, start(w), period, period / 48, method="DOP853")
        assert res.status == "ok"
        spans[name] = np.max(np.abs(res.x[:, 0] - r0))
    e = eps  # eccentricity of the sub-circular start (first order in eps)
    print(f"{strength}: max |r - r0| over one orbit {spans['J2']:.3g} m with the J2 rate, "
          f"{spans['Kepler']:.4g} m with the J2-free rate (first order: {2 * e * r0:.4g} m)")
    assert spans["J2"] < 1.0
    assert spans["Kepler"] == pytest.approx(2 * e * r0, rel=0.05)
    assert spans["J2"] < 1e-3 * spans["Kepler"]


@pytest.mark.parametrize("mode", ["fixed", "free"])
@pytest.mark.parametrize("formulation", ["A", "C"])
def test_reduced_jacobi_integral_with_the_j2_potential(formulation, mode):
    """test_reduced.py's Jacobi integral E - omega0 H with the exaggerated J2 (the reference
    point still on its circle r0, omega0 t): conserved with the J2 potential in E; without it the
    integral drifts by far more (measured ~2e-6 of it; the J2 term changes the gravity-gradient
    torque, so the libration differs too)."""
    p = _j2_params("exaggerated", formulation)
    model = CircularModel(p, formulation, climber=mode)
    x0 = model.initial_state(0.1, -0.05, 0.2 * p.orbit_rate, -0.1 * p.orbit_rate)
    if mode == "free":
        x0[4], x0[5] = 0.45 * p.tether_length, 20.0
    res = simulate(model, x0, 2 * np.pi / p.orbit_rate, 1800.0, method="DOP853")
    assert res.t[-1] > 2 * 3600
    xf = model.to_full_state(res.t, res.x)

    def jacobi(pp):
        return energy(formulation, xf, pp) - p.orbit_rate * angular_momentum(formulation, xf, pp)

    J, J_central = jacobi(p), jacobi(p.replace(j2=0.0))
    drift = np.max(np.abs(J - J[0])) / abs(J[0])
    drift_central = np.max(np.abs(J_central - J_central[0])) / abs(J_central[0])
    print(f"{formulation} {mode}: Jacobi drift with the J2 potential {drift:.2e}, without "
          f"{drift_central:.2e}")
    assert drift < DRIFT_TOL
    assert drift_central > 1e3 * DRIFT_TOL
    # and the libration is not the J2-free one
    ref = simulate(CircularModel(p.replace(j2=0.0), formulation, climber=mode), x0,
                   res.t[-1], 1800.0, method="DOP853")
    n = min(len(ref.t), len(res.t))
    assert np.max(np.abs(ref.x[:n, :2] - res.x[:n, :2])) > 1e-3  # rad


@pytest.mark.parametrize("mode", ["fixed", "prescribed", "free"])
@pytest.mark.parametrize("formulation", ["A", "C"])
def test_reduced_rows_equal_the_full_rows_with_j2(formulation, mode):
    """The reduced models are generated separately from the full model's equations; with J2 on
    they still equal the full model's (theta1, theta2, l1) rows on the circle (as
    test_reduced.py checks without J2), and J2 changes them."""
    p = _j2_params("exaggerated", formulation)
    model = CircularModel(p, formulation, climber=mode,
                          profile=ClimberProfile() if mode == "prescribed" else None)
    central = CircularModel(p.replace(j2=0.0), formulation, climber=mode,
                            profile=ClimberProfile() if mode == "prescribed" else None)
    rng = np.random.default_rng(30)
    n = 20
    x = _random_reduced(model, n, rng)
    Q = rng.uniform(-1e7, 1e7, (n, model.force_dim))
    if mode == "free":
        Q[:, 2] = rng.uniform(-30, 30, n)
    t = 1_500.0
    idx = [2, 3, 5] if mode == "free" else [2, 3]
    got = np.array([model.derivative(t, xi, Qi) for xi, Qi in zip(x, Q)])[:, idx]
    want = np.array([_full_rows_accelerations(model, t, xi, Qi) for xi, Qi in zip(x, Q)])
    plain = np.array([central.derivative(t, xi, Qi) for xi, Qi in zip(x, Q)])[:, idx]
    w2 = p.orbit_rate ** 2
    scale = np.array([w2, w2, w2 * p.tether_length])[:len(idx)]
    err = np.max(np.abs(got - want) / scale)
    effect = np.max(np.abs(got - plain) / scale)
    print(f"{formulation} {mode}: |reduced - full rows| {err:.1e}, J2's effect {effect:.1e} "
          "(units of omega0^2)")
    assert err < 1e-9 and effect > 1e-3


def _model_kinds(p, f):
    return [FullModel(p, f), FullModel(p, f, climber=ClimberProfile()),
            CircularModel(p, f, climber="fixed"), CircularModel(p, f, climber="prescribed"),
            CircularModel(p, f, climber="free")]


@pytest.mark.skipif(not _jit.ENABLED, reason="numba kernels disabled")
@pytest.mark.parametrize("formulation", ["A", "C"])
def test_compiled_kernels_agree_with_numpy_with_j2(formulation):
    """The numba kernels take the same k array (J2 included): an RK4 step agrees with numpy to
    rounding (1e-11 of each component's scale, as test_batch.py), and J2 moves it by far more."""
    p = _j2_params("earth", formulation)
    rng = np.random.default_rng(8)
    for model in _model_kinds(p, formulation):
        if isinstance(model, FullModel):
            x = model.initial_state(rng.uniform(0.3, 0.7) * p.tether_length)
            x[2:4] = rng.uniform(-0.3, 0.3, 2)
            x[7:9] = p.orbit_rate * rng.uniform(-1, 1, 2)
            x = model.constrain(900.0, x)
        else:
            x = _random_reduced(model, 1, rng)[0]
        a = rk4_step(model, 900.0, x, None, 240.0, 2, compiled=True)
        b = rk4_step(model, 900.0, x, None, 240.0, 2, compiled=False)
        plain = type(model)(p.replace(j2=0.0), formulation, climber=model.climber,
                            **({"profile": model.profile} if isinstance(model, CircularModel)
                               else {}))
        c = rk4_step(plain, 900.0, x, None, 240.0, 2, compiled=True)
        s = state_scale(model)
        np.testing.assert_allclose(a / s, b / s, rtol=0, atol=1e-11)
        assert np.max(np.abs(a - c) / s) > 1e-9


@pytest.mark.parametrize("formulation", ["A", "C"])
def test_zero_j2_is_the_central_field(formulation):
    """j2 = 0 (the default) gives the central field's equations exactly, whatever earth_radius;
    j2 > 0 changes them."""
    p = TSSParams.for_formulation(formulation)
    assert p.j2 == 0.0 and p.earth_radius == EARTH_RADIUS
    other = p.replace(earth_radius=1.0e7)
    rng = np.random.default_rng(2)
    for m0, m1, m2 in zip(_model_kinds(p, formulation), _model_kinds(other, formulation),
                          _model_kinds(p.replace(j2=EARTH_J2), formulation)):
        if isinstance(m0, FullModel):
            x = m0.initial_state(0.4 * p.tether_length)
            x[2:4] = rng.uniform(-0.3, 0.3, 2)
        else:
            x = _random_reduced(m0, 1, rng)[0]
        d0 = m0.derivative(1_000.0, x)
        np.testing.assert_array_equal(d0, m1.derivative(1_000.0, x))
        assert not np.allclose(d0, m2.derivative(1_000.0, x), rtol=1e-9, atol=0)


def test_earth_constants_are_the_earths():
    assert EARTH_J2 == pytest.approx(LITERATURE_J2, rel=1e-4)
    assert EARTH_RADIUS == pytest.approx(LITERATURE_EARTH_RADIUS, abs=1.0)


def j2_mass_centre_acceleration(p: TSSParams, positions) -> np.ndarray:
    """(2,) inertial acceleration, m/s^2, of the mass centre from the J2 force alone: Newton's
    second law with the closed-form J2 part of each mass's gravity (the gradient of
    ``-mu J2 Re^2 / (2 |R|^3)``: ``-3/2 mu J2 Re^2 R / |R|^5`` per unit mass). The tether, the
    torques and the climber force are internal: they cancel in the sum."""
    m = np.array([p.m_A, p.m_B, p.m_D])
    dist = np.linalg.norm(positions, axis=-1)
    force = -(1.5 * p.mu * p.j2 * p.earth_radius ** 2 * m / dist ** 5)[:, None] * positions
    return force.sum(axis=0) / m.sum()


@pytest.mark.parametrize("strength", STRENGTHS)
def test_mass_centre_j2_acceleration_is_newtons(strength):
    """Formulation C at random states (angles, rates, climber anywhere, under random forces):
    the J2 model's (r_ddot, nu_ddot) minus the central field's at the same state is the J2
    acceleration of the mass centre, in polar components: r_ddot - r nu_dot^2 = a.e_r and
    r nu_ddot + 2 r_dot nu_dot = a.e_nu, so the differences are a.e_r and a.e_nu / r (the
    velocity terms are the same state's). Exact up to rounding: the J2 part is ~4e-5 (Earth) of
    a gravity of ~0.2 m/s^2, whose rounding through the mass-matrix solve stays below 1e-9 of
    it (measured ~1e-12); 1e-6 of the J2 part is required, so 2x, 0.5x or a wrong power of
    |R| fails by orders of magnitude."""
    p = _j2_params(strength, "C")
    model, central = FullModel(p, "C"), FullModel(p.replace(j2=0.0), "C")
    rng = np.random.default_rng(21)
    for _ in range(10):
        x = model.initial_state(rng.uniform(0.1, 0.9) * p.tether_length)
        x[0] *= rng.uniform(0.9, 1.1)
        x[1] = rng.uniform(-np.pi, np.pi)
        x[2:4] = rng.uniform(-1.2, 1.2, 2)
        x[5] = rng.uniform(-0.02, 0.02) * x[0] * p.orbit_rate
        x[6] *= rng.uniform(0.9, 1.1)
        x[7:9] = rng.uniform(-1, 1, 2) * p.orbit_rate
        x[9] = rng.uniform(-50, 50)
        Q = np.concatenate([[0.0, 0.0], rng.uniform(-1e7, 1e7, 2), [rng.uniform(-50, 50)]])
        d = model.derivative(0.0, x, Q) - central.derivative(0.0, x, Q)
        R, _ = inertial_kinematics("C", x, p)
        a = j2_mass_centre_acceleration(p, np.asarray(R))
        e_r = np.array([np.cos(x[1]), np.sin(x[1])])
        e_nu = np.array([-np.sin(x[1]), np.cos(x[1])])
        want = np.array([a @ e_r, a @ e_nu / x[0]])
        # of the size of the point-mass value 3/2 mu J2 Re^2 / r^4: the end masses sit L/2 =
        # 5,000 km (~0.1 r) either side of the centre, where 1/|R|^4 averages to 1/r^4 times
        # 1 + 10 (L/2r)^2 cos^2(theta) - 2 (L/2r)^2 sin^2(theta) ~ 1 - 0.02 .. 1 + 0.14
        print(f"{strength}: radial J2 acceleration / point-mass value "
              f"{abs(want[0]) / (1.5 * p.j2 * p.earth_radius ** 2 * p.mu / x[0] ** 4):.4f}")
        assert abs(want[0]) == pytest.approx(
            1.5 * p.j2 * p.earth_radius ** 2 * p.mu / x[0] ** 4, rel=0.2)
        np.testing.assert_allclose(d[5], want[0], rtol=1e-6)
        # the transverse part (nonzero when the tilted tether puts the masses at unequal |R_i|)
        # to the same accuracy, at the radial part's scale
        np.testing.assert_allclose(d[6] * x[0], want[1] * x[0], rtol=0, atol=1e-6 * abs(want[0]))
