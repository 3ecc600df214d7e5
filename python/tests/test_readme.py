"""The README's Python example runs as written."""

from __future__ import annotations

import re

from conftest import ROOT


def readme_example() -> str:
    text = (ROOT / "README.md").read_text()
    section = text.split("\n## Python", 1)[1]
    match = re.search(r"```python\n(.*?)```", section, re.S)
    assert match, "README.md: the Python section has no ```python block"
    return match.group(1)


def test_the_readme_example_runs(capsys):
    exec(compile(readme_example(), "README.md (Python)", "exec"), {"__name__": "readme"})
    printed = capsys.readouterr().out
    assert "flights" in printed and "guaranteed_positive" in printed, printed
