"""book.toml: all chapters and appendices with the book's own titles and
pages; 'ready' means notebook, library modules and exercises are all in."""

import importlib
import re
from pathlib import Path

import pytest

from toon3d import book

ROOT = Path(__file__).resolve().parents[1]
BOOK_TEXT = ROOT.parent / "shared" / "book"
BOOK = book.load()


def contents_page():
    """{'1': ('3D basics', 1), ..., 'A': (...)} from the book's 'Contents at a glance'."""
    texts = sorted(BOOK_TEXT.glob("*.txt"))
    assert texts, f"the book's text is missing from {BOOK_TEXT}"
    text = texts[0].read_text(encoding="utf-8")
    glance = text[text.index("Contents at a glance"):text.index("Contents in summary")]
    found = {}
    for m in re.finditer(r"(Chapter|Appendix) (\w+): (.+?)\t(\d+)", glance):
        found[m.group(2)] = (m.group(3).strip(), int(m.group(4)))
    return found


def test_every_chapter_and_appendix_with_the_books_title_and_page():
    contents = contents_page()
    assert len(contents) == 21
    assert [c.number for c in BOOK.chapters] == [str(i) for i in range(1, 19)] + ["A", "B", "C"]
    for c in BOOK.chapters:
        assert (c.title, c.page) == contents[c.number]


def test_slugs_and_notebook_paths():
    for c in BOOK.chapters:
        prefix = c.number.zfill(2) if c.number.isdigit() else c.number
        assert re.fullmatch(rf"chapters/{prefix}-[a-z0-9-]+\.ipynb", c.notebook), c.notebook


@pytest.mark.parametrize("chapter", BOOK.chapters, ids=lambda c: c.slug)
def test_status_matches_what_exists(chapter):
    notebook = ROOT / chapter.notebook
    if chapter.ready:
        assert notebook.is_file(), f"{chapter.notebook} is ready but missing"
        for m in chapter.modules:
            importlib.import_module(f"toon3d.{m}")
        for e in chapter.exercises:
            assert (ROOT / e.solution).is_file(), e.solution
            assert (ROOT / e.notebook).is_file(), e.notebook
    else:
        assert not notebook.exists(), f"{chapter.notebook} exists but the chapter is planned"
        for e in chapter.exercises:
            assert not (ROOT / e.notebook).exists(), f"{e.notebook} published for a planned chapter"


def test_exercise_ids_unique_and_points_positive():
    ids = [e.id for e in BOOK.exercises]
    assert len(ids) == len(set(ids))
    for e in BOOK.exercises:
        assert e.id.startswith(e.chapter.zfill(2) + "-"), e.id
        assert e.functions and all(f.points > 0 for f in e.functions)


def test_chapter_one_is_ready():
    assert BOOK.chapter("1").ready


def test_bad_status_is_rejected(tmp_path):
    text = re.sub(r'^status = "ready"', 'status = "done"', (ROOT / "book.toml").read_text(),
                  count=1, flags=re.M)
    (tmp_path / "book.toml").write_text(text)
    with pytest.raises(ValueError, match=r"status must be one of \('ready', 'planned'\); got 'done'"):
        book.load.__wrapped__(tmp_path / "book.toml")
