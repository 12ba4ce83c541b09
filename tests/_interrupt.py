"""A training callback that interrupts a run (as a crash or Ctrl-C would), for the resume tests."""
from stable_baselines3.common.callbacks import BaseCallback


class Interrupt(Exception):
    pass


class InterruptAt(BaseCallback):
    """Raise (as a crash or Ctrl-C would) once the run has passed ``n`` steps."""

    def __init__(self, n):
        super().__init__()
        self.n = n

    def _on_step(self):
        if self.num_timesteps >= self.n:
            raise Interrupt
        return True
