"""The README's Python snippet prints the h/W = 0.1 rows of its "Robust vs minimal" table."""

import contextlib
import io
import os
import pathlib
import re

ROOT = pathlib.Path(__file__).resolve().parents[2]


def test_readme_snippet_reproduces_the_robust_vs_minimal_rows():
    readme = (ROOT / "README.md").read_text()
    python_section = readme[readme.index("## Python") :]
    snippet = re.search(r"```python\n(.*?)```", python_section, re.S).group(1)
    assert len(snippet.strip().splitlines()) <= 10
    table = readme[readme.index("### Robust vs minimal") :]
    table = table[: table.index("\n###", 1)]
    expected = [l for l in table.splitlines() if l.startswith("| 0.1 | ")]
    assert len(expected) == 6
    out = io.StringIO()
    cwd = os.getcwd()
    os.chdir(ROOT)
    try:
        with contextlib.redirect_stdout(out):
            exec(compile(snippet, "README.md", "exec"), {})
    finally:
        os.chdir(cwd)
    assert out.getvalue().splitlines() == expected
