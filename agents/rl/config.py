"""The record of one training run: what ``train.py`` and a sweep trial ask
:func:`agents.rl.training.train` to do."""
from __future__ import annotations

import dataclasses

from .hyperparams import ALGOS
from .vec import VEC_KINDS


@dataclasses.dataclass(frozen=True)
class TrainConfig:
    """One training run (or its resumption). ``None`` fields take the hyperparameters' value
    (``agents/rl/hyperparams.yaml``: the algorithm's defaults <- the task's entry <- ``hyperparams``).

    Attributes:
        env_id: the Gymnasium ID trained on, e.g. ``"tss_gym/Libration-A-v0"``.
        algo: ``"ppo"`` or ``"sac"`` (the entry's ``algo_class`` may name an sb3-contrib successor),
            or a learner guided by SDRE-alpha (:mod:`agents.rl.guided`): ``"ppo_residual"``,
            ``"sac_residual"`` (a bounded residual on SDRE-alpha), ``"ppo_bc"``, ``"sac_bc"`` (a
            warm start from SDRE-alpha's rollouts).
        timesteps: total env steps (over every invocation); None: the entry's ``n_timesteps``.
        seed: the training seed, in [0, 999]: copy ``i`` in the ``k``-th invocation resets from
            ``seed * 10**6 + k * n_envs + i``, inside the run's own block of the training range
            (``agents.evaluation.seeds.training_reset_seeds``).
        out_dir: the run directory (agent, ``run.json``, ``checkpoints/``, ``tb/``).
        n_envs: parallel env copies; None: the entry's ``n_envs`` (else 1).
        env_kwargs: ``gym.make`` keyword arguments that define the task (used for evaluation too;
            the entry's ``env_kwargs`` are training-only settings merged under them).
        hyperparams: overrides of the yaml entry (``--hyperparams``; dots nest).
        resume: continue from ``out_dir/checkpoints`` (a fresh start where there is none).
        checkpoint_freq: env steps between checkpoints (0: only at the end); None: the entry's
            (else 10,000).
        vec: ``"dummy"``, ``"subproc"`` or ``"native"``; None: the entry's (else ``"dummy"``).
        progress_bar: SB3's progress bar.
        verbose: SB3's verbosity.
        command: the command line recorded in ``run.json`` (None: a description of the call).
        eval_freq: env steps between held-out evaluations during training (0: none); None: the
            entry's (else 0).
        eval_episodes: episodes of each held-out evaluation; None: the entry's (else 20).
        keep_best: the run's agent is the policy of its best held-out evaluation (the lowest
            validation cost on the curve, the untrained policy's included; SB3's
            ``EvalCallback(best_model_save_path=...)``) instead of the last one; needs
            ``eval_freq > 0``. None: the entry's (else False). The entry's ``keep_best_rule``
            ``"success"`` selects the highest validation success rate instead, ties by the cost
            (``agents.rl.hyperparams.KEEP_BEST_RULES``).
        reference: ``(label, cost)`` printed beside each held-out cost, or None.
        init_from: an agent zip of the same algorithm and spaces (e.g. a shipped agent of the
            nominal task) whose policy weights, actor and critic, the new run starts from instead
            of a random initialisation (fine-tuning; read without unpickling); None: none.
    """

    env_id: str
    algo: str
    timesteps: int | None
    seed: int
    out_dir: object
    n_envs: int | None = None
    env_kwargs: dict = dataclasses.field(default_factory=dict)
    hyperparams: dict = dataclasses.field(default_factory=dict)
    resume: bool = False
    checkpoint_freq: int | None = None
    vec: str | None = None
    progress_bar: bool = False
    verbose: int = 0
    command: str | None = None
    eval_freq: int | None = None
    eval_episodes: int | None = None
    keep_best: bool | None = None
    reference: tuple | None = None
    init_from: str | None = None

    def __post_init__(self):
        if self.algo not in ALGOS:
            raise ValueError(f"algo = {self.algo!r} is not one of {ALGOS}")
        if self.vec is not None and self.vec not in VEC_KINDS:
            raise ValueError(f"vec = {self.vec!r} is not one of {VEC_KINDS}")
        object.__setattr__(self, "env_kwargs", dict(self.env_kwargs or {}))
        object.__setattr__(self, "hyperparams", dict(self.hyperparams or {}))
