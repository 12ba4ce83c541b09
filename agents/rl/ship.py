"""Shipping a run: its agent into ``agents/pretrained/<algo>_<task>.zip`` with the JSON record
of the run that made it."""
from __future__ import annotations

import json
import shutil
from pathlib import Path

from ..pretrained import PRETRAINED
from ..pretrained.manifest import write_manifest
from .checkpoints import read_checkpoint
from .provenance import _commit_before, _iso_minus


def ship(out_dir, dest_dir=None, from_checkpoint: bool = False):
    """Copy a run's agent into ``agents/pretrained/<algo>_<task>.zip`` with ``<algo>_<task>.json``.
    The JSON carries the run's record, with a residual run's ``residual`` spec, so
    ``load_agent(zip, env)`` gives back the policy the run acts with.

    ``from_checkpoint``: ship the last checkpoint of a run that did not finish (the JSON then
    says ``complete: false`` and gives the steps reached and the steps asked for)."""
    out_dir = Path(out_dir)
    dest = Path(dest_dir) if dest_dir else PRETRAINED
    dest.mkdir(parents=True, exist_ok=True)
    if not from_checkpoint and (out_dir / "run.json").exists():
        info = json.loads((out_dir / "run.json").read_text())
        src = out_dir / info["model"]
        info["complete"] = info["num_timesteps"] >= info["timesteps"]
        info.setdefault("git_commit_at_end", info.get("git_commit"))
        info["git_commit"] = info.get("git_commit_at_start") or _commit_before(_iso_minus(
            info["finished_at"], info.get("wall_s", 0)))
        info["git_commit_note"] = "HEAD when the run started (files may have had local edits)"
    else:
        st = read_checkpoint(out_dir)
        if st is None:
            raise FileNotFoundError(f"no checkpoint in {out_dir / 'checkpoints'}")
        src = Path(st["model"])
        start = _iso_minus(st["saved_at"], st.get("wall_s", 0))
        info = {k: st.get(k) for k in ("env_id", "algo", "seed", "timesteps", "n_envs",
                                        "env_kwargs", "task_env_kwargs", "vec", "hyperparams",
                                        "command", "command_history")}
        # the guided learners' record and the seeding (absent from older checkpoints)
        info.update({k: st[k] for k in ("seed_scheme", "reset_seeds", "residual",
                                        "warmup_steps", "warm_start") if k in st})
        info.update(num_timesteps=int(st["num_timesteps"]), wall_s=round(st.get("wall_s", 0), 1),
                    git_commit=_commit_before(start), git_commit_note="HEAD when the run started",
                    finished_at=st["saved_at"], complete=False,
                    model=f"{info['algo']}_{info['env_id'].split('/')[-1]}.zip")
        if st.get("git_commit_at_start"):
            info["git_commit"] = st["git_commit_at_start"]
    name = f"{info['algo']}_{info['env_id'].split('/')[-1]}"
    info["model"] = f"{name}.zip"
    shutil.copy2(src, dest / f"{name}.zip")
    (dest / f"{name}.json").write_text(json.dumps(info, indent=1))
    write_manifest(dest)  # the shipped bytes are what load_agent will accept
    return dest / f"{name}.zip"
