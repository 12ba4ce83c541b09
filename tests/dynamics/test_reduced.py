"""The circular-orbit reduced models (generated separately, by substituting r = r0, r_dot = 0,
nu_dot = omega0 into the full model's equations) agree with the full model whose reference
point is driven along the same circle, and their linearized natural frequencies about
theta1 = theta2 = 0 match an independent eigen-analysis.
"""
import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.linalg import eigh

from tss_gym.dynamics import (CircularModel, ClimberProfile, FullModel, angular_momentum, energy,
                              full_terms, inertial_kinematics, simulate, state_scale)
from tss_gym.params import TSSParams

FORMULATIONS = ["A", "C"]
MODES = ["fixed", "prescribed", "free"]


def _model(formulation, mode, l1_fixed=None):
    params = TSSParams.for_formulation(formulation)
    profile = ClimberProfile() if mode == "prescribed" else None
    return CircularModel(params, formulation, climber=mode, l1_fixed=l1_fixed, profile=profile)


def _random_reduced(model, n, rng):
    w, L = model.params.orbit_rate, model.params.tether_length
    x = np.empty((n, model.state_dim))
    x[:, 0:2] = rng.uniform(-1.0, 1.0, (n, 2))
    x[:, 2:4] = w * rng.uniform(-3, 3, (n, 2))
    if model.state_dim == 6:
        x[:, 4] = rng.uniform(0.05, 0.95, n) * L
        x[:, 5] = rng.uniform(-600, 600, n)
    return x


def _full_rows_accelerations(model, t, x, Q_red):
    """Accelerations of the reduced coordinates from the FULL model's Lagrange equations with
    the r and nu rows dropped and r_ddot = nu_ddot = 0 (a plain linear solve on the rows)."""
    xf = model.to_full_state(t, x)
    M, h = full_terms(model.formulation, xf, model.params)
    Qf = np.zeros(xf.shape[:-1] + (5,))
    Qf[..., 2:2 + Q_red.shape[-1]] = Q_red
    rhs = Qf - h
    if model.climber == "free":
        free = [2, 3, 4]
    else:
        free = [2, 3]
        l1dd = np.broadcast_to(model.climber_state(t, x)[2], xf.shape[:-1])
        rhs = rhs - M[..., :, 4] * l1dd[..., None]
    A = M[..., free, :][..., :, free]
    return np.linalg.solve(A, rhs[..., free][..., None])[..., 0]


@pytest.mark.parametrize("formulation", FORMULATIONS)
@pytest.mark.parametrize("mode", MODES)
def test_reduced_accelerations_equal_full_rows(formulation, mode):
    rng = np.random.default_rng(100 + MODES.index(mode) + 10 * FORMULATIONS.index(formulation))
    model = _model(formulation, mode)
    n = 50
    x = _random_reduced(model, n, rng)
    Q = rng.uniform(-1e7, 1e7, (n, model.force_dim))
    if mode == "free":
        Q[:, 2] = rng.uniform(-30, 30, n)  # N on the climber
    # times during the climber's transit (the profile's accelerating, cruising, braking phases)
    times = rng.uniform(0, ClimberProfile().duration, n) if mode == "prescribed" else np.zeros(n)
    got = np.array([model.derivative(t, xi, Qi) for t, xi, Qi in zip(times, x, Q)])
    want = np.array([_full_rows_accelerations(model, t, xi, Qi) for t, xi, Qi in zip(times, x, Q)])
    acc_idx = [2, 3, 5] if mode == "free" else [2, 3]
    got_acc = got[:, acc_idx]
    # scale of each acceleration: angles ~ omega0^2 (rad/s^2), l1 ~ omega0^2 L (m/s^2)
    w2 = model.params.orbit_rate ** 2
    scale = np.array([w2, w2, w2 * model.params.tether_length])[: len(acc_idx)]
    err = np.max(np.abs(got_acc - want) / scale)
    print(f"{formulation} {mode}: max |reduced - full rows| = {err:.2e} (in units of omega0^2)")
    assert np.max(np.abs(want) / scale) > 0.1  # the accelerations are not trivially small
    assert err < 1e-9
    # the rates are passed through
    np.testing.assert_array_equal(got[:, 0:2], x[:, 2:4])


@pytest.mark.parametrize("formulation", FORMULATIONS)
@pytest.mark.parametrize("mode", ["fixed", "prescribed"])
def test_trajectory_of_full_model_held_on_the_circle(formulation, mode):
    """Integrate the FULL model (FullModel.derivative, with the climber held at l1_fixed or moved
    by the profile) under the generalized forces Q_r, Q_nu that keep its reference point on the
    circle (from its own r and nu rows), and compare with the reduced model's trajectory.

    Both are integrated by DOP853 at rtol 1e-12 over 2.5 h (the climber's whole transit in the
    prescribed case); the libration stays bounded (~0.1 rad), so integration errors of order
    1e-12 relative stay far below the 1e-8 rad required."""
    red = _model(formulation, mode)
    p = red.params
    if mode == "fixed":  # a fixed climber, as a profile that has already arrived
        profile = ClimberProfile(l_start=1_000e3, l_end=p.tether_length / 2)
        t0 = profile.duration + 10.0
    else:
        profile, t0 = red.profile, 0.0
    full = FullModel(p, formulation, climber=profile)
    Qtheta = np.array([2e6, -1e6])

    def holding_force(t, xf):
        M, h = full_terms(formulation, xf, p)
        qdd = np.zeros(5)
        qdd[4] = profile(t)[2]
        rhs = -h - M[:, 4] * qdd[4]
        rhs[2:4] += Qtheta
        qdd[2:4] = np.linalg.solve(M[2:4, 2:4], rhs[2:4])
        Q = np.zeros(5)
        Q[2:4] = Qtheta
        Q[0:2] = M[0:2] @ qdd + h[0:2]
        return Q

    def full_rhs(t, xf):
        xf = full.constrain(t, xf)
        return full.derivative(t, xf, holding_force(t, xf))

    x0 = red.initial_state(0.08, -0.05, 0.3 * p.orbit_rate, 0.0)
    red_model = red if mode == "prescribed" else _model(formulation, "fixed", p.tether_length / 2)
    T = 2.5 * 3600.0
    ts = np.linspace(0, T, 31)
    xr = solve_ivp(lambda t, x: red_model.derivative(t, x, Qtheta), (0, T), x0, method="DOP853",
                   rtol=1e-12, atol=1e-12 * state_scale(red_model), t_eval=ts).y.T
    xf0 = red_model.to_full_state(0.0, x0)
    xf0[1] = p.orbit_rate * t0
    xf = solve_ivp(full_rhs, (t0, t0 + T), xf0, method="DOP853", rtol=1e-12,
                   atol=1e-12 * state_scale(full), t_eval=t0 + ts).y.T
    # the full model did stay on the circle
    np.testing.assert_allclose(xf[:, 0], p.orbit_radius, rtol=1e-12)
    np.testing.assert_allclose(xf[:, 1], p.orbit_rate * (t0 + ts), rtol=0, atol=1e-9)
    np.testing.assert_allclose(xf[:, 5], 0.0, atol=1e-9 * p.orbit_rate * p.orbit_radius)
    np.testing.assert_allclose(xf[:, 6], p.orbit_rate, rtol=1e-12)
    dth = np.max(np.abs(xf[:, 2:4] - xr[:, 0:2]))
    drate = np.max(np.abs(xf[:, 7:9] - xr[:, 2:4])) / p.orbit_rate
    print(f"{formulation} {mode}: 2.5 h, max |theta_full - theta_reduced| {dth:.2e} rad, "
          f"rates {drate:.2e} omega0; libration range {np.ptp(xr[:, 0]):.3f} rad")
    assert np.ptp(xr[:, 0]) > 0.05  # it did librate
    assert dth < 1e-8 and drate < 1e-7


# --- linearized natural frequencies ------------------------------------------------------

def _numerical_jacobian(f, x0, steps):
    n = len(x0)
    J = np.empty((n, n))
    for k in range(n):
        e = np.zeros(n)
        e[k] = steps[k]
        J[:, k] = (f(x0 + e) - f(x0 - e)) / (2 * steps[k])
    return J


def independent_frequencies_squared(formulation, l1, params):
    """w^2 of K v = w^2 M0 v: M0 = sum m_i J_i' J_i (J_i = d R_i / d theta) and K the Hessian of
    the effective potential U = sum m_i (-mu / |R_i| - omega0^2 |R_i|^2 / 2) in the frame
    rotating at omega0 with the reference point (at nu = 0 inertial positions are that frame's).

    The gyroscopic (Coriolis) matrix G_jk = 2 omega0 sum m_i (dR_i/dtheta_j x dR_i/dtheta_k)
    vanishes at theta = 0 (every dR_i/dtheta_k is perpendicular to the radial line there), so
    the linearization is M0 theta_ddot + K theta = 0; G is returned to let the test check that.
    """
    m = np.array([params.m_A, params.m_B, params.m_D])
    w0 = params.orbit_rate

    def positions(theta):
        x = np.zeros(10)
        x[0], x[2:4], x[4] = params.orbit_radius, theta, l1
        return inertial_kinematics(formulation, x, params)[0]  # (3, 2)

    def U(theta):
        R = positions(theta)
        d = np.linalg.norm(R, axis=-1)
        return np.sum(m * (-params.mu / d - 0.5 * w0 ** 2 * d ** 2))

    eps = 1e-6
    Jc = [(positions(np.eye(2)[k] * eps) - positions(-np.eye(2)[k] * eps)) / (2 * eps)
          for k in range(2)]
    J = np.stack(Jc, axis=-1)  # (3 masses, 2 components, 2 angles)
    M0 = np.einsum("i,iak,ial->kl", m, J, J)
    G = 2 * w0 * np.einsum("i,ik,il->kl", m, J[:, 0, :], J[:, 1, :])
    G = G - G.T
    # Hessian by central differences (h = 2e-4 rad: truncation ~ h^2 ~ 4e-8 relative,
    # rounding ~ eps |U| / h^2 / |K| ~ 1e-7 relative), Richardson-extrapolated
    def hessian(h):
        K = np.empty((2, 2))
        for a in range(2):
            for b in range(2):
                ea, eb = np.eye(2)[a] * h, np.eye(2)[b] * h
                K[a, b] = (U(ea + eb) - U(ea - eb) - U(-ea + eb) + U(-ea - eb)) / (4 * h * h)
        return K
    K = (4 * hessian(2e-4) - hessian(4e-4)) / 3
    K = 0.5 * (K + K.T)
    w2 = eigh(K, M0, eigvals_only=True)
    return np.sort(w2), M0, G, K


def reduced_frequencies_squared(model):
    w = model.params.orbit_rate
    x0 = np.zeros(4)
    J = _numerical_jacobian(lambda x: model.derivative(0.0, x), x0, [1e-5, 1e-5, 1e-5 * w, 1e-5 * w])
    lam = np.linalg.eigvals(J)
    w2 = np.sort(np.real(-lam ** 2))  # each w^2 appears twice (lambda = +-i w)
    assert np.max(np.abs(np.imag(lam ** 2))) < 1e-6 * np.max(np.abs(lam ** 2))
    np.testing.assert_allclose(w2[0::2], w2[1::2], rtol=1e-6)
    return w2[0::2], J


@pytest.mark.parametrize("formulation", FORMULATIONS)
@pytest.mark.parametrize("l1_frac", [0.5, 0.2, 0.85])
def test_linear_frequencies_match_eigen_analysis(formulation, l1_frac):
    params = TSSParams.for_formulation(formulation)
    l1 = l1_frac * params.tether_length
    model = CircularModel(params, formulation, climber="fixed", l1_fixed=l1)
    # theta = 0 is an equilibrium of the reduced model
    acc0 = model.derivative(0.0, np.zeros(4))[2:]
    assert np.max(np.abs(acc0)) < 1e-12 * params.orbit_rate ** 2
    w2_red, _ = reduced_frequencies_squared(model)
    w2_ind, M0, G, K = independent_frequencies_squared(formulation, l1, params)
    assert np.max(np.abs(G)) < 1e-9 * params.orbit_rate * np.max(np.abs(M0))
    ratio = np.sqrt(np.abs(w2_red)) / params.orbit_rate
    periods = 2 * np.pi / np.sqrt(np.abs(w2_red))
    print(f"{formulation} l1 = {l1 / 1e3:.0f} km: w^2/omega0^2 reduced {w2_red / params.orbit_rate**2}, "
          f"eigen-analysis {w2_ind / params.orbit_rate**2}; |w|/omega0 {ratio}, periods {periods} s")
    np.testing.assert_allclose(w2_red, w2_ind, rtol=1e-6)


@pytest.mark.parametrize("formulation", FORMULATIONS)
@pytest.mark.parametrize("l1_frac", [0.5, 0.3])
def test_short_tether_rigid_mode_is_sqrt3_orbital_rate(formulation, l1_frac):
    """A textbook limit, independent of both computations above: for a tether much shorter than
    the orbit radius, on a Keplerian circle (mu = omega0^2 r0^3), the tidal potential is
    -3/2 omega0^2 sum m_i x_i^2 (x_i radial offsets from the reference point), and the rigid
    motion theta1 = theta2 is an exact eigenmode of it with w^2 = 3 omega0^2 (the classical
    in-plane pitch libration of a dumbbell), whether the pivot is the end mass A or the mass
    centre C. The next term of the tidal expansion (cubic in the offsets) shifts w^2 by
    O(L / r0) ~ 1e-4 when the pivot is A (not the mass centre); we remove it by extrapolating
    from L = 10 km and 5 km to L -> 0 (w^2(L) = 3 + a L + O(L^2): 2 w^2(L/2) - w^2(L)), leaving
    O((L / r0)^2) ~ 1e-7."""
    base = TSSParams.for_formulation(formulation)
    ratios = []
    for L in (10e3, 5e3):
        params = base.replace(mu=base.orbit_rate ** 2 * base.orbit_radius ** 3,
                              tether_length=L, l_min=L / 100)
        model = CircularModel(params, formulation, climber="fixed", l1_fixed=l1_frac * L)
        w2, J = reduced_frequencies_squared(model)
        ratio = w2 / params.orbit_rate ** 2
        k = np.argmin(np.abs(ratio - 3.0))
        # its mode shape is the rigid rotation theta1 = theta2 (to O(L / r0))
        lam, vec = np.linalg.eig(J)
        v = vec[:2, np.argmin(np.abs(lam - 1j * np.sqrt(w2[k] + 0j)))]
        assert abs(v[0] - v[1]) < 1e-3 * abs(v[0])
        ratios.append(ratio[k])
    limit = 2 * ratios[1] - ratios[0]
    print(f"{formulation} l1 = {l1_frac} L: w^2 / omega0^2 = {ratios[0]:.7f} (L = 10 km), "
          f"{ratios[1]:.7f} (5 km), extrapolated to L -> 0: {limit:.8f}")
    assert abs(limit - 3.0) < 1e-5


# --- Jacobi integral ----------------------------------------------------------------------

@pytest.mark.parametrize("formulation", FORMULATIONS)
@pytest.mark.parametrize("mode", ["fixed", "free"])
def test_jacobi_integral_conserved(formulation, mode):
    """With Q = 0 the reduced model has no explicit time dependence in the rotating frame, so its
    Jacobi integral E - omega0 H (energy and angular momentum of the physical state) is
    conserved: the force holding the reference point on the circle does work at the rate
    omega0 times its torque about O. One orbit (the free climber: until the l_min event)."""
    model = _model(formulation, mode)
    p = model.params
    x0 = model.initial_state(0.1, -0.05, 0.2 * p.orbit_rate, -0.1 * p.orbit_rate)
    if mode == "free":
        x0[4], x0[5] = 0.45 * p.tether_length, 20.0
    res = simulate(model, x0, 2 * np.pi / p.orbit_rate, 1800.0, method="DOP853")
    xf = model.to_full_state(res.t, res.x)
    E = energy(formulation, xf, p)
    H = angular_momentum(formulation, xf, p)
    jac = E - p.orbit_rate * H
    drift = np.max(np.abs(jac - jac[0])) / abs(jac[0])
    print(f"{formulation} {mode}: {res.status} at {res.t[-1] / 3600:.2f} h, Jacobi drift {drift:.2e}, "
          f"energy alone varies by {np.ptp(E) / abs(jac[0]):.2e}")
    assert res.t[-1] > 2 * 3600
    assert np.ptp(E) > 1e4 * 1e-9 * abs(jac[0])  # E alone is not conserved: the test sees the H term
    assert drift < 1e-9
