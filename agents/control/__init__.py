"""Controllers: the SDRE baseline (:mod:`.sdre`: controller, Riccati solver, compiled
factorization, the SB3-style policy), the reference baselines (:mod:`.baselines`) and the
solver baselines (:mod:`.mpc`: MPC and the open-loop optimum, CasADi). They use the task
contract only and import nothing of evaluation, the RL side or the benchmark."""
