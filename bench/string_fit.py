"""The string fit (core/string_fit.py) over 10 noise seeds on both rigs: k +20 %, Jb -15 % off the base,
bit speed and TOB measured with noise, the law fitted from the noisy TOB first (the runs of
test/observer/test_string_fit.py). Prints each parameter's worst and mean error, the mean 95 % interval
(and the jackknife's part of it, without the law's) and how often the truth lies inside.

    PYTHONPATH=. python bench/string_fit.py
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path[:0] = [str(ROOT), str(ROOT / "test"), str(ROOT / "test" / "observer")]

from helpers import stamps
from test_string_fit import measured

from drillstring_observer.core.detection.detector import detect
from drillstring_observer.core.rig.calibration import fit_bit_rock
from drillstring_observer.core.rig.string_fit import NAMES, BitRockLaw, fit_string


def one(rig: str, seed: int) -> tuple[list[float], list[float], list[float]]:
    """(errors, 95 % half-widths, jackknife-only half-widths), relative, in the order of NAMES."""
    base, true, tr, bit, tob, top = measured(rig, seed=seed)
    det = detect(stamps(tr), bit, top)
    cal = fit_bit_rock(tr.t, bit, tob, tr.truth.wob, top, det.phases, np.median([c.period for c in det.cycles]), base)
    law = BitRockLaw(cal.mu_s, cal.mu_d, cal.cutting_torque, cal.ci["mu_s"], cal.ci["mu_d"])
    fit = fit_string(tr.t, bit, top, tr.truth.wob, det.phases, law, base)
    jack = fit_string(
        tr.t, bit, top, tr.truth.wob, det.phases, BitRockLaw(cal.mu_s, cal.mu_d, cal.cutting_torque), base
    )
    return (
        [getattr(fit, n) / getattr(true, n) - 1 for n in NAMES],
        [fit.ci_rel[n] for n in NAMES],
        [jack.ci_rel[n] for n in NAMES],
    )


def main() -> None:
    for rig in ("table", "lab-rig"):
        err, ci, jack = (100 * np.array(a) for a in zip(*[one(rig, seed) for seed in range(10)]))
        for j, n in enumerate(NAMES):
            inside = np.mean(np.abs(err[:, j]) <= ci[:, j])
            print(
                f"{rig:8s} {n:3s} error max|.| {np.abs(err[:, j]).max():5.2f} %  mean {err[:, j].mean():+5.2f} %  "
                f"95% CI {ci[:, j].mean():5.2f} % (jackknife alone {jack[:, j].mean():5.2f} %)  truth inside "
                f"{100 * inside:.0f} %"
            )


if __name__ == "__main__":
    main()
