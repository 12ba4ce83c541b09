"""The benchmark's CSV: one row per (task, policy, training seed, test episode), its columns
(:data:`COLUMNS`; a file of fewer, older columns still loads and is extended), and the lock under
which evaluations in several processes append to one file."""
from __future__ import annotations

import csv
import fcntl
import os
from pathlib import Path

from ..control.mpc.defaults import MPC_COUNTS
from ..control.sdre.controller import GAIN_ROUTES

#: route columns of SDRE rows (``agents.control.sdre.controller.GAIN_ROUTES``, prefixed ``route_``)
ROUTE_NAMES = tuple(GAIN_ROUTES)

COLUMNS = (["task", "algo", "seed", "episode", "episode_seed", "cost", "success", "terminated",
            "termination", "steps", "final_angle_deg", "sdre_alpha"]
           + [f"route_{r}" for r in ROUTE_NAMES]
           # appended later (an older CSV without them still loads and is extended):
           # the solver baselines' status, warm start, IPOPT iterations and time (s, episode)
           + ["solver_status", "warm_start", "solver_iterations", "solver_s", "mpc_horizon"]
           + [f"mpc_{k}" for k in MPC_COUNTS]
           # the class a learned run trained (an sb3-contrib successor of SAC where the task's
           # yaml entry names one; blank in rows written before the column: the algo's own)
           + ["algo_class"]
           # MPC's terminal climber deceleration (m/s^2; blank: no such constraint)
           + ["mpc_climber_brake"]
           # MPCPolicy.RULES of the horizon problem's formulation (blank: before the column)
           + ["mpc_rules"]
           # the tuned PD's multiples of the default proportional and derivative gains
           + ["pd_kp_scale", "pd_kd_scale"])



def read_rows(csv_path) -> list[dict]:
    """The CSV's rows (strings as written), [] if there is no file."""
    p = Path(csv_path)
    if not p.exists():
        return []
    with p.open(newline="") as f:
        return list(csv.DictReader(f))


def _upgrade_header(p: Path) -> None:
    """Rewrite a CSV written before the last columns of :data:`COLUMNS` existed (its header a
    prefix of them) with the full header, the new columns empty; other headers raise."""
    with p.open(newline="") as f:
        header = next(csv.reader(f), [])
    if header == list(COLUMNS):
        return
    if header != list(COLUMNS[:len(header)]):
        raise ValueError(f"{p}: its columns {header} are not a prefix of agents.benchmark.store.COLUMNS")
    _rewrite(p, read_rows(p))


def _rewrite(p: Path, rows: list[dict]) -> None:
    """Write ``rows`` as the whole CSV with the full header (through a temporary file)."""
    tmp = p.with_name(f"{p.name}.{os.getpid()}.tmp")
    with tmp.open("w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=COLUMNS, extrasaction="ignore")
        w.writeheader()
        for r in rows:
            w.writerow({k: r.get(k) or "" for k in COLUMNS})
    os.replace(tmp, p)


class csv_lock:
    """An exclusive lock on ``CSV.lock`` beside the CSV: evaluations of other tasks may append
    to the same CSV from other processes (``--mpc-tasks`` split over processes)."""

    def __init__(self, csv_path):
        self.path = Path(str(csv_path) + ".lock")

    def __enter__(self):
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._f = self.path.open("a")
        fcntl.flock(self._f, fcntl.LOCK_EX)
        return self

    def __exit__(self, *exc):
        fcntl.flock(self._f, fcntl.LOCK_UN)
        self._f.close()


def append_rows(csv_path, rows: list[dict]) -> None:
    """Append rows (missing columns left empty); writes the header for a new file and extends
    the header of a file written with fewer columns (``_upgrade_header``); under
    :class:`csv_lock`."""
    p = Path(csv_path)
    p.parent.mkdir(parents=True, exist_ok=True)
    with csv_lock(p):
        new = not p.exists() or p.stat().st_size == 0
        if not new:
            _upgrade_header(p)
        with p.open("a", newline="") as f:
            w = csv.DictWriter(f, fieldnames=COLUMNS, extrasaction="raise")
            if new:
                w.writeheader()
            for r in rows:
                w.writerow({k: ("" if r.get(k) is None else r.get(k, "")) for k in COLUMNS})


def remove_rows(csv_path, task: str, algo: str) -> int:
    """Remove the rows of ``(task, algo)`` from the CSV (under :class:`csv_lock`); returns how
    many were removed. For results made stale by a change of configuration (e.g. MPC rows of
    another horizon), which ``evaluate`` refuses to mix with new ones."""
    p = Path(csv_path)
    with csv_lock(p):
        rows = read_rows(p)
        keep = [r for r in rows if not (r["task"] == task and r["algo"] == algo)]
        _rewrite(p, keep)
    return len(rows) - len(keep)


def _done_keys(rows) -> set:
    return {(r["task"], r["algo"], int(r["seed"])) for r in rows}


def mpc_config(policy) -> dict:
    """The columns of an MPC row that say which MPC made it: horizon, climber constraint and the
    formulation's version (``MPCPolicy.RULES``)."""
    return {"mpc_horizon": policy.horizon,
            "mpc_climber_brake": "" if policy.climber_brake is None else policy.climber_brake,
            "mpc_rules": policy.RULES}


def _mpc_config_key(row: dict) -> tuple:
    """(horizon, climber brake, rules) of a CSV row or of :func:`mpc_config`, as numbers (blank:
    ``''``), so that a row read back compares equal to the config that wrote it."""
    def number(v, kind):
        return "" if v in ("", None) else kind(float(v))
    return (number(row.get("mpc_horizon"), int), number(row.get("mpc_climber_brake"), float),
            number(row.get("mpc_rules"), int))
