"""The observer's own errors, under the simulator's root ``DrillstringError`` (one root for the whole
package: ``except DrillstringError`` catches both packages' errors)."""

from __future__ import annotations

from drillstring_sim.errors import DrillstringError


class ObserverDesignError(DrillstringError, ValueError):
    """The observer cannot be designed (unobservable pair, bad poles, ...)."""
