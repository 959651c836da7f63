"""The surface indicators of a log fed chunk by chunk: windows on a fixed grid from the first sample, each
computed once all its samples are in (``windows.window_rows``); any chunking gives the same rows."""

from __future__ import annotations

import math

import numpy as np

from drillstring_observer.core.lowrate.config import IndicatorConfig
from drillstring_observer.core.lowrate.string_depth import string_at
from drillstring_observer.core.lowrate.summary import IndicatorSummary, summarize
from drillstring_observer.core.lowrate.windows import COLUMNS, IndicatorRows, bottom_source, window_rows
from drillstring_sim.core.params import Geometry

FULL = 0.5  # a window with fewer than this share of its expected samples (a gap) is left out


def window_length(cfg: IndicatorConfig, geometry: Geometry | None, sample_period: float) -> tuple[float, str]:
    """The window [s] and why: the config's, else ``periods`` first-mode periods of the string as the params
    file gives it (the deepest the log is likely to reach), at least ``min_samples`` samples."""
    least = cfg.min_samples * sample_period if math.isfinite(sample_period) else 0.0
    if cfg.window_s > 0:
        short = ""
        if geometry is not None and cfg.window_s < (p := string_at(geometry).period_s):
            short = f": shorter than the string's first-mode period {p:.3g} s, a window may miss the swing"
        return cfg.window_s, f"{cfg.window_s:.3g} s (given{short})"
    if geometry is None:
        w = max(cfg.fallback_window_s, least)
        return w, f"{w:.3g} s (no string geometry to take the period from)"
    p = string_at(geometry).period_s
    w = max(cfg.periods * p, least)
    return (
        w,
        f"{w:.3g} s ({cfg.periods:g} × the string's first-mode period {p:.3g} s, at least {cfg.min_samples} samples)",
    )


class IndicatorStream:
    """Rows of complete windows as the samples come (``feed``), the last one with ``finish``."""

    def __init__(self, cfg: IndicatorConfig, geometry: Geometry | None, sample_period: float, has: set[str]) -> None:
        self.cfg, self.geometry = cfg, geometry
        self.window_s, self.window_why = window_length(cfg, geometry, sample_period)
        self.window_ns = int(round(self.window_s * 1e9))
        self.expected = self.window_s / sample_period if sample_period > 0 else 0.0
        self.source = bottom_source("weight_on_bit" in has, {"bit_depth", "hole_depth"} <= has)
        self.has, self.sample_period = has, sample_period
        self.t0: int | None = None
        self.held: dict[str, np.ndarray] = {}
        self.held_states = np.zeros(0, np.int8)
        self.rows: list[IndicatorRows] = []

    def feed(self, cols: dict[str, np.ndarray | None], states: np.ndarray) -> IndicatorRows:
        """The windows this chunk completes; ``cols`` has ``t_ns`` and any of ``COLUMNS`` (None: not in the log)."""
        t = cols["t_ns"]
        if t is None or t.size == 0:
            return IndicatorRows.concat([])
        if self.t0 is None:
            self.t0 = int(t[0])
        merged = {k: v for k, v in cols.items() if v is not None and (k == "t_ns" or k in COLUMNS)}
        if self.held:
            merged = {k: np.concatenate((self.held[k], v)) for k, v in merged.items()}
        states = np.concatenate((self.held_states, states))
        idx = (merged["t_ns"] - self.t0) // self.window_ns
        cut = int(np.searchsorted(idx, idx[-1], side="left"))  # the last window may go on in the next chunk
        self.held = {k: v[cut:] for k, v in merged.items()}
        self.held_states = states[cut:]
        return self._rows({k: v[:cut] for k, v in merged.items()}, idx[:cut], states[:cut])

    def finish(self) -> IndicatorRows:
        """The last window, if its samples cover it (``FULL``)."""
        if not self.held or self.held["t_ns"].size == 0:
            return IndicatorRows.concat([])
        held, self.held = self.held, {}
        idx = (held["t_ns"] - self.t0) // self.window_ns
        rows = self._rows(held, idx, self.held_states)
        if len(rows):  # the log ends inside its last window: the window ends with it (its time is what was logged)
            last = int(held["t_ns"][-1]) + int(round(self.sample_period * 1e9))
            rows.end_ns[-1] = min(int(rows.end_ns[-1]), last)
        return rows

    def _rows(self, cols: dict, idx: np.ndarray, states: np.ndarray) -> IndicatorRows:
        if idx.size == 0:
            return IndicatorRows.concat([])
        assert self.t0 is not None
        frame = (self.t0, self.window_ns)
        rows = window_rows(cols, idx, states, frame, self.geometry, self.cfg, self.source, self.sample_period)
        keep = rows.samples >= FULL * self.expected
        out = IndicatorRows(**{k: v[keep] for k, v in vars(rows).items()})
        self.rows.append(out)
        return out

    def all_rows(self) -> IndicatorRows:
        return IndicatorRows.concat(self.rows)

    def cannot(self) -> list[str]:
        """What the log's channels do not allow, and why (the summary's ``cannot``)."""
        has, out = self.has, []
        if not ({"surface_torque", "surface_torque_max"} & has):
            out.append("no surface torque: no torque spread index, no bit SSI and no class (the rpm spread only)")
        if self.geometry is None:
            out.append(
                "no string geometry (a params file with geometry:): no bit SSI, no class and no string parameters "
                "over depth (the torque and rpm spreads only)"
            )
        elif "bit_depth" not in has:
            s = string_at(self.geometry)
            out.append(f"no bit depth: the params file's string ({s.pipe_length_m:.0f} m of pipe) throughout")
        if self.source == "rotating":
            out.append(
                "no WOB and no bit and hole depths: on and off bottom not told apart, every rotating window counted"
            )
        if self.window_why.startswith(f"{self.window_s:.3g} s (given:"):
            out.append(f"the window {self.window_why}: those windows are lower bounds")
        if self.geometry is not None and "surface_torque_max" not in has:
            p = min(string_at(self.geometry, r).period_s for r in (None, *self._depths()))
            if self.sample_period > 0.5 * p:
                out.append(
                    f"samples every {self.sample_period:.3g} s without MIN/MAX channels do not resolve the string's "
                    f"{p:.3g} s period: the swing is aliased, the spreads and the bit SSI are lower bounds there"
                )
        if "surface_torque_max" not in has and self.cfg.torque_average_s > 0:
            out.append(
                f"the torque is a {self.cfg.torque_average_s:g} s average without MIN/MAX channels: its swing "
                "corrected by the attenuation at the string's period, a lower bound where that keeps under "
                f"{100 * self.cfg.min_attenuation:.0f} %"
            )
        return out

    def _depths(self) -> list[float]:
        """The counted windows' shallowest depth (the string's shortest period), if any is known."""
        rows = self.all_rows()
        d = rows.depth_m[rows.on_bottom & np.isfinite(rows.depth_m)] if len(rows) else np.zeros(0)
        return [float(d.min())] if d.size else []

    def summary(self) -> IndicatorSummary:
        bands = (self.cfg.mild_ssi, self.cfg.severe_ssi)
        window = (self.window_s, self.window_why)
        return summarize(self.all_rows(), window, self.source, self.geometry, self.cannot(), bands)
