"""Advice: the stick-slip map of an operating point and what the driller can change."""

from __future__ import annotations

from drillstring_observer.core.advice.advice import Advice, AdviceConfig, advise
from drillstring_observer.core.advice.stick_map import AdviceMap, MapConfig, boundary_row, hint_for, row_order

__all__ = ["Advice", "AdviceConfig", "AdviceMap", "MapConfig", "advise", "boundary_row", "hint_for", "row_order"]
