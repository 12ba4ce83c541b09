"""``python -m agents.benchmark evaluate | tune-mpc | remove | report``."""
from .cli import main

if __name__ == "__main__":
    raise SystemExit(main())
