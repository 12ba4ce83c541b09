"""A training run's checkpoints, for ``--resume``.

Checkpoints (``DIR/checkpoints/``) hold, at one consistent instant (the start of a rollout
collection, i.e. after the policy update on every step counted so far):

- ``model_<N>.zip``         the SB3 model (weights, optimizer states, ``num_timesteps = N``);
- ``replay_buffer_<N>.pkl`` SAC's replay buffer (every transition of the N steps);
- ``vecnormalize_<N>.pkl``  the reward-normalization statistics, if the run uses them;
- ``state.json``            written last (atomically): the step counter N, the file names, the
  wall time spent so far and the run's settings. ``--resume`` reads it, so a crash while
  writing a checkpoint leaves the previous one usable; older checkpoint files are removed.

Resuming reloads all of that, calls ``learn(remaining, reset_num_timesteps=False)`` and so ends
at the same ``num_timesteps`` as an uninterrupted run, with the same learning-rate schedule and
TensorBoard curve. What is not restored: the episodes that were in progress (the envs are
reset, so their partial episodes restart from new initial states) and the random-generator
streams (re-seeded from ``seed + N``).
"""
from __future__ import annotations

import json
import os
import time
from pathlib import Path

def _atomic_write(path: Path, text: str):
    tmp = path.with_suffix(path.suffix + ".tmp")
    tmp.write_text(text)
    os.replace(tmp, path)


def read_checkpoint(out_dir) -> dict | None:
    """The last complete checkpoint's ``state.json`` (paths made absolute), or None."""
    ck = Path(out_dir) / "checkpoints"
    sj = ck / "state.json"
    if not sj.exists():
        return None
    st = json.loads(sj.read_text())
    for k in ("model", "replay_buffer", "vecnormalize"):
        if st.get(k):
            st[k] = str(ck / st[k])
    return st


def write_checkpoint(model, out_dir, extra: dict | None = None) -> dict:
    """Save model (+ replay buffer, + VecNormalize) and then ``state.json``; prune older files."""
    ck = Path(out_dir) / "checkpoints"
    ck.mkdir(parents=True, exist_ok=True)
    n = int(model.num_timesteps)
    st = {"num_timesteps": n, "model": f"model_{n}.zip", "replay_buffer": None,
          "vecnormalize": None, "saved_at": time.strftime("%Y-%m-%dT%H:%M:%S")}
    model.save(ck / st["model"])
    if getattr(model, "replay_buffer", None) is not None and hasattr(model, "save_replay_buffer"):
        st["replay_buffer"] = f"replay_buffer_{n}.pkl"
        model.save_replay_buffer(ck / st["replay_buffer"])
    vn = model.get_vec_normalize_env()
    if vn is not None:
        st["vecnormalize"] = f"vecnormalize_{n}.pkl"
        vn.save(str(ck / st["vecnormalize"]))
    st.update(extra or {})
    _atomic_write(ck / "state.json", json.dumps(st, indent=1))
    keep = {st["model"], st["replay_buffer"], st["vecnormalize"], "state.json"}
    for f in ck.iterdir():
        if f.name not in keep and not f.name.endswith(".tmp"):
            f.unlink()
    return st


def make_checkpoint_callback(out_dir, freq: int, extra_fn=None):
    from stable_baselines3.common.callbacks import BaseCallback

    class TSSCheckpoint(BaseCallback):
        """Checkpoint every ``freq`` env steps (summed over the vector env's copies), at the
        start of a rollout collection: after the update on every counted step, so the saved
        model, buffer and counter agree (see the module docstring)."""

        def __init__(self):
            super().__init__(verbose=0)
            self.freq = int(freq)
            self.last = None
            self.stop_requested = False  # set by SIGINT / SIGTERM (see train())
            self.stopped_at = None

        def _on_training_start(self):
            self.last = self.model.num_timesteps

        def _on_rollout_start(self):
            due = self.freq > 0 and self.model.num_timesteps - self.last >= self.freq
            if due or (self.stop_requested and self.stopped_at is None):
                write_checkpoint(self.model, out_dir, extra_fn() if extra_fn else None)
                self.last = self.model.num_timesteps
                if self.stop_requested:
                    self.stopped_at = self.model.num_timesteps

        def _on_step(self):
            return self.stopped_at is None  # False ends learn() right after the stop checkpoint

    return TSSCheckpoint()
