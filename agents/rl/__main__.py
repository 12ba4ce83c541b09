"""``python -m agents.rl ship RUN_DIR [--from-checkpoint]`` ships a run into agents/pretrained/;
``python -m agents.rl write-zoo [--dir hyperparams]`` writes rl-zoo3's ``hyperparams/*.yml``."""
from __future__ import annotations

import argparse

from .ship import ship
from .zoo import ZOO_DIR, write_zoo


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description="ship a trained run into agents/pretrained/, or "
                                             "write rl-zoo3's hyperparams/*.yml")
    ap.add_argument("action", choices=["ship", "write-zoo"])
    ap.add_argument("run_dirs", nargs="*")
    ap.add_argument("--from-checkpoint", action="store_true")
    ap.add_argument("--dir", default=str(ZOO_DIR), help="write-zoo: output folder")
    a = ap.parse_args(argv)
    if a.action == "write-zoo":
        for p in write_zoo(a.dir):
            print(p)
    else:
        if not a.run_dirs:
            ap.error("ship: give at least one RUN_DIR")
        for d in a.run_dirs:
            print(ship(d, from_checkpoint=a.from_checkpoint))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
