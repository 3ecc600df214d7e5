"""`shareguard.reproduce()` is `shareguard reproduce`: the same JSON and the same report."""

from __future__ import annotations

import json

import shareguard as sg
from conftest import run_cli


def test_python_and_the_cli_give_the_same_reproduction(tmp_path):
    # One output folder for both (the report names it), each run's moved aside after it.
    out = tmp_path / "out"
    result = run_cli("reproduce", "--quick", "--seed", "1", "--json", "--out", str(out))
    assert result.returncode == 0, result.stderr
    from_cli = json.loads(result.stdout)
    out.rename(tmp_path / "cli")
    from_python = sg.reproduce(out=out, seed=1, quick=True)
    out.rename(tmp_path / "python")
    assert from_python == from_cli
    def files(folder):
        return sorted(str(p.relative_to(folder)) for p in folder.rglob("*") if p.is_file())

    names = files(tmp_path / "cli")
    assert names == files(tmp_path / "python")
    for name in names:
        if name in ("report.md", "timings.json"):
            continue
        assert (tmp_path / "cli" / name).read_bytes() == (tmp_path / "python" / name).read_bytes(), name
    report = [without_wall_time((tmp_path / d / "report.md").read_text()) for d in ("cli", "python")]
    assert report[0] == report[1]


def without_wall_time(report: str) -> str:
    """report.md less its wall-time table (the only lines that differ between two runs)."""
    lines = report.splitlines()
    start = lines.index("## Wall time")
    end = next(i for i in range(start + 1, len(lines)) if lines[i].startswith("Files:"))
    return "\n".join(lines[:start] + lines[end:])
