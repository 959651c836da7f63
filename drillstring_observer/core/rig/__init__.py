"""The rig from its logs: calibration of the bit-rock law and the string from measured signals."""
