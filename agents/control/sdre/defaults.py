"""SDRE's defaults where a protocol chooses among them: the grid of prescribed degrees of
stability that the benchmark tunes on validation episodes."""

#: prescribed degrees of stability tried for the benchmark's ``sdre_tuned``, in multiples of omega0
ALPHA_GRID = (0.0, 0.02, 0.05, 0.1, 0.2)
