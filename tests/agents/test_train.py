"""train.py / agents.rl.training: smoke runs of PPO and SAC, checkpoints and --resume."""
from __future__ import annotations

import json
import math
import sys
from pathlib import Path

import numpy as np
import pytest
import torch

torch.set_num_threads(1)
ROOT = Path(__file__).resolve().parents[2]
if str(ROOT) not in sys.path:  # train.py lives at the repository root
    sys.path.insert(0, str(ROOT))

from stable_baselines3 import PPO, SAC  # noqa: E402
from stable_baselines3.common.callbacks import BaseCallback  # noqa: E402
from tests._interrupt import Interrupt, InterruptAt  # noqa: E402

from agents.control.baselines import ZeroPolicy  # noqa: E402
from agents.evaluation import evaluate_policy_on, make_env  # noqa: E402
from agents.rl import training as rl_training  # noqa: E402
from agents.rl.checkpoints import read_checkpoint  # noqa: E402
from agents.rl.config import TrainConfig  # noqa: E402
from agents.rl.hyperparams import get_hyperparams, load_hyperparams_file, parse_kv  # noqa: E402
from agents.rl.vec import make_vec  # noqa: E402
from agents.pretrained.sb3_zip import read_data  # noqa: E402


def train(*args, callbacks=None, printer=print, **kwargs):
    """One run of the :class:`TrainConfig` of these arguments; the last policy is the agent
    unless a test asks for ``keep_best`` (the tests below read what training did)."""
    kwargs.setdefault("keep_best", False)
    return rl_training.train(TrainConfig(*args, **kwargs), callbacks=callbacks, printer=printer)

ENV = "tss_gym/Libration-A-v0"
SHORT = {"episode_steps": 50}  # 50 steps of 240 s: short episodes, so a few thousand steps see many
SMALL = {
    "ppo": {"n_steps": 256, "batch_size": 128, "n_epochs": 2, "n_envs": 2},
    "sac": {"learning_starts": 600, "buffer_size": 5000, "batch_size": 32, "n_envs": 1,
            "policy_kwargs": {"net_arch": [32, 32]}},
}


@pytest.mark.parametrize("algo", ["ppo", "sac"])
def test_smoke_train_save_reload_evaluate(tmp_path, algo):
    hp = {**SMALL[algo], **({"learning_starts": 1500} if algo == "sac" else {})}
    model, info = train(ENV, algo, 2000, seed=3, out_dir=tmp_path, env_kwargs=SHORT,
                        hyperparams=hp, checkpoint_freq=1000)
    assert info["num_timesteps"] >= 2000 and model.num_timesteps == info["num_timesteps"]
    path = tmp_path / info["model"]
    assert path.exists() and path.name == f"{algo}_Libration-A-v0.zip"
    assert read_data(path)["tensorboard_log"] is None  # no folder of this machine in the file
    loaded = (PPO if algo == "ppo" else SAC).load(path, device="cpu")
    env = make_env(ENV, SHORT)
    obs, _ = env.reset(seed=0)
    a_saved, _ = model.predict(obs, deterministic=True)
    a_loaded, _ = loaded.predict(obs, deterministic=True)
    np.testing.assert_array_equal(a_saved, a_loaded)  # the file holds the trained weights
    res = evaluate_policy_on(loaded, ENV, n_episodes=2, env_kwargs=SHORT)
    assert math.isfinite(res["cost"]["mean"]) and res["cost"]["mean"] > 0
    assert res["episodes"][0]["steps"] == 50
    run = json.loads((tmp_path / "run.json").read_text())
    assert run["seed"] == 3 and run["num_timesteps"] == info["num_timesteps"]
    assert run["env_kwargs"] == SHORT




@pytest.mark.parametrize("algo", ["sac", "ppo"])
def test_resume_reaches_same_counter_and_keeps_buffer(tmp_path, algo):
    total = 1536 if algo == "ppo" else 1000
    hp = SMALL[algo]
    with pytest.raises(Interrupt):
        train(ENV, algo, total, seed=1, out_dir=tmp_path, env_kwargs=SHORT, hyperparams=hp,
              checkpoint_freq=500, callbacks=[InterruptAt(total - 100)])
    st = read_checkpoint(tmp_path)
    assert st is not None and 500 <= st["num_timesteps"] < total
    cls = PPO if algo == "ppo" else SAC
    ck_model = cls.load(st["model"], device="cpu")
    assert ck_model.num_timesteps == st["num_timesteps"]
    if algo == "sac":
        ck_model.load_replay_buffer(st["replay_buffer"])
        saved = ck_model.replay_buffer
        assert saved.size() == st["num_timesteps"]
    model, info = train(ENV, algo, total, seed=1, out_dir=tmp_path, env_kwargs=SHORT,
                        hyperparams=hp, checkpoint_freq=500, resume=True)
    assert info["resumed_from"] == st["num_timesteps"]
    # an uninterrupted run of the same length ends at the same counter
    _, ref = train(ENV, algo, total, seed=1, out_dir=tmp_path / "ref", env_kwargs=SHORT,
                   hyperparams=hp, checkpoint_freq=0)
    assert model.num_timesteps == info["num_timesteps"] == ref["num_timesteps"]
    final = read_checkpoint(tmp_path)
    assert final["num_timesteps"] == info["num_timesteps"]
    reloaded = cls.load(final["model"], device="cpu")
    assert reloaded.num_timesteps == info["num_timesteps"]
    if algo == "sac":
        reloaded.load_replay_buffer(final["replay_buffer"])
        buf = reloaded.replay_buffer
        assert buf.size() == info["num_timesteps"]
        n = st["num_timesteps"]  # the checkpointed transitions survived the resume unchanged
        np.testing.assert_array_equal(buf.observations[:n], saved.observations[:n])
        np.testing.assert_array_equal(buf.actions[:n], saved.actions[:n])
        np.testing.assert_array_equal(buf.rewards[:n], saved.rewards[:n])


def test_reward_normalization_stats_checkpointed_and_reloaded(tmp_path):
    hp = {**SMALL["ppo"], "normalize": "reward"}
    with pytest.raises(Interrupt):
        train(ENV, "ppo", 1536, seed=2, out_dir=tmp_path, env_kwargs=SHORT, hyperparams=hp,
              checkpoint_freq=500, callbacks=[InterruptAt(1400)])
    st = read_checkpoint(tmp_path)
    assert st["vecnormalize"] is not None
    model, info = train(ENV, "ppo", 1536, seed=2, out_dir=tmp_path, env_kwargs=SHORT,
                        hyperparams=hp, resume=True)
    vn = model.get_vec_normalize_env()
    assert vn is not None and vn.norm_obs is False and vn.norm_reward is True
    assert vn.ret_rms.count > st["num_timesteps"]  # statistics continued, not restarted
    assert info["num_timesteps"] == 1536


def test_cli_default_style_run_writes_comparison(tmp_path):
    import train as train_cli
    out = tmp_path / "run"
    info = train_cli.main(["--env", ENV, "--algo", "ppo", "--timesteps", "512", "--n-envs", "1",
                           "--out", str(out), "--env-kwargs", "episode_steps=40",
                           "--hyperparams", "n_steps=256", "batch_size=64", "n_epochs=1",
                           "--eval-episodes", "2", "--no-progress"])
    assert info["num_timesteps"] == 512
    for f in ("comparison.md", "comparison.json", "comparison.png", "run.json",
              "ppo_Libration-A-v0.zip"):
        assert (out / f).exists(), f
    comp = json.loads((out / "comparison.json").read_text())
    labels = [r["policy"] for r in comp["results"]]
    assert labels[0] == "PPO" and "zero torque" in labels
    # every policy was scored on the same held-out cases
    seeds = {tuple(e["seed"] for e in r["episodes"]) for r in comp["results"]}
    from agents.evaluation import EVAL_SEED
    assert seeds == {(EVAL_SEED, EVAL_SEED + 1)}  # the test range's first states
    assert (out / "tb").is_dir() and any((out / "tb").rglob("events.out.tfevents*"))


def test_hyperparams_cover_every_registered_task():
    import tss_gym
    table = load_hyperparams_file()
    for env_id in tss_gym.ENV_IDS:
        for algo in ("ppo", "sac"):
            hp = get_hyperparams(env_id, algo, table=table)
            assert 0.9 < hp["gamma"] < 1.0
            assert hp.get("normalize") in (None, "none", "reward")  # shipped agents: raw obs


def test_overrides_and_parsing():
    assert parse_kv(["a=1", "b=1e-3", "c.d=[64, 64]", "e=true", "f=x"]) == {
        "a": 1, "b": 1e-3, "c": {"d": [64, 64]}, "e": True, "f": "x"}
    hp = get_hyperparams(ENV, "ppo", {"learning_rate": 1e-4, "policy_kwargs": {"net_arch": [8]}})
    assert hp["learning_rate"] == 1e-4 and hp["policy_kwargs"]["net_arch"] == [8]
    assert "activation_fn" in hp["policy_kwargs"]  # nested defaults kept
    with pytest.raises(ValueError, match="algo"):
        get_hyperparams(ENV, "dqn")
    with pytest.raises(ValueError, match="KEY=VALUE"):
        parse_kv(["novalue"])


def test_vec_kinds():
    v = make_vec(ENV, 2, 0, SHORT, "dummy")
    assert v.num_envs == 2
    v.close()
    with pytest.raises(ValueError, match="vec"):
        make_vec(ENV, 2, 0, SHORT, "threads")
    v = make_vec(ENV, 2, 0, SHORT, "native")
    assert v.num_envs == 2
    v.close()

class SignalAt(BaseCallback):
    """Send this process SIGINT (Ctrl-C) once the run has passed ``n`` steps."""

    def __init__(self, n):
        super().__init__()
        self.n, self.sent = n, False

    def _on_step(self):
        if self.num_timesteps >= self.n and not self.sent:
            import os
            import signal
            self.sent = True
            os.kill(os.getpid(), signal.SIGINT)
        return True


def test_ctrl_c_checkpoints_then_resume_finishes(tmp_path):
    from agents.rl.training import Interrupted
    hp = SMALL["ppo"]  # 2 envs x 256 steps = 512 per rollout
    with pytest.raises(Interrupted) as exc:
        train(ENV, "ppo", 2048, seed=4, out_dir=tmp_path, env_kwargs=SHORT, hyperparams=hp,
              checkpoint_freq=0, callbacks=[SignalAt(600)])
    st = read_checkpoint(tmp_path)
    assert st["num_timesteps"] == exc.value.num_timesteps == 1024  # the next rollout boundary
    assert not (tmp_path / "run.json").exists()  # not reported as finished
    model, info = train(ENV, "ppo", 2048, seed=4, out_dir=tmp_path, env_kwargs=SHORT,
                        hyperparams=hp, resume=True)
    assert info["resumed_from"] == 1024 and info["num_timesteps"] == 2048


# ----------------------------------------------------------------------------- held-out curve
def test_batched_heldout_costs_equal_the_evaluation_episodes():
    """The periodic evaluation (one batched vector env) scores the same episodes as
    agents.evaluation (one single env per episode): same seeds, same costs to rounding."""
    from agents.evaluation.heldout import heldout_costs
    model = PPO("MlpPolicy", make_env(ENV, SHORT), seed=5, device="cpu",
                policy_kwargs={"log_std_init": 0.0})  # untrained: some nonzero torque
    costs = heldout_costs(model, ENV, 3, seed=10_000, env_kwargs=SHORT)
    ref = evaluate_policy_on(model, ENV, n_episodes=3, seed=10_000, env_kwargs=SHORT)
    np.testing.assert_allclose(costs, [e["cost"] for e in ref["episodes"]], rtol=1e-6)
    zero = evaluate_policy_on(ZeroPolicy(make_env(ENV, SHORT)), ENV, 3, 10_000, SHORT)
    assert not np.allclose(costs, [e["cost"] for e in zero["episodes"]])  # not a trivial match
    with pytest.raises(ValueError, match="n_episodes"):
        heldout_costs(model, ENV, 0)


def test_heldout_success_is_each_episodes_own_criterion():
    """The batched held-out scoring reports each episode's success as the single env's last
    info["success"]: a policy that plays SDRE-alpha on even copies and zero torque on odd ones
    succeeds on the even ones only (Suppression-C-v1, full episodes); no criterion: None."""
    import gymnasium as gym
    from agents import SDREPolicy
    from agents.evaluation.heldout import heldout_episodes
    env_id, alpha = "tss_gym/Suppression-C-v1", 3.64605e-6  # the alpha tuned on validation

    class EvenSDRE:
        def __init__(self, env):
            self.sdre = SDREPolicy(env, alpha=alpha)

        def predict(self, obs, deterministic=True):
            a = np.stack([self.sdre.predict(o)[0] for o in np.atleast_2d(obs)])
            a[1::2] = 0.0
            return a, None

    env = gym.make(env_id)
    policy = EvenSDRE(env)
    got = heldout_episodes(policy, env_id, 4, seed=10_000)
    single = []
    for i in range(4):
        obs, _ = env.reset(seed=10_000 + i)
        done = False
        while not done:
            a = policy.predict(obs)[0][0] if i % 2 == 0 else np.zeros(env.action_space.shape,
                                                                       np.float32)
            obs, _, terminated, truncated, info = env.step(a)
            done = terminated or truncated
        single.append(bool(info["success"]))
    assert got["success"].tolist() == single
    assert any(single) and not all(single)  # both outcomes occur: not a constant
    lib = SDREPolicy(make_env(ENV, SHORT))
    assert heldout_episodes(lib, ENV, 2, seed=10_000, env_kwargs=SHORT)["success"] is None


def test_periodic_evaluation_curve_in_run_json(tmp_path):
    lines = []
    model, info = train(ENV, "ppo", 2048, seed=6, out_dir=tmp_path, env_kwargs=SHORT,
                        hyperparams={**SMALL["ppo"], "vec": "native"}, checkpoint_freq=0,
                        eval_freq=1024, eval_episodes=2,
                        reference=("SDRE", 100.0), printer=lambda m, **k: lines.append(m))
    curve = info["curve"]
    assert [p["steps"] for p in curve] == [0, 1024, 2048]  # start, every 1024 steps, the end
    assert all(a["learn_s"] <= b["learn_s"] for a, b in zip(curve, curve[1:]))
    from agents.evaluation.heldout import heldout_costs
    final = heldout_costs(model, ENV, 2, env_kwargs=SHORT).mean()
    assert curve[-1]["cost"] == pytest.approx(final, rel=1e-9)  # the end point is the saved policy
    assert info["eval_wall_s"] > 0 and info["vec"] == "native"
    run = json.loads((tmp_path / "run.json").read_text())
    assert run["curve"] == curve and run["wall_s"] == info["wall_s"]
    assert len(lines) == 3 and "held-out cost" in lines[-1] and "steps/s" in lines[-1]
    assert "ETA" in lines[1] and "(SDRE 100: x" in lines[-1]


def test_resume_continues_the_curve(tmp_path):
    hp = {**SMALL["ppo"], "vec": "native"}
    with pytest.raises(Interrupt):
        train(ENV, "ppo", 2048, seed=7, out_dir=tmp_path, env_kwargs=SHORT, hyperparams=hp,
              checkpoint_freq=512, eval_freq=512, eval_episodes=1, printer=lambda *a, **k: None,
              callbacks=[InterruptAt(1500)])
    st = read_checkpoint(tmp_path)
    assert [p["steps"] for p in st["curve"]][-1] == st["num_timesteps"]
    _, info = train(ENV, "ppo", 2048, seed=7, out_dir=tmp_path, env_kwargs=SHORT,
                    hyperparams=hp, resume=True, eval_freq=512, eval_episodes=1,
                    printer=lambda *a, **k: None)
    steps = [p["steps"] for p in info["curve"]]
    assert steps[0] == 0 and steps[-1] == 2048 and steps == sorted(set(steps))
    assert info["wall_s"] >= st["wall_s"] and info["cpu_s"] >= st["cpu_s"]


def test_keep_best_ships_the_lowest_point_of_the_curve(tmp_path):
    """keep_best: the saved and returned agent is the policy of the curve's lowest held-out
    cost (scored again on the same episodes it gives that cost), its own step count in the
    file; the record keeps the steps trained, and best/ holds only the selected policy."""
    from agents.evaluation.heldout import heldout_costs
    hp = {**SMALL["ppo"], "vec": "native", "learning_rate": 3e-3}
    model, info = train(ENV, "ppo", 3072, seed=8, out_dir=tmp_path, env_kwargs=SHORT,
                        hyperparams=hp, checkpoint_freq=0, eval_freq=512, eval_episodes=2,
                        keep_best=True, printer=lambda *a, **k: None)
    curve = info["curve"]
    low = min(curve, key=lambda p: p["cost"])
    assert low["steps"] != curve[-1]["steps"]  # the run exercises a selection before its end
    assert info["keep_best"] is True and info["num_timesteps"] == 3072
    assert info["selected"] == {"rule": "lowest held-out cost", "steps": low["steps"],
                                "cost": low["cost"]}
    saved = PPO.load(tmp_path / info["model"], device="cpu")
    assert saved.num_timesteps == low["steps"] == model.num_timesteps
    assert read_data(tmp_path / info["model"])["tensorboard_log"] is None
    again = heldout_costs(saved, ENV, 2, env_kwargs=SHORT).mean()
    assert again == pytest.approx(low["cost"], rel=1e-9)
    assert [f.name for f in (tmp_path / "best").iterdir()] == [f"model_{low['steps']}.zip"]
    # the checkpoint keeps the last policy, which a longer run resumes from
    assert read_checkpoint(tmp_path)["num_timesteps"] == 3072
    assert json.loads((tmp_path / "run.json").read_text())["selected"] == info["selected"]


@pytest.mark.parametrize("rule", ["cost", "success"])
def test_keep_best_rule_success_ranks_by_success_then_cost(tmp_path, monkeypatch, rule):
    """keep_best_rule: with 'success' the agent is the evaluation of the highest success rate,
    ties by the lower cost; with 'cost' the lowest cost whatever its success. The held-out
    scores are scripted (a task with a success criterion trains too slowly for a test) so that
    the two rules pick different evaluations; the shipped model is that evaluation's policy."""
    import agents.rl.monitor as monitor
    script = iter([(5.0, 0.5), (3.0, 0.25), (4.0, 0.75), (2.0, 0.75), (1.0, 0.5), (6.0, 0.75),
                   (7.0, 0.0)])

    def scripted(model, env_id, n_episodes, seed=None, env_kwargs=None, residual=None):
        cost, success = next(script)
        return {"costs": np.full(n_episodes, cost), "success": np.arange(4) < 4 * success}

    monkeypatch.setattr(monitor, "heldout_episodes", scripted)
    hp = {**SMALL["ppo"], "vec": "native", "keep_best_rule": rule}
    model, info = train(ENV, "ppo", 3072, seed=8, out_dir=tmp_path, env_kwargs=SHORT,
                        hyperparams=hp, checkpoint_freq=0, eval_freq=512, eval_episodes=4,
                        keep_best=True, printer=lambda *a, **k: None)
    curve = info["curve"]
    assert [(p["cost"], p["success"]) for p in curve] == [
        (5.0, 0.5), (3.0, 0.25), (4.0, 0.75), (2.0, 0.75), (1.0, 0.5), (6.0, 0.75), (7.0, 0.0)]
    want = curve[3] if rule == "success" else curve[4]
    assert info["selected"] == {"rule": rl_training.KEEP_BEST_RULES[rule], "steps": want["steps"],
                                "cost": want["cost"], "success": want["success"]}
    assert PPO.load(tmp_path / info["model"], device="cpu").num_timesteps == want["steps"]


def test_keep_best_rule_is_checked(tmp_path):
    """An unknown rule, and the success rule on a task without a success criterion, stop the
    run with the parameter's name."""
    hp = {**SMALL["ppo"], "vec": "native"}
    kw = dict(env_kwargs=SHORT, checkpoint_freq=0, eval_freq=512, eval_episodes=1,
              keep_best=True, printer=lambda *a, **k: None)
    with pytest.raises(ValueError, match="keep_best_rule = 'lowest'"):
        train(ENV, "ppo", 1024, seed=8, out_dir=tmp_path / "a",
              hyperparams={**hp, "keep_best_rule": "lowest"}, **kw)
    with pytest.raises(ValueError, match="keep_best_rule = 'success'.*no success criterion"):
        train(ENV, "ppo", 1024, seed=8, out_dir=tmp_path / "b",
              hyperparams={**hp, "keep_best_rule": "success"}, **kw)


def test_keep_best_resumes_with_the_best_so_far(tmp_path):
    """An interrupted keep_best run resumes with the best policy its checkpoint names: the
    selected point is the lowest of the whole curve, before and after the interruption."""
    hp = {**SMALL["ppo"], "vec": "native", "learning_rate": 3e-3}
    kw = dict(env_kwargs=SHORT, hyperparams=hp, eval_freq=512, eval_episodes=1,
              keep_best=True, printer=lambda *a, **k: None)
    with pytest.raises(Interrupt):
        train(ENV, "ppo", 2048, seed=9, out_dir=tmp_path, checkpoint_freq=512,
              callbacks=[InterruptAt(1500)], **kw)
    st = read_checkpoint(tmp_path)
    assert st["best"]["cost"] == min(p["cost"] for p in st["curve"])
    assert (tmp_path / "best" / st["best"]["model"]).exists()
    _, info = train(ENV, "ppo", 2048, seed=9, out_dir=tmp_path, resume=True, **kw)
    assert info["selected"]["cost"] == min(p["cost"] for p in info["curve"])
    assert info["curve"][0]["steps"] == 0 and info["curve"][-1]["steps"] == 2048


def test_keep_best_milestones_see_the_policy_the_run_would_ship(tmp_path):
    """A keep_best run's milestone reports carry ``keep_best_cost``: the lowest curve point up to
    and including that instant (what the run ships if it stops there, e.g. a pruned trial)."""
    from agents.rl.monitor import Milestones
    seen = []
    hp = {**SMALL["ppo"], "vec": "native", "learning_rate": 3e-3}
    _, info = rl_training.train(
        TrainConfig(ENV, "ppo", 2048, 10, tmp_path, env_kwargs=SHORT, hyperparams=hp,
                    checkpoint_freq=0, eval_freq=512, eval_episodes=1, keep_best=True),
        printer=lambda *a, **k: None,
        milestones=Milestones((1024, 1536), lambda model: 0.0,
                              lambda n, v, st: seen.append((n, st["keep_best_cost"]))))
    assert [n for n, _ in seen] == [1024, 1536]
    for n, shipped in seen:
        assert shipped == min(p["cost"] for p in info["curve"] if p["steps"] <= n)


def test_keep_best_needs_the_held_out_evaluations(tmp_path):
    with pytest.raises(ValueError, match="eval_freq > 0"):
        train(ENV, "ppo", 512, seed=1, out_dir=tmp_path, env_kwargs=SHORT,
              hyperparams=SMALL["ppo"], eval_freq=0, keep_best=True)
    with pytest.raises(ValueError, match="keep_best = 'yes'"):
        train(ENV, "ppo", 512, seed=1, out_dir=tmp_path, env_kwargs=SHORT,
              hyperparams={**SMALL["ppo"], "keep_best": "yes"}, eval_freq=256, keep_best=None)


def test_algo_class_choices():
    from agents.evaluation.loading import algo_class
    assert algo_class("sac").__name__ == "SAC" and algo_class("ppo", "PPO").__name__ == "PPO"
    with pytest.raises(ValueError, match="algo_class"):
        algo_class("ppo", "SAC")
    with pytest.raises(ValueError, match="algo_class"):
        algo_class("sac", "DQN")
