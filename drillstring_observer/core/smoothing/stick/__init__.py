"""The stick/slip-aware smoother: the RTS smoother told when the bit is stuck (one algorithm, one entry)."""
