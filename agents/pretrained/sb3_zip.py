"""Load a Stable-Baselines3 zip for acting without unpickling anything.

An SB3 zip stores its weights as tensors (read with ``torch.load(weights_only=True)``) and its
settings in a JSON ``data`` file, where every non-JSON object (the policy class, its kwargs, the
spaces, the schedules, the buffers) is a base64 cloudpickle: unpickling it runs whatever code the
file's author put there. :func:`load_for_acting` passes SB3 a replacement for **every** pickled
entry (``custom_objects``, which SB3 uses instead of deserialising), rebuilt from the readable
parts of the JSON and an allow-list of classes, so a zip from elsewhere can be evaluated without
running its code. What it rebuilds is what ``predict`` needs: the policy network and its spaces.
Training state (schedules, replay buffer, last observations) is not restored; continue training
from a checkpoint of your own run instead.
"""
from __future__ import annotations

import ast
import json
import re
import zipfile
from pathlib import Path

import numpy as np
from gymnasium import spaces

#: Classes a policy's kwargs may name (``activation_fn``, ``optimizer_class``), by their
#: ``<class '...'>`` text in the zip's JSON.
ALLOWED_CLASSES = {
    **{f"torch.nn.modules.activation.{n}": ("torch.nn", n)
       for n in ("ReLU", "Tanh", "ELU", "LeakyReLU", "SiLU", "GELU", "Sigmoid", "Softplus", "Mish")},
    "torch.optim.adam.Adam": ("torch.optim", "Adam"),
    "torch.optim.adamw.AdamW": ("torch.optim", "AdamW"),
    "torch.optim.rmsprop.RMSprop": ("torch.optim", "RMSprop"),
    "torch.optim.sgd.SGD": ("torch.optim", "SGD"),
}
_CLASS_TEXT = re.compile(r"^<class '([\w.]+)'>$")
#: Pickled entries that acting never reads: loaded as None.
_NONE_WHEN_ACTING = frozenset({
    "_last_obs", "_last_original_obs", "_last_episode_starts", "ep_info_buffer",
    "ep_success_buffer", "clip_range_vf", "rollout_buffer_class", "action_noise"})


class UnsafeAgentFile(ValueError):
    """The zip names something the safe loader cannot rebuild without running its code."""


def read_data(path) -> dict:
    """The zip's ``data`` JSON (nothing deserialised)."""
    try:
        with zipfile.ZipFile(path) as z:
            return json.loads(z.read("data"))
    except (OSError, KeyError, ValueError, zipfile.BadZipFile) as err:
        raise ValueError(f"{path}: not a Stable-Baselines3 zip ({type(err).__name__}: {err})") from None


def _allowed_class(text: str, where: str):
    import importlib

    m = _CLASS_TEXT.match(text) if isinstance(text, str) else None
    if m is None or m.group(1) not in ALLOWED_CLASSES:
        raise UnsafeAgentFile(f"{where} = {text!r} is not one of the allowed classes "
                              f"{sorted(ALLOWED_CLASSES)}")
    module, name = ALLOWED_CLASSES[m.group(1)]
    return getattr(importlib.import_module(module), name)


def policy_kwargs_of(data: dict) -> dict:
    """The policy's kwargs from the readable part of ``data['policy_kwargs']``."""
    entry = data.get("policy_kwargs", {})
    if not isinstance(entry, dict):
        raise UnsafeAgentFile(f"policy_kwargs = {entry!r}: expected a dict")
    out = {}
    for key, value in entry.items():
        if key.startswith(":"):
            continue
        if isinstance(value, str) and value.startswith("<"):
            out[key] = _allowed_class(value, f"policy_kwargs[{key!r}]")
        elif isinstance(value, (int, float, bool, list, dict)) or value is None:
            out[key] = value
        else:
            raise UnsafeAgentFile(f"policy_kwargs[{key!r}] = {value!r} cannot be read without "
                                  "unpickling")
    return out


def _array(text: str) -> np.ndarray:
    """A numpy array from its ``str()`` text (``'[-1000. -1000.]'``)."""
    return np.array(ast.literal_eval(re.sub(r"(?<=[\d.])\s+(?=[-\d.])", ", ", text.strip())
                                     .replace("inf", "1e999")), dtype=float)


def box_of(entry: dict, where: str) -> spaces.Box:
    """A Box from the readable fields of a saved space."""
    if entry.get(":type:") != "<class 'gymnasium.spaces.box.Box'>":
        raise UnsafeAgentFile(f"{where}: {entry.get(':type:')!r} is not a gymnasium Box")
    shape, dtype = tuple(entry["_shape"]), np.dtype(entry["dtype"])
    low = _array(entry["low"]).reshape(shape).astype(dtype)
    high = _array(entry["high"]).reshape(shape).astype(dtype)
    return spaces.Box(low, high, shape, dtype=dtype)


def _check_space(saved: spaces.Box, given, where: str) -> None:
    if (not isinstance(given, spaces.Box) or saved.shape != given.shape
            or saved.dtype != given.dtype or not np.array_equal(saved.low, given.low)
            or not np.array_equal(saved.high, given.high)):
        raise ValueError(f"{where}: the zip was saved for {saved}, the env has {given}")


def load_for_acting(path, algo_cls, env=None, device: str = "cpu"):
    """``algo_cls.load(path)`` with every pickled entry of the zip replaced (see the module doc).
    ``env`` (optional): its spaces must equal the saved ones. ``UnsafeAgentFile`` when the zip
    names a policy class other than ``algo_cls``'s ``MlpPolicy`` or a kwarg outside the
    allow-list."""
    from stable_baselines3.common.buffers import ReplayBuffer
    from stable_baselines3.common.type_aliases import TrainFreq, TrainFrequencyUnit

    data = read_data(path)
    policy_class = algo_cls.policy_aliases["MlpPolicy"]
    saved_module = data.get("policy_class", {}).get("__module__")
    if saved_module != policy_class.__module__:
        raise UnsafeAgentFile(f"{path}: policy class from {saved_module!r}; {algo_cls.__name__} "
                              f"loads {policy_class.__module__}.{policy_class.__name__} only")
    obs_space = box_of(data["observation_space"], "observation_space")
    act_space = box_of(data["action_space"], "action_space")
    if env is not None:
        _check_space(obs_space, env.observation_space, f"{path}: observation_space")
        _check_space(act_space, env.action_space, f"{path}: action_space")
    custom = {key: None for key, value in data.items()
              if isinstance(value, dict) and ":serialized:" in value}
    custom.update(policy_class=policy_class, policy_kwargs=policy_kwargs_of(data),
                  observation_space=obs_space, action_space=act_space)
    if "lr_schedule" in custom:
        custom["lr_schedule"] = lambda _progress: 0.0  # acting only: no optimiser step
    if "learning_rate" in custom:
        custom["learning_rate"] = 0.0  # a schedule (e.g. yaml's lin_...) is pickled; not acted on
    if "clip_range" in custom:
        custom["clip_range"] = 0.2
    if "train_freq" in custom:
        custom["train_freq"] = TrainFreq(1, TrainFrequencyUnit.STEP)
    if "replay_buffer_class" in custom or "buffer_size" in data:
        # a one-transition plain buffer: acting samples nothing (n_steps is the buffer's)
        custom.update(replay_buffer_class=ReplayBuffer, replay_buffer_kwargs={}, buffer_size=1,
                      n_steps=1)
    if "rollout_buffer_class" in custom:
        custom.update(rollout_buffer_class=None, rollout_buffer_kwargs={})
    for key in ("_last_obs", "_last_original_obs", "_last_episode_starts"):
        custom[key] = None
    leftover = [k for k, v in custom.items() if v is None and k not in _NONE_WHEN_ACTING]
    if leftover:
        raise UnsafeAgentFile(f"{path}: pickled entries {leftover} have no safe replacement")
    return algo_cls.load(str(Path(path)), device=device, custom_objects=custom)
