"""The pruning scheduler of a sweep's search (:mod:`agents.rl.sweep`): Ray Tune's ASHA, whose
rungs survive a killed driver. Imported only in search mode (it needs ``ray[tune]``).

Tune saves the searcher's state with the experiment and restores it (``Tuner.restore``), but not
the scheduler's: a restored ASHA would forget the costs the finished trials had at each rung and
let a worse trial run on. :class:`ResumableASHA` writes its rungs (each trial's cost at each rung
reached) and its stop decisions to a JSON file after every result, and reads them back before it
takes its first trial, so the restored driver cuts at the same levels. A trial it stopped that a
restored driver starts again (its stop was not yet in Tune's experiment state) is stopped again
at its first result.
"""
from __future__ import annotations

import json
import os
from pathlib import Path

from ray.tune.schedulers import ASHAScheduler, TrialScheduler


class ResumableASHA(ASHAScheduler):
    """:class:`ray.tune.schedulers.ASHAScheduler` that keeps its rungs in ``state_path``."""

    def __init__(self, state_path, **kwargs):
        super().__init__(**kwargs)
        self.state_path = str(state_path)
        self.stopped: set[str] = set()  # the trials this scheduler pruned
        self._loaded = False

    def _load(self):
        if self._loaded:
            return
        self._loaded = True
        path = Path(self.state_path)
        if not path.exists():
            return
        state = json.loads(path.read_text())
        for bracket, saved in zip(self._brackets, state["brackets"]):
            for (milestone, recorded), (saved_milestone, values) in zip(bracket._rungs, saved):
                if float(saved_milestone) != float(milestone):
                    raise ValueError(f"{path}: rung {saved_milestone} where the scheduler has "
                                     f"{milestone} (another search's state?)")
                recorded.update(values)
        self.stopped = set(state["stopped"])
        self._num_stopped = int(state["num_stopped"])

    def _save(self):
        path = Path(self.state_path)
        path.parent.mkdir(parents=True, exist_ok=True)
        state = {"brackets": [[[m, dict(r)] for m, r in b._rungs] for b in self._brackets],
                 "stopped": sorted(self.stopped), "num_stopped": self._num_stopped}
        tmp = path.with_suffix(path.suffix + ".tmp")
        tmp.write_text(json.dumps(state, indent=1))
        os.replace(tmp, path)

    def on_trial_add(self, tune_controller, trial):
        self._load()
        super().on_trial_add(tune_controller, trial)

    def on_trial_result(self, tune_controller, trial, result):
        self._load()
        if trial.trial_id in self.stopped:
            return TrialScheduler.STOP
        action = super().on_trial_result(tune_controller, trial, result)
        if action == TrialScheduler.STOP and result.get(self._time_attr, 0) < self._max_t:
            self.stopped.add(trial.trial_id)
        self._save()
        return action

    def on_trial_complete(self, tune_controller, trial, result):
        self._load()
        super().on_trial_complete(tune_controller, trial, result)
        self._save()
