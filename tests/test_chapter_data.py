"""The chapters' data travels with the repository (Binder clones nothing
else): every file in chapters/data is credited with its checksum and sits
beside its licence, and no notebook reads from outside the repository."""

import hashlib
import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT / "chapters" / "data"


def test_every_data_file_is_credited_with_its_checksum_and_licence():
    readme = (DATA / "README.md").read_text()
    listed = dict((path, digest) for digest, path in re.findall(r"^([0-9a-f]{64})  (\S+)$", readme, re.M))
    files = {p.relative_to(DATA).as_posix(): p for p in DATA.rglob("*")
             if p.is_file() and p.name != "README.md" and not p.name.startswith("LICENSE")}
    assert sorted(files) == sorted(listed)
    for rel, p in files.items():
        assert hashlib.sha256(p.read_bytes()).hexdigest() == listed[rel], rel
        assert f"| `{rel}` |" in readme, f"{rel} has no credits row"
        assert list(p.parent.glob("LICENSE-*.txt")), f"{rel} has no licence beside it"


def test_notebooks_read_nothing_outside_the_repository():
    sources = sorted((ROOT / "tools" / "notebooks").glob("*.py"))
    assert sources
    for src in sources:
        text = src.read_text()
        for bad in ("shared/data", '"shared"', 'Path("..")', "../"):
            assert bad not in text, f"{src.name} reads outside the repository ({bad!r})"
