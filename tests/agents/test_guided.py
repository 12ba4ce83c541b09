"""The guided learners through train.py / train(TrainConfig): a residual run's step 0 is SDRE
exactly, its record and shipped JSON carry the spec and load back into the acting policy, resume
continues (the critic warm-up knows the steps done), warm starts record their teacher; the block
reset seeds of two runs are disjoint; SAC's 3-step returns are in effect."""
from __future__ import annotations

import json
import sys
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

pytest.importorskip("stable_baselines3")
import torch  # noqa: E402
from stable_baselines3.common.callbacks import BaseCallback  # noqa: E402
from tests._interrupt import Interrupt, InterruptAt  # noqa: E402

import tss_gym  # noqa: F401,E402
from agents import SDREPolicy  # noqa: E402
from agents.control.residual import ResidualPolicy, combine  # noqa: E402
from agents.evaluation import seeds  # noqa: E402
from agents.evaluation.heldout import heldout_costs  # noqa: E402
from agents.evaluation.loading import load_agent  # noqa: E402
from agents.rl import training as rl_training  # noqa: E402
from agents.rl.checkpoints import read_checkpoint  # noqa: E402
from agents.rl.config import TrainConfig  # noqa: E402
from agents.rl.hyperparams import (ALGOS, GUIDED_KEYS, base_algo, get_hyperparams,  # noqa: E402
                                   guidance_of, load_hyperparams_file)
from agents.rl.residual import actor_head  # noqa: E402
from agents.rl.ship import ship  # noqa: E402

torch.set_num_threads(1)
ROOT = Path(__file__).resolve().parents[2]
if str(ROOT) not in sys.path:  # train.py lives at the repository root
    sys.path.insert(0, str(ROOT))

ENV = "tss_gym/Libration-A-v0"
SHORT = {"episode_steps": 50}
SMALL = {
    "ppo": {"n_steps": 128, "batch_size": 128, "n_epochs": 1, "n_envs": 2},
    "sac": {"learning_starts": 100, "buffer_size": 3000, "batch_size": 32, "n_envs": 2,
            "policy_kwargs": {"net_arch": [32, 32]}},
}


def train(*args, callbacks=None, **kwargs):
    kwargs.setdefault("keep_best", False)  # the agent is the last policy: what training did
    return rl_training.train(TrainConfig(*args, **kwargs), callbacks=callbacks,
                             printer=lambda *a, **k: None)




class FirstObservations(BaseCallback):
    """The observations learn() starts from (after its reset)."""

    def __init__(self):
        super().__init__()
        self.obs = None

    def _on_training_start(self):
        self.obs = np.array(self.model._last_obs, copy=True)

    def _on_step(self):
        return True


def _sdre_cost(n):
    return heldout_costs(SDREPolicy(gym.make(ENV, **SHORT)), ENV, n, env_kwargs=SHORT)


# --------------------------------------------------------------------------- the algorithms
def test_guided_names_resolve_to_their_base_and_its_task_settings():
    assert [base_algo(a) for a in ALGOS] == ["ppo", "sac"] * 4 + ["ppo"]
    assert [guidance_of(a) for a in ALGOS] == [None, None, "residual", "residual", "bc", "bc",
                                               "shaped", "shaped", "imitation"]
    table = load_hyperparams_file()
    for algo in ALGOS[2:]:
        assert algo in table["defaults"], algo  # each has its documented defaults block
        hp = get_hyperparams(ENV, algo, table=table)
        plain = get_hyperparams(ENV, base_algo(algo), table=table)
        assert hp["learning_rate"] == plain["learning_rate"]  # the base's settings underneath
        assert set(GUIDED_KEYS) & set(hp), algo
    # a task's setting of the base applies to its guided learners (TQC on Libration-C, single
    # envs on the robust variants)
    assert get_hyperparams("tss_gym/Libration-C-v0", "sac_residual")["algo_class"] == "TQC"
    assert get_hyperparams("tss_gym/RobustLibration-A-v0", "ppo_bc")["vec"] == "dummy"
    assert get_hyperparams(ENV, "ppo_residual")["policy_kwargs"]["net_arch"] == [64, 64]
    with pytest.raises(ValueError, match="algo"):
        TrainConfig(ENV, "ppo_mpc", 10, 0, "x")


def test_zoo_files_hold_no_guided_learner():
    """rl-zoo3 cannot express a base controller: no zoo algorithm maps to a guided learner."""
    from agents.rl.zoo import ZOO_ALGOS, ZOO_DROP, zoo_entry
    assert {a for a, _ in ZOO_ALGOS.values()} == {"ppo", "sac"}
    for algo in ("ppo", "sac"):
        entry = zoo_entry(get_hyperparams(ENV, algo))
        assert not set(GUIDED_KEYS) & set(entry)
    assert "sdre_alpha" in ZOO_DROP


@pytest.mark.parametrize("algo", ["ppo_residual", "sac_residual"])
def test_residual_run_starts_at_sdre_ships_and_loads_as_its_policy(tmp_path, algo):
    hp = {**SMALL[base_algo(algo)], "warmup_steps": 128}
    model, info = train(ENV, algo, 512, seed=2, out_dir=tmp_path / "run", env_kwargs=SHORT,
                        hyperparams=hp, checkpoint_freq=0, eval_freq=256, eval_episodes=3)
    curve = info["curve"]
    assert curve[0]["steps"] == 0
    # the untrained residual agent is SDRE exactly, on the same held-out starts
    assert curve[0]["cost"] == _sdre_cost(3).mean()
    assert info["residual"] == {"base": "sdre", "alpha": 0.0, "scale": 0.3}
    run = json.loads((tmp_path / "run" / "run.json").read_text())
    assert run["residual"] == info["residual"] and run["warmup_steps"] == 128
    # the run folder's own zip (train.py's output) loads as the combined policy through run.json
    in_run = load_agent(tmp_path / "run" / run["model"], gym.make(ENV, **SHORT))
    assert isinstance(in_run, ResidualPolicy)
    assert heldout_costs(in_run, ENV, 3, env_kwargs=SHORT).mean() == pytest.approx(
        curve[-1]["cost"], rel=1e-9)
    shipped = ship(tmp_path / "run", dest_dir=tmp_path / "shipped")
    assert shipped.name == f"{algo}_Libration-A-v0.zip"
    assert json.loads(shipped.with_suffix(".json").read_text())["residual"] == info["residual"]
    policy = load_agent(shipped, gym.make(ENV, **SHORT))
    assert isinstance(policy, ResidualPolicy)
    # the shipped agent replays the run's last held-out cost: the combined policy was scored
    assert heldout_costs(policy, ENV, 3, env_kwargs=SHORT).mean() == pytest.approx(
        curve[-1]["cost"], rel=1e-9)
    bare = heldout_costs(model, ENV, 3, env_kwargs=SHORT).mean()
    assert bare != pytest.approx(curve[-1]["cost"], rel=1e-3)  # not the bare residual's


def test_residual_resume_continues_and_the_warmup_knows_the_steps_done(tmp_path):
    hp = {**SMALL["ppo"], "warmup_steps": 768}  # 2 copies x 128 = 256 steps per update
    with pytest.raises(Interrupt):
        train(ENV, "ppo_residual", 1280, seed=5, out_dir=tmp_path, env_kwargs=SHORT,
              hyperparams=hp, checkpoint_freq=256, callbacks=[InterruptAt(600)])
    st = read_checkpoint(tmp_path)
    assert st["num_timesteps"] == 512 and st["residual"]["base"] == "sdre"
    from stable_baselines3 import PPO
    frozen = PPO.load(st["model"], device="cpu")
    head = actor_head(frozen)
    assert not head.weight.detach().any() and not head.bias.detach().any()  # still frozen
    critic_at_checkpoint = frozen.policy.value_net.weight.detach().clone()
    # an unfinished residual run ships from its checkpoint as its acting policy too
    partial = ship(tmp_path, dest_dir=tmp_path / "partial", from_checkpoint=True)
    record = json.loads(partial.with_suffix(".json").read_text())
    assert record["residual"] == st["residual"] and record["complete"] is False
    assert isinstance(load_agent(partial, gym.make(ENV, **SHORT)), ResidualPolicy)
    # and so does the checkpoint's own zip, through the checkpoint's state.json
    assert isinstance(load_agent(tmp_path / "checkpoints" / Path(st["model"]).name,
                                 gym.make(ENV, **SHORT)), ResidualPolicy)
    starts = FirstObservations()
    model, info = train(ENV, "ppo_residual", 1280, seed=5, out_dir=tmp_path, env_kwargs=SHORT,
                        hyperparams=hp, checkpoint_freq=256, resume=True, callbacks=[starts])
    assert info["resumed_from"] == 512 and info["num_timesteps"] == 1280
    assert actor_head(model).weight.detach().any()  # unfrozen at 768 steps, then moved
    assert not torch.equal(model.policy.value_net.weight.detach(), critic_at_checkpoint)
    assert info["residual"] == st["residual"]
    # the resume resets from the run's own block, after the first invocation's seeds
    block = 5 * seeds.RUN_BLOCK
    assert info["reset_seeds"] == [[block, block + 1], [block + 2, block + 3]]
    env = gym.make(ENV, **SHORT)
    expected = np.stack([env.reset(seed=block + 2 + i)[0] for i in range(2)])
    np.testing.assert_array_equal(starts.obs, expected)


@pytest.mark.parametrize("algo", ["ppo_bc", "sac_bc"])
def test_warm_started_runs_record_their_teacher(tmp_path, algo):
    import train as train_cli
    base = base_algo(algo)
    hp = [f"{k}={v}" for k, v in SMALL[base].items() if k != "policy_kwargs"]
    out = tmp_path / "run"
    info = train_cli.main(["--env", ENV, "--algo", algo, "--timesteps", "256", "--seed", "4",
                           "--out", str(out), "--env-kwargs", "episode_steps=50",
                           "--hyperparams", *hp, "bc_steps=60", "bc_epochs=3",
                           "--eval-episodes", "2", "--no-progress", "--eval-freq", "0"])
    ws = info["warm_start"]
    assert ws["teacher"] == {"base": "sdre", "alpha": 0.0}
    assert ws["env_steps"] == 60 * 2 and ws["steps_per_copy"] == 60
    assert ws["masked_steps"] == 2 * 10  # 60 steps = one 50-step episode and a cut tail of 10
    assert len(ws["actor_loss_first_last"]) == 2 and ws["epochs"] == 3
    run = json.loads((out / "run.json").read_text())
    assert run["warm_start"] == ws and "residual" not in run
    assert (out / "comparison.json").exists()
    if algo == "sac_bc":
        from stable_baselines3 import SAC
        model = SAC.load(out / info["model"], device="cpu")
        model.load_replay_buffer(read_checkpoint(out)["replay_buffer"])
        # the teacher's transitions, then the run's own (vector steps of 2 copies)
        assert model.replay_buffer.size() == 60 + 256 // 2


def test_an_imitation_run_starts_from_the_optimum_s_clone(tmp_path):
    """ppo_imitation: the trajectory optimum on the run's own first training starts, its
    corrections to SDRE-alpha cloned into the residual's actor: the shipped policy (frozen by the
    warm-up) is closer to the optimum's actions than SDRE on those starts, and it is not SDRE."""
    pytest.importorskip("casadi")
    from agents.rl.imitation import demonstration
    # a bound of 1 reaches the optimum's actions (SDRE's differ from them by up to 1 here)
    hp = {**SMALL["ppo"], "warmup_steps": 512, "bc_episodes": 2, "bc_epochs": 1000,
          "bc_batch_size": 50, "residual_scale": 1.0}
    model, info = train(ENV, "ppo_imitation", 256, seed=3, out_dir=tmp_path / "run",
                        env_kwargs=SHORT, hyperparams=hp, checkpoint_freq=0, eval_freq=256,
                        eval_episodes=3)
    ws = info["warm_start"]
    block = 3 * seeds.RUN_BLOCK
    assert ws["teacher"] == {"base": "optimal", "success_fraction": None, "episodes": 2,
                             "reset_seeds": [block, block + 1]}
    assert ws["env_steps"] == 2 * 50 and ws["teacher_fallbacks"] == 0
    for ep in ws["episodes"]:  # the optimum is never worse than the residual's base
        assert ep["cost"] < ep["sdre_alpha_cost"]
    assert info["residual"] == {"base": "sdre", "alpha": 0.0, "scale": 1.0}
    assert info["curve"][0]["cost"] != pytest.approx(_sdre_cost(3).mean(), rel=1e-6)
    assert info["curve"][-1]["cost"] == info["curve"][0]["cost"]  # the actor stayed frozen
    policy = load_agent(tmp_path / "run" / info["model"], gym.make(ENV, **SHORT))
    assert isinstance(policy, ResidualPolicy)
    env = gym.make(ENV, **SHORT)
    for key, value, message in (("bc_episodes", 0, r"bc_episodes = 0 must be an integer in \[1, inf\)"),
                                ("bc_success_fraction", 0.5, "bc_success_fraction: success_fraction "
                                 "= 0.5: tss_gym/Libration-A-v0 has no success criterion")):
        with pytest.raises(ValueError, match=message):
            train(ENV, "ppo_imitation", 256, seed=3, out_dir=tmp_path / key, env_kwargs=SHORT,
                  hyperparams={**hp, key: value}, checkpoint_freq=0, eval_freq=0)
    for s in (block, block + 1):
        obs, optimum, base, _, _ = demonstration(env, s, None, 0.0)
        clone = policy.predict(obs)[0]
        # the closest a bounded residual gets: its target clipped to [-1, 1]
        floor = np.abs(combine(base, optimum - base, 1.0) - optimum).mean()
        gap = np.abs(clone - optimum).mean() - floor
        assert gap < 0.25 * (np.abs(base - optimum).mean() - floor), (s, gap, floor)


def test_a_warm_start_that_ends_no_episode_is_an_error(tmp_path):
    """Teacher steps shorter than an episode leave every return unknown: named, not fitted."""
    import train as train_cli
    hp = [f"{k}={v}" for k, v in SMALL["ppo"].items() if k != "policy_kwargs"]
    with pytest.raises(ValueError, match=r"bc_steps = 40: 2 of 2 env copies ended no episode"):
        train_cli.main(["--env", ENV, "--algo", "ppo_bc", "--timesteps", "256", "--seed", "4",
                        "--out", str(tmp_path / "run"), "--env-kwargs", "episode_steps=50",
                        "--hyperparams", *hp, "bc_steps=40", "bc_epochs=1",
                        "--eval-episodes", "2", "--no-progress", "--eval-freq", "0"])


@pytest.mark.parametrize("algo", ["ppo_bc", "sac_bc"])
def test_every_task_s_warm_start_covers_a_whole_training_episode(algo):
    """The yaml's bc_steps per copy reach the end of the training env's episode on every
    benchmark task (a shorter warm start is the ValueError above)."""
    from agents.evaluation.envs import BENCHMARK_IDS, make_env
    for env_id in BENCHMARK_IDS:
        hp = get_hyperparams(env_id, algo)
        env = make_env(env_id, hp.get("env_kwargs"))
        assert hp["bc_steps"] >= env.unwrapped.episode_steps, (env_id, algo)


def test_residual_from_train_py_compares_the_combined_policy(tmp_path):
    import train as train_cli
    out = tmp_path / "run"
    train_cli.main(["--env", ENV, "--algo", "ppo_residual", "--timesteps", "256", "--out", str(out),
                    "--n-envs", "2", "--env-kwargs", "episode_steps=50", "--hyperparams",
                    "n_steps=128", "batch_size=128", "n_epochs=1", "--eval-episodes", "2",
                    "--no-progress", "--eval-freq", "0"])
    comp = json.loads((out / "comparison.json").read_text())
    by = {r["policy"]: r for r in comp["results"]}
    # the warm-up (65,536 steps by default) kept the actor frozen: the agent is its base
    sdre = [k for k in by if k.startswith("SDRE")][0]
    assert [e["cost"] for e in by["PPO_RESIDUAL"]["episodes"]] == [
        e["cost"] for e in by[sdre]["episodes"]]


# --------------------------------------------------------------------------- seeds
def test_runs_reset_from_disjoint_blocks():
    five = [set(seeds.training_reset_seeds(s, 128, k)) for s in range(5) for k in range(10)]
    assert sum(map(len, five)) == len(set().union(*five)) == 5 * 10 * 128
    assert seeds.training_reset_seeds(3, 4) == [3_000_000, 3_000_001, 3_000_002, 3_000_003]
    assert seeds.training_reset_seeds(seeds.MAX_RUN_SEED, 1)[0] in seeds.TRAINING
    with pytest.raises(seeds.SeedRangeError, match="seed"):
        seeds.check_training_block(seeds.MAX_RUN_SEED + 1, 1)
    with pytest.raises(seeds.SeedRangeError, match="block"):  # would reach the next run's block
        seeds.check_training_block(0, 256, seeds.RUN_BLOCK // 256)


def test_two_training_runs_start_from_their_own_blocks(tmp_path):
    env = gym.make(ENV, **SHORT)
    got = {}
    for s in (0, 1):
        starts = FirstObservations()
        _, info = train(ENV, "ppo", 256, seed=s, out_dir=tmp_path / str(s), env_kwargs=SHORT,
                        hyperparams=SMALL["ppo"], checkpoint_freq=0, callbacks=[starts])
        assert info["seed_scheme"] == "block"
        first = s * seeds.RUN_BLOCK
        assert info["reset_seeds"] == [[first, first + 1]]
        expected = np.stack([env.reset(seed=first + i)[0] for i in range(2)])
        np.testing.assert_array_equal(starts.obs, expected)  # what the envs really reset from
        got[s] = starts.obs
    assert not np.array_equal(got[0][1], got[1][0])  # run 1 copy 0 is no longer run 0 copy 1


# --------------------------------------------------------------------------- SAC's n-step returns
def test_training_sac_uses_three_step_returns(tmp_path):
    """The SAC that training builds from the yaml holds SB3's NStepReplayBuffer with n_steps 3 and
    the run's gamma; its samples are 3-step discounted sums bootstrapped with gamma^3, cut at an
    episode's end. (SB3's warning "n_steps=3 is ignored" comes from loading a saved model, whose
    replay_buffer_class is NStepReplayBuffer already; its saved buffer kwargs keep the 3 steps.)"""
    from stable_baselines3.common.buffers import NStepReplayBuffer
    hp = {"learning_starts": 100, "buffer_size": 2000, "batch_size": 32, "n_envs": 1}
    yaml_hp = get_hyperparams(ENV, "sac", hp)
    assert yaml_hp["n_steps"] == 3
    model, _ = train(ENV, "sac", 200, seed=0, out_dir=tmp_path, env_kwargs=SHORT,
                     hyperparams=hp, checkpoint_freq=0)
    rb = model.replay_buffer
    assert type(rb) is NStepReplayBuffer and rb.n_steps == 3 and rb.gamma == yaml_hp["gamma"]
    g = rb.gamma
    # a hand-built sequence: rewards 1, 10, 100, 1000, 10000; the episode ends after step 3
    buf = NStepReplayBuffer(16, model.observation_space, model.action_space, device="cpu",
                            n_envs=1, **model.replay_buffer_kwargs)
    obs_dim, act_dim = model.observation_space.shape[0], model.action_space.shape[0]
    rewards, dones = [1.0, 10.0, 100.0, 1000.0, 10000.0], [False, False, False, True, False]
    for t, (r, d) in enumerate(zip(rewards, dones)):
        buf.add(np.full((1, obs_dim), t, dtype=np.float32),
                np.full((1, obs_dim), t + 1, dtype=np.float32), np.zeros((1, act_dim)),
                np.array([r]), np.array([d]), [{}])
    s = buf._get_samples(np.array([0, 1, 2]))
    np.testing.assert_allclose(s.rewards.numpy()[:, 0],
                               [1 + g * 10 + g**2 * 100, 10 + g * 100 + g**2 * 1000,
                                100 + g * 1000], rtol=1e-6)
    np.testing.assert_allclose(s.discounts.numpy()[:, 0], [g**3, g**3, g**2], rtol=1e-6)
    np.testing.assert_array_equal(s.dones.numpy()[:, 0], [0, 1, 1])  # the window meets the end
    np.testing.assert_array_equal(s.next_observations.numpy()[:, 0], [3, 4, 4])
    # and the run's own buffer: a sampled reward is the 3-step sum of the stored ones
    n = rb.pos - 3
    s = rb._get_samples(np.arange(n))
    stored = rb.rewards[:, 0]
    ends = np.logical_or(rb.dones[:, 0], rb.timeouts[:, 0])
    assert ends[:n].any()  # the 50-step episodes end inside the sampled stretch
    ref = []
    for t in range(n):
        acc, k = 0.0, 0
        while k < 3:
            acc += g**k * stored[t + k]
            if ends[t + k]:
                break
            k += 1
        ref.append(acc)
    np.testing.assert_allclose(s.rewards.numpy()[:, 0], ref, rtol=1e-5)


def test_a_checkpoint_of_the_old_scheme_resumes_with_it(tmp_path):
    """A checkpoint without ``seed_scheme`` (made before the block scheme) resumes as it was made:
    the range check of ``seed + steps done``, and the record says ``offset``."""
    with pytest.raises(Interrupt):
        train(ENV, "ppo", 1024, seed=6, out_dir=tmp_path, env_kwargs=SHORT,
              hyperparams=SMALL["ppo"], checkpoint_freq=256, callbacks=[InterruptAt(600)])
    state_file = tmp_path / "checkpoints" / "state.json"
    state = json.loads(state_file.read_text())
    for key in ("seed_scheme", "reset_seeds"):
        state.pop(key)
    state_file.write_text(json.dumps(state))
    _, info = train(ENV, "ppo", 1024, seed=6, out_dir=tmp_path, env_kwargs=SHORT,
                    hyperparams=SMALL["ppo"], checkpoint_freq=256, resume=True)
    assert info["seed_scheme"] == "offset" and info["reset_seeds"] == [[6, 7]]
