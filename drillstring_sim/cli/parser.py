"""The one way every console tool builds its argument parser.

``tool_parser`` gives each tool the same face: ``--version`` (the installed package's
version, from ``importlib.metadata``), an epilog with at least one example command, and
a help layout that keeps the example's line breaks. ``scenario_help`` is the ``--scenario``
help that lists the presets (from the simulator's own table, so it cannot drift).
"""

from __future__ import annotations

import argparse
from importlib import metadata

DISTRIBUTION = "drillstring_monitor"


def package_version() -> str:
    """The installed distribution's version (``unknown`` when run from a tree that is not installed)."""
    try:
        return metadata.version(DISTRIBUTION)
    except metadata.PackageNotFoundError:
        return "unknown"


class _Formatter(argparse.HelpFormatter):
    """Wraps the description as usual, keeps the example epilog's lines as they are."""

    def _fill_text(self, text: str, width: int, indent: str) -> str:
        if text.startswith("example"):
            return "".join(indent + line for line in text.splitlines(keepends=True))
        return super()._fill_text(text, width, indent)


def _epilog(examples: str | list[str]) -> str:
    lines = [examples] if isinstance(examples, str) else list(examples)
    return "example" + ("s" if len(lines) > 1 else "") + ":\n" + "\n".join(f"  {e}" for e in lines)


def tool_parser(prog: str, description: str, examples: str | list[str], **kw) -> argparse.ArgumentParser:
    """An ``ArgumentParser`` with ``--version`` and an ``example:`` epilog (one or more command lines)."""
    ap = argparse.ArgumentParser(
        prog=prog, description=description.replace("``", ""), epilog=_epilog(examples), formatter_class=_Formatter, **kw
    )
    add_version(ap, prog)
    return ap


def add_version(ap: argparse.ArgumentParser, prog: str) -> None:
    ap.add_argument(
        "--version", action="version", version=f"{prog} {package_version()}", help="print the package version and exit"
    )


def sub_parser(sub, name: str, help_text: str, examples: str | list[str]) -> argparse.ArgumentParser:
    """A sub-command's parser (``sub`` from ``add_subparsers``) with the same example epilog."""
    return sub.add_parser(
        name, help=help_text, description=help_text, epilog=_epilog(examples), formatter_class=_Formatter
    )


def scenario_help(default: str | None = "voltage-step") -> str:
    """The ``--scenario`` help: a preset (every name listed) or a scenario YAML."""
    from drillstring_sim.core.scenarios import presets

    tail = f" (default {default})" if default else ""
    return f"preset name ({', '.join(sorted(presets()))}) or a scenario YAML (e.g. config/scenario.yaml){tail}"
