"""A log through the whole analysis, chunk by chunk, every output written as it goes (file adapter).

The one pipeline behind ``drillstring_analyze`` (and every tool that analyses a log): the log
source hands out aligned chunks, the core ``Analyzer`` observes and detects, and the writers
(results.mcap, estimates.csv, the figure's envelopes) take each part; memory is bounded by the
chunk at any log length. A read that fails part-way is run again on a salvaged copy
(``with_chunks``): the outputs of the abandoned pass are let go first.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, replace
from pathlib import Path

from drillstring_observer.core.analysis import AnalysisResult, Analyzer, SourceSummary
from drillstring_observer.core.estimation import LogCredibility
from drillstring_observer.core.smoothing import Estimator
from drillstring_observer.io.logs import ChunkRead, ReadStats, with_chunks
from drillstring_observer.io.logs.plausibility import small_torque
from drillstring_observer.io.outputs import (
    DECIMATED_NS,
    FULL,
    NONE,
    EstimatesCsv,
    EstimatesParquet,
    Plot,
    ResultsMcap,
    draw_report,
    write_events_csv,
    write_indicators_csv,
    write_phases_csv,
    write_summary,
)
from drillstring_observer.io.units import SI, OutputUnits


@dataclass(frozen=True)
class PerSample:
    """The per-sample outputs asked for beside the CSVs and the figure: results.mcap's mode
    (``FULL``, ``DECIMATED``, ``NONE``: ``results_mcap.RESULTS_MODES``) and estimates.parquet."""

    results_mcap: str = FULL
    parquet: bool = False


class _Outputs:
    """The per-sample outputs of one pass, opened with its first chunk."""

    def __init__(
        self, out: Path, an: Analyzer, csv: bool, figure: bool, total: int, units: OutputUnits, tap, want: PerSample
    ) -> None:
        self.tap = tap
        wanted = an.estimated or an.tally.indicators is not None  # the estimates, or the surface indicators
        every = 0 if want.results_mcap == FULL else DECIMATED_NS
        mcap = wanted and want.results_mcap != NONE
        self.mc = ResultsMcap(out / "results.mcap", an.names, every) if mcap else None
        self.est = EstimatesCsv(out / "estimates.csv", units) if csv else None
        self.pq = EstimatesParquet(out / "estimates.parquet") if want.parquet and an.estimated else None
        self.plot = Plot(total) if figure else None

    def add(self, part, an: Analyzer) -> None:
        if self.mc is not None:
            self.mc.add(part, an.detector.events)
        if self.est is not None:
            self.est.add(part, an.names)
        if self.pq is not None:
            self.pq.add(part, an.names)
        if self.plot is not None:
            self.plot.add(part, an.names)
        if self.tap is not None:
            self.tap(part, an.names)

    def abort(self) -> None:
        for w in (self.mc, self.est, self.pq):
            if w is not None:
                w.abort()

    def close(self, res: AnalysisResult) -> int:
        n_results = self.mc.close(res.detection.events, res.indicators) if self.mc is not None else 0
        for w in (self.est, self.pq):
            if w is not None:
                w.close()
        return n_results


def _consume(
    chunks: ChunkRead,
    an: Analyzer,
    out: Path,
    csv: bool,
    figure: bool,
    timing: dict,
    units: OutputUnits = SI,
    cred: LogCredibility | None = None,
    tap=None,
    want: PerSample = PerSample(),
):
    """Feed the chunks through the analyzer, the credibility judge and the writers; (outputs, log start [s])."""
    outputs, t_start = None, None
    it = iter(chunks)
    try:
        while True:
            t0 = time.perf_counter()
            sig = next(it, None)
            timing["read"] += time.perf_counter() - t0
            if sig is None:
                part = an.flush()  # a smoother's last samples
                if cred is not None:
                    cred.feed(part)
                if outputs is not None and part is not None and part.signals.t_ns.size:
                    outputs.add(part, an)
                return outputs, t_start or 0.0
            part = an.feed(sig)
            if cred is not None:
                cred.feed(part)
            t0 = time.perf_counter()
            if outputs is None:
                t_start = float(sig.t[0]) if sig.t_ns.size else 0.0
                outputs = _Outputs(out, an, csv, figure, chunks.base_messages or sig.t_ns.size, units, tap, want)
            if part.signals.t_ns.size:  # a smoother holds a chunk's newest samples back
                outputs.add(part, an)
            timing["write"] += time.perf_counter() - t0
    except BaseException:
        # a read that fails part-way is run again on a salvaged copy: let go of the files now,
        # so nothing of this pass is flushed into the next one's
        if outputs is not None:
            outputs.abort()
        raise


def _verdict(cred: LogCredibility, an: Analyzer):
    """The credibility verdict: the lumped filter's innovations, or the wave relation's own check where it made
    the bit's estimate (its figures beside; the innovations judge the lumped model, which is not the estimate)."""
    verdict = cred.verdict()
    wave = an.wave_credibility()
    if verdict is None or wave is None:
        return verdict
    return replace(verdict, credible=wave.credible, reason=f"wave relation: {wave.why}")


def _figure_name(log) -> str:
    if isinstance(log, (str, Path)):
        return Path(log).name
    return f"{Path(log[0]).name} (+{len(log) - 1} files)" if len(log) > 1 else Path(log[0]).name


def _title(name: str, res: AnalysisResult) -> str:
    """The figure's title: the log and the estimator that made the estimate."""
    obs = res.summary.observer
    if not obs.estimated:
        return name
    share = obs.stick_share
    kept = (
        f" (stick/slip-aware on {100 * share:.0f} % of the log)"
        if share is not None and obs.estimator is Estimator.AUTO
        else ""
    )
    sm = obs.string_model
    wave = f", bit from the wave relation (τ {sm.travel_time_s:.2g} s)" if sm is not None and sm.kind == "wave" else ""
    return f"{name} — {obs.design} {obs.estimator.label}{kept}{wave}"


def _log_name(log) -> str:
    """How the summary and the figure name a log: its path, or its files' paths (several files of one log)."""
    if isinstance(log, (str, Path)):
        return str(log)
    return " ".join(str(p) for p in log)


@dataclass(frozen=True)
class LogAnalysis:
    """A log analysed: the result, what the read counted, the log's first time [s] and the
    messages written to results.mcap."""

    result: AnalysisResult
    stats: ReadStats
    t_start: float
    results_mcap_messages: int


def run_analysis(
    log,
    out: Path,
    params,
    cfg,
    fmap,
    csv: bool,
    figure: bool,
    progress=None,
    chunk: int | None = None,
    units: OutputUnits = SI,
    tap=None,
    want: PerSample = PerSample(),
):
    """The log through the analysis, every output written in ``out`` (CSVs and the figure in
    ``units``) but summary.json (``analyze_log`` adds the source's counts to it); ``tap(part,
    state names)``, when given, sees every part as the writers do (the demo's interval figures);
    ``want``: results.mcap's mode and estimates.parquet."""
    if fmap is not None:  # what the map says of its channels: a recorder's interval averages
        ind = replace(
            cfg.indicators,
            torque_average_s=fmap.average("surface_torque"),
            speed_average_s=fmap.average("surface_speed"),
        )
        cfg = replace(cfg, indicators=ind)

    def consume(chunks: ChunkRead):
        an = Analyzer(params, cfg)
        timing = {"read": 0.0, "write": 0.0}
        cred = LogCredibility(an)
        outputs, t_start = _consume(chunks, an, out, csv, figure, timing, units, cred, tap, want)
        res = an.finish()
        res.summary.credibility = _verdict(cred, an)
        t0 = time.perf_counter()
        n_results = outputs.close(res) if outputs is not None else 0
        write_events_csv(res, out / "events.csv", units)
        write_phases_csv(res, out / "stick_phases.csv", units)
        write_indicators_csv(res, out, units)
        timing["write"] += time.perf_counter() - t0
        t0 = time.perf_counter()
        if outputs is not None and outputs.plot is not None:
            draw_report(outputs.plot, res, out / "report.png", title=_title(_figure_name(log), res), units=units)
        timing["figure"] = time.perf_counter() - t0
        # the analysis' own observe/detect time was spent inside the read/write loop;
        # read = the log source's own time + decode (CDR to arrays) + align
        read = chunks.stats()
        dec, ali = read.decode_s, read.align_s
        res.summary.timing_s = {
            "read": round(timing["read"] - dec - ali, 3),
            "decode": round(dec, 3),
            "align": round(ali, 3),
            **res.summary.timing_s,
            "write": round(timing["write"], 3),
            "figure": round(timing["figure"], 3),
        }
        return res, t_start, n_results

    small = small_torque(params.k)  # the unit check on the rig's own scale (a lab rig's 5 N·m are no surprise)
    (res, t_start, n_results), stats = with_chunks(log, consume, fmap, progress=progress, chunk=chunk, min_torque=small)
    return LogAnalysis(res, stats, t_start, n_results)


def analyze_log(
    log,
    out: Path,
    params,
    cfg,
    fmap,
    csv: bool,
    figure: bool,
    progress=None,
    units: OutputUnits = SI,
    tap=None,
    want: PerSample = PerSample(),
) -> LogAnalysis:
    """``drillstring_analyze``'s whole job on one log: ``run_analysis``, then summary.json with
    the source's counts and the total time; ``log`` is named in the summary as given. The one
    path every tool that analyses a log takes (the fleet and the demo too)."""
    t0 = time.perf_counter()
    log = Path(log) if isinstance(log, str) else log
    done = run_analysis(log, out, params, cfg, fmap, csv, figure, progress, units=units, tap=tap, want=want)
    stats, summary = done.stats, done.result.summary
    summary.source = SourceSummary(
        log=_log_name(log),
        messages=stats.messages,
        skipped_messages=stats.skipped_messages,
        skipped_rows=stats.skipped_rows or None,
        late_samples=stats.late_samples,
        salvaged=stats.salvaged,
    )
    summary.warnings = list(stats.warnings)  # implausible or assumed units (the console prints them too)
    summary.timing_s["total"] = round(time.perf_counter() - t0, 3)
    write_summary(done.result, out / "summary.json")
    return done
