"""Write a notebook from a percent-format Python script.

    .venv/bin/python tools/py2nb.py draft.py chapters/01-3d-basics.ipynb

Cells start at lines ``# %%`` (code) or ``# %% [markdown]`` (markdown; each
line's leading ``# `` is removed). ``# %% tags=["hide"]`` style metadata is
not supported: keep notebooks plain. The output has no outputs (ready to commit).
"""

from __future__ import annotations

import re
import sys

import nbformat

MARK = re.compile(r"^# %%( \[markdown\])?\s*$")


def convert(text: str) -> nbformat.NotebookNode:
    cells, kind, lines = [], None, []

    def flush():
        body = "\n".join(lines).strip("\n")
        if kind is None or not body:
            return
        if kind == "markdown":
            body = "\n".join(re.sub(r"^# ?", "", ln) for ln in body.splitlines())
            cells.append(nbformat.v4.new_markdown_cell(body))
        else:
            cells.append(nbformat.v4.new_code_cell(body))

    for line in text.splitlines():
        m = MARK.match(line)
        if m:
            flush()
            kind, lines = ("markdown" if m.group(1) else "code"), []
        else:
            lines.append(line)
    flush()
    nb = nbformat.v4.new_notebook(cells=cells)
    nb.metadata["kernelspec"] = {"name": "python3", "display_name": "Python 3", "language": "python"}
    nb.metadata["language_info"] = {"name": "python"}
    return nb


def main(src: str, dst: str) -> None:
    with open(src, encoding="utf-8") as f:
        nb = convert(f.read())
    nbformat.validate(nb)
    nbformat.write(nb, dst)
    print(f"{dst}: {len(nb.cells)} cells")


if __name__ == "__main__":
    main(*sys.argv[1:])
