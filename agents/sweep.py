"""``python -m agents.sweep ...``: the benchmark's training sweep (:mod:`agents.rl.sweep`)."""
from agents.rl.sweep import main

if __name__ == "__main__":
    raise SystemExit(main())
