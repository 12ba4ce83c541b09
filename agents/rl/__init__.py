"""The RL side: training PPO / SAC agents on the tss-gym tasks and sweeping them.

- :mod:`.hyperparams` (``hyperparams.yaml`` beside it: read, merged, SB3 arguments),
  :mod:`.zoo` (rl-baselines3-zoo's files generated from it);
- :mod:`.config` (:class:`TrainConfig`, the record of a run), :mod:`.training` (the loop),
  :mod:`.vec` (the vector env), :mod:`.sb3_vec` (SB3's adapter of the batched env),
  :mod:`.checkpoints` (resume), :mod:`.monitor` (learning time, held-out cost during training),
  :mod:`.provenance` (git commits), :mod:`.ship` (into ``agents/pretrained/``);
- :mod:`.sweep` (Ray Tune trials; ``python -m agents.sweep``).

``python -m agents.rl ship RUN_DIR`` / ``python -m agents.rl write-zoo``. Imports the controllers
and the evaluation, never the benchmark.
"""
