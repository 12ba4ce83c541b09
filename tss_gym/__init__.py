"""tss-gym: libration control of a tethered satellite system (two-piece dumbbell).

``import tss_gym`` registers the environment IDs with Gymnasium (see :data:`ENV_IDS`);
``gym.make("tss_gym:tss_gym/Libration-A-v0")`` imports this module first and so works without it.
"""
from .params import TSSParams

__version__ = "0.1.0"

#: Registered ID -> (entry point, formulation): the ten ``-v0`` IDs, then the later versions of
#: :data:`VERSION_KWARGS`, every ``-v1`` before the ``-v2`` (their registrations add those
#: kwargs, :data:`ID_KWARGS`).
ENV_IDS = {
    f"tss_gym/{task}-{f}-v0": (f"tss_gym.envs.{module}:{cls}", f)
    for task, module, cls in (("Libration", "libration", "LibrationEnv"),
                              ("ClimberTransit", "climber_transit", "ClimberTransitEnv"),
                              ("ClimberTransfer", "climber_transfer", "ClimberTransferEnv"),
                              ("FullOrbit", "full_orbit", "FullOrbitEnv"),
                              ("Suppression", "suppression", "SuppressionEnv"))
    for f in ("A", "C")
}

#: What each later version of a task changes over the version before it: ``VERSION_KWARGS[task]
#: [n - 1]`` are the kwargs that ``-v<n>`` adds to ``-v<n-1>``'s (the same env class; the older
#: IDs stay registered and unchanged, ``docs/envs.md``, "Versions"). ``-v1``: Suppression observes
#: the episode clock (its cost weight exp(2 alpha t) makes the cost to come depend on t);
#: FullOrbit ends at the circular tasks' angle bound, 60 deg
#: (``tss_gym.envs.task.DEFAULT_ANGLE_BOUND``, kept here so that registering imports no env
#: module; ``tests/envs/test_v1.py`` checks it). ClimberTransfer ``-v1`` and FullOrbit ``-v2``:
#: a step whose free climber is outside the tether at an RK4 stage fails on every route
#: (``EpisodeRules.climber_stage_check``; ``tests/envs/test_climber_limit_routes.py``).
VERSION_KWARGS = {"FullOrbit": ({"angle_bound": 1.0471975511965976},
                                {"climber_stage_check": True}),
                  "Suppression": ({"observe_clock": True},),
                  "ClimberTransfer": ({"climber_stage_check": True},)}
#: What a task's ``-v1`` changes over its ``-v0`` (the first entry of :data:`VERSION_KWARGS`).
V1_KWARGS = {task: dict(versions[0]) for task, versions in VERSION_KWARGS.items()}

#: Registered ID -> its registration's kwargs beyond the formulation (empty for the ``-v0`` IDs).
ID_KWARGS = {env_id: {} for env_id in ENV_IDS}
for _n in range(1, 1 + max(len(v) for v in VERSION_KWARGS.values())):
    for _task, _versions in VERSION_KWARGS.items():
        if _n <= len(_versions):
            for _f in ("A", "C"):
                ENV_IDS[f"tss_gym/{_task}-{_f}-v{_n}"] = ENV_IDS[f"tss_gym/{_task}-{_f}-v0"]
                ID_KWARGS[f"tss_gym/{_task}-{_f}-v{_n}"] = {
                    **ID_KWARGS[f"tss_gym/{_task}-{_f}-v{_n - 1}"], **_versions[_n - 1]}

#: Robust variant ID -> (entry point, formulation, extra kwargs): each task of :data:`ENV_IDS`
#: with the truth drawn anew at each reset, sensor noise, a one-step action delay, actuator lag,
#: a disturbance torque, Earth's J2 in the true model and the slack rule (``docs/envs.md``, "Robust variants"). Single env only.
ROBUST_IDS: dict = {}

#: The robust variants' options (SI units; observation-noise stds in observation units).
ROBUST_OPTIONS = {
    # relative half-ranges of the truth around the nominal parameters, uniform per reset
    "randomize": {"m_A": 0.1, "m_B": 0.5, "m_D": 0.1, "tether_length": 0.05},
    "action_delay": 1,          # steps: the torque lands one control interval (240 s) late
    "actuator_lag": 60.0,       # s, first-order lag of the torque actuators
    "disturbance_std": 1.0e4,   # N*m, Ornstein-Uhlenbeck torque on each angle (1% of 1 MN*m) ...
    "disturbance_tau": 3600.0,  # s, ... correlated over an hour
    "slack_terminates": True,   # a slack tether segment ends the episode
    "j2": 1.08263e-3,           # Earth's J2 in the true model (tss_gym.params.EARTH_J2)
}
#: Observation noise of the robust variants by observation name (the others are noiseless):
#: 5e-4 rad (0.03 deg) on the angles, 5e-4 omega0 on their rates, 0.5 km on the climber's
#: position and 5 m/s-class noise on its rate, 43 m on the orbit radius.
ROBUST_OBS_NOISE = {
    "theta1/0.1": 5e-3, "theta2/0.1": 5e-3,
    "theta1_dot/(0.1 omega0)": 5e-3, "theta2_dot/(0.1 omega0)": 5e-3,
    "2 l1/L - 1": 1e-4, "l1_dot/(omega0 1000 km)": 5e-3,
    "r/r0 - 1": 1e-6, "r_dot/(r0 omega0)": 1e-5, "nu_dot/omega0 - 1": 1e-5,
}
#: The observation names of each task (the robust noise applies to those it lists).
_OBS_NAMES = {
    "Libration": ("theta1/0.1", "theta2/0.1", "theta1_dot/(0.1 omega0)", "theta2_dot/(0.1 omega0)"),
    "ClimberTransit": ("theta1/0.1", "theta2/0.1", "theta1_dot/(0.1 omega0)",
                       "theta2_dot/(0.1 omega0)", "2 l1/L - 1", "l1_dot/(omega0 1000 km)"),
    "FullOrbit": ("r/r0 - 1", "theta1/0.1", "theta2/0.1", "2 l1/L - 1", "r_dot/(r0 omega0)",
                  "nu_dot/omega0 - 1", "theta1_dot/(0.1 omega0)", "theta2_dot/(0.1 omega0)",
                  "l1_dot/(omega0 1000 km)"),
}
_OBS_NAMES.update(Suppression=_OBS_NAMES["Libration"], ClimberTransfer=_OBS_NAMES["ClimberTransit"])


def robust_kwargs(task: str) -> dict:
    """The robust options of ``tss_gym/Robust<task>-<F>-v<n>`` (``task``: e.g. ``'Libration'``;
    the variant of a later version also has that ID's :data:`ID_KWARGS`)."""
    names = _OBS_NAMES[task]
    noise = {n: v for n, v in ROBUST_OBS_NOISE.items() if n in names}
    return {**ROBUST_OPTIONS, "randomize": dict(ROBUST_OPTIONS["randomize"]), "obs_noise": noise}


for _env_id, (_entry, _f) in ENV_IDS.items():
    _task, _, _version = _env_id.split("/")[1].rsplit("-", 2)
    ROBUST_IDS[f"tss_gym/Robust{_task}-{_f}-{_version}"] = (
        _entry, _f, {**ID_KWARGS[_env_id], **robust_kwargs(_task)})

#: Episode length in orbits of the tasks whose horizon is not the default two orbits (kept here,
#: not imported from the task file, so that registering imports no dynamics);
#: ``tests/envs`` checks it against ``tss_gym.envs.suppression.SUPPRESSION_ORBITS``.
_ORBITS = {"SuppressionEnv": 10.0}


def register_envs() -> None:
    """Register the IDs (idempotent; also the ``gymnasium.envs`` entry point).

    The formulation is passed as the ``formulation`` kwarg. ``max_episode_steps`` is the default
    ``episode_steps`` (two orbits; ten for Suppression): Gymnasium's ``TimeLimit`` then agrees with the env's own
    truncation, and wrappers that read the time limit work (see ``TSSEnv`` for other horizons).
    ``vector_entry_point``: the native batched env
    (:mod:`tss_gym.envs.vector`), so ``gym.make_vec(ID, num_envs=N,
    vectorization_mode="vector_entry_point")`` steps all copies in one call.
    """
    import gymnasium as gym

    from .envs.task import DEFAULT_ORBITS, default_episode_steps

    for env_id, (entry_point, formulation) in ENV_IDS.items():
        if env_id not in gym.registry:
            cls = entry_point.split(":")[1]
            orbits = _ORBITS.get(cls, DEFAULT_ORBITS)
            steps = default_episode_steps(TSSParams.for_formulation(formulation).orbit_rate,
                                          orbits=orbits)
            gym.register(id=env_id, entry_point=entry_point,
                         kwargs={"formulation": formulation, **ID_KWARGS[env_id]},
                         max_episode_steps=steps,
                         vector_entry_point=f"tss_gym.envs.vector:{cls[:-3]}VectorEnv")
    for env_id, (entry_point, formulation, extra) in ROBUST_IDS.items():
        if env_id not in gym.registry:
            cls = entry_point.split(":")[1]
            steps = default_episode_steps(TSSParams.for_formulation(formulation).orbit_rate,
                                          orbits=_ORBITS.get(cls, DEFAULT_ORBITS))
            gym.register(id=env_id, entry_point=entry_point,
                         kwargs={"formulation": formulation, **extra}, max_episode_steps=steps)


register_envs()

__all__ = ["TSSParams", "ENV_IDS", "ID_KWARGS", "VERSION_KWARGS", "V1_KWARGS", "ROBUST_IDS",
           "register_envs"]
