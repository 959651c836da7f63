"""Analysis of a whole log: signals on one time base through estimation, smoothing and detection."""
