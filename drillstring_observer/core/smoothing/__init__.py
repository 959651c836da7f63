"""Smoothing: estimates that use later samples (RTS, fixed-lag, the stick/slip-aware pass) and the choice among them."""
