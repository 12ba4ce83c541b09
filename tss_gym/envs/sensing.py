"""Sensor and actuator imperfections and a disturbance torque of a task (:class:`Sensing`, all off
by default), validated from an env's keyword arguments."""
from __future__ import annotations

import dataclasses
import inspect

import numpy as np

from ..params import check_int, check_range


@dataclasses.dataclass(frozen=True)
class Sensing:
    """Sensor and actuator imperfections, and a disturbance torque (all off by default).

    The commanded action ``a_k`` becomes the applied one in this order: **delay** (the action
    given ``action_delay`` steps earlier; zero before the episode has that many), **first-order
    lag** of time constant ``actuator_lag`` s (``u_k = u_(k-1) + (1 - exp(-dt/lag)) (a - u_(k-1))``,
    ``u = 0`` at the start), **actuator noise** (Gaussian, std ``actuator_noise`` in action
    units), then the clip to [-1, 1]; the cost's ``a'Ra`` is that of the applied action. The
    **disturbance** is an Ornstein-Uhlenbeck torque on each libration angle, held over a step:
    ``d_(k+1) = rho d_k + disturbance_std sqrt(1 - rho^2) xi``, ``rho = exp(-dt /
    disturbance_tau)``, started from its stationary law ``N(0, disturbance_std^2)``: stationary
    std ``disturbance_std`` N*m, correlation ``exp(-|tau| / disturbance_tau)``, one-sided power
    spectral density ``4 std^2 tau_c / (1 + (2 pi f tau_c)^2)`` (N*m)^2/Hz. **Observation noise**:
    Gaussian, std ``obs_noise`` per observation entry (scaled units; a scalar for every entry, an
    (obs_dim,) array, or a dict by observation name, ``task.obs_names``, the others noiseless),
    added before the clip to the observation box.

    Draws come from a generator of their own, spawned from the reset seed's ``SeedSequence``, so
    enabling them does not change the start states (``SeedSequence.spawn`` draws nothing from the
    start's stream). Standard normals, in this order and each only when enabled: at reset the
    disturbance's start (2) and the observation noise (obs_dim); per step the actuator noise
    (n_act), the disturbance's next value (2) and the observation noise (obs_dim).
    """

    obs_noise: np.ndarray | None = None
    action_delay: int = 0
    actuator_lag: float = 0.0
    actuator_noise: float = 0.0
    disturbance_std: float = 0.0
    disturbance_tau: float = 0.0

    NAMES = ("obs_noise", "action_delay", "actuator_lag", "actuator_noise", "disturbance_std",
             "disturbance_tau")

    @property
    def enabled(self) -> bool:
        return (self.obs_noise is not None or self.action_delay > 0 or self.actuator_lag > 0
                or self.actuator_noise > 0 or self.disturbance_std > 0)

    def active(self) -> list:
        """The names of the options that are on."""
        on = {"obs_noise": self.obs_noise is not None, "action_delay": self.action_delay > 0,
              "actuator_lag": self.actuator_lag > 0, "actuator_noise": self.actuator_noise > 0,
              "disturbance_std": self.disturbance_std > 0}
        return [k for k, v in on.items() if v]

    @classmethod
    def build(cls, obs_dim: int, obs_noise=None, action_delay: int = 0, actuator_lag: float = 0.0,
              actuator_noise: float = 0.0, disturbance_std: float = 0.0,
              disturbance_tau: float = 0.0, obs_names: tuple = ()) -> "Sensing":
        """Validated options (ValueError naming the kwarg and its range). ``obs_noise`` may also
        be a dict ``{observation name: std}`` (names of ``obs_names``; the others noiseless)."""
        if isinstance(obs_noise, dict):
            unknown = sorted(set(obs_noise) - set(obs_names))
            if unknown:
                raise ValueError(f"obs_noise: {unknown} are not observation names of this task; "
                                 f"allowed: {list(obs_names)}")
            obs_noise = [float(obs_noise.get(n, 0.0)) for n in obs_names]
        if obs_noise is not None:
            v = np.array(obs_noise, dtype=float)
            if v.ndim == 0:
                v = np.full(obs_dim, float(v))
            if v.shape != (obs_dim,) or not np.all(np.isfinite(v)) or (v < 0).any():
                raise ValueError(f"obs_noise = {obs_noise!r} must be None, a std in [0, inf) or "
                                 f"({obs_dim},) stds in [0, inf) (observation units)")
            obs_noise = v
        action_delay = check_int("action_delay", action_delay, 0)
        actuator_lag = check_range("actuator_lag", actuator_lag, 0.0, low_open=False)
        actuator_noise = check_range("actuator_noise", actuator_noise, 0.0, low_open=False)
        disturbance_std = check_range("disturbance_std", disturbance_std, 0.0, low_open=False)
        disturbance_tau = check_range("disturbance_tau", disturbance_tau, 0.0, low_open=False)
        if disturbance_std > 0 and not disturbance_tau > 0:
            raise ValueError(f"disturbance_tau = {disturbance_tau!r} must lie in (0, inf) s when "
                             f"disturbance_std > 0")
        return cls(obs_noise, action_delay, actuator_lag, actuator_noise, disturbance_std,
                   disturbance_tau)


#: The keywords of :meth:`Sensing.build` that an env passes through (every task accepts them).
SENSING_KEYWORDS = frozenset(inspect.signature(Sensing.build).parameters) - {"obs_dim", "obs_names"}
