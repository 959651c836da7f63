"""The live observer's health on ``/diagnostics``: what ``ObserverNode`` reports at 1 Hz.

* ``input_rate_hz``: surface-speed samples per second (arrivals on the joint-state topic in
  the last second of wall time), with ``surface_rate_hz`` and, for the current variant,
  ``power_rate_hz`` per topic, and ``sample_rate_hz`` from the header stamps of those samples;
* before the first sample the status is OK, "waiting for input" (STALE only once samples
  have come and stopped);
* a ``current`` observer given joint states with a surface torque but no motor power says
  how to fix it (``-p variant:=torque``);
* the credibility of the estimate from its innovations over the last ``CREDIBILITY_WINDOW``
  s (``core.credibility``): WARN with the reason when they are far above the noise model;
* what the stick-slip detector runs on (``detector_input``: ``lumped`` or, on a long string, ``wave``), its
  ``detector_lag_s`` and why (``detector_input_why``).
"""

from __future__ import annotations

import math
import time
from collections import Counter, deque

import numpy as np
from diagnostic_msgs.msg import DiagnosticStatus, KeyValue

from drillstring_observer.core.estimation import Credibility, InnovationMonitor

RATE_WINDOW = 1.0  # s of wall time the input rates count over
CREDIBILITY_WINDOW = 10.0  # s of samples the live credibility is judged on


class InputRates:
    """Arrivals per topic over the last ``RATE_WINDOW`` s (monotonic wall time), with the
    header stamps of the samples that arrived."""

    def __init__(self) -> None:
        self.times: dict[str, deque[tuple[float, int]]] = {}

    def add(self, topic: str, now: float, stamp_ns: int) -> None:
        self.times.setdefault(topic, deque()).append((now, stamp_ns))
        self._trim(topic, now)

    def _trim(self, topic: str, now: float) -> deque[tuple[float, int]]:
        q = self.times.setdefault(topic, deque())
        while q and q[0][0] < now - RATE_WINDOW:
            q.popleft()
        return q

    def rate(self, topic: str, now: float) -> float:
        """Arrivals per second on ``topic``."""
        return len(self._trim(topic, now)) / RATE_WINDOW

    def stamp_rate(self, topic: str, now: float) -> float:
        """The sample rate of the stamps that arrived in the window [Hz] (NaN for fewer than 2):
        the sensor's rate, whether the stream comes in real time, faster or in bursts."""
        q = self._trim(topic, now)
        if len(q) < 2:
            return math.nan
        stamps = sorted(s for _, s in q)
        span = (stamps[-1] - stamps[0]) * 1e-9
        return (len(stamps) - 1) / span if span > 0 else math.nan


class ObserverHealth:
    """The state behind the node's diagnostics: input rates, surface torque seen, the
    innovation monitor of the running estimate, what was already reported."""

    def __init__(self) -> None:
        self.rates = InputRates()
        self.started = time.monotonic()
        self.last_torque: float | None = None  # monotonic time of the last non-zero surface torque
        self.monitor: InnovationMonitor | None = None
        self.skips_reported: Counter[str] = Counter()
        self.resets_reported: Counter[str] = Counter()

    def new_estimator(self) -> None:
        """The observer was (re)built: its innovations start afresh."""
        self.monitor = None

    def saw_joint_state(self, msg, idx: int, now: float) -> None:
        """Note a surface torque in a joint state (``effort``, finite and non-zero)."""
        if len(msg.effort) > idx and math.isfinite(msg.effort[idx]) and msg.effort[idx] != 0.0:
            self.last_torque = now

    def innovation(self, observer, t_ns: int, u: float, y, z: np.ndarray) -> None:
        """One estimated sample into the innovation monitor (made once the observer knows
        its nominal period)."""
        if self.monitor is None:
            if observer.nominal is None:
                return
            o = observer.options
            self.monitor = InnovationMonitor(
                observer.design, observer.nominal, o.timeout, o.jitter, window=CREDIBILITY_WINDOW
            )
        self.monitor.step(t_ns, u, y, z)

    def credibility(self) -> Credibility | None:
        return None if self.monitor is None else self.monitor.judge()


def credibility_values(c: Credibility | None) -> dict[str, str]:
    """The credibility as diagnostic key/values."""
    if c is None:
        return {"estimate_credible": "not judged", "credibility": "no estimate yet"}
    out = {
        "estimate_credible": {True: "yes", False: "no", None: "not judged"}[c.credible],
        "credibility": c.reason,
        "innovation_samples": str(c.samples),
        "innovation_effective_samples": f"{c.effective_samples:.0f}",
        "innovation_nis": f"{c.nis:.4g}",
        "innovation_nis_bound": f"{c.nis_bound:.4g}",
    }
    for name, v in c.innovation_rms.items():
        out[f"innovation_rms_{name}"] = f"{v:.4g}"
        out[f"innovation_model_std_{name}"] = f"{c.model_std[name]:.4g}"
    return out


def detector_input_values(source) -> dict[str, str]:
    """What the stick-slip detector (its status and events) runs on (a ``core.live.DetectorFeed``): ``lumped`` (the
    two-inertia estimate, at once) or ``wave`` (the wave relation's, ``detector_lag_s`` late: NaN until its
    smoothing is fixed), and why (``wave.choose_estimator``)."""
    return {"detector_input": source.kind, "detector_lag_s": f"{source.lag:.3f}", "detector_input_why": source.why}


def input_type_problems(node) -> list[str]:
    """Publishers of another type on a configured input topic (they never connect)."""
    problems = []
    wanted = {node.get_parameter("joint_states_topic").value: "sensor_msgs/msg/JointState"}
    if node.variant == "current":
        wanted[node.get_parameter("power_topic").value] = "sensor_msgs/msg/BatteryState"
    for topic, expect in wanted.items():
        try:
            infos = node.get_publishers_info_by_topic(topic)
        except Exception:
            continue
        for info in infos:
            if info.topic_type != expect:
                problems.append(
                    f"{info.node_name or 'a node'} publishes {info.topic_type} on {topic} (expected {expect})"
                )
    return problems


def _no_power(node, h: ObserverHealth, power_age: float, now: float) -> str:
    joint, power = node.get_parameter("joint_states_topic").value, node.get_parameter("power_topic").value
    msg = (
        f"no motor power on {power} for {'ever' if power_age == math.inf else f'{power_age:.1f} s'}: joint states "
        "cannot be paired"
    )
    if h.last_torque is not None and now - h.last_torque <= node.sensor_timeout:
        msg += (
            f"; surface torque is arriving on {joint}: start with -p variant:=torque (the torque variant needs no "
            "motor power)"
        )
    return msg


def level_and_message(
    node, h: ObserverHealth, now: float, cred: Credibility | None, new_skips: Counter, new_resets: Counter
):
    """The status level and message, the most urgent first."""
    wrong = input_type_problems(node)
    age = math.inf if node.rx.last_rx is None else now - node.rx.last_rx
    power_age = math.inf if node.rx.last_power is None else now - node.rx.last_power
    if wrong:
        return DiagnosticStatus.ERROR, "wrong message type: " + "; ".join(wrong)
    if node.rx.last_rx is None:
        topics = [node.get_parameter("joint_states_topic").value] + (
            [node.get_parameter("power_topic").value] if node.variant == "current" else []
        )
        return (
            DiagnosticStatus.OK,
            f"waiting for input on {' and '.join(topics)} (no sample yet, {now - h.started:.0f} s)",
        )
    if age > node.sensor_timeout:
        return DiagnosticStatus.STALE, f"no input for {age:.1f} s"
    if node.variant == "current" and power_age > node.sensor_timeout:
        return DiagnosticStatus.WARN, _no_power(node, h, power_age, now)
    if cred is not None and cred.credible is False:
        return DiagnosticStatus.WARN, f"{cred.reason} (observer {node.design.label}, last {CREDIBILITY_WINDOW:g} s)"
    if new_skips:
        return DiagnosticStatus.WARN, "samples rejected in the last second: " + ", ".join(
            f"{n} {r}" for r, n in new_skips.most_common()
        )
    if new_resets:
        return DiagnosticStatus.WARN, "observer re-initialised: " + ", ".join(
            f"{r.replace('_', ' ')}" for r in new_resets
        )
    return DiagnosticStatus.OK, "estimating"


def observer_status(node, h: ObserverHealth, name: str) -> DiagnosticStatus:
    """The node's health as one DiagnosticStatus (called at 1 Hz)."""
    now = time.monotonic()
    skipped = node.observer.skipped + node.skipped
    new_skips = skipped - h.skips_reported
    h.skips_reported = Counter(skipped)
    resets = Counter({k: v for k, v in node.observer.resets.items() if k != "start"})
    new_resets = resets - h.resets_reported
    h.resets_reported = resets
    cred = h.credibility()
    level, msg = level_and_message(node, h, now, cred, new_skips, new_resets)
    age = math.inf if node.rx.last_rx is None else now - node.rx.last_rx
    surface = h.rates.rate("surface", now)
    stamp_rate = h.rates.stamp_rate("surface", now)
    values = {
        "input_rate_hz": f"{surface:g}",
        "surface_rate_hz": f"{surface:g}",
        "sample_rate_hz": "-" if math.isnan(stamp_rate) else f"{stamp_rate:.4g}",
    }
    if node.variant == "current":
        values["power_rate_hz"] = f"{h.rates.rate('power', now):g}"
    values.update(
        {
            "last_sample_age_s": "inf" if age == math.inf else f"{age:.3f}",
            "samples_estimated": str(node.published),
            "samples_skipped": str(sum(skipped.values())),
            "unpaired": str(node.unpaired),
            "resets": str(sum(resets.values())),
            "design": node.design.label,
            "variant": node.variant,
            "stick_slip": node.detector.severity,
            **detector_input_values(node.chain.input),
            **credibility_values(cred),
        }
    )
    if node.wave is not None:  # a long string: the wave relation's estimate, this late (NaN until its smoothing is set)
        values["wave_lag_s"] = f"{node.wave.lag:.3f}"
        values["wave_estimates"] = str(node.wave.published)
    for reason, n in sorted(skipped.items()):
        values[f"skipped_{reason}"] = str(n)
    for reason, n in sorted(resets.items()):
        values[f"reset_{reason}"] = str(n)
    return DiagnosticStatus(
        level=level,
        name=name,
        message=msg,
        hardware_id="drill_string",
        values=[KeyValue(key=k, value=v) for k, v in values.items()],
    )
