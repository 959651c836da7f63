"""bench/RESULTS.md is exactly what bench/run.py writes: rendered from bench/RESULTS.json alone it
equals the committed file, so the next `make bench` loses no hand-written line (those belong in
bench/JOURNAL.md, which no command rewrites)."""

from __future__ import annotations

import importlib.util
import json
import re
import shutil
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
BENCH = ROOT / "bench"


def _results_md():
    spec = importlib.util.spec_from_file_location("results_md", BENCH / "results_md.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_results_md_is_rendered_from_results_json_alone():
    res = json.loads((BENCH / "RESULTS.json").read_text())
    assert _results_md().render(res) == (BENCH / "RESULTS.md").read_text(), (
        "bench/RESULTS.md is not what bench/run.py writes: run `python bench/run.py --render` "
        "(and move any hand-written text to bench/JOURNAL.md)"
    )


def test_every_benchmark_is_a_section_with_its_command():
    module = _results_md()
    res = json.loads((BENCH / "RESULTS.json").read_text())
    text = module.render(res)
    assert set(res) - set(module.META) == set(module.SECTIONS)
    for name in module.SECTIONS:
        assert f"Reproduce: `python bench/run.py --only {name}` (measured {res['measured_at'][name]})." in text


def test_run_py_renders_without_the_old_file(tmp_path):
    shutil.copy(BENCH / "RESULTS.json", tmp_path / "RESULTS.json")
    out = tmp_path / "RESULTS.md"
    r = subprocess.run(
        [sys.executable, str(BENCH / "run.py"), "--render", "--output", str(out)],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert r.returncode == 0, r.stderr
    assert out.read_text() == (BENCH / "RESULTS.md").read_text()


def test_the_journal_is_dated_and_keeps_its_entries():
    text = (BENCH / "JOURNAL.md").read_text()
    entries = text.split("\n## ")[1:]
    assert entries, "bench/JOURNAL.md has no entries"
    dates = []
    for entry in entries:
        line = entry.splitlines()[2]
        assert line.startswith("*Entered 2"), f"entry {entry.splitlines()[0]!r} has no date line"
        dates.append(line.split()[1:3])
    assert dates == sorted(dates), "bench/JOURNAL.md's entries are not in date order"


def test_no_command_writes_the_journal():
    writers = []
    for path in [*sorted(BENCH.glob("*.py")), ROOT / "Makefile"]:
        for line in path.read_text().splitlines():
            if "JOURNAL" in line and re.search(r"write|open\(|>", line) and not line.lstrip().startswith("#"):
                writers.append(f"{path.name}: {line.strip()}")
    assert not writers, f"bench/JOURNAL.md is hand-written, yet {writers}"
