"""What a training run measures of itself: its learning time (:class:`LearningClock`, the
held-out evaluations left out), the held-out cost of the current policy every ``eval_freq``
steps (:func:`make_eval_callback`), printed and kept as the run's learning curve, and a caller's
measurements at fixed step counts (:class:`Milestones`, e.g. a sweep trial's intermediate
validation costs)."""
from __future__ import annotations

import dataclasses
import time
from typing import Callable

import numpy as np

from ..evaluation.heldout import heldout_episodes

def _fmt_s(seconds: float) -> str:
    seconds = max(0.0, float(seconds))
    if seconds < 100:
        return f"{seconds:.0f} s"
    m, s = divmod(int(round(seconds)), 60)
    return f"{m} min {s:02d} s" if m < 60 else f"{m // 60} h {m % 60:02d} min"


class LearningClock:
    """Learning time: time since ``start()`` plus ``prior`` (earlier invocations), minus the
    time spent in held-out evaluations (they measure the run; they are not learning). Wall
    time, and this process's CPU time (``time.process_time``: all its threads), which other
    work on a shared machine does not inflate."""

    def __init__(self, prior: float = 0.0, prior_eval: float = 0.0, prior_cpu: float = 0.0,
                 prior_eval_cpu: float = 0.0):
        self.prior, self.eval_s, self.t0 = float(prior), float(prior_eval), None
        self.prior_cpu, self.eval_cpu_s, self.c0 = float(prior_cpu), float(prior_eval_cpu), None
        self._eval_at_start, self._eval_cpu_at_start = self.eval_s, self.eval_cpu_s

    def start(self):
        self.t0, self.c0 = time.time(), time.process_time()

    def learning_s(self) -> float:
        return self.prior + (time.time() - self.t0) - (self.eval_s - self._eval_at_start)

    def learning_cpu_s(self) -> float:
        return (self.prior_cpu + (time.process_time() - self.c0)
                - (self.eval_cpu_s - self._eval_cpu_at_start))

    def timed_eval(self, fn):
        """``fn()``, its wall and CPU time booked as evaluation."""
        t, c = time.time(), time.process_time()
        try:
            return fn()
        finally:
            self.eval_s += time.time() - t
            self.eval_cpu_s += time.process_time() - c

    def state(self) -> dict:
        return {"wall_s": self.learning_s(), "eval_wall_s": self.eval_s,
                "cpu_s": self.learning_cpu_s(), "eval_cpu_s": self.eval_cpu_s}


def make_eval_callback(env_id: str, freq: int, n_episodes: int, timesteps: int, clock,
                       env_kwargs: dict | None = None, reference: tuple | None = None,
                       curve: list | None = None, printer=print, residual=None, on_point=None):
    """Every ``freq`` env steps (at the start of a rollout collection) and at the end: the
    held-out cost of the current deterministic policy (:func:`heldout_episodes`), appended to
    ``curve`` as ``{"steps", "learn_s", "learn_cpu_s", "cost"}`` (and ``"success"``, the fraction
    of the episodes that met the task's success criterion, on a task that has one) and printed with the steps/s, the ETA and, if
    ``reference = (label, cost)`` is given, the ratio to that cost. TensorBoard:
    ``eval/heldout_cost``. ``residual``: the :class:`~agents.control.residual.ResidualSpec` of a
    residual run, whose acting policy (base + residual) is scored, not the bare residual.
    ``on_point(model, point)``: called after each evaluation with the model and its curve point
    (e.g. to keep the best policy)."""
    from stable_baselines3.common.callbacks import BaseCallback
    curve = [] if curve is None else curve

    class HeldoutEval(BaseCallback):
        def __init__(self):
            super().__init__(verbose=0)
            self.freq, self.curve = int(freq), curve
            self.last = None
            self.rate_mark = None  # (steps, learning s) at the previous report

        def _on_training_start(self):
            self.last = self.model.num_timesteps
            self.rate_mark = (self.model.num_timesteps, clock.learning_s())
            if not self.curve:  # the untrained policy: the curve's first point
                self.evaluate()

        def _on_rollout_start(self):
            if self.freq > 0 and self.model.num_timesteps - self.last >= self.freq:
                self.evaluate()

        def _on_training_end(self):
            if not self.curve or self.curve[-1]["steps"] != self.model.num_timesteps:
                self.evaluate()

        def _on_step(self):
            return True

        def evaluate(self):
            n_steps, learn_s = int(self.model.num_timesteps), clock.learning_s()
            cpu_s = clock.learning_cpu_s()
            got = clock.timed_eval(lambda: heldout_episodes(
                self.model, env_id, n_episodes, env_kwargs=env_kwargs, residual=residual))
            cost = float(np.mean(got["costs"]))
            self.last = n_steps
            point = {"steps": n_steps, "learn_s": round(learn_s, 2),
                     "learn_cpu_s": round(cpu_s, 2), "cost": cost}
            if got["success"] is not None:
                point["success"] = float(np.mean(got["success"]))
                self.logger.record("eval/heldout_success", point["success"])
            self.curve.append(point)
            self.logger.record("eval/heldout_cost", cost)
            if on_point is not None:
                on_point(self.model, self.curve[-1])
            s0, l0 = self.rate_mark
            rate = (n_steps - s0) / (learn_s - l0) if learn_s > l0 and n_steps > s0 else None
            self.rate_mark = (n_steps, learn_s)
            msg = (f"{n_steps:>10,}/{timesteps:,} steps ({n_steps / timesteps:4.0%})  "
                   f"learning {_fmt_s(learn_s)}")
            if rate:
                msg += f"  {rate:,.0f} steps/s  ETA {_fmt_s((timesteps - n_steps) / rate)}"
            msg += f"  held-out cost {cost:.4g}"
            if "success" in point:
                msg += f", success {point['success']:.0%}"
            if reference:
                msg += f"  ({reference[0]} {reference[1]:.4g}: x{cost / reference[1]:.3f})"
            printer(msg, flush=True)

    return HeldoutEval()


@dataclasses.dataclass(frozen=True)
class Milestones:
    """A caller's measurements of the policy at fixed env-step counts.

    At the first rollout start at or past each of ``steps`` (env steps, summed over the vector
    env's copies), ``measure(model)`` is called, its wall and CPU time booked on the learning
    clock as evaluation (not learning), then ``report(num_timesteps, value, clock_state)`` with
    the step count reached, what ``measure`` returned and :meth:`LearningClock.state` after it.
    Several milestones crossed by one rollout give one measurement. Milestones at or past the
    run's end are not measured here (the caller measures the finished run itself)."""

    steps: tuple
    measure: Callable
    report: Callable

    def __post_init__(self):
        steps = tuple(sorted(int(s) for s in self.steps))
        if any(s < 1 for s in steps):
            raise ValueError(f"Milestones.steps = {self.steps!r}: every entry must be an integer "
                             "in [1, inf)")
        object.__setattr__(self, "steps", steps)


def make_milestone_callback(milestones: Milestones, clock):
    """The SB3 callback of :class:`Milestones` on the run's ``clock``."""
    from stable_baselines3.common.callbacks import BaseCallback

    class MilestoneEval(BaseCallback):
        def __init__(self):
            super().__init__(verbose=0)
            self.pending = list(milestones.steps)

        def _on_rollout_start(self):
            n_steps = int(self.model.num_timesteps)
            if self.pending and n_steps >= self.pending[0]:
                self.pending = [s for s in self.pending if s > n_steps]
                value = clock.timed_eval(lambda: milestones.measure(self.model))
                milestones.report(n_steps, value, clock.state())

        def _on_step(self):
            return True

    return MilestoneEval()
