"""Which code made a run: the git commit at its start and end (``-dirty`` with local edits)."""
from __future__ import annotations

import subprocess
import time
from pathlib import Path

def git_commit(cwd=None) -> str | None:
    try:
        sha = subprocess.run(["git", "rev-parse", "HEAD"], cwd=cwd or Path(__file__).parent,
                             capture_output=True, text=True, timeout=10).stdout.strip()
        dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"],
                               cwd=cwd or Path(__file__).parent, capture_output=True, text=True,
                               timeout=10).stdout.strip()
        return (sha + ("-dirty" if dirty else "")) if sha else None
    except Exception:
        return None


def _commit_before(when: str, cwd=None) -> str | None:
    """The commit that was HEAD of the current branch at ISO time ``when`` (local clock)."""
    try:
        return subprocess.run(["git", "log", "-1", f"--before={when}", "--format=%H"],
                              cwd=cwd or Path(__file__).parent, capture_output=True, text=True,
                              timeout=10).stdout.strip() or None
    except Exception:
        return None


def _iso_minus(when: str, seconds: float) -> str:
    t = time.mktime(time.strptime(when, "%Y-%m-%dT%H:%M:%S")) - float(seconds)
    return time.strftime("%Y-%m-%dT%H:%M:%S", time.localtime(t))
