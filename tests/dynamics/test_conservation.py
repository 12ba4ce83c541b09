"""Free motion (Q = 0) of the full model conserves energy and angular momentum; under constant
generalized forces the energy changes by exactly their work.

Reference integrator: ``simulate(method='DOP853')`` (rtol 1e-12). One orbit is 2 pi / omega0.

From the paper's section 4.1 state (climber at rest at mid-tether) the free climber slides to
the D end and reaches ``l_min`` after about 9 h, before one orbit is over: the free climber is
unstable everywhere along the tether (tidal and centrifugal forces push it away from the mass
centre), so that run goes to the event. A second state stays clear for a full orbit: the same
rigid radial rotation with the climber at rest at l1 = 4,610 km. It was found by bisection on
the initial climber position between 4,000 km (the climber falls to A within 0.3 orbit) and
4,900 km (it goes to D within 0.45 orbit); near the separating trajectory the climber lingers,
and here it ends the orbit at about 6,660 km. The test asserts that it does stay clear, so a
change in the dynamics that moved it would fail loudly rather than pass a shortened run.
"""
import numpy as np
import pytest

from tss_gym.dynamics import FullModel, angular_momentum, energy, inertial_kinematics, simulate
from tss_gym.dynamics.kinematics import convert_state

DRIFT_TOL = 1e-9  # issue 2: relative drift over one orbit with the reference integrator
L1_CLEAR = 4_610e3  # m, see the module docstring


def _orbit(model):
    return 2 * np.pi / model.params.orbit_rate


def _state(formulation, l1=None):
    """The section 4.1 state (optionally with another climber position), in ``formulation``."""
    a = FullModel(formulation="A")
    x = a.initial_state(l1)
    return convert_state(x, "A", formulation, a.params) if formulation != "A" else x


def _drifts(formulation, res, params):
    E = energy(formulation, res.x, params)
    H = angular_momentum(formulation, res.x, params)
    return np.max(np.abs(E - E[0])) / abs(E[0]), np.max(np.abs(H - H[0])) / abs(H[0])


@pytest.mark.parametrize("formulation", ["A", "C"])
def test_paper_state_conserves_until_the_climber_limit(formulation):
    model = FullModel(formulation=formulation)
    x0 = model.initial_state()
    # the formulation-C default state is the same physical state as formulation A's
    np.testing.assert_allclose(x0, _state(formulation), rtol=0, atol=1e-6)
    res = simulate(model, x0, _orbit(model), 300.0, method="DOP853")
    assert res.status == "l1_limit"
    assert 8 * 3600 < res.t[-1] < 10 * 3600  # the climber reaches l_min after ~9 h
    dE, dH = _drifts(formulation, res, model.params)
    print(f"{formulation}: paper state to the event at {res.t[-1] / 3600:.2f} h: "
          f"energy drift {dE:.2e}, angular-momentum drift {dH:.2e}")
    assert dE < DRIFT_TOL and dH < DRIFT_TOL


@pytest.mark.parametrize("formulation", ["A", "C"])
def test_full_orbit_conserves(formulation):
    model = FullModel(formulation=formulation)
    p = model.params
    res = simulate(model, _state(formulation, L1_CLEAR), _orbit(model), 600.0, method="DOP853")
    assert res.status == "ok" and res.t[-1] >= _orbit(model)
    # not a trivial motion: the orbit is eccentric, the tether librates, the climber travels
    R, _ = inertial_kinematics(formulation, res.x, p)
    dist = np.linalg.norm(R[:, 0], axis=-1)
    assert dist.max() / dist.min() > 1.2
    assert np.ptp(res.x[:, 2]) > 0.3 and np.ptp(res.x[:, 4]) > 1_000e3
    dE, dH = _drifts(formulation, res, p)
    print(f"{formulation}: one orbit from l1 = {L1_CLEAR / 1e3:.0f} km: energy drift {dE:.2e}, "
          f"angular-momentum drift {dH:.2e}")
    assert dE < DRIFT_TOL and dH < DRIFT_TOL


@pytest.mark.parametrize("formulation", ["A", "C"])
def test_power_balance_constant_forces(formulation):
    """With constant generalized forces Q, E(t) - E(0) = int Q . q_dot dt = Q . (q(t) - q(0)).

    Every component of Q is nonzero and does work of at least 1e3 times the tolerance
    (1e-9 |E|, ~50 J) over the run, so a sign or index error in how any force enters the
    equations breaks the balance by far more than the tolerance."""
    model = FullModel(formulation=formulation)
    p = model.params
    Q = np.array([0.5, 1e6, 2e7, -1.5e7, 0.2])  # N, N*m, N*m, N*m, N
    res = simulate(model, _state(formulation, L1_CLEAR), 6 * 3600.0, 600.0, forces=Q,
                   method="DOP853")
    assert res.status == "ok"
    E = energy(formulation, res.x, p)
    work_k = (res.x[:, :5] - res.x[0, :5]) * Q  # work of each generalized force
    work = work_k.sum(axis=1)
    err = np.abs((E - E[0]) - work)
    tol = DRIFT_TOL * abs(E[0])
    print(f"{formulation}: max |work| {np.max(np.abs(work)):.3e} J, max |dE - W| {err.max():.3e} J "
          f"({err.max() / abs(E[0]):.1e} of |E|)")
    assert np.all(np.max(np.abs(work_k), axis=0) > 1e3 * tol)
    assert err.max() < tol


@pytest.mark.parametrize("formulation", ["A", "C"])
def test_angular_momentum_changes_by_the_q_nu_torque(formulation):
    """nu rotates every mass rigidly about O, so Q_nu is the external torque about O and
    dH/dt = Q_nu exactly; Q_theta and Q_l1 (no component along that rotation) leave H alone."""
    model = FullModel(formulation=formulation)
    p = model.params
    Q = np.array([0.3, 2e6, 2e7, -1.5e7, 0.2])
    res = simulate(model, _state(formulation, L1_CLEAR), 3 * 3600.0, 600.0, forces=Q,
                   method="DOP853")
    H = angular_momentum(formulation, res.x, p)
    expected = Q[1] * (res.t - res.t[0])
    assert np.max(np.abs(expected)) > 1e3 * DRIFT_TOL * abs(H[0])
    np.testing.assert_allclose(H - H[0], expected, rtol=0, atol=DRIFT_TOL * abs(H[0]))
