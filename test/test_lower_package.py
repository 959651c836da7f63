"""drillstring_sim is the lower package: no file of it names the upper one, not even in a string or a comment.

The observer builds on the simulator (its topic table, bag writer, errors, entry-point launcher), never the
other way round; the console-script table of the observer's tools lives in drillstring_observer/cli/entry.py
and its errors in drillstring_observer/errors.py.
"""

from __future__ import annotations

from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
UPPER = "drillstring_observer"


def test_lower_package_never_names_the_upper_one():
    files = [p for p in (ROOT / "drillstring_sim").rglob("*") if p.is_file() and "__pycache__" not in p.parts]
    assert files
    naming = [str(p.relative_to(ROOT)) for p in files if UPPER in p.read_text(encoding="utf8", errors="replace")]
    assert naming == []


def test_each_package_owns_its_entry_points_and_errors():
    import drillstring_observer.cli.entry as observer_entry
    import drillstring_observer.errors as observer_errors
    import drillstring_sim.errors as sim_errors

    assert not hasattr(sim_errors, "ObserverDesignError")
    assert issubclass(observer_errors.ObserverDesignError, sim_errors.DrillstringError)
    assert issubclass(observer_errors.ObserverDesignError, ValueError)
    assert observer_entry.analyze.args[0].startswith(UPPER)
