"""The benchmark's new rows end to end. Learned rows for every trainable algorithm: a residual run
plays its test episodes on the SDRE-alpha base its run.json records (not the yaml's current
alpha), the guided learners are picked, shipped and loaded back like PPO and SAC, the report
orders them, and a sweep directory holding an unknown algorithm or an unfinished run says so.
The tuned PD baseline: its choice in pd_tuning.json and the rows played with it."""
from __future__ import annotations

import json
import shutil

import gymnasium as gym
import numpy as np
import pytest

pytest.importorskip("stable_baselines3")
import torch  # noqa: E402

import tss_gym  # noqa: F401,E402
from agents.benchmark import config as bconfig  # noqa: E402
from agents.benchmark import evaluate as bevaluate  # noqa: E402
from agents.benchmark import report as breport  # noqa: E402
from agents.benchmark import store  # noqa: E402
from agents.control.baselines import PD_GAIN_SCALES, PDPolicy  # noqa: E402
from agents.control.residual import ResidualPolicy, ResidualSpec  # noqa: E402
from agents.evaluation import seeds  # noqa: E402
from agents.evaluation.loading import load_agent  # noqa: E402
from agents.evaluation.rollout import rollout  # noqa: E402
from agents.pretrained.manifest import read_manifest  # noqa: E402
from agents.rl import guided  # noqa: E402
from agents.rl.hyperparams import ALGOS, sdre_alpha_for  # noqa: E402

torch.set_num_threads(1)

ENV = "tss_gym/Libration-A-v0"
TASK = "Libration-A-v0"
TASK_KW = {"episode_steps": 40}
HP = {"n_envs": 4, "n_steps": 32, "batch_size": 64, "n_epochs": 1, "eval_freq": 0,
      "warmup_steps": 0, "bc_steps": 40, "bc_epochs": 1, "bc_batch_size": 64}  # one episode
N_TEST = 2


def _omega0():
    return float(gym.make(ENV).unwrapped.task.omega0)


#: the base alpha the residual run trains on: not the yaml's (0 on Libration-A), so a benchmark
#: that rebuilt the base from the yaml would play another policy
TRAINED_ALPHA = 0.2 * _omega0()


@pytest.fixture(scope="module")
def sweep_dir(tmp_path_factory):
    """A sweep with a ppo_residual run (trained on alpha = TRAINED_ALPHA) and a ppo_bc run."""
    from agents.rl.sweep import run_trial
    assert sdre_alpha_for(ENV) != TRAINED_ALPHA
    out = tmp_path_factory.mktemp("guided_sweep")
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(guided, "sdre_alpha_for", lambda env_id, table=None: TRAINED_ALPHA)
        for algo in ("ppo_residual", "ppo_bc"):
            run_trial({"env_id": ENV, "algo": algo, "seed": 0, "out": str(out),
                       "timesteps": 128, "hyperparams": HP, "env_kwargs": TASK_KW,
                       "validation_episodes": 2})
    return out


@pytest.fixture(scope="module")
def evaluated(sweep_dir, tmp_path_factory):
    out = tmp_path_factory.mktemp("guided_pre")
    lines = []
    res = bevaluate.evaluate(bconfig.BenchmarkConfig(
        sweep_dir, out, n_episodes=N_TEST, validation_episodes=2, grid=(0.0,), ship=True,
        env_kwargs=TASK_KW, optimal_episodes=0, mpc_episodes=0), printer=lines.append)
    return out, res, store.read_rows(out / "benchmark.csv")


def test_every_trainable_algorithm_is_a_learned_row():
    assert bconfig.LEARNED == ALGOS
    order = bconfig.REPORT_ORDER
    assert all(a in order for a in ALGOS)
    assert order.index("ppo") < order.index("ppo_residual") < order.index("ppo_bc")


def test_residual_rows_use_the_base_the_run_trained_on(sweep_dir, evaluated):
    out, res, rows = evaluated
    run = json.loads((sweep_dir / "runs" / f"ppo_residual_{TASK}_seed0" / "run.json").read_text())
    spec = ResidualSpec.from_dict(run["residual"])
    assert spec.alpha == pytest.approx(TRAINED_ALPHA, rel=1e-12)
    mine = [r for r in rows if r["algo"] == "ppo_residual"]
    assert sorted(int(r["episode"]) for r in mine) == list(range(N_TEST))
    for r in mine:
        assert float(r["sdre_alpha"]) == pytest.approx(TRAINED_ALPHA, rel=1e-12)
        # the base's routes per episode: every decision counted once (not summed over episodes)
        assert sum(int(r[f"route_{k}"]) for k in store.ROUTE_NAMES) == int(r["steps"])
        assert r["algo_class"] == "PPO"
    # the rows replay with the run's model on the run's base, and not on the yaml's alpha
    from stable_baselines3 import PPO
    model = PPO.load(sweep_dir / "runs" / f"ppo_residual_{TASK}_seed0" / run["model"], device="cpu")
    env = gym.make(ENV, **TASK_KW)
    for base_alpha, same in ((spec.alpha, True), (sdre_alpha_for(ENV), False)):
        policy = ResidualPolicy(model, ResidualSpec(alpha=base_alpha, scale=spec.scale), env)
        costs = [rollout(policy, env, seeds.TEST.start + i)["cost"] for i in range(N_TEST)]
        written = [float(r["cost"]) for r in sorted(mine, key=lambda r: int(r["episode"]))]
        assert (costs == pytest.approx(written, rel=1e-9)) is same


def test_guided_picks_ship_and_load_back(sweep_dir, evaluated):
    out, res, rows = evaluated
    assert set(res["picks"]) == {f"ppo_residual_{TASK}", f"ppo_bc_{TASK}"}
    manifest = read_manifest(out)
    for name in res["picks"]:
        assert (out / f"{name}.zip").is_file() and f"{name}.zip" in manifest
        assert f"seeds/{name}_seed0.zip" in manifest
    env = gym.make(ENV, **TASK_KW)
    for path in (out / f"ppo_residual_{TASK}.zip", out / "seeds" / f"ppo_residual_{TASK}_seed0.zip"):
        agent = load_agent(path, env)
        assert isinstance(agent, ResidualPolicy), path
        assert agent.spec.alpha == pytest.approx(TRAINED_ALPHA, rel=1e-12)
        (row,) = [r for r in rows if r["algo"] == "ppo_residual" and r["episode"] == "0"]
        assert rollout(agent, env, int(row["episode_seed"]))["cost"] == pytest.approx(
            float(row["cost"]), rel=1e-9)
    assert not isinstance(load_agent(out / f"ppo_bc_{TASK}.zip", env), ResidualPolicy)


def test_report_orders_the_guided_learners(evaluated):
    out, _, _ = evaluated
    rep = breport.report(out / "benchmark.csv", n_boot=20)
    algos = [r["algo"] for r in rep["per_task"] if r["task"] == TASK]
    # the report's order, not the alphabetical tail of unknown names (ppo_bc < ppo_residual)
    assert algos.index("ppo_residual") < algos.index("ppo_bc")
    assert algos == [a for a in bconfig.REPORT_ORDER if a in algos]
    assert breport.headline(out / "benchmark.csv", n_boot=20)["learned"] == ["ppo_residual",
                                                                              "ppo_bc"]
    # the residual rows' base routes are counted beside SDRE's, at the base's alpha
    (base,) = [r["alpha_per_s"] for r in rep["routes"] if r["policy"] == "ppo_residual"]
    assert base == pytest.approx(TRAINED_ALPHA, rel=1e-12)


def test_unknown_algorithm_raises_and_unfinished_runs_are_counted(sweep_dir, tmp_path):
    sweep = tmp_path / "sweep"
    shutil.copytree(sweep_dir, sweep)
    src = sweep / "runs" / f"ppo_bc_{TASK}_seed0"
    # an unfinished run: counted and named in the output and the result, not evaluated
    part = src.with_name(f"ppo_bc_{TASK}_seed1")
    shutil.copytree(src, part)
    info = json.loads((part / "run.json").read_text())
    (part / "run.json").write_text(json.dumps({**info, "seed": 1,
                                               "timesteps": info["num_timesteps"] + 1}))
    out = tmp_path / "pre"
    lines = []
    res = bevaluate.evaluate(bconfig.BenchmarkConfig(
        sweep, out, n_episodes=1, validation_episodes=2, grid=(0.0,), env_kwargs=TASK_KW,
        optimal_episodes=0, mpc_episodes=0), printer=lines.append)
    assert res["unfinished"] == [part.name]
    assert any("1 unfinished runs not evaluated" in ln and part.name in ln for ln in lines)
    assert {int(r["seed"]) for r in store.read_rows(out / "benchmark.csv")
            if r["algo"] == "ppo_bc"} == {0}
    # an algorithm the benchmark does not know: a clear error naming it, nothing written
    odd = src.with_name(f"dqn_{TASK}_seed0")
    shutil.copytree(src, odd)
    (odd / "run.json").write_text(json.dumps({**info, "algo": "dqn"}))
    with pytest.raises(ValueError, match=r"algo = 'dqn' is not one of"):
        bevaluate.evaluate(bconfig.BenchmarkConfig(
            sweep, tmp_path / "pre2", n_episodes=1, validation_episodes=2, grid=(0.0,),
            env_kwargs=TASK_KW, optimal_episodes=0, mpc_episodes=0), printer=lambda *a: None)
    assert not (tmp_path / "pre2" / "benchmark.csv").exists()
    assert np.isfinite([float(r["cost"]) for r in store.read_rows(out / "benchmark.csv")]).all()


def test_pd_tuned_rows_use_the_gains_chosen_on_validation(sweep_dir, evaluated):
    out, res, rows = evaluated
    pk = json.loads((out / "pd_tuning.json").read_text())[TASK]
    assert pk == res["pd_tuning"][TASK]
    assert len(pk["points"]) == len(PD_GAIN_SCALES) ** 2
    best = min(pk["points"], key=lambda p: p["validation_cost"])
    chosen = (pk["chosen_kp_scale"], pk["chosen_kd_scale"])
    assert chosen == (best["kp_scale"], best["kd_scale"])
    assert pk["env_steps"] > 0 and pk["cpu_s"] > 0
    sk = json.loads((out / "sdre_tuning.json").read_text())[TASK]  # the same record for SDRE
    assert sk["env_steps"] > 0 and sk["cpu_s"] > 0
    tuned = sorted((r for r in rows if r["algo"] == "pd_tuned"), key=lambda r: int(r["episode"]))
    plain = [r for r in rows if r["algo"] == "pd"]
    assert [int(r["episode"]) for r in tuned] == list(range(N_TEST)) and len(plain) == N_TEST
    assert {(float(r["pd_kp_scale"]), float(r["pd_kd_scale"])) for r in tuned} == {chosen}
    assert all(r["pd_kp_scale"] == "" == r["pd_kd_scale"] for r in plain)  # pd: the defaults
    env = gym.make(ENV, **TASK_KW)
    replay = [rollout(PDPolicy.scaled(env, *chosen), env, int(r["episode_seed"]))["cost"]
              for r in tuned]
    assert replay == pytest.approx([float(r["cost"]) for r in tuned], rel=1e-9)
    # another grid whose choice differs from the rows written: refused, not mixed
    other = next(k for k in PD_GAIN_SCALES if k != chosen[0])
    written = (out / "pd_tuning.json").read_text()
    with pytest.raises(ValueError, match="pd_tuned rows"):
        bevaluate.evaluate(bconfig.BenchmarkConfig(
            sweep_dir, out, n_episodes=N_TEST, validation_episodes=2, grid=(0.0,),
            pd_kp_scales=(other,), pd_kd_scales=(chosen[1],), env_kwargs=TASK_KW,
            optimal_episodes=0, mpc_episodes=0), printer=lambda *a: None)
    assert (out / "pd_tuning.json").read_text() == written  # still the choice the rows used
