"""YAML files the user gives: scenarios and rig parameters (file adapter, safe_load only).

Each file kind has one spec (``SCENARIO_SPEC``, ``PARAMS_SPEC`` with ``GEOMETRY_SPEC``,
``NOISE_SPEC``, ``HARMONIC_SPEC``): the keys, how each is read, its unit and meaning. The
ranges are those of the core value types (``Scenario``, ``DrillStringParams``, ``Geometry``,
``SensorNoise``), the same ones the simulator node's parameters use. Every error is one line
naming the file, the key and the value.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

from drillstring_sim.core.params import PARAM_UNITS, DrillStringParams, Geometry, Section, field_names, from_geometry
from drillstring_sim.core.samples import Harmonic
from drillstring_sim.core.scenarios import Scenario, SensorNoise, preset, presets
from drillstring_sim.errors import ConfigError, ParameterError
from drillstring_sim.io.yaml_spec import (
    Key,
    check_keys,
    integer,
    list_of,
    load_yaml,
    mapping,
    number,
    read_mapping,
    schedule,
    text,
)

GEOMETRY_SPEC = tuple(
    Key(name, number, unit, doc)
    for name, unit, doc in (
        ("Rp", "m", "drill-pipe outer radius"),
        ("rp", "m", "drill-pipe inner radius"),
        ("Lp", "m", "drill-pipe length"),
        ("Rc", "m", "drill-collar outer radius"),
        ("rc", "m", "drill-collar inner radius"),
        ("Lc", "m", "drill-collar length"),
        ("Rh", "m", "borehole radius"),
        ("eta", "Pa·s", "mud dynamic viscosity"),
        ("Jm", "kg·m²", "motor and gearbox inertia seen at the string"),
        ("Cm", "N·m·s/rad", "motor viscous damping"),
        ("rho", "kg/m³", "steel density"),
        ("G", "Pa", "steel shear modulus"),
        ("wall_friction", "N·m/m", "Coulomb friction of the string on the wall per m of pipe (0: a vertical hole)"),
    )
)
GEOMETRY_REQUIRED = ("Rp", "rp", "Lp", "Rc", "rc", "Lc", "Rh", "eta")
SECTION_SPEC = (
    Key("R", number, "m", "outer radius", required=True),
    Key("r", number, "m", "inner radius", required=True),
    Key("L", number, "m", "length", required=True),
)


def _section(where: str, value: Any) -> Section:
    return Section(**read_mapping(where, value, SECTION_SPEC, sep="."))


GEOMETRY_SPEC = (
    *GEOMETRY_SPEC,
    Key("sections", list_of(_section, "{R, r, L}"), "", "tubulars between the drill pipe and the collars, top down"),
)


def _geometry(where: str, value: Any) -> Geometry:
    vals = read_mapping(where, value, GEOMETRY_SPEC, sep=".")
    missing = [k for k in GEOMETRY_REQUIRED if k not in vals]
    if missing:
        raise ConfigError(f"{where} needs {', '.join(missing)}")
    return Geometry(**vals)


PARAMS_SPEC = (
    *(Key(name, number, *PARAM_UNITS[name]) for name in field_names()),
    Key("geometry", _geometry, "", "drill-string geometry for the Appendix formulas (Jt, Jb, Ct, Cb, k)"),
)


def params_from_mapping(where: str, data: dict, base: DrillStringParams | None = None) -> DrillStringParams:
    """DrillStringParams from ``{field: value}`` and/or ``{geometry: {...}}``."""
    try:
        vals = read_mapping(where, data, PARAMS_SPEC)
        geometry = vals.pop("geometry", None)
        if geometry is not None:
            return from_geometry(geometry, **vals)
        return (base or DrillStringParams()).replace(**vals)
    except ParameterError as err:
        raise ConfigError(f"{where}: {err}") from None


def load_params(path: str | os.PathLike | None) -> DrillStringParams:
    """Rig parameters from a YAML file; Table 1-2 values when ``path`` is None.

    Accepts the fields of DrillStringParams at the top level (or under
    ``parameters:``) and/or a ``geometry:`` block for the Appendix formulas.
    """
    if path is None or path == "":
        return DrillStringParams()
    data = load_yaml(path)
    if data is None:
        return DrillStringParams()
    data = mapping(str(path), data)
    if set(data) == {"parameters"}:
        data = data["parameters"]
    return params_from_mapping(str(path), data)


def load_geometry(path: str | os.PathLike | None) -> Geometry | None:
    """The ``geometry:`` block of a parameters file (what the wave relation needs: the pipe's Z and τ), None when
    the file gives the lumped fields only or there is no file. Validated as ``load_params`` validates it."""
    if path is None or path == "":
        return None
    data = load_yaml(path)
    if data is None:
        return None
    data = mapping(str(path), data)
    if set(data) == {"parameters"}:
        data = data["parameters"]
    if "geometry" not in data:
        return None
    try:
        return _geometry(f"{path}: geometry", data["geometry"])
    except ParameterError as err:
        raise ConfigError(f"{path}: {err}") from None


GEOMETRY_KEYS = ("Rp", "rp", "Lp", "Rc", "rc", "Lc", "Rh", "eta", "Jm", "Cm", "rho", "G", "wall_friction")


def geometry_yaml(g: Geometry) -> str:
    """A parameters file's ``geometry:`` block for ``g`` (what ``load_geometry`` reads back the same)."""
    lines = ["geometry:"] + [f"  {k}: {getattr(g, k)!r}" for k in GEOMETRY_KEYS]
    if g.sections:
        lines.append("  sections:")
        lines += [f"    - {{R: {s.R!r}, r: {s.r!r}, L: {s.L!r}}}" for s in g.sections]
    return "\n".join(lines) + "\n"


NOISE_SPEC = (
    Key("surface_speed", number, "rad/s", "white-noise std of the measured surface speed"),
    Key("motor_current", number, "A", "white-noise std of the measured motor current"),
)
HARMONIC_SPEC = (
    Key("amplitude", number, "kg", "WOB swing", required=True),
    Key("frequency", number, "Hz", "", required=True),
    Key("phase", number, "rad", "phase at t = 0"),
)


def _noise(where: str, value: Any) -> SensorNoise:
    return SensorNoise(**read_mapping(where, value or {}, NOISE_SPEC, sep="."))


def _harmonic(where: str, value: Any) -> Harmonic:
    item = mapping(where, value)
    check_keys(where, item, tuple(k.name for k in HARMONIC_SPEC))
    if "amplitude" not in item or "frequency" not in item:
        raise ConfigError(f"{where}: needs amplitude and frequency")
    return Harmonic(**{k.name: number(f"{where}.{k.name}", item.get(k.name, 0.0)) for k in HARMONIC_SPEC})


SCENARIO_SPEC = (
    Key("name", text, "", "label of the run (default: the file's name)"),
    Key("duration", number, "s", "simulated time"),
    Key("voltage", schedule, "V", "DC drive voltage: a number or [[time, value], ...] from t = 0"),
    Key("weight_on_bit", schedule, "kg", "weight on bit: a number or [[time, value], ...] from t = 0"),
    Key(
        "wob_perturbation",
        list_of(_harmonic, "{amplitude, frequency, phase}"),
        "",
        "axial-vibration harmonics added to the WOB",
    ),
    Key("parameters", lambda where, v: params_from_mapping(where, v), "", "rig parameters (as a parameters file)"),
    Key("noise", _noise, "", "sensor noise"),
    Key("seed", integer, "", "seed of the sensor noise"),
)


def load_scenario(name_or_path: str) -> Scenario:
    """A preset by name, or a scenario YAML file."""
    if name_or_path in presets():
        return preset(name_or_path)
    p = Path(name_or_path)
    if not p.suffix and not p.exists():
        raise ConfigError(f"unknown scenario {name_or_path!r}; presets: {', '.join(sorted(presets()))}, or a YAML file")
    where = str(p)
    data = load_yaml(p)
    try:
        kw = read_mapping(where, data if data is not None else {}, SCENARIO_SPEC)
        kw.setdefault("name", p.stem)
        return Scenario(**kw)
    except ParameterError as err:
        raise ConfigError(f"{where}: {err}") from None
