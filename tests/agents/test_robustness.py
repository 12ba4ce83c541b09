"""studies.robustness: the conditions are what they say, the oracle knows each episode's truth,
the break-even reads the table right."""
from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import tss_gym
from agents import SDREPolicy
from studies import robustness as rb
from tests._docs_scripts import load_script

rb_docs = load_script("robustness")  # the page's tables: break-even, Markdown


def test_mismatch_conditions_scale_one_parameter_of_the_truth():
    conds = rb.conditions("ClimberTransfer-A-v0")
    mism = [c for c in conds if c[0] != "realism"]
    assert len(mism) == sum(len(f) for f in rb.MISMATCH.values())
    for axis, label, kw in mism:
        env = gym.make("tss_gym/ClimberTransfer-A-v0", **kw)
        _, info = env.reset(seed=5)
        nominal, truth = env.unwrapped.nominal_params, env.unwrapped.params
        assert getattr(truth, axis) == pytest.approx(getattr(nominal, axis) * float(label))
        others = [f for f in ("m_A", "m_B", "m_D", "tether_length") if f != axis]
        assert all(getattr(truth, f) == getattr(nominal, f) for f in others)
        assert not env.unwrapped.sensing.enabled


def test_realism_conditions_turn_on_one_option_each():
    conds = [c for c in rb.conditions("Libration-A-v0") if c[0] == "realism"]
    labels = [c[1] for c in conds]
    assert labels[0] == "nominal" and labels[-1] == "robust variant (all)"
    full = tss_gym.robust_kwargs("Libration")
    assert conds[-1][2] == full
    for _, label, kw in conds[1:-1]:
        assert label in kw and kw[label] == full[label]


def test_oracle_is_rebuilt_from_each_episodes_truth():
    env = gym.make("tss_gym/Libration-A-v0", randomize={"m_D": 0.5})
    oracle = rb.OracleSDRE(env)
    obs, info = env.reset(seed=1)
    oracle.predict(obs, episode_start=np.ones(1, bool))
    assert oracle.policy.task.params == info["params"] != env.unwrapped.nominal_params
    first = oracle.policy
    obs, info2 = env.reset(seed=2)
    oracle.predict(obs, episode_start=np.ones(1, bool))
    assert oracle.policy is not first and oracle.policy.task.params == info2["params"]
    oracle.predict(obs, episode_start=np.zeros(1, bool))  # within an episode: kept
    assert oracle.policy.task.params == info2["params"]


def _rows(costs):
    """Synthetic rows of one axis: costs[(factor, policy)]."""
    return [{"task": "T", "axis": "m_B", "condition": f"{f:g}", "policy": p, "mean": c,
             "low": c, "high": c, "ended_early": 0, "episodes": 1, "costs": [c]}
            for (f, p), c in costs.items()]


def test_break_even_walks_outwards_from_the_nominal_model():
    fs = rb.MISMATCH["m_B"]  # 0.5, 1, 2, 3, 5
    sdre = dict(zip(fs, (1, 1, 2, 3, 4)))
    ppo = dict(zip(fs, (2, 2, 3, 2.5, 1)))  # reaches SDRE above 1 at x3, never below 1
    costs = {(f, "SDRE (nominal model)"): sdre[f] for f in fs}
    costs.update({(f, "PPO"): ppo[f] for f in fs})
    costs.update({(f, "PPO (robust-trained)"): 9.0 for f in fs})
    text = rb_docs.break_even(_rows(costs))[("T", "m_B")]
    assert "none below 1" in text and "x3 (PPO)" in text and "x5" not in text.split(";")[1]
    costs[(1.0, "PPO (robust-trained)")] = 0.5  # ahead without mismatch
    assert "already" in rb_docs.break_even(_rows(costs))[("T", "m_B")]


def test_evaluate_task_scores_every_condition():
    def two_sdre(env, task):
        return [("SDRE (nominal model)", SDREPolicy(env)), ("SDRE (true model)", rb.OracleSDRE(env))]
    rows = rb.evaluate_task("Libration-A-v0", 2, verbose=False, env_kwargs={"episode_steps": 6},
                            policies_fn=two_sdre)
    assert len(rows) == 2 * len(rb.conditions("Libration-A-v0"))
    for r in rows:
        assert r["low"] <= r["mean"] <= r["high"] and len(r["costs"]) == 2
    # with no mismatch the oracle is the nominal SDRE: the same costs
    nom = [r for r in rows if r["axis"] == "m_B" and r["condition"] == "1"]
    assert nom[0]["costs"] == pytest.approx(nom[1]["costs"], rel=1e-12)
    # with a heavy climber the oracle differs from the nominal belief
    heavy = [r for r in rows if r["axis"] == "m_B" and r["condition"] == "5"]
    assert heavy[0]["costs"] != pytest.approx(heavy[1]["costs"], rel=1e-9)
    text = rb_docs.markdown(rows, 2)
    assert "SDRE (true model)" in text and "Break-even" in text


@pytest.mark.parametrize("task", ["Libration-A-v0", "ClimberTransfer-A-v0"])
def test_the_shipped_robust_agent_replays_its_committed_cost(task):
    """The robust-trained agent (``agents/pretrained/ppo_Robust<Task>.zip``, loaded with the
    manifest check and without unpickling) replays the committed study's first episode on the
    nominal task (the mismatch axes' factor 1) to its recorded cost."""
    import json

    pytest.importorskip("stable_baselines3")
    from agents.evaluation.loading import load_agent
    from agents.evaluation.rollout import rollout
    from agents.evaluation.seeds import TEST
    from agents.pretrained import PRETRAINED

    data = json.loads((rb.ROOT / "docs" / "data" / "robustness.json").read_text())
    (row,) = [r for r in data if r["task"] == task and r["policy"] == "PPO (robust-trained)"
              and r["axis"] == "m_B" and r["condition"] == "1"]
    env = gym.make(f"tss_gym/{task}")
    agent = load_agent(str(PRETRAINED / f"ppo_Robust{task}.zip"), env)
    cost = rollout(agent, env, TEST.start)["cost"]
    assert cost == pytest.approx(row["costs"][0], rel=1e-6)
