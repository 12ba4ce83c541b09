"""The solver baselines on the generated equations (CasADi, the ``control`` extra):
:mod:`.optimal` (the open-loop optimum of an episode, the shooting NLP), :mod:`.mpc`
(``MPCPolicy``, the same NLP over a receding horizon) and :mod:`.defaults`. Importing this
package needs no casadi; building a problem does."""
