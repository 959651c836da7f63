"""``drillstring_calibrate LOG --output FITTED.yaml``: fit the rig's bit-rock law (μs, μd, Tc) from a log,
and the string's k, Jb, Cb when the log has a measured bit speed."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

from drillstring_observer.cli.common import add_observer_args, analysis_config
from drillstring_sim.cli.parser import tool_parser
from drillstring_sim.cli.run import run_cli
from drillstring_sim.errors import ConfigError

EXAMPLE = "drillstring_calibrate run1 --output rig7.yaml   (then: drillstring_analyze run2 --params rig7.yaml ...)"


def build_parser() -> argparse.ArgumentParser:
    ap = tool_parser("drillstring_calibrate", __doc__.split("\n\n")[0], EXAMPLE)
    ap.add_argument(
        "log", help="a log with weight on bit, and surface signals (or a measured bit speed and torque-on-bit)"
    )
    ap.add_argument("--output", required=True, help="the fitted parameters YAML to write (calibration.png beside it)")
    ap.add_argument(
        "--map", default=None, help="field map YAML (weight_on_bit, and bit_speed/torque_on_bit when measured)"
    )
    ap.add_argument("--force", action="store_true", help="overwrite an existing output")
    add_observer_args(ap)
    return ap


def _fit_string(sig, cal, params):
    """(StringFit or None, why not): k, Jb, Cb from the measured bit speed and the fitted law."""
    from drillstring_observer.core.detection import detect
    from drillstring_observer.core.rig import BitRockLaw, fit_string
    from drillstring_sim.errors import ParameterError

    bit = sig.bit_speed_measured
    if bit is None or not np.isfinite(bit).any():
        return None, (
            "the log has no measured bit speed (map a bit_speed signal); the observer's bit speed is "
            "computed from k, Jb and Cb, so it cannot fit them"
        )
    top = sig.surface_speed
    if top is None or np.isfinite(top).sum() < 10:
        return None, "the log has no surface speed: the string's twist is built from the top and bit speeds"
    ok = np.flatnonzero(np.isfinite(bit) & np.isfinite(top))
    fill = [np.interp(sig.t, sig.t[ok], a[ok]) for a in (bit, top)]
    phases = detect(sig.t_ns, fill[0], fill[1]).phases
    law = BitRockLaw(cal.mu_s, cal.mu_d, cal.cutting_torque, cal.ci["mu_s"], cal.ci["mu_d"])
    try:
        fit = fit_string(sig.t, bit, top, sig.weight_on_bit / params.g, phases, law, params)
    except ParameterError as err:
        return None, str(err)
    if sig.torque_on_bit is None:
        fit.notes.append(
            "the law (its mu_s - mu_d sets the scale of k, Jb, Cb) was fitted from the observer's torque-on-bit, "
            "which assumes the given k, Jb, Cb: map a measured torque_on_bit, or run again with --params of this fit"
        )
    return fit, ""


def _report(log, source, cal, fit, why, out) -> None:
    ci = {k: ("held" if not np.isfinite(v) else f"± {v:.3g}") for k, v in cal.ci.items()}
    print(f"{log}: fitted from {source}; {cal.wob_levels}")
    print(
        f"  mu_s {cal.mu_s:.4f} {ci['mu_s']}, mu_d {cal.mu_d:.4f} {ci['mu_d']}, cutting torque "
        f"{cal.cutting_torque:.4g} N·m {ci['cutting_torque']}"
    )
    print(
        f"  residual RMS: sliding {cal.residual_rms['sliding']:.3g} N·m, breakaways "
        f"{cal.residual_rms['breakaway']:.3g} N·m "
        f"({cal.breakaways} breakaways)"
    )
    for n in cal.notes:
        print(f"  note: {n}")
    if fit is None:
        print(f"  k, Jb, Cb not fitted (kept from the parameters): {why}")
    else:
        print(
            f"  string from the measured bit speed ({fit.slips} slides, residual {100 * fit.residual_rel:.2f} %): "
            + ", ".join(f"{n} {getattr(fit, n):.4g} ± {fit.ci[n]:.2g}" for n in ("k", "Jb", "Cb"))
        )
        for n in fit.notes:
            print(f"  note: {n}")
    print(f"  parameters in {out} (use --params {out}), figure {out.with_name('calibration.png')}")


def _main(argv: list[str]) -> int:
    from drillstring_observer.core.analysis import analyze
    from drillstring_observer.core.rig import fit_bit_rock
    from drillstring_observer.io.logs import load_map, read_signals
    from drillstring_observer.io.outputs import draw_calibration, ensure_folder, string_lines, write_params_yaml
    from drillstring_sim.io.config import load_params

    args = build_parser().parse_args(argv)
    out = Path(args.output)
    if out.exists() and not args.force:
        raise ConfigError(f"{out}: exists (use --force to overwrite)")
    params = load_params(args.params)
    sig, _ = read_signals(args.log, load_map(args.map))
    if sig.weight_on_bit is None or not np.isfinite(sig.weight_on_bit).any():
        raise ConfigError(
            f"{args.log}: no weight on bit in the log (map a weight_on_bit signal): the law's friction is per WOB"
        )
    res = analyze(sig, params, analysis_config(args))
    measured = sig.bit_speed_measured is not None and sig.torque_on_bit is not None
    if measured:
        bit, tob, source = sig.bit_speed_measured, sig.torque_on_bit, "measured bit speed and torque-on-bit"
    elif res.z is not None:
        bit, tob, source = (
            res.bit_speed_est,
            res.torque_on_bit_est,
            f"the observer's estimates ({res.summary.observer.estimator.value})",
        )
    else:
        raise ConfigError(
            f"{args.log}: neither a measured bit speed and torque-on-bit nor an estimate: {res.summary.observer.reason}"
        )
    wob = sig.weight_on_bit / params.g  # N -> kg
    period = float(np.median([c.period for c in res.detection.cycles])) if res.detection.cycles else float("nan")
    cal = fit_bit_rock(sig.t, bit, tob, wob, sig.surface_speed, res.detection.phases, period, params)
    fit, why = _fit_string(sig, cal, params)
    fitted = cal.params(params) if fit is None else fit.params(cal.params(params))
    ensure_folder(out.parent)
    write_params_yaml(
        cal, fitted, out, str(args.log), string_lines(fit, why) + [f"# note: {n}" for n in (fit.notes if fit else [])]
    )
    draw_calibration(bit, tob, wob, cal, params, out.with_name("calibration.png"))
    _report(args.log, source, cal, fit, why, out)
    return 0


def main(argv: list[str] | None = None) -> int:
    return run_cli("drillstring_calibrate", _main, sys.argv[1:] if argv is None else argv)


if __name__ == "__main__":
    sys.exit(main())
