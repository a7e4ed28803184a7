#!/usr/bin/env python3
"""Write the JSON Schema of every input-file kind to assets/schemas/KIND.schema.json (what
`run_sim.py schema KIND` prints), and the ``#:schema`` line at the top of every shipped file
of each kind, for TOML editors (Taplo, Even Better TOML). ``--check``: change nothing, exit 1
if a file is not what this would write (tests/test_schemas.py runs it)."""

from __future__ import annotations

import json
import os
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from sim_core.schemas import KINDS, json_schema  # noqa: E402

SCHEMAS_DIR = ROOT / "assets" / "schemas"


def schema_path(kind: str) -> Path:
    return SCHEMAS_DIR / f"{kind}.schema.json"


def schema_text(kind: str) -> str:
    return json.dumps(json_schema(kind), indent=2) + "\n"


def directive(kind: str, toml_path: Path) -> str:
    """The first line of a shipped file: its schema, relative to the file."""
    return f"#:schema {Path(os.path.relpath(schema_path(kind), toml_path.parent)).as_posix()}"


def shipped_files():
    """(kind, path) of every shipped input file."""
    for kind in KINDS.values():
        for pattern in kind.shipped:
            for path in sorted(ROOT.glob(pattern)):
                yield kind.name, path


def with_directive(kind: str, path: Path) -> str:
    lines = path.read_text().splitlines(keepends=True)
    if lines and lines[0].startswith("#:schema"):
        lines = lines[1:]
    return directive(kind, path) + "\n" + "".join(lines)


def main(argv=None):
    argv = sys.argv[1:] if argv is None else argv
    check = "--check" in argv
    stale = []
    wanted = {schema_path(k): schema_text(k) for k in KINDS}
    wanted.update({path: with_directive(kind, path) for kind, path in shipped_files()})
    for path, text in wanted.items():
        if path.is_file() and path.read_text() == text:
            continue
        stale.append(path.relative_to(ROOT).as_posix())
        if not check:
            path.parent.mkdir(parents=True, exist_ok=True)
            path.write_text(text)
    verb = "out of date" if check else "written"
    for name in stale:
        print(f"{verb}: {name}")
    return 1 if check and stale else 0


if __name__ == "__main__":
    sys.exit(main())
