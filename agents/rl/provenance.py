"""Which code made a run: the git commit at its start and end (``-dirty`` with local edits)."""
from __future__ import annotations

import subprocess
import time
from pathlib import Path

def git_commit_or_reason(cwd=None) -> tuple[str | None, str | None]:
    """(commit, None), ``commit`` with ``-dirty`` where tracked files have local edits; or (None,
    why git could not tell: not installed, not a repository, a timeout)."""
    where = cwd or Path(__file__).parent
    try:
        head = subprocess.run(["git", "rev-parse", "HEAD"], cwd=where, capture_output=True,
                              text=True, timeout=10)
        if head.returncode != 0:
            return None, f"git rev-parse failed: {head.stderr.strip() or head.returncode}"
        dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"],
                               cwd=where, capture_output=True, text=True, timeout=10)
    except (OSError, subprocess.SubprocessError) as err:
        return None, f"git unavailable: {type(err).__name__}: {err}"
    sha = head.stdout.strip()
    return sha + ("-dirty" if dirty.stdout.strip() else ""), None


def git_commit(cwd=None) -> str | None:
    """The commit of :func:`git_commit_or_reason`, or None (the reason is lost: records use
    :func:`git_commit_or_reason`)."""
    return git_commit_or_reason(cwd)[0]


def _commit_before(when: str, cwd=None) -> str | None:
    """The commit that was HEAD of the current branch at ISO time ``when`` (local clock)."""
    try:
        return subprocess.run(["git", "log", "-1", f"--before={when}", "--format=%H"],
                              cwd=cwd or Path(__file__).parent, capture_output=True, text=True,
                              timeout=10).stdout.strip() or None
    except (OSError, subprocess.SubprocessError):
        return None  # the caller records that the commit is unknown


def _iso_minus(when: str, seconds: float) -> str:
    t = time.mktime(time.strptime(when, "%Y-%m-%dT%H:%M:%S")) - float(seconds)
    return time.strftime("%Y-%m-%dT%H:%M:%S", time.localtime(t))
