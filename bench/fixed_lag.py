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

from drillstring_observer.core.design import design_observer
from drillstring_observer.core.fixed_lag import FixedLagSmoother, fixed_lag_run
from drillstring_observer.core.observer import ObserverOptions, StreamingObserver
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
                print(f"| {name} | {variant} {rate:g} Hz | {ref[0]:.3f}, {ref[1]:.0f} | " + " | ".join(cells) + " |", flush=True)


def cost(rate: float = 100.0, lags=(0.0, 0.5, 1.0)) -> None:
    sc = SCENARIOS["voltage-step"]
    tr = simulate(sc, rate=rate)
    t_ns = np.round(tr.t * 1e9).astype(np.int64).tolist()
    p = sc.parameters
    print(f"\n## Cost per sample ({rate:g} Hz, {len(t_ns)} samples, CPU time, best of 5; load average {os.getloadavg()[0]:.1f})\n")
    print("| variant | " + " | ".join(f"lag {lag:g} s" for lag in lags) + " | held rows at 1 s |")
    print("|---|" + "---|" * len(lags) + "---|")
    for variant in ("current", "torque"):
        d = design_observer(p, "kalman", "paper", variant)
        u, y = inputs(tr, variant)
        u = u.tolist()
        cells, held = [], 0
        for lag in lags:
            best = np.inf
            for _ in range(5):
                obs = StreamingObserver(d, p, ObserverOptions(sample_period=1 / rate))
                fl = FixedLagSmoother(d, lag) if lag else None
                t0 = time.process_time()
                for k, t in enumerate(t_ns):
                    z = obs.step(t, u[k], y[k])
                    if fl is not None:
                        fl.follow(obs, t, u[k], z)
                best = min(best, time.process_time() - t0)
                held = fl.held if fl is not None else held
            cells.append(f"{best / len(t_ns) * 1e6:.1f} µs")
        print(f"| {variant} | " + " | ".join(cells) + f" | {held} |", flush=True)


if __name__ == "__main__":
    if "--cost" not in sys.argv:
        accuracy((100.0,) if "--quick" in sys.argv else (100.0, 10.0))
    cost()
