"""Every console script (found in setup.py's entry points, so a new tool is covered the day it is
added): ``--version`` prints the package version, every option has help, every parser's epilog
has an example, ``--scenario`` lists the presets."""

from __future__ import annotations

import argparse
import ast
import importlib
import re
from pathlib import Path

import pytest

from drillstring_sim.cli.parser import package_version
from drillstring_sim.core.scenarios import presets

ROOT = Path(__file__).resolve().parents[1]


def console_scripts() -> dict[str, str]:
    """{script name: "module:function"} of setup.py's ``console_scripts`` (read, not run)."""
    tree = ast.parse((ROOT / "setup.py").read_text())
    for node in ast.walk(tree):
        if isinstance(node, ast.Dict):
            for k, v in zip(node.keys, node.values, strict=True):
                if isinstance(k, ast.Constant) and k.value == "console_scripts":
                    return dict(e.value.split(" = ") for e in v.elts)
    raise AssertionError("no console_scripts in setup.py")


SCRIPTS = console_scripts()


def tool_module(target: str):
    """The module whose ``main`` a script runs (entry.py's names are partials over ``module:main``)."""
    module, name = target.split(":")
    entry = getattr(importlib.import_module(module), name)
    inner = entry.args[0] if hasattr(entry, "args") and entry.args else target
    return importlib.import_module(inner.split(":")[0]), inner


def parsers(ap: argparse.ArgumentParser):
    """The parser and every sub-command's parser."""
    yield ap
    for action in ap._actions:
        if isinstance(action, argparse._SubParsersAction):
            for sub in action.choices.values():
                yield from parsers(sub)


def test_every_tool_is_found():
    assert len(SCRIPTS) >= 9 and {"drillstring_sim", "drillstring_monitor", "drillstring_fleet"} <= set(SCRIPTS)


@pytest.mark.parametrize("script", sorted(SCRIPTS))
def test_version(script, capsys):
    module, _ = tool_module(SCRIPTS[script])
    with pytest.raises(SystemExit) as exc:
        module.main(["--version"])
    assert exc.value.code == 0
    assert capsys.readouterr().out.strip() == f"{script} {package_version()}"
    assert re.fullmatch(r"\d+\.\d+\.\d+.*", package_version())


@pytest.mark.parametrize("script", sorted(SCRIPTS))
def test_every_option_has_help_and_every_parser_an_example(script):
    module, _ = tool_module(SCRIPTS[script])
    ap = module.build_parser()
    assert ap.prog == script
    for p in parsers(ap):
        assert p.epilog and "example" in p.epilog and script in p.epilog, f"{p.prog}: no example in the epilog"
        for action in p._actions:
            assert action.help and action.help.strip() and action.help != argparse.SUPPRESS, (
                f"{p.prog}: {action.option_strings or action.dest} has no help"
            )
            if "--scenario" in action.option_strings:
                assert all(name in action.help for name in presets()), f"{p.prog} --scenario: {action.help}"
        p.format_help()  # the help renders (no bad % in a help text)


@pytest.mark.parametrize(
    "script, required",
    [
        ("drillstring_analyze", "--output OUTPUT"),
        ("drillstring_map", "--wob LO:HI:N"),
        ("drillstring_record", "(--output OUTPUT | --repair DIR)"),
    ],
)
def test_usage_shows_required_options(script, required):
    module, _ = tool_module(SCRIPTS[script])
    usage = " ".join(module.build_parser().format_usage().split())
    assert required in usage and f"[{required}]" not in usage, usage
