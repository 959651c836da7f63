"""The live observer's core: typed measurements, stamp pairing, one validated configuration and the
estimation + detection chain the observer node runs sample by sample."""

from __future__ import annotations

from drillstring_observer.core.live.chain import LiveChain, Skip
from drillstring_observer.core.live.config import LiveConfig
from drillstring_observer.core.live.pairing import LiveSample, StampPairer
from drillstring_observer.core.live.wave_feed import DetectorFeed, WaveFeed, WaveRow

__all__ = ["DetectorFeed", "LiveChain", "LiveConfig", "LiveSample", "Skip", "StampPairer", "WaveFeed", "WaveRow"]
