"""``python -m agents.benchmark evaluate | tune-mpc | ship | remove | report``."""
from .cli import main

if __name__ == "__main__":
    raise SystemExit(main())
