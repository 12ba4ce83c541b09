"""SHA-256 manifest of the shipped agents (``agents/pretrained/MANIFEST.sha256``).

One line per file, ``<sha256>  <path relative to agents/pretrained>``, the format of
``sha256sum``: ``cd agents/pretrained && sha256sum -c MANIFEST.sha256`` checks it without Python.
Every zip under ``agents/pretrained`` (``seeds/`` included) is listed, and the record beside a
zip (``<name>.json``, which can change how the agent acts: a residual agent's base) with it;
:func:`verify` refuses a shipped file whose bytes differ from its line, or that has no line.
"""
from __future__ import annotations

import hashlib
from pathlib import Path

from . import PRETRAINED
MANIFEST_NAME = "MANIFEST.sha256"


class ManifestError(ValueError):
    """A shipped agent file does not match the manifest."""


def sha256(path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for chunk in iter(lambda: f.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


def shipped_files(root=PRETRAINED) -> list[Path]:
    """Every agent zip under ``root`` and the record beside each (``<name>.json``), sorted."""
    zips = list(Path(root).rglob("*.zip"))
    records = [z.with_suffix(".json") for z in zips if z.with_suffix(".json").is_file()]
    return sorted(zips + records)


def read_manifest(root=PRETRAINED) -> dict[str, str]:
    """{relative path: sha256} of ``root``'s manifest ({} if it has none)."""
    path = Path(root) / MANIFEST_NAME
    if not path.is_file():
        return {}
    out = {}
    for n, line in enumerate(path.read_text().splitlines(), 1):
        digest, sep, name = line.partition("  ")
        if not sep or len(digest) != 64:
            raise ManifestError(f"{path}:{n}: {line!r} is not '<sha256>  <path>'")
        out[name] = digest
    return out


def write_manifest(root=PRETRAINED) -> Path:
    """(Re)write ``root``'s manifest from the files now there; returns its path."""
    root = Path(root)
    lines = [f"{sha256(p)}  {p.relative_to(root).as_posix()}" for p in shipped_files(root)]
    path = root / MANIFEST_NAME
    path.write_text("\n".join(lines) + "\n")
    return path


def is_shipped(path, root=PRETRAINED) -> bool:
    """Whether ``path`` lies under ``root`` (a shipped agent's place)."""
    try:
        Path(path).resolve().relative_to(Path(root).resolve())
    except ValueError:
        return False
    return True


def verify(path, root=PRETRAINED) -> str:
    """The sha256 of the shipped file ``path``, checked against ``root``'s manifest;
    ``ManifestError`` naming the file when it is not listed or its bytes differ."""
    path = Path(path).resolve()
    name = path.relative_to(Path(root).resolve()).as_posix()
    listed = read_manifest(root).get(name)
    if listed is None:
        raise ManifestError(f"{path} is not listed in {Path(root) / MANIFEST_NAME}; a shipped "
                            "agent must be (python -m agents.pretrained.manifest --write after "
                            "shipping)")
    digest = sha256(path)
    if digest != listed:
        raise ManifestError(f"{path}: sha256 {digest} differs from the manifest's {listed} "
                            "(the file was changed or replaced; do not load it)")
    return digest


def main(argv=None) -> int:
    import argparse

    ap = argparse.ArgumentParser(description="Check (default) or rewrite the manifest of the "
                                             "shipped agents.")
    ap.add_argument("--write", action="store_true", help="rewrite it from the files now there")
    ap.add_argument("--root", default=str(PRETRAINED))
    args = ap.parse_args(argv)
    if args.write:
        print(write_manifest(args.root))
        return 0
    bad = []
    for p in shipped_files(args.root):
        try:
            verify(p, args.root)
        except ManifestError as err:
            bad.append(str(err))
    listed = read_manifest(args.root)
    missing = [n for n in listed if not (Path(args.root) / n).is_file()]
    for line in bad + [f"listed but absent: {n}" for n in missing]:
        print(line)
    print(f"{len(shipped_files(args.root))} files, {len(bad)} mismatched or unlisted, "
          f"{len(missing)} listed but absent")
    return 1 if bad or missing else 0


if __name__ == "__main__":
    raise SystemExit(main())
