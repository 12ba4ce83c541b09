"""A jump start from a classical controller's rollouts: behaviour cloning of the actor and a critic
fitted to the controller's returns, before reinforcement learning continues.

:func:`collect` plays a teacher (SDRE-alpha or MPC, anything with ``predict``) on the trainer's
own VecEnv, from the training run's own start seeds, for whole episodes; :func:`returns_to_go`
turns the rewards into discounted returns (a step whose episode is cut by the end of the
collection is masked, never fitted to a truncated sum); :func:`clone` fits

- PPO: the Gaussian mean to the teacher's action and ``V(s)`` to the return;
- SAC / TQC: the squashed deterministic action to the teacher's, and the critics ``Q(s, a_teacher)``
  (and their targets) to the return; the teacher's transitions are also put in the replay buffer.

Numbers go back as a :class:`WarmStartReport`: the fits' first and last losses and how many steps
were masked.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Rollouts:
    """Teacher rollouts: arrays (T, N, ...) of observations, actions (in [-1, 1]), rewards,
    dones (episode ended after the step), and the observations after each step."""

    obs: np.ndarray
    actions: np.ndarray
    rewards: np.ndarray
    dones: np.ndarray
    next_obs: np.ndarray


@dataclass(frozen=True)
class WarmStartReport:
    steps: int
    masked_steps: int
    actor_loss: tuple
    critic_loss: tuple

    def as_dict(self) -> dict:
        return {"steps": self.steps, "masked_steps": self.masked_steps,
                "actor_loss_first_last": list(self.actor_loss),
                "critic_loss_first_last": list(self.critic_loss)}


def collect(venv, teacher, n_steps: int) -> Rollouts:
    """``n_steps`` steps of every copy of ``venv`` (SB3 VecEnv) under ``teacher.predict``."""
    if isinstance(n_steps, bool) or not isinstance(n_steps, int) or n_steps < 1:
        raise ValueError(f"n_steps = {n_steps!r} must be an integer in [1, inf)")
    obs = venv.reset()
    O, A, R, D, O1 = [], [], [], [], []
    for _ in range(n_steps):
        a, _ = teacher.predict(obs, deterministic=True)
        a = np.clip(np.asarray(a, dtype=np.float32), -1.0, 1.0)
        nxt, r, done, infos = venv.step(a)
        after = nxt.copy()
        for i in np.flatnonzero(done):  # SB3 autoreset: the true last observation is in info
            after[i] = infos[i].get("terminal_observation", nxt[i])
        O.append(obs); A.append(a); R.append(r); D.append(done); O1.append(after)
        obs = nxt
    return Rollouts(*(np.asarray(v) for v in (O, A, R, D, O1)))


def returns_to_go(rewards: np.ndarray, dones: np.ndarray, gamma: float):
    """(returns, valid) of (T, N) rewards: the discounted sum to the episode's end; ``valid``
    False where the episode runs past the collection's end."""
    if not 0.0 <= gamma <= 1.0:
        raise ValueError(f"gamma = {gamma!r} must lie in [0, 1]")
    T, N = rewards.shape
    out = np.zeros((T, N))
    valid = np.zeros((T, N), dtype=bool)
    acc = np.zeros(N)
    ended = np.zeros(N, dtype=bool)  # an episode end lies ahead of step t
    for t in range(T - 1, -1, -1):
        d = dones[t].astype(bool)
        acc = np.where(d, 0.0, acc)
        ended = ended | d
        acc = rewards[t] + gamma * acc
        out[t] = acc
        valid[t] = ended
    return out, valid


def _batches(n: int, batch_size: int, rng: np.random.Generator):
    idx = rng.permutation(n)
    for k in range(0, n, batch_size):
        yield idx[k:k + batch_size]


def clone(model, data: Rollouts, gamma: float, epochs: int = 20, batch_size: int = 256,
          learning_rate: float = 1e-3, seed: int = 0, fill_buffer: bool = True) -> WarmStartReport:
    """Fit ``model``'s actor and critic to ``data`` (see the module doc)."""
    import torch
    import torch.nn.functional as F

    returns, valid = returns_to_go(data.rewards, data.dones, gamma)
    obs = data.obs.reshape(-1, data.obs.shape[-1])
    act = data.actions.reshape(-1, data.actions.shape[-1])
    ret = returns.reshape(-1)
    ok = valid.reshape(-1)
    rng = np.random.default_rng(seed)
    policy = model.policy
    device = policy.device
    to = lambda a: torch.as_tensor(a, dtype=torch.float32, device=device)  # noqa: E731
    on_policy = hasattr(policy, "action_net")
    if on_policy:
        params = list(policy.parameters())
    else:
        params = list(policy.actor.parameters()) + list(policy.critic.parameters())
    opt = torch.optim.Adam(params, lr=learning_rate)
    target_action = np.clip(act, -1 + 1e-3, 1 - 1e-3)  # reachable by a squashed actor
    actor_losses, critic_losses = [], []
    for _ in range(epochs):
        la, lc, n = 0.0, 0.0, 0
        for b in _batches(len(obs), batch_size, rng):
            o, a = to(obs[b]), to(target_action[b])
            if on_policy:
                mean = policy.get_distribution(o).distribution.mean
                actor_loss = F.mse_loss(mean, a)
                v = policy.predict_values(o).squeeze(-1)
            else:
                actor_loss = F.mse_loss(policy.actor(o, deterministic=True), a)
                qs = policy.critic(o, to(act[b]))  # SAC: a tuple of (B, 1); TQC: (B, n, q)
                v = (qs.reshape(len(b), -1) if torch.is_tensor(qs)
                     else torch.cat([q.reshape(len(b), -1) for q in qs], dim=1))
            m = to(ok[b])
            v = v.reshape(len(b), -1)  # (B, 1) or (B, critics x quantiles)
            err = ((v - to(ret[b])[:, None]) ** 2).mean(dim=1)
            critic_loss = (err * m).sum() / m.sum().clamp(min=1.0)
            opt.zero_grad()
            (actor_loss + critic_loss).backward()
            opt.step()
            la += float(actor_loss.detach()) * len(b)
            lc += float(critic_loss.detach()) * len(b)
            n += len(b)
        actor_losses.append(la / n)
        critic_losses.append(lc / n)
    if not on_policy:
        policy.critic_target.load_state_dict(policy.critic.state_dict())
        if fill_buffer and getattr(model, "replay_buffer", None) is not None:
            T, N = data.rewards.shape
            for t in range(T):
                model.replay_buffer.add(data.obs[t], data.next_obs[t], data.actions[t],
                                        data.rewards[t], data.dones[t], [{} for _ in range(N)])
    return WarmStartReport(int(ok.size), int((~ok).sum()), (actor_losses[0], actor_losses[-1]),
                           (critic_losses[0], critic_losses[-1]))


def clone_actor(model, obs: np.ndarray, actions: np.ndarray, epochs: int = 60,
                batch_size: int = 256, learning_rate: float = 1e-3, seed: int = 0) -> tuple:
    """Fit only ``model``'s actor to demonstrations: observations (M, obs_dim) and the actions
    (M, n_act) in [-1, 1] that the agent should output there (PPO: the Gaussian mean; SAC / TQC:
    the squashed deterministic action). The critic is left to the reinforcement learning that
    follows (a residual learner's ``warmup_steps``). Returns the fit's (first, last) epoch loss."""
    import torch
    import torch.nn.functional as F

    obs = np.asarray(obs, dtype=np.float32)
    actions = np.asarray(actions, dtype=np.float32)
    if obs.ndim != 2 or actions.ndim != 2 or len(obs) != len(actions) or not len(obs):
        raise ValueError(f"obs {obs.shape} and actions {actions.shape} must be (M, obs_dim) and "
                         "(M, n_act) with the same M >= 1")
    policy = model.policy
    device = policy.device
    to = lambda a: torch.as_tensor(a, dtype=torch.float32, device=device)  # noqa: E731
    on_policy = hasattr(policy, "action_net")
    params = list(policy.parameters()) if on_policy else list(policy.actor.parameters())
    opt = torch.optim.Adam(params, lr=learning_rate)
    target = np.clip(actions, -1 + 1e-3, 1 - 1e-3)  # reachable by a squashed actor
    rng = np.random.default_rng(seed)
    losses = []
    for _ in range(epochs):
        total = 0.0
        for b in _batches(len(obs), batch_size, rng):
            o, a = to(obs[b]), to(target[b])
            out = (policy.get_distribution(o).distribution.mean if on_policy
                   else policy.actor(o, deterministic=True))
            loss = F.mse_loss(out, a)
            opt.zero_grad()
            loss.backward()
            opt.step()
            total += float(loss.detach()) * len(b)
        losses.append(total / len(obs))
    return losses[0], losses[-1]
