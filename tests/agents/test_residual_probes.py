"""studies.residual_probes: every probe's command is one train.py run that differs from the
common settings only where the probe says, and the committed record is those runs'."""
from __future__ import annotations

import json

from studies import residual_probes as rp


def _hyperparams(cmd):
    i = cmd.index("--hyperparams")
    return dict(kv.split("=", 1) for kv in cmd[i + 1:] if "=" in kv)


def test_each_probe_is_the_common_run_with_its_change_and_the_warmup():
    from train import build_parser  # the script the commands name parses them

    for name in rp.PROBES:
        cmd = rp.probe_command(name)
        args = build_parser().parse_args(cmd)
        assert (args.env, args.algo, args.seed, args.timesteps) == (
            rp.ENV_ID, rp.ALGO, 0, rp.STEPS)
        assert _hyperparams(cmd)["warmup_steps"] == str(rp.WARMUP)
        assert args.out.endswith(f"residual_probes/{name}")
        assert args.eval_freq == (57_440 if name == "whole_episodes" else 65_536)
    assert _hyperparams(rp.probe_command("gamma1_lr1e-4"))["gamma"] == "1.0"


def test_the_committed_record_holds_every_probe_from_step_zero():
    data = json.loads(rp.DATA.read_text())
    assert set(data["probes"]) == set(rp.PROBES)
    for name, p in data["probes"].items():
        assert p["command"] == "python train.py " + " ".join(rp.probe_command(name)).replace(
            str(rp.ROOT) + "/", "")
        assert p["curve"][0][0] == 0 and p["num_timesteps"] >= rp.STEPS
        # the actor is frozen until the warm-up ends: the policy, and its cost, do not move
        assert len({c for s, c in p["curve"] if s < rp.WARMUP}) == 1
