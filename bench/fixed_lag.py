"""The live fixed-lag smoother (issue 17): `python bench/fixed_lag.py [--quick | --cost]`.

Accuracy: RMS error after 5 s of bit speed [rad/s] and torque-on-bit [N·m] of the fixed-lag
estimate (``core.fixed_lag``: the streaming filter sample by sample, the smoother behind it)
for several lags, against the linear RTS smoother over the whole log, on the scenarios and
noise of ``bench/smoother.py`` at 100 Hz (and 10 Hz unless --quick); the ratio is the worse of
the two (speed, torque) ratios to the RTS smoother. Cost: µs per sample of the node's core
work (``StreamingObserver.step``, plus ``FixedLagSmoother.follow`` for a lag), CPU time of this
process (``time.process_time``: less disturbed than wall time by other work on a shared machine),
best of 5 runs over 60 s of 100 Hz samples; the smoother's share is the difference.
"""

from __future__ import annotations

import os
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
sys.path.insert(0, str(Path(__file__).resolve().parent))

from smoother import SCENARIOS, inputs, rms, smooth  # bench/smoother.py: the same scenarios, noise and RTS

from drillstring_observer.core.estimation.design import design_observer
from drillstring_observer.core.estimation.observer import ObserverOptions, StreamingObserver
from drillstring_observer.core.smoothing.fixed_lag import FixedLagSmoother, fixed_lag_run
from drillstring_sim.core.scenarios import simulate

LAGS = (0.1, 0.2, 0.3, 0.5, 0.75, 1.0, 1.5)


def accuracy(rates) -> None:
    print("| scenario | case | RTS | " + " | ".join(f"lag {lag:g} s" for lag in LAGS) + " |")
    print("|---|---|---|" + "---|" * len(LAGS))
    for name, sc in SCENARIOS.items():
        p = sc.parameters
        for rate in rates:
            tr = simulate(sc, rate=rate)
            t_ns = np.round(tr.t * 1e9).astype(np.int64)
            for variant in ("current", "torque"):
                d = design_observer(p, "kalman", "paper", variant)
                u, y = inputs(tr, variant)
                ref = rms(tr, smooth(d, p, t_ns, u, y, rate))
                cells = []
                for lag in LAGS:
                    e = rms(tr, fixed_lag_run(d, p, t_ns, u, y, lag, ObserverOptions(sample_period=1 / rate)))
                    cells.append(f"{e[0]:.3f}, {e[1]:.0f} ({max(e[0] / ref[0], e[1] / ref[1]):.2f}x)")
                print(
                    f"| {name} | {variant} {rate:g} Hz | {ref[0]:.3f}, {ref[1]:.0f} | " + " | ".join(cells) + " |",
                    flush=True,
                )


def per_sample(d, p, rate, t_ns, u, y, lag, runs=5) -> tuple[float, FixedLagSmoother | None]:
    """Best CPU seconds per sample of step (+ follow) over the log, and the last smoother."""
    best, fl = np.inf, None
    for _ in range(runs):
        obs = StreamingObserver(d, p, ObserverOptions(sample_period=1 / rate))
        fl = FixedLagSmoother(d, lag) if lag else None
        t0 = time.process_time()
        for k, t in enumerate(t_ns):
            z = obs.step(t, u[k], y[k])
            if fl is not None and z is not None:
                fl.follow(obs, t, u[k], z)
        best = min(best, time.process_time() - t0)
    return best / len(t_ns), fl


def cost(rate: float = 100.0, lags=(0.0, 0.5, 1.0)) -> None:
    sc = SCENARIOS["voltage-step"]
    tr = simulate(sc, rate=rate)
    p = sc.parameters
    print(
        f"\n## Cost per sample ({rate:g} Hz, {tr.t.size} samples, CPU time, best of 5; load average "
        f"{os.getloadavg()[0]:.1f})\n"
    )
    print(
        "| variant | stamps | "
        + " | ".join(f"lag {lag:g} s" for lag in lags)
        + " | rows held (lag 1 s) | rows: one product / runs and steps / smooth_segment |"
    )
    print("|---|---|" + "---|" * len(lags) + "---|---|")
    for variant in ("current", "torque"):
        d = design_observer(p, "kalman", "paper", variant)
        u, y = inputs(tr, variant)
        for stamps, keep in (("regular", slice(None)), ("1 sample in 100 dropped", np.arange(tr.t.size) % 100 != 50)):
            t_ns = np.round(tr.t[keep] * 1e9).astype(np.int64).tolist()
            uk, yk = u[keep].tolist(), y[keep]
            cells, fl = [], None
            for lag in lags:
                sec, fl = per_sample(d, p, rate, t_ns, uk, yk, lag)
                cells.append(f"{sec * 1e6:.1f} µs")
            print(
                f"| {variant} | {stamps} | "
                + " | ".join(cells)
                + f" | {fl.held} | {fl.fast} / {fl.mixed} / {fl.slow} |",
                flush=True,
            )


if __name__ == "__main__":
    if "--cost" not in sys.argv:
        accuracy((100.0,) if "--quick" in sys.argv else (100.0, 10.0))
    cost()
