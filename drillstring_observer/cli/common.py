"""Command-line pieces shared by every tool that observes (same words everywhere)."""

from __future__ import annotations

import argparse

from drillstring_observer.core.analysis import AnalysisConfig
from drillstring_observer.core.detection import SETTABLE, DetectorConfig
from drillstring_observer.core.estimation import POLE_PRESETS, Variant, design_names
from drillstring_observer.core.lowrate import OPERATOR_WINDOW, IndicatorConfig
from drillstring_observer.core.smoothing import ESTIMATORS
from drillstring_sim.cli.run import run_cli  # noqa: F401  (re-exported: the tools' error wrapper)
from drillstring_sim.io.config import load_geometry


def add_observer_args(ap: argparse.ArgumentParser) -> None:
    g = ap.add_argument_group("observer")
    g.add_argument("--design", choices=design_names(), default="kalman", help="gain design (default kalman)")
    g.add_argument(
        "--poles",
        default="paper",
        help=f"pole set for --design poles: {' | '.join(POLE_PRESETS)} | p1,p2,... (rad/s, negative)",
    )
    g.add_argument(
        "--variant",
        choices=("auto", *(v.value for v in Variant)),
        default="auto",
        help="current: voltage in, speed+current out; torque: surface torque in, speed out (default auto)",
    )
    g.add_argument(
        "--estimator",
        choices=ESTIMATORS,
        default="auto",
        help="auto: the stick/slip-aware smoother where the log resolves the stick/slip edges, the linear RTS "
        "smoother elsewhere (default); smoother: stick/slip-aware everywhere; rts: the linear RTS smoother; "
        "filter: the causal Kalman filter (--design poles is always causal)",
    )
    g.add_argument(
        "--fine-grid",
        type=int,
        default=1,
        metavar="M",
        help="at low rates, run the stick/slip-aware pass on up to M rows per sample interval where the samples "
        "do not resolve the stick/slip edges (current variant, 10 Hz: 0.038 against 0.044 rad/s, but about "
        "12 s more per hour of log; default 1: the sample grid)",
    )
    g.add_argument(
        "--causal", action="store_true", help="the causal filter that equals the live node (--estimator filter)"
    )
    g.add_argument(
        "--params", default=None, help="rig parameters YAML (DrillStringParams fields or geometry); default Table 1-2"
    )
    g.add_argument(
        "--indicator-window",
        type=float,
        default=0.0,
        metavar="S",
        help="the surface indicators' window [s] (default 0: two first-mode periods of the string at its depth; "
        f"{OPERATOR_WINDOW:g} for an operator's 3 s surface index)",
    )


def add_detector_args(ap: argparse.ArgumentParser) -> None:
    """One option per settable detector constant (``detector_config.SETTABLE``)."""
    g = ap.add_argument_group("stick-slip detector (times follow the measured period unless set)")
    defaults = DetectorConfig()
    for name, (unit, meaning, _) in SETTABLE.items():
        g.add_argument(
            f"--{name.replace('_', '-')}",
            type=float,
            default=getattr(defaults, name),
            metavar=unit.upper() or "X",
            help=f"{meaning} (default {getattr(defaults, name):g}{' ' + unit if unit else ''})",
        )


def detector_config(args: argparse.Namespace) -> DetectorConfig:
    return DetectorConfig(**{name: getattr(args, name) for name in SETTABLE if hasattr(args, name)})


def analysis_config(args: argparse.Namespace) -> AnalysisConfig:
    estimator = "filter" if getattr(args, "causal", False) else getattr(args, "estimator", "auto")
    return AnalysisConfig(
        design=args.design,
        poles=args.poles,
        variant=args.variant,
        estimator=estimator,
        detector=detector_config(args),
        fine_grid=getattr(args, "fine_grid", 1),
        geometry=load_geometry(getattr(args, "params", None)),  # the string itself: the wave relation where τ is long
        indicators=IndicatorConfig(window_s=getattr(args, "indicator_window", 0.0)),
    )
