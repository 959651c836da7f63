"""Estimation: the PI unknown-input observer of the paper (eq. 12-16) and its Kalman form, streaming and batch."""
