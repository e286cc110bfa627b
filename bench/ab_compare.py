#!/usr/bin/env python3
"""Compares the old and new runs that bench/ab_before_after.sh wrote (rN_BENCH_{old,new}.txt):
every Markdown table row of the outputs, every numeric cell, median over the rounds, new/old.

Usage: bench/ab_compare.py OUT_DIR [--all]   (default: only the cells that moved by > 10 %)
"""
import collections
import pathlib
import re
import statistics
import sys

NUMBER = re.compile(r"^-?\d+(\.\d+)?$")


def cells_of(path):
    """{(section, row label, column name): value} of one output."""
    out = {}
    section, header = "", None
    for line in path.read_text(errors="replace").splitlines():
        if line.startswith("#"):
            section, header = line.lstrip("# ").strip(), None
            continue
        if not line.startswith("|"):
            header = None if not line.strip() else header
            continue
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if header is None:
            header = cells
            continue
        if all(set(c) <= set("-: ") for c in cells):
            continue
        label = " / ".join(c for c in cells if not NUMBER.match(c.rstrip("x%")))
        for name, c in zip(header, cells):
            text = c.rstrip("x%")
            if NUMBER.match(text):
                out[(section, label, name)] = float(text)
    return out


def main():
    folder = pathlib.Path(sys.argv[1])
    show_all = "--all" in sys.argv
    runs = collections.defaultdict(lambda: collections.defaultdict(list))
    for f in sorted(folder.glob("r*_*_*.txt")):
        _, bench, version = f.stem.split("_", 2)
        for key, value in cells_of(f).items():
            runs[(bench,) + key][version].append(value)
    moved = 0
    print("| bench | table | row | column | old (median) | new (median) | new/old |")
    print("|---|---|---|---|---:|---:|---:|")
    for key in sorted(runs):
        old, new = runs[key].get("old"), runs[key].get("new")
        if not old or not new:
            continue
        o, n = statistics.median(old), statistics.median(new)
        ratio = n / o if o else float("inf") if n else 1.0
        if show_all or abs(ratio - 1) > 0.10:
            moved += 1
            print(f"| {key[0]} | {key[1][:40]} | {key[2][:50]} | {key[3]} | {o:g} | {n:g} | {ratio:.2f} |")
    print(f"\n{moved} of {len(runs)} cells shown")


if __name__ == "__main__":
    main()
