"""A run's policy started from another agent's weights (fine-tuning, e.g. a nominal task's shipped
agent trained on the task's robust variant), the zip read without unpickling."""
from __future__ import annotations

from pathlib import Path

from ..pretrained.manifest import sha256


def init_policy_from(model, path) -> dict:
    """Copy the policy weights (actor, critic, exploration std; targets for SAC) of the agent zip
    ``path`` into ``model``, an SB3 model of the same class, spaces and layer sizes; the optimiser
    starts afresh. Returns ``{"path", "sha256"}`` for the run's record. ``ValueError`` naming
    ``init_from`` when the file is missing or its layers differ."""
    from ..pretrained.sb3_zip import load_for_acting

    path = Path(path)
    if not path.is_file():
        raise ValueError(f"init_from = {str(path)!r} is not a file (an agent zip)")
    source = load_for_acting(path, type(model), env=model.get_env())
    own, theirs = model.policy.state_dict(), source.policy.state_dict()
    shapes = lambda d: {k: tuple(v.shape) for k, v in d.items()}  # noqa: E731
    if shapes(own) != shapes(theirs):
        raise ValueError(f"init_from = {str(path)!r}: its policy's layers {shapes(theirs)} differ "
                         f"from this run's {shapes(own)} (the same net_arch is needed)")
    model.policy.load_state_dict(theirs)
    return {"path": str(path), "sha256": sha256(path)}
