"""The calibration's outputs: the report lines (printed, and the parameters file's header), the
parameters YAML with each key's provenance, and calibration.png (file adapter)."""

from __future__ import annotations

import math
import textwrap
from pathlib import Path

import numpy as np
import yaml

from drillstring_observer.core.rig import NAMES, Calibration, StringFit
from drillstring_observer.core.rig.check import Row
from drillstring_observer.core.rig.identify import Verdict
from drillstring_sim.core.params import DrillStringParams
from drillstring_sim.errors import BagError

LAW_KEYS = {"mu_s": "mu_s", "mu_d": "mu_d", "cutting_torque": "epsilon"}


def _value(name: str, value: float, ci: float, verdict: Verdict | None, unit: str = "") -> str:
    u = f" {unit}" if unit else ""
    if verdict is not None and not verdict.identified:
        return f"{name} {value:.5g}{u} (kept: {verdict.text()})"
    rel = f" ({verdict.text().removeprefix('± ')} of the slip torque)" if name == "cutting torque" and verdict else ""
    rel = rel or (f" ({100 * ci / abs(value):.1f} %)" if value and math.isfinite(ci) else "")
    return f"{name} {value:.5g}{u} ± {ci:.3g}{rel}" if math.isfinite(ci) else f"{name} {value:.5g}{u} (held)"


def law_lines(cal: Calibration, g_r: float) -> list[str]:
    """The fitted law, the torques it gives at the log's mean WOB, what was not identified and why."""
    v = cal.verdicts
    held = {n: (v.get(n) if n in cal.held else None) for n in ("mu_s", "mu_d", "cutting_torque")}
    lines = [
        f"{cal.wob_levels}; {cal.breakaways} breakaways, {cal.sliding_samples} sliding samples",
        "bit-rock law (bounded fit: Tc >= 0, 0 <= mu_d <= mu_s; 95 % intervals): "
        + ", ".join(
            [
                _value("mu_s", cal.mu_s, cal.ci["mu_s"], held["mu_s"] or v.get("mu_s")),
                _value("mu_d", cal.mu_d, cal.ci["mu_d"], held["mu_d"] or v.get("mu_d")),
                _value("cutting torque", cal.cutting_torque, cal.ci["cutting_torque"], v.get("cutting_torque"), "N·m"),
            ]
        ),
        f"the law at the log's mean WOB {cal.mean_wob:.5g} kg: slip torque {cal.slip_torque(g_r):.5g} N·m, "
        f"breakaway torque {cal.breakaway_torque(g_r):.5g} N·m",
        f"residual RMS: sliding {cal.residual_rms['sliding']:.3g} N·m, breakaways {cal.residual_rms['breakaway']:.3g} "
        "N·m",
    ]
    lines += [f"correlated: {a} and {b} (ρ {r:+.2f})" for a, b, r in cal.correlated]
    return lines + [f"note: {n}" for n in cal.notes]


def string_lines(fit: StringFit | None, why_not: str) -> list[str]:
    """k, Jb and Cb: fitted (values, 95 % intervals, residual), or why the log does not identify them."""
    if fit is None:
        return [f"k, Jb, Cb not identified from this log (kept from the base): {why_not}"]
    vals = ", ".join(_value(n, getattr(fit, n), fit.ci[n], fit.verdicts.get(n)) for n in ("k", "Jb", "Cb"))
    hp, hp_ci = fit.half_period
    lines = [
        f"string from the measured bit speed ({fit.slips} slides, residual {100 * fit.residual_rel:.2f} %): {vals}",
        f"the slides' half-period π·sqrt(Jb/k) (what they measure best): {hp:.4g} s ± {100 * hp_ci / hp:.1f} %",
    ]
    lines += [f"correlated: {a} and {b} (ρ {r:+.2f})" for a, b, r in fit.correlated]
    return lines + [f"note: {n}" for n in fit.notes]


def check_lines(rows: list[Row] | None, how: str, kept: tuple[str, ...] = ()) -> list[str]:
    """The fitted rig against the log (``how``: the operating point, or why there is no comparison;
    ``kept``: the fitted keys that are the base's, named when a figure is outside its limit)."""
    if rows is None:
        return [f"check against the log: not made: {how}"]
    lines = [f"check: the fitted rig simulated at the log's operating point ({how}):"]
    lines += [f"  {r.text()}" for r in rows]
    bad = [r.name.replace("_", " ") for r in rows if not r.ok]
    if bad:
        suspects = f"; kept from the base, the first suspects: {', '.join(kept)}" if kept else ""
        lines.append(
            f"check: {', '.join(bad)} outside the limits: the rig written does not reproduce this log{suspects}"
        )
    return lines


def provenance(
    cal: Calibration, fit: StringFit | None, why_not: str, base: dict[str, str], force: frozenset[str]
) -> dict[str, str]:
    """{key: where its value came from}: fitted (with its interval), or the base's (and why)."""
    out = dict(base)
    verdicts = {**cal.verdicts, **(fit.verdicts if fit else {})}
    for name, key in {**LAW_KEYS, **{n: n for n in NAMES}}.items():
        held = name in cal.held or (fit is None and name in NAMES) or (fit is not None and name in fit.held)
        v = verdicts.get(name)
        if held:
            why = f"not identified from this log: {why_not}" if v is None else v.text()
            why = "held with mu_s and mu_d as a pair" if v is not None and v.identified else why
            out[key] = f"{why}; {base[key]}"
        elif v is not None:
            anyway = " (not identified, written anyway: --write-unidentified)" if not v.identified else ""
            out[key] = f"fitted {v.text()}{anyway}"
            if key == "epsilon":
                out[key] = (
                    f"the cutting torque {cal.cutting_torque:.5g} N·m at depth_of_cut, fitted {v.text()} "
                    f"of the slip torque{anyway}"
                )
    if fit is not None and "Jb" in fit.held and "k" not in fit.held and any("half-period" in n for n in fit.notes):
        out["k"] = f"fitted {fit.verdicts['k'].text()} through the slides' half-period π·sqrt(Jb/k), Jb {base['Jb']}"
    if fit is not None and "k" in fit.held and "Jb" not in fit.held and any("half-period" in n for n in fit.notes):
        out["Jb"] = f"fitted {fit.verdicts['Jb'].text()} through the slides' half-period π·sqrt(Jb/k), k {base['k']}"
    return out


def write_params_yaml(params: DrillStringParams, path: Path, lines: list[str], sources: dict[str, str]) -> None:
    """A parameters file every tool takes through ``--params``: every field with where it came from, the
    report's lines (what the tool printed) as the header."""
    body = []
    for key, value in params.as_dict().items():
        text = yaml.safe_dump({key: value}, default_flow_style=False).strip()
        body.append(f"{text}  # {sources.get(key, '')}".rstrip(" #"))
    head = [f"# {line}" for line in lines]
    try:
        path.write_text("\n".join(head + body) + "\n")
    except OSError as err:
        raise BagError(f"{path}: cannot write: {err.strerror or err}") from None


def _wob_levels(wob_kg: np.ndarray) -> np.ndarray:
    """The WOB levels to draw the law at: the mean, or the 10/50/90 % quantiles when it varies."""
    w = wob_kg[np.isfinite(wob_kg)]
    if not w.size:
        return np.zeros(0)
    q = np.percentile(w, [10, 50, 90])
    return q if q[2] - q[0] > 0.02 * abs(q[1]) else np.array([float(np.mean(w))])


def draw_calibration(
    bit: np.ndarray,
    tob: np.ndarray,
    wob_kg: np.ndarray,
    cal: Calibration,
    params: DrillStringParams,
    path: Path,
    check: list[str] | None = None,
) -> None:
    """calibration.png: torque-on-bit against bit speed (the hysteresis plot), the fitted law over it and
    the check against the log (``check``: its lines) in a box."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    ok = np.isfinite(bit) & np.isfinite(tob)
    step = max(1, int(ok.sum() // 20000))
    scale, unit = (1000.0, "kN·m") if ok.any() and np.nanmedian(np.abs(tob[ok])) >= 1000 else (1.0, "N·m")
    fig, (ax, box) = plt.subplots(2, 1, figsize=(10, 8), gridspec_kw={"height_ratios": [4, 1.2]})
    box.axis("off")
    sc = ax.scatter(bit[ok][::step], tob[ok][::step] / scale, c=wob_kg[ok][::step], s=2, cmap="viridis", alpha=0.5)
    fig.colorbar(sc, ax=ax, label="weight on bit [kg]")
    g_r = 0.5 * params.g * params.Rbit
    top = np.nanpercentile(np.abs(bit[ok]), 99.5) if ok.any() else 1.0
    for w in _wob_levels(wob_kg[ok]):
        slide, hold = cal.slip_torque(g_r, w) / scale, cal.breakaway_torque(g_r, w) / scale
        ax.plot([0.02 * top, top], [slide] * 2, color="tab:red", lw=1.5)
        ax.plot([0.0, 0.0], [0.0, hold], color="tab:red", lw=2.5)
        ax.plot([0.0], [hold], marker="v", color="tab:red")
        ax.annotate(f"{w:.4g} kg", (top, slide), fontsize=8, va="bottom", ha="right", color="tab:red")
    if check:
        wrapped = [w for line in check for w in textwrap.wrap(line, 120, subsequent_indent="    ")]
        box.text(0.0, 1.0, "\n".join(wrapped), transform=box.transAxes, fontsize=8, va="top", family="monospace")
    ax.set_xlabel("bit speed [rad/s]")
    ax.set_ylabel(f"torque-on-bit [{unit}]")
    ax.set_title(f"fitted law (red): μs {cal.mu_s:.4g}, μd {cal.mu_d:.4g}, Tc {cal.cutting_torque / scale:.4g} {unit}")
    ax.grid(alpha=0.3)
    fig.tight_layout()
    try:
        fig.savefig(path, dpi=90)
    except OSError as err:
        raise BagError(f"{path}: cannot write: {err.strerror or err}") from None
    finally:
        plt.close(fig)
