"""Presets of the distributed string: 1, 3 and 5 km of 5" drill pipe over 200 m of 9" collars in a 12¼" hole
(``config/rig_geometry.yaml``'s string at other lengths), WOB 20 t, the paper's bit-rock law (Table 2).

Measured with 40 elements (160 for the higher modes) over 120 s (the first mode with a held top in brackets):

* ``string-1km``: stiff PI at 2 rad/s (4.3 s): stick-slip every ~5.0 s, the bit stuck ~35 %;
* ``string-3km``: stiff PI at 2 rad/s (8.1 s): every ~10.7 s, stuck ~54 %;
* ``string-5km``: stiff PI at 3 rad/s (11.1 s): every ~13.5 s, stuck ~46 %;
* ``string-3km-dc``: the paper's DC motor at 60 V on the 3 km string: every ~13.6 s, stuck ~68 %;
* ``string-3km-soft``: the impedance-matched PI at 2 rad/s: no stick-slip after the start (the soft drive cures it);
* ``string-3km-mixed``: 60 m of collars, thin mud, Stribeck bit, stiff PI at 4 rad/s (5.4 s; second mode 1.6 s):
  two stops a cycle, 2.6 s and 4.2 s apart;
* ``string-tapered``: 2200 m of 5⅞" pipe, 150 m of heavy-weight pipe, 150 m of 8" collars (4.3 s; second mode
  1.25 s), Stribeck bit, stiff PI at 40 rpm: stops 4.8-5 s apart with one 2-3 s later in every few cycles.

* ``string-3km-higher``: 20 m of collars (a light BHA), thin mud, Stribeck bit, stiff PI at 4 rad/s (4.33 s;
  1.43 s, 0.84 s): stops about once a second, the higher modes dominating; irregular, not one clean mode.

A clean stick-slip in one higher mode (the bit stopping once per second-mode period, regularly) was not found: with
the collars of a usual BHA (40-200 m) the first mode took the stick-slip (1-5 km, 2-8 rad/s, 20-40 t, Stribeck bit
1-8 rad/s, stiff or soft drive, Coulomb or velocity-weakening wall friction); only a light BHA lets the higher modes in.

Stick-slip periods are longer than the held-top first mode: the bit's stuck phase adds to the cycle.
"""

from __future__ import annotations

import dataclasses
import math

from drillstring_sim.core.distributed.drive import DcMotor, soft_control, stiff_control
from drillstring_sim.core.distributed.run import StringScenario
from drillstring_sim.core.distributed.string import build_string
from drillstring_sim.core.params import Geometry, Section
from drillstring_sim.core.scenarios import SensorNoise
from drillstring_sim.errors import ParameterError

BENCH_NOISE = SensorNoise(surface_speed=0.01, motor_current=0.1)  # rad/s, A: the house bench's (bench/smoother.py)


def rig_geometry(length: float, collars: float = 200.0, eta: float = 0.02) -> Geometry:
    """``config/rig_geometry.yaml``'s string with ``length`` m of pipe, ``collars`` m of collars, mud viscosity eta."""
    return Geometry(
        Rp=0.0635, rp=0.0543, Lp=length, Rc=0.1143, rc=0.0286, Lc=collars, Rh=0.155, eta=eta, Jm=500.0, Cm=10.0
    )


def _pi(length: float, speed: float, soft: bool = False, name: str = "") -> StringScenario:
    g = rig_geometry(length)
    model = build_string(g, 40)
    drive = (soft_control if soft else stiff_control)(model, ((0.0, speed),))
    return StringScenario(name, g, drive, weight_on_bit=((0.0, 20000.0),), noise=BENCH_NOISE)


def string_presets() -> dict[str, StringScenario]:
    return {
        "string-1km": _pi(1000.0, 2.0, name="string-1km"),
        "string-3km": _pi(3000.0, 2.0, name="string-3km"),
        "string-5km": _pi(5000.0, 3.0, name="string-5km"),
        "string-3km-dc": StringScenario(
            "string-3km-dc",
            rig_geometry(3000.0),
            DcMotor(((0.0, 60.0),)),
            weight_on_bit=((0.0, 20000.0),),
            noise=BENCH_NOISE,
        ),
        "string-3km-soft": _pi(3000.0, 2.0, soft=True, name="string-3km-soft"),
        "string-3km-mixed": mixed_mode(),
        "string-tapered": tapered(),
        "string-3km-higher": higher_mode(),
    }


def higher_mode() -> StringScenario:
    """3 km over only 20 m of collars (a light BHA: the bit end nearly free, every mode moves the bit) in thin mud
    (η 0.005 Pa·s), WOB 20 t, a Stribeck bit (3 rad/s), stiff PI at 4 rad/s: after the start the bit stops about
    once a second, the second and third modes (1.43 s, 0.84 s; the first 4.33 s) dominating most windows. 160
    elements (19 m, 5.9 ms of travel each): at 40 the chain's dispersion smears the fronts these fast stops send
    (the bit speed 14 % off the 160-element one)."""
    g = rig_geometry(3000.0, collars=20.0, eta=0.005)
    drive = stiff_control(build_string(g, 40), ((0.0, 4.0),))
    return StringScenario(
        "string-3km-higher", g, drive, weight_on_bit=((0.0, 20000.0),), stribeck=3.0, elements=160, noise=BENCH_NOISE
    )


TAPER = (Section(0.0746, 0.0508, 150.0),)  # 150 m of 5⅞" heavy-weight pipe (4" bore)


def tapered() -> StringScenario:
    """A string like the issue's third-party one: 2200 m of 5⅞" drill pipe, 150 m of 5⅞" heavy-weight pipe, 150 m
    of 8" collars in a 12¼" hole (modes 4.3 s and 1.25 s with a held top), WOB 30 t, Stribeck bit (4 rad/s),
    stiff PI at 40 rpm."""
    g = Geometry(
        Rp=0.0746, rp=0.0641, Lp=2200.0, Rc=0.1016, rc=0.0357, Lc=150.0, Rh=0.1556, eta=0.02, Jm=500.0, Cm=10.0
    )
    g = dataclasses.replace(g, sections=TAPER)
    drive = stiff_control(build_string(g, 40), ((0.0, 40 * 2 * math.pi / 60),))
    return StringScenario("string-tapered", g, drive, weight_on_bit=((0.0, 30000.0),), stribeck=4.0, noise=BENCH_NOISE)


def mixed_mode() -> StringScenario:
    """3 km over 60 m of collars in thin mud (η 0.005 Pa·s), WOB 30 t, a velocity-weakening bit (Stribeck speed
    4 rad/s), stiff PI at 4 rad/s: two stops per cycle, 2.6 s and 4.2 s apart (the second mode, 1.6 s, in it)."""
    g = rig_geometry(3000.0, collars=60.0, eta=0.005)
    drive = stiff_control(build_string(g, 40), ((0.0, 4.0),))
    return StringScenario(
        "string-3km-mixed", g, drive, weight_on_bit=((0.0, 30000.0),), stribeck=4.0, noise=BENCH_NOISE
    )


def string_preset(name: str) -> StringScenario:
    table = string_presets()
    if name not in table:
        raise ParameterError(f"unknown string preset {name!r}; presets: {', '.join(sorted(table))}")
    return table[name]
