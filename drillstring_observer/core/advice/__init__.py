"""Advice: the stick-slip map of an operating point and what the driller can change."""
