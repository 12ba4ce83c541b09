"""agents.evaluation: determinism, metric definitions, any-object-with-predict."""
from __future__ import annotations

import math

import numpy as np
import pytest
import torch

torch.set_num_threads(1)

from agents.control.baselines import ZeroPolicy  # noqa: E402
from agents.evaluation import evaluate_policy_on, make_env, settle_index  # noqa: E402
from agents.evaluation.envs import torques_from  # noqa: E402
from agents.evaluation.table import markdown_table  # noqa: E402
from tests.docs_scripts import docs_script  # noqa: E402

ENV = "tss_gym/Libration-A-v0"
SHORT = {"episode_steps": 60}


class ConstantPolicy:
    """Any object with predict() works: constant action."""

    def __init__(self, a):
        self.a = np.asarray(a, dtype=np.float32)

    def predict(self, obs, state=None, episode_start=None, deterministic=True):
        return self.a.copy(), state


def test_deterministic_twice_and_seed_dependent():
    from stable_baselines3 import PPO
    env = make_env(ENV, SHORT)
    model = PPO("MlpPolicy", env, seed=0, device="cpu")  # untrained but non-trivial weights
    r1 = evaluate_policy_on(model, ENV, n_episodes=3, env_kwargs=SHORT)
    r2 = evaluate_policy_on(model, ENV, n_episodes=3, env_kwargs=SHORT)
    assert r1["episodes"] == r2["episodes"]
    assert r1["cost"] == r2["cost"]
    r3 = evaluate_policy_on(model, ENV, n_episodes=3, env_kwargs=SHORT, seed=123)
    assert r3["cost"]["mean"] != r1["cost"]["mean"]  # other seeds, other initial states


def test_cost_is_minus_return_and_torques_match_actions():
    env = make_env(ENV, SHORT)
    pol = ConstantPolicy([0.3, -0.2])
    res = evaluate_policy_on(pol, ENV, n_episodes=1, env_kwargs=SHORT, seed=7)
    obs, info = env.reset(seed=7)
    ret, done = 0.0, False
    while not done:
        obs, r, te, tr, info = env.step(pol.a)
        ret += r
        done = te or tr
    assert res["cost"]["mean"] == pytest.approx(-ret, rel=1e-12)
    lim = env.unwrapped.task.force_limits
    assert res["peak_torque"]["max"] == pytest.approx(0.3 * lim[0] / 1e6)
    # effort: int sum Q^2 dt in (MN*m)^2 * orbit, constant torques over 60 steps of dt
    task = env.unwrapped.task
    period = 2 * math.pi / task.omega0
    a = pol.a.astype(float)  # the float32 action the env received
    expect = ((a[0] * lim[0] / 1e6) ** 2 + (a[1] * lim[1] / 1e6) ** 2) * 60 * task.dt / period
    assert res["effort"]["mean"] == pytest.approx(expect, rel=1e-9)
    tq = torques_from(task, info, pol.a)
    np.testing.assert_allclose(tq, a * lim, rtol=1e-12)


def test_settle_index_definition():
    b = 1.0
    assert settle_index([2, 0.5, 0.4, 0.3], b) == 1
    assert settle_index([0.5, 0.4], b) == 0
    assert settle_index([0.5, 2.0, 0.5, 0.5], b) == 2  # re-entering after leaving counts from the last exit
    assert settle_index([0.5, 0.5, 2.0], b) is None  # outside at the end: never settled
    assert settle_index([0.5, 0.5], b, terminated=True) is None


def test_zero_torque_metrics_and_table():
    env = make_env(ENV, SHORT)
    res = evaluate_policy_on(ZeroPolicy(env), ENV, n_episodes=20, env_kwargs=SHORT)
    assert res["n_episodes"] == 20 and len({e["seed"] for e in res["episodes"]}) == 20
    assert res["peak_torque"]["max"] == 0.0 and res["effort"]["max"] == 0.0
    # start angles up to 5 deg, 60 steps (4 h) without torque: some case is not within 0.5 deg
    assert res["success_rate"] < 1.0
    for e in res["episodes"]:
        assert e["success"] == math.isfinite(e["settle_orbits"])
    md = markdown_table([("zero torque", res)])
    assert md.startswith("| policy |") and "zero torque" in md


def test_bad_episode_count():
    with pytest.raises(ValueError, match="n_episodes"):
        evaluate_policy_on(ConstantPolicy([0, 0]), ENV, n_episodes=0)


def test_sdre_on_same_cases():
    from agents.control.baselines import make_sdre
    env = make_env(ENV, {"episode_steps": 20})
    sd = evaluate_policy_on(make_sdre(env, alpha=0.0), ENV, 2, env_kwargs={"episode_steps": 20})
    z = evaluate_policy_on(ZeroPolicy(env), ENV, 2, env_kwargs={"episode_steps": 20})
    assert [e["seed"] for e in sd["episodes"]] == [e["seed"] for e in z["episodes"]]
    assert sd["peak_torque"]["max"] > 0


def test_readme_block_generated_in_place(tmp_path):
    update_readme = docs_script("agents_page").update_readme
    readme = tmp_path / "README.md"
    readme.write_text("# x\n<!-- BEGIN agents -->\nprose\n<!-- END agents -->\ntail\n")
    update_readme("tss_gym/Libration-A-v0", "| t1 |", "eval/a.png", "cmd1", readme=readme)
    update_readme("tss_gym/Libration-C-v0", "| c |", "eval/c.png", "cmd2", readme=readme)
    update_readme("tss_gym/Libration-A-v0", "| t2 |", "eval/a.png", "cmd3", readme=readme)
    text = readme.read_text()
    assert text.count("<!-- table tss_gym/Libration-A-v0 -->") == 1
    assert "| t2 |" in text and "| t1 |" not in text and "| c |" in text and "prose" in text
    assert text.index("| t2 |") < text.index("<!-- END agents -->") < text.index("tail")


SHIPPED = [f"{algo}_{task}-{f}-v0" for task in ("Libration", "ClimberTransfer")
           for f in ("A", "C") for algo in ("ppo", "sac")]


@pytest.mark.parametrize("name", SHIPPED)
def test_shipped_agent_loads_and_runs(name):
    import json
    from pathlib import Path

    from stable_baselines3 import PPO
    root = Path(__file__).resolve().parents[2] / "agents" / "pretrained"
    path = root / f"{name}.zip"
    if not path.exists():
        pytest.skip(f"{path.relative_to(root.parents[1])} is not shipped (not trained yet)")
    from agents.evaluation import load_agent
    algo, task = name.split("_", 1)
    meta = json.loads((root / f"{name}.json").read_text())
    model = load_agent(str(path))
    # the class it trained: the algo's own, or the sb3-contrib successor its hyperparameters name
    assert type(model).__name__ == (meta["hyperparams"].get("algo_class") or algo.upper())
    assert isinstance(model, PPO) == (algo == "ppo")
    for key in ("command", "seed", "num_timesteps", "wall_s", "git_commit"):
        assert key in meta, key
    # the policy the run ships: keep_best's selected step, else the last
    assert model.num_timesteps == (meta.get("selected") or {}).get("steps", meta["num_timesteps"])
    env_id = f"tss_gym/{task}"
    env = make_env(env_id)  # the registered defaults: the agent acts on gym.make(ID)'s observations
    assert model.observation_space.shape == env.observation_space.shape
    obs, _ = env.reset(seed=EVAL_SEED_FOR_TEST)
    done, ret, n = False, 0.0, 0
    while not done:
        a, _ = model.predict(obs, deterministic=True)
        assert env.action_space.contains(np.asarray(a, dtype=np.float32))
        obs, r, te, tr, _ = env.step(a)
        ret += r
        n += 1
        done = te or tr
    assert math.isfinite(ret) and n > 0


EVAL_SEED_FOR_TEST = 10_000


def test_optimal_row_and_gap_column():
    """The optimum's row replays its actions through the same loop (same cost), its gap is 0,
    every other row's gap is (cost - optimal) / optimal on the same episodes and >= 0 (the
    optimum is never worse than SDRE or zero, which seed it)."""
    pytest.importorskip("casadi", reason="casadi is not installed (extra 'control')")
    from agents.control.baselines import ZeroPolicy, make_sdre
    from agents.evaluation.optimum import add_optimal_row
    kw = {"episode_steps": 20}
    env = make_env(ENV, kw)
    results = [(lab, evaluate_policy_on(pol, ENV, 3, env_kwargs=kw))
               for lab, pol in (("SDRE", make_sdre(env, alpha=0.0)), ("zero", ZeroPolicy(env)))]
    results = add_optimal_row(results, ENV, 2, env_kwargs=kw, verbose=False)
    label, opt = results[-1]
    assert label == "optimal (open loop, full knowledge)" and opt["n_episodes"] == 2
    assert opt["gap"]["max"] == pytest.approx(0.0, abs=1e-6)
    costs = np.array([e["cost"] for e in opt["episodes"]])
    for lab, r in results[:-1]:
        c = np.array([e["cost"] for e in r["episodes"][:2]])
        assert r["gap"]["mean"] == pytest.approx(np.mean((c - costs) / costs), rel=1e-12)
        assert r["gap"]["min"] >= 0.0, lab
    table = markdown_table(results)
    assert "gap to optimal" in table and "optimal (open loop, full knowledge)" in table


def test_headline_table_keeps_the_optimum_apart(tmp_path):
    """The optimum (computed on fewer episodes) is a column of its own and never the bold best;
    each policy carries its gap to it."""
    import json

    headline_table = docs_script("agents_page").headline_table
    res = {"env_id": "tss_gym/Libration-A-v0", "results": [
        {"policy": "PPO", "cost": {"mean": 100.0, "median": 90.0}, "n_episodes": 20,
         "seed": 10000, "gap": {"mean": 0.5}},
        {"policy": "SDRE (alpha=0)", "cost": {"mean": 120.0, "median": 95.0}, "n_episodes": 20,
         "seed": 10000, "gap": {"mean": 0.25}},
        {"policy": "optimal (open loop, full knowledge)", "optimal": {}, "n_episodes": 3,
         "seed": 10000, "cost": {"mean": 60.0, "median": 60.0}, "gap": {"mean": 0.0}}]}
    (tmp_path / "Libration-A-v0.json").write_text(json.dumps(res))
    table = headline_table(tmp_path)
    row = next(line for line in table.splitlines() if "Libration-A" in line)
    assert "**100 (90)**, +50%" in row and "120 (95), +25%" in row and row.endswith("60 (N = 3) |")
    assert "first N = 3 episodes" in table


def test_the_command_line_scores_pd_at_default_and_scaled_gains(tmp_path, capsys):
    """``--pd`` and ``--pd-scales KP KD``: PD rows whose costs are those of PDPolicy and
    PDPolicy.scaled played on the same starts (the scaled law is another policy: its cost
    differs); a scale that is not > 0 stops with the option's name."""
    from agents.control.baselines import PDPolicy
    from agents.evaluate import main
    env = make_env(ENV, SHORT)
    results = main(["--env", ENV, "--pd", "--pd-scales", "2", "0.5", "--episodes", "3",
                    "--env-kwargs", "episode_steps=60", "--out", str(tmp_path)])
    by_label = dict(results)  # [(label, result)]
    want = evaluate_policy_on(PDPolicy(env), ENV, 3, env_kwargs=SHORT)
    scaled = evaluate_policy_on(PDPolicy.scaled(env, 2.0, 0.5), ENV, 3, env_kwargs=SHORT)
    got = {label: [e["cost"] for e in r["episodes"]] for label, r in by_label.items()}
    assert got["PD"] == pytest.approx([e["cost"] for e in want["episodes"]], rel=1e-9)
    assert got["PD (gains x 2, 0.5)"] == pytest.approx(
        [e["cost"] for e in scaled["episodes"]], rel=1e-9)
    assert got["PD"] != pytest.approx(got["PD (gains x 2, 0.5)"], rel=1e-3)
    with pytest.raises(SystemExit):
        main(["--env", ENV, "--pd-scales", "0", "1", "--out", str(tmp_path)])
    assert "--pd-scales 0.0 1.0: both scales must be real numbers > 0" in capsys.readouterr().err
