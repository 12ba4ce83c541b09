"""The training loop behind ``train.py`` and the sweeps: one run of a :class:`TrainConfig`
(hyperparameters, vector env, checkpoints and resume, held-out monitoring), saved as
``DIR/<algo>_<task>.zip`` with ``DIR/run.json``. Checkpoints: :mod:`.checkpoints`."""
from __future__ import annotations

import dataclasses
import json
import math
import shutil
import signal
import time
from pathlib import Path

from ..control.residual import ResidualSpec
from ..evaluation.envs import make_env
from ..evaluation.loading import algo_class
from ..evaluation.seeds import check_training_run, training_reset_seeds
from .checkpoints import make_checkpoint_callback, read_checkpoint, write_checkpoint
from .config import TrainConfig
from .cost_cap import VecStepCostCap, check_cap
from .fine_tune import init_policy_from
from .guided import residual_spec, shaping_spec, warm_start, warmup_steps_of
from .hyperparams import (ALGOS, KEEP_BEST_RULES, _merge, base_algo, get_hyperparams,
                          guidance_of, sb3_kwargs)
from .monitor import LearningClock, make_eval_callback, make_milestone_callback
from .provenance import git_commit_or_reason
from .residual import make_critic_warmup, make_residual_vec_env, zero_residual_head
from .vec import make_vec

def _rank(point: dict, rule: str) -> tuple:
    """A curve point's place under ``rule`` (lower is better)."""
    if rule == "success":
        return (-float(point["success"]), float(point["cost"]))
    return (float(point["cost"]),)


class Interrupted(Exception):
    """Training stopped by a signal after writing a checkpoint (continue with resume=True)."""

    def __init__(self, out_dir, num_timesteps, timesteps):
        super().__init__(f"stopped at {num_timesteps} of {timesteps} steps; checkpoint in "
                         f"{Path(out_dir) / 'checkpoints'} (continue with --resume)")
        self.num_timesteps = num_timesteps


def train(config: TrainConfig, callbacks=None, printer=print, milestones=None):
    """Train (or resume) the run ``config`` describes; returns (model, run_info). Saves
    DIR/<algo>_<task>.zip. ``callbacks``: extra SB3 callbacks; ``printer``: where the progress
    lines go; ``milestones``: a :class:`~agents.rl.monitor.Milestones`, measurements at fixed
    step counts whose time is booked as evaluation, like the held-out evaluations'.

    ``vec``, ``eval_freq`` and ``eval_episodes`` default to the hyperparameters' (else
    ``"dummy"``, 0 = no periodic evaluation, 20). With ``eval_freq > 0`` the held-out cost is
    measured at the start, every ``eval_freq`` env steps and at the end
    (:func:`make_eval_callback`; ``reference = (label, cost)`` is printed beside it), and
    ``run_info["curve"]`` holds the points. With ``keep_best`` the agent saved (and returned) is
    the policy of the curve's lowest point (``run_info["selected"]``: its ``steps`` and ``cost``;
    ``num_timesteps`` stays the steps trained); the checkpoints keep training the last one. The
    hyperparameter ``keep_best_rule`` (:data:`~agents.rl.hyperparams.KEEP_BEST_RULES`) makes it the point of the highest
    held-out success rate instead, ties by the cost (tasks with a success criterion only).
    ``milestones``' report then also gets ``keep_best_cost`` in its clock state: the cost of the
    policy the run would ship if it stopped there (the curve's lowest point so far; the
    evaluations run before the milestones at the same instant). ``run_info["wall_s"]`` is the
    learning wall time over all invocations without those evaluations (``eval_wall_s``).

    The guided learners (:mod:`.guided`): a residual run's record holds its ``residual`` spec and
    the held-out evaluations score the combined policy (:func:`acting_policy`); a warm-started
    run's record holds the ``warm_start`` report (its teacher env steps are not counted in
    ``num_timesteps``; their time is in ``wall_s``). Reset seeds: the ``seed_scheme`` and the
    ``reset_seeds`` ``[first, last]`` of each invocation (:mod:`agents.evaluation.seeds`)."""
    from stable_baselines3.common.utils import set_random_seed
    from stable_baselines3.common.vec_env import VecNormalize

    c = config
    env_id, algo, seed, resume, command = c.env_id, c.algo, int(c.seed), c.resume, c.command
    if algo not in ALGOS:
        raise ValueError(f"algo = {algo!r} is not one of {ALGOS}")
    out_dir = Path(c.out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    hp = get_hyperparams(env_id, algo, c.hyperparams)
    # env_kwargs (the command line's) define the task and are used for evaluation too; the
    # hyperparams' env_kwargs are training-only settings (e.g. shorter training episodes)
    task_env_kwargs = dict(c.env_kwargs or {})
    env_kwargs = _merge(hp.get("env_kwargs", {}) or {}, task_env_kwargs)
    n_envs = int(c.n_envs or hp.get("n_envs", 1))
    timesteps = int(c.timesteps if c.timesteps is not None else hp.get("n_timesteps", 100_000))
    if timesteps < 1:
        raise ValueError(f"timesteps = {timesteps!r} is outside the allowed range [1, inf)")
    checkpoint_freq = int(c.checkpoint_freq if c.checkpoint_freq is not None
                          else hp.get("checkpoint_freq", 10_000))
    vec = c.vec or hp.get("vec", "dummy")
    eval_freq = int(c.eval_freq if c.eval_freq is not None else hp.get("eval_freq", 0))
    eval_episodes = int(c.eval_episodes or hp.get("eval_episodes", 20))
    explicit = c.keep_best is not None or "keep_best" in c.hyperparams
    keep_best = c.keep_best if c.keep_best is not None else hp.get("keep_best", False)
    if not isinstance(keep_best, bool):
        raise ValueError(f"keep_best = {keep_best!r} must be true or false")
    if keep_best and eval_freq <= 0 and not explicit:
        keep_best = False  # the yaml's default, on a run without held-out evaluations (recorded)
    if keep_best and eval_freq <= 0:
        raise ValueError(f"keep_best = True selects among the held-out evaluations: it needs "
                         f"eval_freq > 0 (env steps between them), got eval_freq = {eval_freq}")
    keep_best_rule = hp.get("keep_best_rule", "cost")
    if keep_best_rule not in KEEP_BEST_RULES:
        raise ValueError(f"keep_best_rule = {keep_best_rule!r} is not one of "
                         f"{tuple(KEEP_BEST_RULES)}")
    normalize = hp.get("normalize", None)
    if normalize not in (None, False, "none", "reward"):
        raise ValueError(f"normalize = {normalize!r} is not one of (none, reward): shipped "
                         "agents act on raw observations")
    cost_cap = check_cap(hp.get("step_cost_cap"))
    cls = algo_class(base_algo(algo), hp.get("algo_class"))
    guidance = guidance_of(algo)
    spec = residual_spec(env_id, algo, hp)
    shaping = shaping_spec(env_id, algo, hp)
    warmup_steps = warmup_steps_of(hp) if guidance else 0
    state = read_checkpoint(out_dir) if resume else None
    if resume and state is None:
        print(f"--resume: no checkpoint in {out_dir / 'checkpoints'}; starting from scratch")
    start_steps = int(state["num_timesteps"]) if state else 0
    if state and state.get("algo", algo) != algo:
        raise ValueError(f"--resume: the checkpoint in {out_dir} is a {state['algo']!r} run, "
                         f"not {algo!r}")
    # a checkpoint of a run made before the block scheme resumes as it was made
    seed_scheme = state.get("seed_scheme", "offset") if state else "block"
    history = (list(state.get("command_history") or ([state["command"]] if state.get("command")
                                                      else [])) if state else [])
    invocation = len(history)  # 0: the first start, 1: the first resume, ...
    # the protocol: every reset seed of a training run (or a resumed one) is a training seed, and
    # under the block scheme one of the run's own block (disjoint from every other run's)
    if seed_scheme == "block":
        reset_seeds = training_reset_seeds(seed, n_envs, invocation)
    else:
        check_training_run(seed, n_envs, start_steps)
        # what those runs really reset from: SB3's load re-seeds the copies from ``seed + i``
        # after make_vec's ``seed + start_steps + i``
        reset_seeds = [seed + i for i in range(n_envs)]
    set_random_seed(seed + start_steps)
    venv = make_vec(env_id, n_envs, reset_seeds[0] if seed_scheme == "block" else
                    seed + start_steps, env_kwargs, vec)
    capper = None  # on the task's own reward, before any learner's wrapper
    if cost_cap is not None:
        kept = (state or {}).get("step_cost_cap") or {}  # a resumed run counts on
        venv = capper = VecStepCostCap(venv, cost_cap, kept.get("capped_steps", 0),
                                       kept.get("largest_capped_cost", 0.0))
    base_env = make_env(env_id, env_kwargs) if guidance else None  # the base's / teacher's task
    if spec is not None:
        venv = make_residual_vec_env(venv, spec, base_env)
    if shaping is not None:
        from .shaping import make_shaped_vec_env
        venv = make_shaped_vec_env(venv, shaping, base_env)
    if normalize == "reward":
        if state and state.get("vecnormalize"):
            venv = VecNormalize.load(state["vecnormalize"], venv)
        else:
            venv = VecNormalize(venv, norm_obs=False, norm_reward=True, gamma=hp.get("gamma", 0.99))
    tb = str(out_dir / "tb")
    clock = LearningClock(*(float((state or {}).get(k, 0.0)) for k in
                            ("wall_s", "eval_wall_s", "cpu_s", "eval_cpu_s")))
    curve = list(state.get("curve") or []) if state else []
    # the best held-out policy so far (keep_best): a file of best/ that the checkpoint names
    best = dict((state or {}).get("best") or {})
    if best and not (out_dir / "best" / best["model"]).exists():
        raise FileNotFoundError(f"--resume: the checkpoint's best policy {best['model']} is not "
                                f"in {out_dir / 'best'}")

    def keep_if_best(model, point):
        if keep_best_rule == "success" and "success" not in point:
            raise ValueError(f"keep_best_rule = 'success': {env_id} has no success criterion "
                             "(use keep_best_rule = 'cost')")
        if not best or _rank(point, keep_best_rule) < _rank(best, keep_best_rule):
            name = f"model_{int(point['steps'])}.zip"
            _save_agent(model, out_dir / "best" / name)
            best.update(model=name, steps=int(point["steps"]), cost=float(point["cost"]))
            if "success" in point:
                best["success"] = float(point["success"])
    if state:
        model = cls.load(state["model"], env=venv, device="cpu", tensorboard_log=tb)
        if state.get("replay_buffer") and hasattr(model, "load_replay_buffer"):
            model.load_replay_buffer(state["replay_buffer"])
        if model.num_timesteps != start_steps:
            raise RuntimeError(f"checkpoint step counter {start_steps} != model's "
                               f"{model.num_timesteps}")
    else:
        model = cls(hp.get("policy", "MlpPolicy"), venv, seed=seed, device="cpu",
                    tensorboard_log=tb, verbose=c.verbose, **sb3_kwargs(hp))
    init = (state or {}).get("init_from")
    if c.init_from is not None and state is None:
        if guidance:
            raise ValueError(f"init_from = {c.init_from!r}: for the plain learners (ppo, sac); "
                             f"{algo!r} builds its own start from SDRE-alpha")
        init = init_policy_from(model, c.init_from)
    if seed_scheme == "block":
        # SB3's constructor and load re-seed the env copies from ``seed + i``: the run's own
        # block replaces that at the reset learn() starts with
        venv.seed(reset_seeds[0])
    clock.start()
    warm = (state or {}).get("warm_start")
    if spec is not None and state is None:
        zero_residual_head(model)  # the untrained agent acts as its base exactly
    if guidance == "bc" and state is None:
        warm = warm_start(model, venv, base_env, env_id, hp, seed)  # learning time: on the clock
        venv.seed(reset_seeds[0])  # RL starts from the run's first reset seeds, as without it
    if guidance == "imitation" and state is None:
        from .imitation import imitation_warm_start
        warm = imitation_warm_start(model, base_env, hp, seed, spec)  # on the clock as well
    commit_at_start, commit_note = (((state or {}).get("git_commit_at_start"), None)
                                    if (state or {}).get("git_commit_at_start")
                                    else git_commit_or_reason())
    history.append(command or f"train({env_id!r}, {algo!r}, {timesteps}, seed={seed})")
    seed_ranges_used = list((state or {}).get("reset_seeds") or [])
    seed_ranges_used.append([reset_seeds[0], reset_seeds[-1]])
    settings = {"env_id": env_id, "algo": algo, "seed": int(seed), "timesteps": timesteps,
                "n_envs": n_envs, "env_kwargs": env_kwargs, "task_env_kwargs": task_env_kwargs,
                "vec": vec, "eval_freq": eval_freq, "eval_episodes": eval_episodes,
                "keep_best": keep_best, "hyperparams": _jsonable(hp), "command": command,
                "command_history": history,
                "git_commit_at_start": commit_at_start, "seed_scheme": seed_scheme,
                "reset_seeds": seed_ranges_used}
    if spec is not None:
        settings["residual"] = spec.as_dict()
    if shaping is not None:
        settings["shaping"] = shaping.as_dict()
    if guidance:
        settings["warmup_steps"] = warmup_steps
    if warm is not None:
        settings["warm_start"] = _jsonable(warm)
    if init is not None:
        settings["init_from"] = init
    def checkpoint_record(times: dict) -> dict:  # what state.json holds beside the files
        return {**times, "curve": curve, **settings, **({"best": dict(best)} if keep_best else {}),
                **({"step_cost_cap": capper.record()} if capper else {})}

    extra = lambda: checkpoint_record(clock.state())  # noqa: E731
    remaining = timesteps - model.num_timesteps
    if remaining > 0:
        ckpt = make_checkpoint_callback(out_dir, checkpoint_freq, extra)
        cb = [ckpt] + list(callbacks or [])
        if warmup_steps > 0:  # knows the steps done: a resumed run stays frozen only until then
            cb.insert(0, make_critic_warmup(warmup_steps))
        if milestones is not None:  # before the checkpoint, as the held-out evaluations
            if keep_best:  # what the run would ship if it stopped there: the curve's best so far
                report = milestones.report
                milestones = dataclasses.replace(milestones, report=lambda n, v, st: report(
                    n, v, {**st, "keep_best_cost": best.get("cost")}))
            cb.insert(0, make_milestone_callback(milestones, clock))
        if eval_freq > 0:  # before the checkpoint: it then holds the point at its own instant
            cb.insert(0, make_eval_callback(env_id, eval_freq, eval_episodes, timesteps, clock,
                                            task_env_kwargs, c.reference, curve, printer,
                                            residual=spec,
                                            on_point=keep_if_best if keep_best else None))
        # Ctrl-C / SIGTERM: checkpoint at the next consistent instant, then stop (resumable)
        def _request_stop(signum, frame):
            if ckpt.stop_requested:  # second signal: give up at once
                raise KeyboardInterrupt
            ckpt.stop_requested = True
            print(f"\nsignal {signum}: checkpointing and stopping (resume with --resume)",
                  flush=True)

        old = {}
        for sig in (signal.SIGINT, signal.SIGTERM):
            try:
                old[sig] = signal.signal(sig, _request_stop)
            except ValueError:  # not the main thread
                pass
        try:
            model.learn(remaining, callback=cb, reset_num_timesteps=state is None,
                        tb_log_name=algo, progress_bar=c.progress_bar)
        finally:
            for sig, h in old.items():
                signal.signal(sig, h)
        if ckpt.stopped_at is not None:
            raise Interrupted(out_dir, ckpt.stopped_at, timesteps)
    times = clock.state()
    commit_at_end, end_note = git_commit_or_reason()
    if commit_note or end_note:  # shown in the run's record, never dropped
        settings["git_commit_unknown"] = "; ".join(n for n in (commit_note, end_note) if n)
    final = out_dir / f"{algo}_{env_id.split('/')[-1]}.zip"
    trained_steps = int(model.num_timesteps)
    # the last policy: what a longer run resumes from
    write_checkpoint(model, out_dir, checkpoint_record(times))
    if keep_best:
        if not best:
            raise ValueError(f"keep_best = True: the run in {out_dir} has no held-out evaluation "
                             "to select (it was trained without keep_best)")
        shutil.copyfile(out_dir / "best" / best["model"], final)
        for f in (out_dir / "best").iterdir():  # the earlier bests were never selected
            if f.name != best["model"]:
                f.unlink()
        model = cls.load(final, env=venv, device="cpu", tensorboard_log=tb)
        settings["selected"] = {"rule": KEEP_BEST_RULES[keep_best_rule],
                                "steps": best["steps"], "cost": best["cost"],
                                **({"success": best["success"]} if "success" in best else {})}
    else:
        _save_agent(model, final)
    info = {**settings, **({"step_cost_cap": capper.record()} if capper else {}),
            "num_timesteps": trained_steps,
            **{k: round(v, 3) for k, v in times.items()}, "curve": curve,
            "resumed_from": start_steps if state else None, "git_commit": commit_at_end,
            "model": final.name, "finished_at": time.strftime("%Y-%m-%dT%H:%M:%S")}
    (out_dir / "run.json").write_text(json.dumps(info, indent=1))
    return model, info


def _save_agent(model, path: Path):
    """``model.save(path)``; the agent file names no folder of this machine (its TensorBoard
    logs are the run's tb/)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    tb_dir, model.tensorboard_log = model.tensorboard_log, None
    try:
        model.save(path)
    finally:
        model.tensorboard_log = tb_dir


def acting_policy(model, info: dict, env=None):
    """The policy a run acts with: ``model`` itself, or for a residual run (``info["residual"]``)
    :class:`~agents.control.residual.ResidualPolicy` on its base (``env``: an env of the task;
    default ``make_env(info["env_id"], info["task_env_kwargs"])``)."""
    from ..control.residual import ResidualPolicy
    if not info.get("residual"):
        return model
    env = make_env(info["env_id"], info.get("task_env_kwargs") or {}) if env is None else env
    return ResidualPolicy(model, ResidualSpec.from_dict(info["residual"]), env)


def _jsonable(o):
    if isinstance(o, dict):
        return {k: _jsonable(v) for k, v in o.items()}
    if isinstance(o, (list, tuple)):
        return [_jsonable(v) for v in o]
    if isinstance(o, float) and not math.isfinite(o):
        return str(o)
    if isinstance(o, (int, float, str, bool)) or o is None:
        return o
    return str(o)
