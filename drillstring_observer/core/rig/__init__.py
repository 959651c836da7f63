"""The rig from its logs: calibration of the bit-rock law and the string from measured signals."""

from __future__ import annotations

from drillstring_observer.core.rig.calibration import Calibration, fit_bit_rock
from drillstring_observer.core.rig.string_fit import NAMES, BitRockLaw, StringFit, fit_string

__all__ = ["NAMES", "BitRockLaw", "Calibration", "StringFit", "fit_bit_rock", "fit_string"]
