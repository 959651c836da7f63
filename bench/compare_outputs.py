"""Behaviour unchanged, shown: run the tools of two revisions on the same inputs and compare.

    python bench/compare_outputs.py --base REV [--head REV] [--keep DIR]

Each revision is checked out into a temporary git worktree and its console scripts are run
from it (the entry points named in its own setup.py, so a revision that moved its modules
runs as it was). Inputs: every sample bag of bags/ (the four presets, and field_hf.bag with
its map), and the four presets simulated afresh by each revision's drillstring_sim (20 s,
100 Hz). Compared: the simulated bags (every message, topic, log time and bytes),
results.mcap (every message), events.csv, stick_phases.csv, estimates.csv, and summary.json
without its timing. Exit 0 when everything is identical; otherwise each difference is listed.
"""

from __future__ import annotations

import argparse
import ast
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PRESETS = ("voltage-step", "wob-step", "damping", "perturbed-wob")


def entry_points(tree: Path) -> dict[str, str]:
    """{console script: 'module:function'} from a tree's setup.py."""
    text = (tree / "setup.py").read_text()
    for node in ast.walk(ast.parse(text)):
        if isinstance(node, ast.Dict):
            for k, v in zip(node.keys, node.values):
                if isinstance(k, ast.Constant) and k.value == "console_scripts":
                    return dict(item.value.replace(" ", "").split("=", 1) for item in v.elts)
    raise SystemExit(f"{tree}/setup.py: no console_scripts")


def run_tool(tree: Path, name: str, args: list[str]) -> subprocess.CompletedProcess:
    module, func = entry_points(tree)[name].split(":")
    code = f"import sys; sys.argv = [{name!r}] + sys.argv[1:]; import {module} as m; sys.exit(m.{func}())"
    env = dict(os.environ, PYTHONPATH=str(tree), MPLBACKEND="Agg")
    return subprocess.run([sys.executable, "-c", code, *args], env=env, capture_output=True, text=True, cwd=tree)


def produce(tree: Path, out: Path) -> None:
    """Every output of one revision into ``out``."""
    out.mkdir(parents=True)
    jobs = []
    for name in PRESETS:
        jobs.append((f"bag-{name}", ["drillstring_analyze", str(ROOT / "bags" / name), "--csv", "--no-figure"]))
    jobs.append(
        (
            "field_hf",
            [
                "drillstring_analyze",
                str(ROOT / "bags" / "field_hf.bag"),
                "--map",
                str(ROOT / "bags" / "field_map.yaml"),
                "--csv",
                "--no-figure",
            ],
        )
    )
    for name in PRESETS:
        sim = out / f"sim-{name}"
        r = run_tool(tree, "drillstring_sim", ["--scenario", name, "--duration", "20", "--output", str(sim)])
        if r.returncode:
            raise SystemExit(f"{tree}: drillstring_sim {name} failed:\n{r.stderr}")
        jobs.append((f"simbag-{name}", ["drillstring_analyze", str(sim), "--csv", "--no-figure"]))
    for label, cmd in jobs:
        r = run_tool(tree, cmd[0], [*cmd[1:], "--output", str(out / label), "--quiet"])
        if r.returncode:
            raise SystemExit(f"{tree}: {' '.join(cmd)} failed:\n{r.stderr}")


def mcap_messages(path: Path) -> list[tuple]:
    from mcap.reader import make_reader

    with open(path, "rb") as fh:
        return [
            (ch.topic, m.log_time, m.publish_time, bytes(m.data))
            for _, ch, m in make_reader(fh).iter_messages(log_time_order=False)
        ]


def _strip_timing(obj):
    if isinstance(obj, dict):
        return {k: _strip_timing(v) for k, v in obj.items() if k not in ("timing_s",)}
    if isinstance(obj, list):
        return [_strip_timing(v) for v in obj]
    return obj


def compare(a: Path, b: Path) -> list[str]:
    diffs = []
    for fa in sorted(a.rglob("*")):
        rel = fa.relative_to(a)
        fb = b / rel
        if fa.is_dir():
            continue
        if not fb.exists():
            diffs.append(f"{rel}: only in base")
            continue
        if fa.suffix == ".mcap":
            ma, mb = mcap_messages(fa), mcap_messages(fb)
            if ma != mb:
                n = sum(x != y for x, y in zip(ma, mb)) + abs(len(ma) - len(mb))
                diffs.append(f"{rel}: {n} of {len(ma)} messages differ")
        elif fa.name == "summary.json":
            ja, jb = (_strip_timing(json.loads(f.read_text())) for f in (fa, fb))
            ja.get("source", {}).pop("log", None)
            jb.get("source", {}).pop("log", None)
            if ja != jb:
                keys = sorted(k for k in set(ja) | set(jb) if ja.get(k) != jb.get(k))
                diffs.append(
                    f"{rel}: differs in {', '.join(keys)}: "
                    f"{json.dumps({k: (ja.get(k), jb.get(k)) for k in keys})[:600]}"
                )
        elif fa.suffix in (".csv",):
            if fa.read_bytes() != fb.read_bytes():
                diffs.append(f"{rel}: contents differ")
        elif fa.name == "metadata.yaml":
            continue  # bag metadata: message counts are compared through the messages
    for fb in sorted(b.rglob("*")):
        if fb.is_file() and not (a / fb.relative_to(b)).exists():
            diffs.append(f"{fb.relative_to(b)}: only in head")
    return diffs


def worktree(rev: str, where: Path) -> Path:
    subprocess.run(
        ["git", "-C", str(ROOT), "worktree", "add", "--detach", str(where), rev], check=True, capture_output=True
    )
    return where


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--base", required=True, help="revision to compare against (e.g. the commit before a refactor)")
    ap.add_argument("--head", default=None, help="revision to check (default: the working tree)")
    ap.add_argument("--keep", default=None, help="keep the outputs in this directory")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory(prefix="compare_outputs_") as tmp:
        tmp = Path(tmp)
        keep = Path(args.keep) if args.keep else tmp
        trees = [worktree(args.base, tmp / "base")]
        trees.append(worktree(args.head, tmp / "head") if args.head else ROOT)
        try:
            for label, tree in zip(("base", "head"), trees):
                produce(tree, keep / f"out-{label}")
            diffs = compare(keep / "out-base", keep / "out-head")
        finally:
            for t in trees:
                if t != ROOT:
                    subprocess.run(
                        ["git", "-C", str(ROOT), "worktree", "remove", "--force", str(t)], capture_output=True
                    )
    if diffs:
        print(f"{len(diffs)} difference(s) between {args.base} and {args.head or 'the working tree'}:")
        for d in diffs:
            print("  " + d)
        return 1
    print(
        f"identical: every output of {args.base} and {args.head or 'the working tree'} "
        f"({len(PRESETS) + 1} sample logs, {len(PRESETS)} simulated presets; timing aside)"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
