"""The ``j2`` kwarg: the Earth's J2 in the true model only (``nominal_params`` keep j2 = 0, what a
controller models), reproducible from the seed, bit-identical to the plain env at j2 = 0; the
tensions include the J2 force on each mass (closed form at the radial equilibrium, Newton on the
free full model, the compiled link formula against the complex step); bad values and the vector
env's refusal. J2's size: the env's first step moves the mass centre by the closed-form J2
acceleration (Newton, with the literature J2: a mis-scaled constant or term fails), in the plain
IDs with ``j2`` and in the robust IDs, whose J2 is the Earth's."""
from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import tss_gym
from tss_gym import _jit
from tss_gym.dynamics import inertial_kinematics
from tss_gym.envs.tension import TensionStep, gravity, inertial_accelerations, tether_tensions
from tss_gym.params import EARTH_J2

#: The Earth's J2 and radius from the geodetic literature (EGM2008: J2 = -sqrt(5) C20 =
#: 1.0826267e-3; IERS 2010: 1.0826359e-3; WGS 84: Re = 6,378,137 m), not from the code.
LITERATURE_J2 = 1.0826267e-3
LITERATURE_EARTH_RADIUS = 6_378_137.0

FULL = "tss_gym/FullOrbit-A-v0"
LIB = "tss_gym/Libration-A-v0"
STEPS = 300  # 20 h at dt = 240 s: most of an orbit


def _rollout(env, seed=1, steps=STEPS):
    """Observations, rewards and states of ``steps`` steps of zero action (the free flight: the
    full model's climber stays clear of the ends for longer than STEPS from these seeds)."""
    obs, _ = env.reset(seed=seed)
    rows, rewards, states = [obs], [], []
    for k in range(steps):
        obs, r, term, trunc, info = env.step(np.zeros(env.action_space.shape))
        rows.append(obs)
        rewards.append(r)
        states.append(info["state"])
        assert not term and not trunc, info["termination"]
    return np.array(rows), np.array(rewards), np.array(states)


def test_j2_is_in_the_truth_only_and_changes_the_trajectory():
    on = gym.make(FULL, j2=EARTH_J2)
    u = on.unwrapped
    assert u.nominal_params.j2 == 0.0 and u.nominal_task.params.j2 == 0.0
    assert u.nominal_task.model.params.j2 == 0.0
    assert u.params.j2 == EARTH_J2 and u.model.params.j2 == EARTH_J2 and u.task.params.j2 == EARTH_J2
    assert u.params == u.nominal_params.replace(j2=EARTH_J2)  # nothing else differs
    _, info = on.reset(seed=1)
    assert info["params"] == u.params
    obs_on, rew_on, x_on = _rollout(on)
    obs_again, rew_again, _ = _rollout(gym.make(FULL, j2=EARTH_J2))
    np.testing.assert_array_equal(obs_on, obs_again)  # same seed, same trajectory
    np.testing.assert_array_equal(rew_on, rew_again)
    obs_off, rew_off, x_off = _rollout(gym.make(FULL))
    np.testing.assert_array_equal(obs_on[0], obs_off[0])  # the same start
    dr = np.max(np.abs(x_on[:, 0] - x_off[:, 0]))
    dtheta = np.max(np.abs(x_on[:, 2:4] - x_off[:, 2:4]))
    dobs = np.max(np.abs(obs_on - obs_off))
    print(f"after {STEPS} steps: max |dr| {dr:.4g} m, max |dtheta| {dtheta:.3g} rad, "
          f"max |dobs| {dobs:.3g}, return {rew_on.sum():.6g} vs {rew_off.sum():.6g}")
    # far above float32 rounding of the observation (~1e-7 relative) and the pinned tolerance
    assert dobs > 1e-3
    assert not np.array_equal(rew_on, rew_off)
    # and of J2's size: the first step's drift of the mass centre (test_first_step_drift_...)
    f = u.model.formulation
    drift = (np.linalg.norm(_mass_centre(u.params, f, x_on[0]))
             - np.linalg.norm(_mass_centre(u.params, f, x_off[0])))
    start = _rollout_start_state(gym.make(FULL, j2=EARTH_J2))
    assert drift == pytest.approx(_first_step_drift(u.params, f, start, u.dt), rel=1e-3)


def _mass_centre(p, formulation, x) -> np.ndarray:
    """(2,) inertial position, m, of the mass centre of the full-model state ``x``."""
    R, _ = inertial_kinematics(formulation, np.asarray(x, dtype=float), p)
    m = np.array([p.m_A, p.m_B, p.m_D])
    return (m[:, None] * np.asarray(R)).sum(axis=0) / m.sum()


def _first_step_drift(p, formulation, x0, dt) -> float:
    """The radial drift, m, that J2 gives the mass centre over one step ``dt``, s, from ``x0``:
    1/2 a_r dt^2, with a_r the radial J2 acceleration of the mass centre by Newton (the sum of
    the closed-form J2 forces ``-3/2 mu J2 Re^2 m_i R_i / |R_i|^5`` over the masses, divided by
    the total mass; tether, torques and climber force are internal) with the literature J2 and
    Re. Neglected: the change of a_r over the step and the orbit's response to the drift itself,
    relative (n dt)^2 ~ 3e-4 and e n dt ~ 5e-4 (n ~ 7e-5 rad/s, dt = 240 s, the start's
    eccentricity e ~ 0.03): the drift must match to 1e-3 (measured ~7e-5)."""
    R, _ = inertial_kinematics(formulation, np.asarray(x0, dtype=float), p)
    R = np.asarray(R)
    m = np.array([p.m_A, p.m_B, p.m_D])
    dist = np.linalg.norm(R, axis=-1)
    j2_term = 1.5 * p.mu * LITERATURE_J2 * LITERATURE_EARTH_RADIUS ** 2
    force = -(j2_term * m / dist ** 5)[:, None] * R
    centre = _mass_centre(p, formulation, x0)
    a_r = force.sum(axis=0) / m.sum() @ (centre / np.linalg.norm(centre))
    return 0.5 * a_r * dt ** 2


def _rollout_start_state(env, seed=1):
    env.reset(seed=seed)
    return env.unwrapped.state.copy()


def test_the_robust_variants_j2_is_the_earths():
    """The robust IDs' J2 is the Earth's: the literature value, not a mis-scaled constant."""
    assert tss_gym.ROBUST_OPTIONS["j2"] == pytest.approx(LITERATURE_J2, rel=1e-4)
    assert EARTH_J2 == pytest.approx(LITERATURE_J2, rel=1e-4)
    for env_id in tss_gym.ROBUST_IDS:
        p = gym.make(env_id).reset(seed=0)[1]["params"]  # the truth, drawn at reset
        assert p.j2 == pytest.approx(LITERATURE_J2, rel=1e-4), env_id
        assert p.earth_radius == pytest.approx(LITERATURE_EARTH_RADIUS, abs=1.0), env_id


@pytest.mark.parametrize("env_id, kwargs", [
    (FULL, {"j2": EARTH_J2}), ("tss_gym/FullOrbit-C-v1", {"j2": EARTH_J2}),
    ("tss_gym/RobustFullOrbit-A-v1", {}), ("tss_gym/RobustFullOrbit-C-v0", {})])
def test_first_step_drift_of_the_mass_centre_is_j2s(env_id, kwargs):
    """The env with J2 against its J2-free twin (``j2=0``: the same seed draws the same truth,
    noise and disturbance; the disturbance torques are internal and move no mass centre): after
    one zero-action step from the same start, the mass centre sits lower by the closed-form
    drift (:func:`_first_step_drift`); 2x or 0.5x J2, anywhere from the constant to the model,
    fails by 100% or 50%."""
    on, off = gym.make(env_id, **kwargs), gym.make(env_id, j2=0.0)
    u = on.unwrapped
    f = u.model.formulation
    x0 = _rollout_start_state(on)
    np.testing.assert_array_equal(x0, _rollout_start_state(off))
    assert off.unwrapped.params == u.params.replace(j2=0.0)
    states = []
    for env in (on, off):
        _, _, term, trunc, info = env.step(np.zeros(env.action_space.shape, np.float32))
        assert not term and not trunc
        states.append(info["state"])
    drift = (np.linalg.norm(_mass_centre(u.params, f, states[0]))
             - np.linalg.norm(_mass_centre(u.params, f, states[1])))
    want = _first_step_drift(u.params, f, x0, u.dt)
    print(f"{env_id}: first-step drift {drift:.6g} m, closed form {want:.6g} m")
    assert want < 0
    assert drift == pytest.approx(want, rel=1e-3)


@pytest.mark.parametrize("env_id", [FULL, LIB, "tss_gym/ClimberTransfer-C-v0"])
def test_zero_j2_is_the_plain_env(env_id):
    plain, zero = gym.make(env_id), gym.make(env_id, j2=0.0)
    assert zero.unwrapped.params is zero.unwrapped.nominal_params
    a, ra, _ = _rollout(plain, steps=20)
    b, rb, _ = _rollout(zero, steps=20)
    np.testing.assert_array_equal(a, b)
    np.testing.assert_array_equal(ra, rb)
    assert "params" not in zero.reset(seed=0)[1]


@pytest.mark.parametrize("fused", [True, False])
def test_tension_closed_form_with_j2(fused):
    """Libration-A, theta = 0 at rest, zero torque: the radial line stays an equilibrium (the J2
    force is radial in the orbit plane) and each mass's gravity gains its J2 term:
    outer = m_D (omega0^2 r_D - mu/r_D^2 (1 + 3/2 J2 Re^2/r_D^2)), inner = outer + the same of B."""
    env = gym.make(LIB, j2=EARTH_J2, info_tension=True)
    u = env.unwrapped
    u.fused_step = fused
    p = u.params
    _, info = env.reset(seed=0, options={"state": np.zeros(4)})
    w, mu, r0, L, l1 = p.orbit_rate, p.mu, p.orbit_radius, p.tether_length, u.model.l1_fixed

    def pull(m, r, j2):
        return m * (w ** 2 * r - mu / r ** 2 * (1 + 1.5 * j2 * p.earth_radius ** 2 / r ** 2))

    r_B, r_D = r0 + l1, r0 + L
    outer = pull(p.m_D, r_D, p.j2)
    inner = outer + pull(p.m_B, r_B, p.j2)
    central = pull(p.m_D, r_D, 0.0)
    assert abs(outer - central) > 1e6 * 1e-12 * outer  # J2's part is far above the tolerance
    np.testing.assert_allclose(info["tension"], [inner, outer], rtol=1e-12)
    _, _, _, _, info = env.step(np.zeros(2))
    np.testing.assert_allclose(info["tension"], [inner, outer], rtol=1e-9)
    # the nominal model's tensions are the J2-free ones
    plain = gym.make(LIB, info_tension=True)
    _, info0 = plain.reset(seed=0, options={"state": np.zeros(4)})
    np.testing.assert_allclose(info0["tension"][1], central, rtol=1e-12)


@pytest.mark.parametrize("formulation", ["A", "C"])
def test_newton_on_the_free_full_model_with_j2(formulation):
    """As test_tension.py's Newton check, with the J2 force in each mass's gravity: the tether's
    force on A (m_A a_A - F_A) is along A->B with the inner tension, on D along D->B with the
    outer one, and the frictionless climber gives both segments the same tension; without the J2
    term in F the balance fails by far more than the tolerance."""
    env = gym.make(f"tss_gym/FullOrbit-{formulation}-v0", j2=EARTH_J2, info_tension=True)
    u = env.unwrapped
    p = u.params
    env.reset(seed=3)
    for _ in range(20):
        _, _, _, _, info = env.step(np.zeros(3))
    t, x, Q = u.time, u.state, np.zeros(5)
    R, acc = inertial_accelerations(u.model, t, x, Q)
    m = np.array([p.m_A, p.m_B, p.m_D])[:, None]
    net = m * acc - gravity(p, R)
    net_central = m * acc - gravity(p.replace(j2=0.0), R)
    T = tether_tensions(u.model, t, x, Q)
    u_AB = (R[1] - R[0]) / np.linalg.norm(R[1] - R[0])
    u_DB = (R[1] - R[2]) / np.linalg.norm(R[1] - R[2])
    scale = np.abs(net).max()
    np.testing.assert_allclose(net[0], T[0] * u_AB, atol=1e-11 * scale)
    np.testing.assert_allclose(net[2], T[1] * u_DB, atol=1e-11 * scale)
    assert T[0] == pytest.approx(T[1], rel=1e-10)
    assert np.abs(net_central[0] - T[0] * u_AB).max() > 1e3 * 1e-11 * scale
    np.testing.assert_allclose(info["tension"], T, rtol=1e-10)


@pytest.mark.skipif(not _jit.ENABLED, reason="the compiled route needs numba")
@pytest.mark.parametrize("env_id", ["tss_gym/Libration-C-v0", "tss_gym/ClimberTransit-A-v0",
                                    "tss_gym/ClimberTransfer-C-v0", FULL])
def test_compiled_tensions_equal_the_complex_step_with_j2(env_id):
    env = gym.make(env_id, angle_bound=None, j2=EARTH_J2, info_tension=True)
    u = env.unwrapped
    ts = TensionStep(u.model)
    assert ts.compiled and u.model.params.j2 == EARTH_J2
    rng = np.random.default_rng(0)
    env.reset(seed=1)
    states, times, forces = [], [], []
    for _ in range(6):
        _, _, _, _, info = env.step(rng.uniform(-1, 1, env.action_space.shape))
        states.append(info["state"])
        times.append(info["time"])
        forces.append(info["forces"])
    X, T, F = np.array(states), np.array(times), np.array(forces)
    want = tether_tensions(u.model, T, X, F)
    np.testing.assert_allclose(ts(T, X, F), want, rtol=1e-11)
    np.testing.assert_allclose(info["tension"], want[-1], rtol=1e-11)
    # the J2 term is in both: the nominal (J2-free) model's tensions differ by far more
    plain = TensionStep(u.nominal_task.model)(T, X, F)
    assert np.max(np.abs(plain - want) / np.abs(want)) > 1e-8


@pytest.mark.parametrize("bad", [-1e-3, float("nan"), float("inf"), True, None, "0.001"])
def test_bad_j2_values(bad):
    with pytest.raises(ValueError, match=r"j2 = .*\[0, inf\)"):
        gym.make(FULL, j2=bad)


def test_vector_env_refuses_a_nonzero_j2():
    with pytest.raises(ValueError, match="j2: .*single env"):
        gym.make_vec(LIB, num_envs=2, vectorization_mode="vector_entry_point", j2=EARTH_J2)
    vec = gym.make_vec(LIB, num_envs=2, vectorization_mode="vector_entry_point", j2=0.0)
    assert vec.unwrapped.params.j2 == 0.0
    # J2 in the task's own model (then also the nominal one) is accepted everywhere
    p = tss_gym.TSSParams.for_formulation("A", j2=EARTH_J2)
    vec = gym.make_vec(LIB, num_envs=2, vectorization_mode="vector_entry_point", params=p)
    assert vec.unwrapped.params.j2 == EARTH_J2
    single = gym.make(LIB, params=p)
    assert single.unwrapped.nominal_params.j2 == EARTH_J2 == single.unwrapped.params.j2


def test_j2_with_randomize():
    """A dict draws around the J2 truth (the other fields as without j2, from the same seed;
    ``j2`` itself may be randomized); a callable sets the whole truth and refuses the kwarg."""
    spec = {"m_B": 0.5, "tether_length": 0.2}
    a = gym.make(LIB, randomize=spec, j2=EARTH_J2)
    b = gym.make(LIB, randomize=spec)
    pa, pb = a.reset(seed=7)[1]["params"], b.reset(seed=7)[1]["params"]
    assert pa == pb.replace(j2=EARTH_J2) and pa.m_B != a.unwrapped.nominal_params.m_B
    assert a.unwrapped.nominal_params.j2 == 0.0
    c = gym.make(LIB, randomize={"j2": 0.5}, j2=EARTH_J2)
    draws = [c.reset(seed=s)[1]["params"].j2 for s in range(5)]
    assert all(0.5 * EARTH_J2 <= v <= 1.5 * EARTH_J2 for v in draws) and len(set(draws)) == 5
    with pytest.raises(ValueError, match="j2 = .*callable randomize"):
        gym.make(LIB, randomize=lambda rng: tss_gym.TSSParams(), j2=EARTH_J2)
