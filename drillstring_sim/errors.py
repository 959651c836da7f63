"""Exceptions shared by the whole package (one root, subclasses that are also built-ins)."""

from __future__ import annotations


class DrillstringError(Exception):
    """Root of every error this package raises on purpose."""


class ParameterError(DrillstringError, ValueError):
    """A physical parameter is missing, of the wrong type or out of range."""


class ConfigError(DrillstringError, ValueError):
    """A configuration, scenario, map or parameter file cannot be used."""


class BagError(DrillstringError, OSError):
    """A bag or log cannot be read or written."""
