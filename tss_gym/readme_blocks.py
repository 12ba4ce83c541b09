"""Transitional: the block splicer lives in ``docs/_scripts/blocks.py``."""
import importlib.util as _u
import pathlib as _p

_spec = _u.spec_from_file_location(
    "_docs_blocks", _p.Path(__file__).resolve().parents[1] / "docs" / "_scripts" / "blocks.py")
_mod = _u.module_from_spec(_spec)
_spec.loader.exec_module(_mod)
globals().update({k: v for k, v in vars(_mod).items() if not k.startswith("__")})
