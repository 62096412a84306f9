"""The book's Python blocks run as written: every ```python block of docs/*.md (but
docs/python.md's example, which python/tests/test_readme.py runs, and blocks marked
```python,ignore, whose page names the test that makes the same calls), each in a fresh
interpreter in a folder whose `out/fmu` holds the exported FMUs, as the book's commands leave
it."""

import re
import subprocess
import sys
from pathlib import Path

import pytest

DOCS = Path(__file__).resolve().parents[2] / "docs"


def blocks():
    """(page, first line, code) of every ```python block in the book, and the marked ones."""
    run, ignored = [], []
    for page in sorted(DOCS.glob("*.md")):
        text = page.read_text()
        for m in re.finditer(r"^```(python[^\n]*)\n(.*?)^```", text, re.S | re.M):
            line = text[: m.start()].count("\n") + 1
            item = (page.name, line, m.group(2))
            (ignored if "ignore" in m.group(1).split(",")[1:] else run).append(item)
    return run, ignored


RUN, IGNORED = blocks()
CASES = [b for b in RUN if b[0] != "python.md"]


def test_the_book_has_the_blocks_this_test_expects():
    # python.md: exactly the example test_readme.py runs; fmus.md: the fmpy and libcosim calls
    assert [b[0] for b in RUN].count("python.md") == 1
    assert sum(b[0] == "fmus.md" for b in CASES) >= 4
    # an ignored block must say on its page which test makes its calls
    for page, line, _ in IGNORED:
        after = (DOCS / page).read_text().splitlines()[line:]
        assert any("tests/python/test_" in s for s in after[:40]), (page, line)


@pytest.mark.parametrize("page,line,code", CASES, ids=[f"{p}:{n}" for p, n, _ in CASES])
def test_a_book_block_runs(page, line, code, fmu_dir, tmp_path):
    (tmp_path / "out").mkdir()
    (tmp_path / "out" / "fmu").symlink_to(fmu_dir.resolve())
    r = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, capture_output=True,
                       text=True, timeout=300)
    assert r.returncode == 0, f"docs/{page}:{line}\n{r.stdout[-2000:]}\n{r.stderr[-3000:]}"
    assert r.stdout.strip(), "every block prints what it computed"
