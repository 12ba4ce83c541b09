"""True parameters drawn at each reset (``randomize``): reproducible from the seed, recorded in
the info, used by the dynamics (the closed-form tension with the drawn masses), the nominal ones
kept for controllers, the start states unchanged, and bad values."""
from __future__ import annotations

import dataclasses

import gymnasium as gym
import numpy as np
import pytest

import tss_gym

LIB = "tss_gym/Libration-A-v0"
SPEC = {"m_B": 0.5, "m_D": 0.3, "tether_length": 0.2}


def test_same_seed_same_truth_and_the_documented_draws():
    a, b = gym.make(LIB, randomize=SPEC), gym.make(LIB, randomize=SPEC)
    nominal = a.unwrapped.nominal_params
    pa = a.reset(seed=7)[1]["params"]
    assert b.reset(seed=7)[1]["params"] == pa
    # one random() double per name, sorted, from the generator spawned from the seed
    rng = np.random.Generator(np.random.PCG64(np.random.SeedSequence(7).spawn(1)[0]))
    want = {n: getattr(nominal, n) * (1 - r + 2 * r * rng.random()) for n, r in sorted(SPEC.items())}
    assert pa == dataclasses.replace(nominal, **want)
    for name, r in SPEC.items():
        assert abs(getattr(pa, name) / getattr(nominal, name) - 1) <= r
    assert a.reset(seed=8)[1]["params"] != pa  # a new truth per episode
    assert a.unwrapped.nominal_params == nominal == tss_gym.TSSParams.for_formulation("A")
    assert a.unwrapped.params == a.unwrapped._last_info["params"]
    assert a.step(np.zeros(2))[4]["params"] == a.unwrapped.params


def test_start_states_do_not_change():
    plain, rand = gym.make(LIB), gym.make(LIB, randomize=SPEC)
    for seed in (0, 1):
        np.testing.assert_array_equal(plain.reset(seed=seed)[1]["state"],
                                      rand.reset(seed=seed)[1]["state"])


def test_the_dynamics_use_the_truth():
    """At formulation A's radial equilibrium the outer tension is m_D (omega0^2 r_D - mu / r_D^2)
    with the drawn m_D and L (the climber at the true L/2)."""
    env = gym.make(LIB, randomize={"m_D": 0.4, "tether_length": 0.3}, info_tension=True)
    _, info = env.reset(seed=3, options={"state": np.zeros(4)})
    p = info["params"]
    assert p.m_D != env.unwrapped.nominal_params.m_D
    r_D = p.orbit_radius + p.tether_length
    outer = p.m_D * (p.orbit_rate ** 2 * r_D - p.mu / r_D ** 2)
    assert info["tension"][1] == pytest.approx(outer, rel=1e-12)
    assert env.unwrapped.model.l1_fixed == p.tether_length / 2
    o1, r1, *_ = env.step(np.ones(2))
    ref = gym.make(LIB, params=p)  # the same truth given directly
    ref.reset(seed=3, options={"state": np.zeros(4)})
    o2, r2, *_ = ref.step(np.ones(2))
    np.testing.assert_array_equal(o1, o2)
    assert r1 == r2


def test_callable_sampler():
    def heavy_climber(rng):
        return dataclasses.replace(tss_gym.TSSParams.for_formulation("C"), m_B=100 * (1 + 2 * rng.random()))
    env = gym.make("tss_gym/ClimberTransfer-C-v0", randomize=heavy_climber)
    p0 = env.reset(seed=1)[1]["params"]
    assert 100 <= p0.m_B <= 300 and env.reset(seed=1)[1]["params"] == p0
    bad = gym.make(LIB, randomize=lambda rng: 3.0)
    with pytest.raises(ValueError, match="expected a TSSParams"):
        bad.reset(seed=0)


@pytest.mark.parametrize("spec, match", [
    ({"m_X": 0.1}, "not a TSSParams field"), ({"m_D": 1.0}, r"randomize\['m_D'\]"),
    ({"m_D": -0.1}, r"randomize\['m_D'\]"), ({}, "non-empty dict"), (0.3, "non-empty dict")])
def test_bad_values(spec, match):
    with pytest.raises(ValueError, match=match):
        gym.make("tss_gym/FullOrbit-A-v0", randomize=spec)


def test_off_by_default_and_vector_refusal():
    for env_id in tss_gym.ENV_IDS:
        env = gym.make(env_id)
        assert "params" not in env.reset(seed=0)[1]
        assert env.unwrapped.params is env.unwrapped.nominal_params
    with pytest.raises(ValueError, match="randomize: per-copy"):
        gym.make_vec(LIB, num_envs=2, vectorization_mode="vector_entry_point", randomize=SPEC)


def test_m_A_has_no_effect_in_formulation_A_circular_models():
    """The documented caveat: A is held on its circle, so its mass does not enter."""
    p = tss_gym.TSSParams.for_formulation("A")
    for env_id in (LIB, "tss_gym/ClimberTransfer-A-v0"):
        a = gym.make(env_id)
        b = gym.make(env_id, params=dataclasses.replace(p, m_A=3 * p.m_A))
        a.reset(seed=0)
        b.reset(seed=0)
        for _ in range(10):
            act = np.full(a.action_space.shape, 0.5)
            sa, sb = a.step(act), b.step(act)
            np.testing.assert_array_equal(sa[4]["state"], sb[4]["state"])
            assert sa[1] == sb[1]
