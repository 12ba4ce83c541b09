"""The sweep on a Ray cluster (``--address``): a head started here (``ray start --head``, one CPU,
its own temporary directory and ports), one tiny trial run through it, the head always stopped.

Only this test's head is stopped (its process group is killed): ``ray stop`` would stop every
Ray on the machine. It runs when ``TSS_GYM_TEST_CLUSTER=1`` (marker ``cluster``): starting a head,
a driver and a worker took over a minute on a loaded two-core machine, more than a test of the
default suite may."""
from __future__ import annotations

import json
import os
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import pytest

pytest.importorskip("ray.tune", reason="the sweep extra (ray[tune]) is not installed")

from agents.evaluation import seeds  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
ENV = "tss_gym/Libration-A-v0"


def _free_ports(n: int) -> list[int]:
    socks = [socket.socket() for _ in range(n)]
    try:
        for s in socks:
            s.bind(("127.0.0.1", 0))
        return [s.getsockname()[1] for s in socks]
    finally:
        for s in socks:
            s.close()


def _stop(proc: subprocess.Popen, timeout: float = 30.0):
    """SIGTERM the head (it shuts its processes down), then SIGKILL what is left of its group."""
    if proc.poll() is None:
        os.killpg(proc.pid, signal.SIGTERM)
        try:
            proc.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            pass
    try:
        os.killpg(proc.pid, signal.SIGKILL)
    except ProcessLookupError:
        pass
    proc.wait(timeout=timeout)


@pytest.mark.cluster
@pytest.mark.skipif(os.environ.get("TSS_GYM_TEST_CLUSTER") != "1",
                    reason="starts a Ray head (over a minute on a loaded machine): "
                           "TSS_GYM_TEST_CLUSTER=1 runs it")
def test_a_sweep_runs_on_a_ray_cluster_through_its_address(tmp_path):
    port, client_port, agent_port = _free_ports(3)
    temp = tempfile.mkdtemp(prefix="rayh", dir="/tmp")  # short: Ray's socket paths must fit
    env = {**os.environ, "PYTHONPATH": str(ROOT), "RAY_worker_niceness": "0"}
    log = tmp_path / "head.log"
    ray_cli = Path(sys.executable).with_name("ray")
    with open(log, "w") as sink:
        head = subprocess.Popen(
            [str(ray_cli), "start", "--head", "--block", f"--port={port}", "--num-cpus=1",
             "--node-ip-address=127.0.0.1", f"--temp-dir={temp}", "--include-dashboard=false",
             f"--ray-client-server-port={client_port}",
             f"--dashboard-agent-listen-port={agent_port}", "--disable-usage-stats"],
            cwd=ROOT, env=env, stdout=sink, stderr=subprocess.STDOUT, start_new_session=True)
    try:
        deadline = time.time() + 60
        while "Ray runtime started" not in log.read_text():
            if head.poll() is not None or time.time() > deadline:
                pytest.fail("the Ray head did not start: " + log.read_text()[-3000:])
            time.sleep(0.2)
        out = tmp_path / "sweep"
        done = subprocess.run(
            [sys.executable, "-m", "agents.sweep", "--env", ENV, "--algo", "ppo", "--seeds", "3",
             "--timesteps", "256", "--validation-episodes", "2", "--address", f"127.0.0.1:{port}",
             "--env-kwargs", "episode_steps=12", "--hyperparams", "n_envs=4", "n_steps=16",
             "batch_size=32", "n_epochs=1", "eval_freq=0", "policy_kwargs.net_arch=[8]",
             "--out", str(out)], cwd=ROOT, env=env, capture_output=True, text=True, timeout=180)
        assert done.returncode == 0, done.stdout[-2000:] + done.stderr[-3000:]
        (trial,) = json.loads((out / "sweep.json").read_text())["trials"]
        assert trial["status"] == "finished" and trial["error"] is None
        assert trial["seed"] == 3 and trial["num_timesteps"] >= 256 and trial["cpu_s"] > 0
        val = json.loads((Path(trial["run_dir"]) / "validation.json").read_text())
        assert val["first_seed"] == seeds.VALIDATION.start and len(val["costs"]) == 2
        # the trial ran on this head: its worker logs are in the head's temporary directory
        workers = list(Path(temp).glob("session_*/logs/worker-*"))
        assert workers, sorted(p.name for p in Path(temp).glob("session_*/logs/*"))[:50]
    finally:
        _stop(head)
        shutil.rmtree(temp, ignore_errors=True)
