"""The docs scripts (``docs/_scripts/<page>.py``) as modules for the tests: imported as
``docs._scripts.<page>`` from the repository root (``docs`` and ``docs/_scripts`` are namespace
packages; a script imports its sibling ``blocks`` relatively when imported so)."""
from __future__ import annotations

import importlib
import pathlib

ROOT = pathlib.Path(__file__).resolve().parents[1]


def docs_script(page: str):
    """The module of ``docs/_scripts/<page>.py``."""
    return importlib.import_module(f"docs._scripts.{page}")
