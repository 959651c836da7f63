"""``drillstring_calibrate LOG --output FITTED.yaml``: fit the rig's bit-rock law (μs, μd, Tc) from a log,
and the string's k, Jb, Cb when the log has a measured bit speed."""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import numpy as np

from drillstring_observer.cli.common import add_observer_args, analysis_config
from drillstring_sim.cli.parser import tool_parser
from drillstring_sim.cli.run import run_cli
from drillstring_sim.errors import ConfigError

EXAMPLE = "drillstring_calibrate run1 --output rig7.yaml   (then: drillstring_analyze run2 --params rig7.yaml ...)"


def build_parser() -> argparse.ArgumentParser:
    from drillstring_observer.cli.rig_base import rig_names

    ap = tool_parser("drillstring_calibrate", __doc__.split("\n\n")[0], EXAMPLE)
    ap.add_argument(
        "log", help="a log with weight on bit, and surface signals (or a measured bit speed and torque-on-bit)"
    )
    ap.add_argument("--output", required=True, help="the fitted parameters YAML to write (calibration.png beside it)")
    ap.add_argument(
        "--map", default=None, help="field map YAML (weight_on_bit, and bit_speed/torque_on_bit when measured)"
    )
    ap.add_argument("--force", action="store_true", help="overwrite an existing output")
    ap.add_argument(
        "--rig",
        choices=rig_names(),
        default=None,
        help="the base rig is this preset's parameters (instead of --params): what the log does not identify keeps "
        "its value",
    )
    ap.add_argument(
        "--write-unidentified",
        default="",
        metavar="NAMES",
        help=f"write these fitted values even when the log does not identify them (comma list of {', '.join(FITTED)})",
    )
    add_observer_args(ap)
    return ap


FITTED = ("mu_s", "mu_d", "cutting_torque", "k", "Jb", "Cb")


def _names(text: str) -> frozenset[str]:
    names = frozenset(n.strip() for n in text.split(",") if n.strip())
    unknown = sorted(names - set(FITTED))
    if unknown:
        raise ConfigError(f"--write-unidentified: unknown parameter {unknown[0]!r} (one of {', '.join(FITTED)})")
    return names


def _fit_string(sig, cal, params, force):
    """(StringFit or None, why not, stick phases on the measured bit speed or None): k, Jb, Cb from the
    measured bit speed and the fitted law."""
    from drillstring_observer.core.detection import detect
    from drillstring_observer.core.rig import BitRockLaw, fit_string
    from drillstring_sim.errors import ParameterError

    bit = sig.bit_speed_measured
    if bit is None or not np.isfinite(bit).any():
        return (
            None,
            (
                "the log has no measured bit speed (map a bit_speed signal); the observer's bit speed is "
                "computed from k, Jb and Cb, so it cannot fit them"
            ),
            None,
        )
    top = sig.surface_speed
    if top is None or np.isfinite(top).sum() < 10:
        return None, "the log has no surface speed: the string's twist is built from the top and bit speeds", None
    ok = np.flatnonzero(np.isfinite(bit) & np.isfinite(top))
    fill = [np.interp(sig.t, sig.t[ok], a[ok]) for a in (bit, top)]
    phases = detect(sig.t_ns, fill[0], fill[1]).phases
    law = BitRockLaw(cal.mu_s, cal.mu_d, cal.cutting_torque, cal.ci["mu_s"], cal.ci["mu_d"])
    try:
        fit = fit_string(sig.t, bit, top, sig.weight_on_bit / params.g, phases, law, params, force)
    except ParameterError as err:
        return None, str(err), phases
    if sig.torque_on_bit is None:
        fit.notes.append(
            "the law (its mu_s - mu_d sets the scale of k, Jb, Cb) was fitted from the observer's torque-on-bit, "
            "which assumes the given k, Jb, Cb: map a measured torque_on_bit, or run again with --params of this fit"
        )
    return fit, "", phases


def _long_string(args):
    """The geometry of a long string (the wave relation makes its estimates: ``wave.choose_estimator``), else None."""
    from drillstring_observer.core.wave import choose_estimator
    from drillstring_sim.io.config import load_geometry

    g = load_geometry(args.params)
    return g if g is not None and choose_estimator(g).kind == "wave" else None


def _check_string(sig, geometry, fitted, bit, tob, wob, phases):
    """``_check`` on the distributed string of a long string's geometry (issue 23)."""
    from drillstring_observer.core.detection import detect
    from drillstring_observer.core.rig import check
    from drillstring_sim.errors import ParameterError

    logf = check.figures(sig.t, bit, tob, wob, sig.surface_speed, phases)
    if not np.isfinite(logf.period):
        return None, "the log has fewer than 3 stick phases"
    dc = sig.motor_voltage is not None and np.isfinite(sig.motor_voltage).any()
    volts = float(np.nanmedian(sig.motor_voltage)) if dc else math.nan
    op = check.OperatingPoint(volts, float(np.nanmean(wob)), float(np.nanmean(sig.surface_speed)), "")
    try:
        t, b, q, w, tp = check.simulate_string_at(geometry, fitted, op, logf.period, dc)
    except (ParameterError, ValueError) as err:
        return None, f"the fitted law on the string cannot be simulated at the log's operating point: {err}"
    simf = check.figures(t, b, q, w, tp, detect(np.round(t * 1e9).astype(np.int64), b, tp).phases)
    if not np.isfinite(simf.period):
        return (
            None,
            f"the fitted law on the string does not stick-slip at the log's operating point (WOB {op.wob:.4g} kg)",
        )
    how = (
        f"the DC motor at {volts:.4g} V, the log's" if dc else f"a stiff speed control at {op.surface_speed:.4g} rad/s"
    )
    return check.compare(logf, simf), f"the distributed string of the geometry, {how}; WOB {op.wob:.4g} kg, its mean"


def _check(sig, fitted, bit, tob, wob, phases):
    """(rows or None, the operating point or why not): the fitted rig simulated at the log's operating point."""
    from drillstring_observer.core.detection import detect
    from drillstring_observer.core.rig import check
    from drillstring_sim.errors import ParameterError

    logf = check.figures(sig.t, bit, tob, wob, sig.surface_speed, phases)
    if not np.isfinite(logf.period):
        return None, "the log has fewer than 3 stick phases"
    top = float(np.nanmean(sig.surface_speed))
    measured = sig.motor_voltage is not None and np.isfinite(sig.motor_voltage).any()
    volts = (
        float(np.nanmedian(sig.motor_voltage))
        if measured
        else check.steady_voltage(fitted, top, float(np.nanmean(bit)), float(np.nanmean(np.abs(tob))))
    )
    op = check.OperatingPoint(volts, float(np.nanmean(wob)), top, "the log's motor voltage" if measured else "")
    rate = 1.0 / sig.median_period()
    try:
        for _ in range(1 if measured else 2):  # without a measured voltage: one correction on the surface speed
            t, b, q, w, tp = check.simulate_at(fitted, op, logf.period, rate)
            simf = check.figures(t, b, q, w, tp, detect(np.round(t * 1e9).astype(np.int64), b, tp).phases)
            if not measured:
                op = check.OperatingPoint(check.corrected_voltage(fitted, op, float(np.mean(tp))), op.wob, top, "")
    except (ParameterError, ValueError) as err:
        return None, f"the fitted rig cannot be simulated at the log's operating point: {err}"
    if not np.isfinite(simf.period):
        return None, f"the fitted rig does not stick-slip at the log's operating point ({volts:.4g} V, {op.wob:.4g} kg)"
    src = op.source or f"the voltage that gives the log's mean surface speed {top:.4g} rad/s"
    return check.compare(logf, simf), f"{volts:.4g} V, {src}; WOB {op.wob:.4g} kg, its mean"


def _law_inputs(args, sig, res):
    """(bit speed, torque-on-bit, what they are): measured downhole, or the observer's estimates."""
    if sig.bit_speed_measured is not None and sig.torque_on_bit is not None:
        return sig.bit_speed_measured, sig.torque_on_bit, "measured bit speed and torque-on-bit"
    if res.z is not None:
        return (
            res.bit_speed_est,
            res.torque_on_bit_est,
            f"the observer's estimates ({res.summary.observer.estimator.value})",
        )
    raise ConfigError(
        f"{args.log}: neither a measured bit speed and torque-on-bit nor an estimate: {res.summary.observer.reason}"
    )


def _kept(cal, fit) -> tuple[str, ...]:
    """The fitted parameters that are the base's values in the file."""
    return tuple(cal.held) + (("k", "Jb", "Cb") if fit is None else tuple(fit.held))


def _main(argv: list[str]) -> int:
    from drillstring_observer.cli.rig_base import load_base, refuse_other_scale
    from drillstring_observer.core.analysis import analyze
    from drillstring_observer.core.rig import fit_bit_rock
    from drillstring_observer.io.logs import load_map, read_signals
    from drillstring_observer.io.outputs import calibration as files
    from drillstring_observer.io.outputs import ensure_folder

    args = build_parser().parse_args(argv)
    out = Path(args.output)
    if out.exists() and not args.force:
        raise ConfigError(f"{out}: exists (use --force to overwrite)")
    force = _names(args.write_unidentified)
    params, sources, named = load_base(args.params, args.rig)
    sig, _ = read_signals(args.log, load_map(args.map))
    if sig.weight_on_bit is None or not np.isfinite(sig.weight_on_bit).any():
        raise ConfigError(
            f"{args.log}: no weight on bit in the log (map a weight_on_bit signal): the law's friction is per WOB"
        )
    wob = sig.weight_on_bit / params.g  # N -> kg
    if named is None:
        refuse_other_scale(args.log, sig, float(np.nanmean(wob)))
    res = analyze(sig, params, analysis_config(args))
    bit, tob, source = _law_inputs(args, sig, res)
    period = float(np.median([c.period for c in res.detection.cycles])) if res.detection.cycles else float("nan")
    cal = fit_bit_rock(sig.t, bit, tob, wob, sig.surface_speed, res.detection.phases, period, params, force=force)
    geometry = _long_string(args)
    if geometry is None:
        fit, why, phases = _fit_string(sig, cal, params, force)
    else:  # the string is its geometry: the two-inertia k, Jb, Cb are not what estimates or checks it
        fit, why, phases = None, "a long string (the wave relation): the string is the params file's geometry", None
    fitted = cal.params(params) if fit is None else fit.params(cal.params(params))
    at = phases if phases is not None else res.detection.phases
    if geometry is None:
        rows, how = _check(sig, fitted, bit, tob, wob, at)
    else:
        rows, how = _check_string(sig, geometry, fitted, bit, tob, wob, at)
    g_r = 0.5 * params.g * params.Rbit
    lines = [
        f"drillstring_calibrate {args.log}: fitted from {source}, base rig {named or 'the default (Table 1-2)'}",
        *files.law_lines(cal, g_r),
        *files.string_lines(fit, why),
        *files.check_lines(rows, how, _kept(cal, fit)),
    ]
    ensure_folder(out.parent)
    files.write_params_yaml(fitted, out, lines, files.provenance(cal, fit, why, sources, force))
    files.draw_calibration(
        bit, tob, wob, cal, params, out.with_name("calibration.png"), files.check_lines(rows, how, _kept(cal, fit))
    )
    print(lines[0])
    for line in lines[1:]:
        print(f"  {line}")
    print(f"  parameters in {out} (use --params {out}), figure {out.with_name('calibration.png')}")
    return 0


def main(argv: list[str] | None = None) -> int:
    return run_cli("drillstring_calibrate", _main, sys.argv[1:] if argv is None else argv)


if __name__ == "__main__":
    sys.exit(main())
