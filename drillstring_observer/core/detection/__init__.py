"""Detection: stick phases, stick-slip cycles, severity classes and events from a bit-speed signal."""
