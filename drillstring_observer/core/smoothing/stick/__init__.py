"""The stick/slip-aware smoother: the RTS smoother told when the bit is stuck (one algorithm, one entry)."""

from __future__ import annotations

from drillstring_observer.core.smoothing.stick.smoother import StickAwareSmoother

__all__ = ["StickAwareSmoother"]
