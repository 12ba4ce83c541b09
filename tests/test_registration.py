"""Which forms register the IDs: ``import tss_gym``, or the module form
``gym.make("tss_gym:tss_gym/<ID>")`` (Gymnasium imports the module before the lookup). Gymnasium
1.x loads no plugin entry points, so the bare ID without the import is not found. Each case runs
in a fresh interpreter (this one has imported tss_gym already)."""
from __future__ import annotations

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _run(code: str) -> str:
    out = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True,
                         timeout=300)
    assert out.returncode == 0, out.stderr
    return out.stdout.strip()


def test_the_module_form_registers_the_ids_without_the_import():
    assert _run("import gymnasium as gym; "
                "print(gym.make('tss_gym:tss_gym/Libration-A-v0').spec.id)") == \
        "tss_gym/Libration-A-v0"


def test_the_bare_id_needs_the_import():
    assert _run("import gymnasium as gym\n"
                "try:\n    gym.make('tss_gym/Libration-A-v0')\n"
                "except gym.error.NamespaceNotFound:\n    print('not found')\n") == "not found"
    assert _run("import gymnasium as gym, tss_gym; "
                "print(gym.make('tss_gym/Libration-A-v0').spec.id)") == "tss_gym/Libration-A-v0"
