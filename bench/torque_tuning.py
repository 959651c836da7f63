"""The torque variant at 100 Hz (issue 17's ≤ 0.10 rad/s / ≤ 200 N·m): `python bench/torque_tuning.py`.

On voltage-step seed 1 (σ(Ωt) 0.01 rad/s, σ(i) 0.1 A, RMS after 5 s, 60 s log), torque variant:

1. the linear RTS smoother at its best: Nelder-Mead over the logs of all five Kalman noise
   parameters (speed_std, tob_walk, bit_accel, top_accel, torque_std), then one at a time;
2. what limits it: the same optimisation with less sensor noise (σ(i) scaled with σ(Ωt));
3. where its error is: stuck, sliding, within 0.2 s of an edge;
4. the stick/slip-aware pass's parameters (``StickConfig``) one at a time around the defaults,
   then a grid of the ones that matter; the torque defaults (``default_config``) came from it;
5. between the tuned rates: RTS, ``StickConfig()`` and ``default_config`` at 50 and 20 Hz on
   voltage-step, deep-well-wob and perturbed-wob;
6. the lab rig: the Kalman defaults against ``tob_walk`` scaled by the rig's torque scale
   squared and ``torque_std`` = 0.3 A × K;
7. more logs not tuned on, torque 100 Hz: the other presets and deep-well-wob seeds 1 and 3.

About 1 minute on one core; ``--part N`` runs one part.
"""

from __future__ import annotations

import dataclasses
import sys
from pathlib import Path

import numpy as np
from scipy.optimize import minimize

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
sys.path.insert(0, str(Path(__file__).resolve().parent))

from smoother import NOISE, SCENARIOS, inputs, rms, smooth

from drillstring_observer.core.estimation.design import design_observer
from drillstring_observer.core.estimation.gains import TABLE1_TUNING, KalmanTuning
from drillstring_observer.core.smoothing.rts import steady
from drillstring_observer.core.smoothing.stick.smoother import StickConfig, default_config, stick_smooth_segment
from drillstring_sim.core.params import DrillStringParams
from drillstring_sim.core.scenarios import SensorNoise, preset, simulate

RATE = 100.0
KALMAN_RIG = DrillStringParams()  # the rig the Kalman defaults were tuned on (Table 1)
NAMES = ("speed_std", "tob_walk", "bit_accel", "top_accel", "torque_std")


class Case:
    """One simulated log and its torque-variant inputs."""

    def __init__(self, scenario, rate: float = RATE) -> None:
        self.p, self.rate = scenario.parameters, rate
        self.tr = simulate(scenario, rate=rate)
        self.t_ns = np.round(self.tr.t * 1e9).astype(np.int64)
        self.u, self.y = inputs(self.tr, "torque")

    def rts(self, tuning: KalmanTuning | None = None):
        d = design_observer(self.p, "kalman", "paper", "torque", tuning or KalmanTuning())
        return d, smooth(d, self.p, self.t_ns, self.u, self.y, self.rate)

    def stick(self, cfg: StickConfig | None, tuning: KalmanTuning | None = None):
        """RMS of the pass with ``cfg`` (None: ``default_config`` for the rate)."""
        d, zs = self.rts(tuning)
        h = 1 / self.rate
        zk = stick_smooth_segment(d, self.p, h, self.u, self.y, zs, steady(d, h)[4], cfg or default_config(d, h))
        return rms(self.tr, zk)


def best_linear(case: Case, x0: dict, names=NAMES):
    def cost(x):
        return rms(case.tr, case.rts(KalmanTuning(**dict(zip(names, np.exp(x)))))[1])[0]

    res = minimize(
        cost,
        np.log([x0[n] for n in names]),
        method="Nelder-Mead",
        options={"maxfev": 150, "xatol": 0.05, "fatol": 1e-4},
    )
    best = dict(zip(names, np.exp(res.x)))
    return best, rms(case.tr, case.rts(KalmanTuning(**best))[1]), res.nfev


def linear(case: Case) -> None:
    d = KalmanTuning().for_rig(KALMAN_RIG).__dict__
    print("## 1. Linear RTS, torque 100 Hz, voltage-step seed 1\n")
    print(f"default tuning: {rms(case.tr, case.rts()[1])[0]:.4f} rad/s, {rms(case.tr, case.rts()[1])[1]:.0f} N·m")
    best, r, nfev = best_linear(case, d)
    print(
        f"Nelder-Mead over {', '.join(NAMES)} ({nfev} runs): {r[0]:.4f} rad/s, {r[1]:.0f} N·m at "
        + ", ".join(f"{k} {v:.3g}" for k, v in best.items())
    )
    print("\n| parameter | × default | bit speed | Tob |\n|---|---|---|---|")
    for name in NAMES:
        for f in (0.1, 0.3, 3.0, 10.0):
            r = rms(case.tr, case.rts(dataclasses.replace(KalmanTuning(), **{name: d[name] * f}))[1])
            print(f"| {name} | {f:g} | {r[0]:.4f} | {r[1]:.0f} |")


def noise_floor() -> None:
    print("\n## 2. Best-tuned linear RTS against the sensor noise (voltage-step seed 1)\n")
    print("| σ(Ωt) rad/s | σ(i) A | bit speed | Tob |\n|---|---|---|---|")
    names = NAMES[:4]
    for sig in (0.01, 0.003, 0.001, 0.0001):
        case = Case(dataclasses.replace(SCENARIOS["voltage-step"], noise=SensorNoise(sig, 10 * sig)))
        x0 = {**KalmanTuning().for_rig(KALMAN_RIG).__dict__, "speed_std": 3 * sig}
        _, r, _ = best_linear(case, x0, names)
        print(f"| {sig:g} | {10 * sig:g} | {r[0]:.4f} | {r[1]:.0f} |", flush=True)


def error_where(case: Case) -> None:
    zs = case.rts()[1]
    tr = case.tr
    e = zs[:, 2] - tr.truth.bit_speed
    m = tr.t > 5.0
    stuck = tr.truth.bit_speed < 1e-6
    near = np.zeros_like(stuck)
    for k in np.flatnonzero(np.diff(stuck.astype(int))) + 1:
        near[max(0, k - 20) : k + 20] = True
    print("\n## 3. Where the default RTS's bit-speed error is (after 5 s)\n")
    print("| samples | share of time | RMS rad/s | share of squared error |\n|---|---|---|---|")
    for name, s in (("stuck", stuck & ~near), ("sliding", ~stuck & ~near), ("within 0.2 s of an edge", near)):
        s = s & m
        print(
            f"| {name} | {s.sum() / m.sum():.2f} | {np.sqrt(np.mean(e[s] ** 2)):.4f} | "
            f"{np.sum(e[s] ** 2) / np.sum(e[m] ** 2):.2f} |"
        )


def stick(case: Case) -> None:
    print("\n## 4. Stick/slip-aware pass, torque 100 Hz, voltage-step seed 1\n")
    print(f"StickConfig(): {case.stick(StickConfig())[0]:.4f}, {case.stick(StickConfig())[1]:.0f}\n")
    print("| parameter | value | bit speed | Tob |\n|---|---|---|---|")
    for k, vals in (
        ("speed_fraction", (0.02, 0.1)),
        ("min_fraction", (0.02, 0.08)),
        ("slide_walk", (0.01, 0.03, 0.1, 1.0)),
        ("stuck_walk", (3.0, 300.0)),
        ("jump_fraction", (0.1, 1.0)),
        ("pseudo_fraction", (1e-4, 1e-2)),
        ("shift_fraction", (0.0, 0.03, 0.1)),
        ("refinements", (0, 2)),
    ):
        for v in vals:
            r = case.stick(StickConfig(**{k: v}))
            print(f"| {k} | {v:g} | {r[0]:.4f} | {r[1]:.0f} |", flush=True)
    print("\n| slide_walk | shift_fraction | jump_fraction | bit speed | Tob |\n|---|---|---|---|---|")
    for sw in (0.003, 0.01, 0.03):
        for sh in (0.06, 0.1, 0.15):
            for jf in (0.3, 0.5):
                r = case.stick(StickConfig(slide_walk=sw, shift_fraction=sh, jump_fraction=jf))
                print(f"| {sw:g} | {sh:g} | {jf:g} | {r[0]:.4f} | {r[1]:.0f} |", flush=True)


def between_rates() -> None:
    print("\n## 5. Torque variant between 100 and 10 Hz: RTS | StickConfig() | default_config\n")
    print(
        "| scenario | rate | default_config slide_walk, shift | RTS | StickConfig() | default_config "
        "|\n|---|---|---|---|---|---|"
    )
    for name in ("voltage-step", "deep-well-wob", "perturbed-wob"):
        for rate in (50.0, 20.0):
            case = Case(SCENARIOS[name], rate)
            d, zs = case.rts()
            c = default_config(d, 1 / rate)
            cells = " | ".join(
                "{:.3f}, {:.0f}".format(*r) for r in (rms(case.tr, zs), case.stick(StickConfig()), case.stick(None))
            )
            print(f"| {name} | {rate:g} Hz | {c.slide_walk:.3f}, {c.shift_fraction:.3f} | {cells} |", flush=True)


def lab_rig() -> None:
    print(
        "\n## 6. lab-rig, torque variant (same sensor noise): Table 1's tuning | the rig default | rig-scaled by hand\n"
    )
    ref = max(KALMAN_RIG.cutting_torque, KALMAN_RIG.k, 1.0)
    print("| rate | tuning | RTS | StickConfig() | default_config |\n|---|---|---|---|---|")
    for rate in (100.0, 10.0):
        case = Case(SCENARIOS["lab-rig"], rate)
        p = case.p
        scaled = KalmanTuning(tob_walk=1e7 * (max(p.cutting_torque, p.k, 1.0) / ref) ** 2, torque_std=0.3 * p.K)
        for label, tun in (
            ("Table 1's", KalmanTuning(**TABLE1_TUNING)),
            ("rig default", KalmanTuning()),
            (f"tob_walk {scaled.tob_walk:.3g}, torque_std {scaled.torque_std:.3g}", scaled),
        ):
            r = (rms(case.tr, case.rts(tun)[1]), case.stick(StickConfig(), tun), case.stick(None, tun))
            print(f"| {rate:g} Hz | {label} | " + " | ".join("{:.3f}, {:.2f}".format(*x) for x in r) + " |", flush=True)


def unseen() -> None:
    print("\n## 7. Torque variant, 100 Hz, logs not tuned on\n")
    sets = {n: dataclasses.replace(preset(n), noise=NOISE) for n in ("wob-step", "damping", "stick-slip", "deep-well")}
    for seed in (1, 3):
        sets[f"deep-well-wob seed {seed}"] = dataclasses.replace(SCENARIOS["deep-well-wob"], seed=seed)
    print("| scenario | duration | RTS | StickConfig() | default_config |\n|---|---|---|---|---|")
    for name, sc in sets.items():
        c = Case(sc)
        r = (rms(c.tr, c.rts()[1]), c.stick(StickConfig()), c.stick(None))
        print(
            f"| {name} | {sc.duration:g} s | " + " | ".join("{:.3f}, {:.0f}".format(*x) for x in r) + " |", flush=True
        )


if __name__ == "__main__":
    parts = [int(sys.argv[sys.argv.index("--part") + 1])] if "--part" in sys.argv else [1, 2, 3, 4, 5, 6, 7]
    seed1 = Case(SCENARIOS["voltage-step"]) if {1, 3, 4} & set(parts) else None
    for k, fn in (
        (1, lambda: linear(seed1)),
        (2, noise_floor),
        (3, lambda: error_where(seed1)),
        (4, lambda: stick(seed1)),
        (5, between_rates),
        (6, lab_rig),
        (7, unseen),
    ):
        if k in parts:
            fn()
