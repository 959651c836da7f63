"""What a tool imports before it does anything (issue 27: start-up is most of a short run and of the test suite's
~150 tool processes). The tools, the nodes and the analysis on the default design import none of scipy.signal,
scipy.stats and scipy.optimize (with them, 0.5 + 0.2 s of a 2.4 s start: ``bench/JOURNAL.md``, 2026-12-24); the
poles design imports scipy.signal's place_poles where it is used, a long string's period and the calibration's
fits scipy.optimize's brentq and lsq_linear. A real process each: an import made by another test cannot hide one."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]
HEAVY = ("scipy.signal", "scipy.stats", "scipy.optimize")
MODULES = (
    "drillstring_observer.cli.analyze",
    "drillstring_observer.cli.calibrate",
    "drillstring_observer.cli.fleet",
    "drillstring_observer.cli.monitor",
    "drillstring_observer.cli.observer",
    "drillstring_observer.ros.observer_node",
    "drillstring_observer.ros.recorder",
    "drillstring_sim.cli.sim",
    "drillstring_sim.cli.map",
)


def loaded(code: str) -> list[str]:
    check = f"{code}; import sys; print(' '.join(m for m in {HEAVY!r} if m in sys.modules))"
    out = subprocess.run([sys.executable, "-c", check], capture_output=True, text=True, timeout=120, check=True)
    return out.stdout.split()


def test_no_tool_imports_scipy_signal_stats_or_optimize():
    assert loaded("; ".join(f"import {m}" for m in MODULES)) == []


def test_an_analysis_on_the_default_design_imports_none_of_them(tmp_path):
    """``drillstring_analyze`` of a sample bag, every output: the Kalman design, the auto smoother, the
    credibility check's χ², the report."""
    bag = ROOT / "bags" / "voltage-step"
    code = (
        "from drillstring_observer.cli.analyze import main; "
        f"assert main([{str(bag)!r}, '--output', {str(tmp_path / 'out')!r}, '--quiet']) == 0"
    )
    assert loaded(code) == []
    assert "estimate_credible" in (tmp_path / "out" / "summary.json").read_text()


def test_first_order_is_lfilters_arithmetic_bit_for_bit():
    """y_n = λ·y_{n−1} + x_n by the BLAS band solve equals lfilter([1], [1, −λ], x, zi=[λ·y0]) exactly."""
    from scipy.signal import lfilter

    from drillstring_observer.core.estimation.linear_run import first_order

    rng = np.random.default_rng(3)
    for lam in (0.999 + 0.01j, 0.5 - 0.3j, 1e-5 + 0j, 0.99999 + 0j, -0.7 + 0.2j):
        for n in (1, 2, 17, 40000):
            x = rng.standard_normal(n) + 1j * rng.standard_normal(n)
            ref, _ = lfilter([1.0], [1.0, -lam], x, zi=np.array([lam * (0.3 - 0.2j)]))
            got = first_order(lam, x, 0.3 - 0.2j)
            assert np.array_equal(got, ref), (lam, n)
    assert first_order(0.5, np.zeros(0), 1.0).size == 0


@pytest.mark.parametrize("q, df", [(0.999, 3.0), (0.999, 760.5), (0.975, 7.0)])
def test_the_quantiles_are_scipy_stats_own(q, df):
    from scipy.special import chdtri, stdtrit
    from scipy.stats import chi2, t

    assert chdtri(df, 1.0 - q) == chi2.ppf(q, df) and stdtrit(df, q) == t.ppf(q, df)
