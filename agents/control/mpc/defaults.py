"""MPC's defaults where a protocol chooses among them, and the solver outcomes it counts."""

#: MPC horizons (control intervals) the benchmark tries on validation episodes; one value: no tuning
DEFAULT_MPC_HORIZON = (30, 60)
#: the benchmark protocol's least number of validation episodes per horizon, the target that the
#: report measures the committed tuning against (``agents.benchmark.report.mpc_protocol_shortfall``)
PROTOCOL_MPC_VALIDATION_EPISODES = 3
#: validation episodes per horizon (``--mpc-validation-episodes``' default): the protocol's
DEFAULT_MPC_VALIDATION_EPISODES = PROTOCOL_MPC_VALIDATION_EPISODES
#: MPC solver outcomes counted per episode (``MPCPolicy.stats``)
MPC_COUNTS = ("solved", "acceptable", "failed", "retry_cold", "fallback_shift", "fallback_sdre")
