"""Loads a docs script (``docs/_scripts/<name>.py``) as a module, the way
``python docs/_scripts/<name>.py`` sees it: its sibling ``blocks`` importable by that name."""
from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

SCRIPTS = Path(__file__).resolve().parents[1] / "docs" / "_scripts"


def _load(name: str, path: Path):
    spec = importlib.util.spec_from_file_location(name, path)
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    spec.loader.exec_module(module)
    return module


def load_script(name: str):
    """The module of ``docs/_scripts/<name>.py`` (``"blocks"``: the splicer itself)."""
    blocks = sys.modules.get("blocks")
    if blocks is None or Path(getattr(blocks, "__file__", "")) != SCRIPTS / "blocks.py":
        blocks = _load("blocks", SCRIPTS / "blocks.py")
    if name == "blocks":
        return blocks
    return _load(f"docs_script_{name}", SCRIPTS / f"{name}.py")
