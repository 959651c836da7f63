"""Presets of the distributed string: 1, 3 and 5 km of 5" drill pipe over 200 m of 9" collars in a 12¼" hole
(``config/rig_geometry.yaml``'s string at other lengths), WOB 20 t, the paper's bit-rock law (Table 2).

===========  =====================  ==================  ======================================
preset       drive                  first mode (held)   stick-slip (measured, 40 elements)
===========  =====================  ==================  ======================================
string-1km   stiff PI, 2 rad/s      4.3 s               period ~5.0 s, bit stuck ~35 %
string-3km   stiff PI, 2 rad/s      8.1 s               period ~10.7 s, stuck ~54 %
string-5km   stiff PI, 3 rad/s      11.1 s              period ~13.5 s, stuck ~43 %
string-3km-dc  DC motor, 60 V       8.1 s               the paper's drive on the 3 km string
string-3km-soft  soft PI, 2 rad/s   8.1 s               the impedance-matched drive
===========  =====================  ==================  ======================================

Stick-slip periods are longer than the held-top first mode: the bit's stuck phase adds to the cycle.
"""

from __future__ import annotations

from drillstring_sim.core.distributed.drive import DcMotor, soft_control, stiff_control
from drillstring_sim.core.distributed.run import StringScenario
from drillstring_sim.core.distributed.string import build_string
from drillstring_sim.core.params import Geometry
from drillstring_sim.core.scenarios import SensorNoise
from drillstring_sim.errors import ParameterError

BENCH_NOISE = SensorNoise(surface_speed=0.01, motor_current=0.1)  # rad/s, A: the house bench's (bench/smoother.py)


def rig_geometry(length: float, collars: float = 200.0) -> Geometry:
    """``config/rig_geometry.yaml``'s string with ``length`` m of pipe and ``collars`` m of collars."""
    return Geometry(
        Rp=0.0635, rp=0.0543, Lp=length, Rc=0.1143, rc=0.0286, Lc=collars, Rh=0.155, eta=0.02, Jm=500.0, Cm=10.0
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
    }


def string_preset(name: str) -> StringScenario:
    table = string_presets()
    if name not in table:
        raise ParameterError(f"unknown string preset {name!r}; presets: {', '.join(sorted(table))}")
    return table[name]
