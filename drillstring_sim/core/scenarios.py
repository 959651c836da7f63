"""Scenarios: schedules of the driller's inputs, and the batch simulation of one.

The presets reproduce the paper's figures 5-7 and 11 (Table 1-2 parameters):

* ``voltage-step``: WOB 15 t, v 125 V → 200 V at t = 20 s (fig. 5)
* ``wob-step``: v 125 V, WOB 15 t → 8 t at t = 20 s (fig. 6)
* ``damping``: WOB 15 t, v 125 V with Ct 63.54, Cb 56.85 N·m·s/rad (fig. 7, bottom)
* ``perturbed-wob``: WOB 15 t with an axial-vibration perturbation, v 125 V (fig. 11);
  the paper does not give the perturbation, we use 1.5 t at 1.5 Hz plus 0.75 t at
  4.1 Hz (±15 %), typical of bit bounce on a PDC bit.

Two presets of other scales, for detection that must hold on any rig (parameters of our own,
also in ``config/lab_rig.yaml`` and ``config/deep_well.yaml`` for ``--params``):

* ``lab-rig``: a laboratory test rig (Jb 0.04 kg·m², k 10 N·m/rad, 0.05 m bit, WOB 60 kg,
  20 V drive): stick-slip with a 0.40 s period, the bit stuck ~20 % of each cycle, SSI ~1.1,
  mean bit speed ~7 rad/s (67 rpm), torques of a few N·m;
* ``deep-well``: a long, soft string (Jt 2500, Jb 400 kg·m², k 150 N·m/rad, Table 1 drive,
  WOB 15 t, 125 V): stick-slip with a 12 s period, stuck ~38 %, SSI ~1.4.

Two whose cycles vary as a rig's do (``variation``: a random WOB of ±15 % with a correlation time of three
periods, μs drawn afresh within ±10 % once a period; seeded, so the same run every time), with sensor noise:

* ``lab-rig-varying``: the lab rig at 12 V, 60 kg for 120 s (0.43 s period: at 20 V a WOB 15 % low for a
  second ends its stick-slip for good, the rig is bistable there);
* ``field-varying``: the paper's string at 125 V, 15 t for 300 s (3.9 s period).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

import numpy as np

from drillstring_sim.core.integrator import HybridSimulator
from drillstring_sim.core.params import DrillStringParams
from drillstring_sim.core.samples import Harmonic, Samples
from drillstring_sim.core.variation import RigVariation, friction_schedule, wob_schedule
from drillstring_sim.errors import ParameterError

Schedule = tuple[tuple[float, float], ...]


@dataclass(frozen=True)
class SensorNoise:
    """Standard deviations of the measurement noise: rad/s and A (white, Gaussian)."""

    surface_speed: float = 0.0
    motor_current: float = 0.0

    def __post_init__(self) -> None:
        for name in ("surface_speed", "motor_current"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) and v >= 0):
                raise ParameterError(f"noise {name} must be a number >= 0, got {v!r}")


def _check_schedule(name: str, sched: Schedule, lo: float, hi: float) -> Schedule:
    if not sched:
        raise ParameterError(f"{name} needs at least one (time, value) pair")
    out = []
    last = -math.inf
    for item in sched:
        if len(item) != 2:
            raise ParameterError(f"{name} entries must be [time, value], got {item!r}")
        t, v = float(item[0]), float(item[1])
        if not (math.isfinite(t) and math.isfinite(v)):
            raise ParameterError(f"{name} entries must be finite, got {item!r}")
        if t <= last:
            raise ParameterError(f"{name} times must increase, got {t!r} after {last!r}")
        if not lo <= v <= hi:
            raise ParameterError(f"{name} value must be in [{lo}, {hi}], got {v!r}")
        last = t
        out.append((t, v))
    if out[0][0] > 0.0:
        raise ParameterError(f"{name} must start at t = 0, got first time {out[0][0]!r}")
    return tuple(out)


def schedule_values(sched: Schedule, t: np.ndarray) -> np.ndarray:
    """Piecewise-constant schedule values at the times t (a value holds from its time on)."""
    times = np.array([ti for ti, _ in sched])
    values = np.array([vi for _, vi in sched])
    return values[np.searchsorted(times, np.asarray(t, dtype=float), side="right") - 1]


def value_at(sched: Schedule, t: float) -> float:
    """Piecewise-constant schedule value at time t."""
    v = sched[0][1]
    for ti, vi in sched:
        if ti <= t:
            v = vi
        else:
            break
    return v


MAX_VOLTAGE = 1000.0  # V
MAX_WOB = 100_000.0  # kg


@dataclass(frozen=True)
class Scenario:
    """A simulation set-up. Times in s, voltage in V, WOB in kg."""

    name: str = "custom"
    duration: float = 60.0
    voltage: Schedule = ((0.0, 125.0),)
    weight_on_bit: Schedule = ((0.0, 15000.0),)
    wob_perturbation: tuple[Harmonic, ...] = ()
    static_friction: Schedule = ()  # μs over time (variation.friction_schedule); () = the parameters' mu_s
    variation: RigVariation | None = None  # WOB and μs varying like a rig's, laid out by ``expanded``
    parameters: DrillStringParams = field(default_factory=DrillStringParams)
    noise: SensorNoise = field(default_factory=SensorNoise)
    seed: int = 1

    def __post_init__(self) -> None:
        if not (isinstance(self.duration, (int, float)) and math.isfinite(self.duration) and self.duration > 0):
            raise ParameterError(f"duration must be > 0 s, got {self.duration!r}")
        object.__setattr__(self, "voltage", _check_schedule("voltage", self.voltage, -MAX_VOLTAGE, MAX_VOLTAGE))
        object.__setattr__(self, "weight_on_bit", _check_schedule("weight_on_bit", self.weight_on_bit, 0.0, MAX_WOB))
        swing = sum(abs(h.amplitude) for h in self.wob_perturbation)
        for h in self.wob_perturbation:
            if not (
                math.isfinite(h.frequency) and h.frequency > 0 and math.isfinite(h.amplitude) and math.isfinite(h.phase)
            ):
                raise ParameterError(
                    f"wob_perturbation entries need finite amplitude/phase and frequency > 0, got {h!r}"
                )
        low = min(v for _, v in self.weight_on_bit)
        if swing > low:
            raise ParameterError(f"wob_perturbation amplitude {swing!r} exceeds the lowest weight on bit {low!r}")
        if self.static_friction:
            mu = _check_schedule("static_friction", self.static_friction, self.parameters.mu_d, 10.0)
            object.__setattr__(self, "static_friction", mu)
        if not isinstance(self.seed, int) or isinstance(self.seed, bool):
            raise ParameterError(f"seed must be an integer, got {self.seed!r}")

    def change_times(self) -> list[float]:
        times = {t for t, _ in self.voltage[1:]} | {t for t, _ in self.weight_on_bit[1:]}
        return sorted(times | {t for t, _ in self.static_friction[1:]})

    def expanded(self, duration: float) -> Scenario:
        """The scenario with its ``variation`` laid out as WOB and μs schedules over ``duration`` s (itself
        without a variation): a run of any length varies throughout."""
        v = self.variation
        if v is None:
            return self
        wob = wob_schedule(self.weight_on_bit, duration, v.period, v.wob, v.correlation_periods, v.seed)
        mu = friction_schedule(self.parameters.mu_s, duration, v.period, v.mu_s, v.seed)
        return dataclasses.replace(self, weight_on_bit=wob, static_friction=mu, variation=None)

    def parameters_at(self, t: float) -> DrillStringParams:
        """The parameters in force at time t (μs from ``static_friction`` when it is given)."""
        if not self.static_friction:
            return self.parameters
        return self.parameters.replace(mu_s=value_at(self.static_friction, t))


LAB_RIG = DrillStringParams(
    Jt=0.5,
    Jb=0.04,
    Ct=0.05,
    Cb=0.01,
    k=10.0,
    r=1.0,
    l=0.002,
    Km=0.5,
    n=5.0,
    epsilon=2e6,
    depth_of_cut=1e-4,
    mu_s=0.6,
    mu_d=0.35,
    Rbit=0.05,
)
DEEP_WELL = DrillStringParams(Jt=2500.0, Jb=400.0, Ct=60.0, Cb=60.0, k=150.0)


def presets() -> dict[str, Scenario]:
    base = Scenario()
    return {
        "voltage-step": Scenario(name="voltage-step", voltage=((0.0, 125.0), (20.0, 200.0))),
        "wob-step": Scenario(name="wob-step", weight_on_bit=((0.0, 15000.0), (20.0, 8000.0))),
        "damping": Scenario(name="damping", parameters=base.parameters.replace(Ct=63.54, Cb=56.85)),
        "perturbed-wob": Scenario(
            name="perturbed-wob",
            wob_perturbation=(Harmonic(1500.0, 1.5, 0.0), Harmonic(750.0, 4.1, 1.0)),
        ),
        "stick-slip": Scenario(name="stick-slip"),
        "lab-rig": Scenario(
            name="lab-rig", duration=60.0, voltage=((0.0, 20.0),), weight_on_bit=((0.0, 60.0),), parameters=LAB_RIG
        ),
        "deep-well": Scenario(name="deep-well", duration=400.0, parameters=DEEP_WELL),
        "lab-rig-varying": varying("lab-rig-varying", 120.0, 0.43, 12.0, 60.0, LAB_RIG, SensorNoise(0.01, 0.01)),
        "field-varying": varying("field-varying", 300.0, 3.9, 125.0, 15000.0, base.parameters, SensorNoise(0.01, 0.1)),
    }


def varying(
    name: str,
    duration: float,
    period: float,
    voltage: float,
    wob: float,
    params: DrillStringParams,
    noise: SensorNoise,
    seed: int = 1,
) -> Scenario:
    """A steady operating point whose WOB and μs vary like a rig's (``variation``) on the time scale of
    its stick-slip ``period`` (s)."""
    return Scenario(
        name=name,
        duration=duration,
        voltage=((0.0, voltage),),
        weight_on_bit=((0.0, wob),),
        variation=RigVariation(period, seed=seed),
        parameters=params,
        noise=noise,
        seed=seed,
    )


def preset(name: str) -> Scenario:
    table = presets()
    if name not in table:
        raise ParameterError(f"unknown scenario {name!r}; presets: {', '.join(sorted(table))}")
    return table[name]


@dataclass
class Trajectory:
    """A simulated run sampled at ``rate``: truth states plus the noisy measurements."""

    scenario: Scenario
    truth: Samples
    surface_speed: np.ndarray  # measured Ωt [rad/s]
    motor_current: np.ndarray  # measured i [A]
    step: float

    @property
    def t(self) -> np.ndarray:
        return self.truth.t

    @property
    def motor_torque(self) -> np.ndarray:
        """Motor torque at the string K·i from the measured current [N·m]."""
        return self.scenario.parameters.K * self.motor_current


def sample_times(duration: float, rate: float) -> np.ndarray:
    """Sample times k/rate for k = 0 .. floor(duration·rate), from integer nanoseconds."""
    if not (rate > 0 and math.isfinite(rate)):
        raise ParameterError(f"rate must be > 0 Hz, got {rate!r}")
    period_ns = round(1e9 / rate)
    n = int(math.floor(duration * 1e9 / period_ns + 1e-9)) + 1
    return np.arange(n, dtype=np.int64) * period_ns


def add_noise(
    noise: SensorNoise, rngs: tuple[np.random.Generator, np.random.Generator], speed: np.ndarray, current: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Measured copies of Ωt and i with the scenario's white noise (truth untouched).

    One random stream per sensor, so a run made in chunks has the noise of a run made whole."""
    speed_m = speed + (rngs[0].normal(0.0, noise.surface_speed, speed.shape) if noise.surface_speed > 0 else 0.0)
    current_m = current + (rngs[1].normal(0.0, noise.motor_current, current.shape) if noise.motor_current > 0 else 0.0)
    return speed_m, current_m


def noise_streams(seed: int) -> tuple[np.random.Generator, np.random.Generator]:
    a, b = np.random.SeedSequence(seed).spawn(2)
    return np.random.default_rng(a), np.random.default_rng(b)


def simulate(scenario: Scenario, rate: float = 100.0, step: float = 1e-3, duration: float | None = None) -> Trajectory:
    """Simulate a scenario from rest; samples at k/rate including t = 0."""
    chunks = list(simulate_chunks(scenario, rate, step, duration, chunk=math.inf))
    if len(chunks) == 1:
        return chunks[0]
    truth = Samples.concat([c.truth for c in chunks])
    return Trajectory(
        chunks[0].scenario,  # with its variation laid out
        truth,
        np.concatenate([c.surface_speed for c in chunks]),
        np.concatenate([c.motor_current for c in chunks]),
        step,
    )


def simulate_chunks(
    scenario: Scenario, rate: float = 100.0, step: float = 1e-3, duration: float | None = None, chunk: float = 600.0
):
    """The same run as ``simulate``, yielded in pieces of ``chunk`` simulated seconds
    (a day-long log does not have to fit in memory at once)."""
    duration = scenario.duration if duration is None else float(duration)
    if not (math.isfinite(duration) and duration > 0):
        raise ParameterError(f"duration must be > 0 s, got {duration!r}")
    scenario = scenario.expanded(duration)
    t_ns = sample_times(duration, rate)
    ts = t_ns / 1e9
    sim = HybridSimulator(
        scenario.parameters_at(0.0),
        value_at(scenario.voltage, 0.0),
        value_at(scenario.weight_on_bit, 0.0),
        scenario.wob_perturbation,
        step=step,
    )
    rngs = noise_streams(scenario.seed)
    stops = [t for t in scenario.change_times() if t < ts[-1]]
    pending = [sim.current()]
    pos = 1
    edges = list(np.arange(chunk, ts[-1], chunk)) if math.isfinite(chunk) else []
    for edge in edges + [float(ts[-1])]:
        for tc in [t for t in stops if sim.t < t <= edge] + [edge]:
            hi = int(np.searchsorted(ts, tc, side="right"))
            pending.append(sim.advance(tc, ts[pos:hi]))
            pos = hi
            if tc in stops:
                sim.set_voltage(value_at(scenario.voltage, tc))
                sim.set_wob(value_at(scenario.weight_on_bit, tc))
                if scenario.static_friction:
                    sim.set_params(scenario.parameters_at(tc))
        truth = Samples.concat(pending)
        pending = []
        # the schedule applies from its change time on: a sample exactly at a change shows the new input
        truth.voltage = schedule_values(scenario.voltage, truth.t)
        speed, current = add_noise(scenario.noise, rngs, truth.top_speed, truth.current)
        yield Trajectory(scenario, truth, speed, current, step)
