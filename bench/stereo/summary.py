#!/usr/bin/env python3
"""Summarises several bench_stereo outputs (docs/benchmarks.md, "The stereo pipeline"):
one row per run with the stage times, census end-to-end, its ratio to StereoBM, and the Aloe
figures; then the median of each column.

    for i in $(seq 1 6); do build/bin/bench_stereo --frames 5 > /tmp/bs/run$i.txt; done
    bench/stereo/summary.py /tmp/bs/run*.txt
"""
import re
import statistics
import sys

ROWS = [
    ("demosaic", r"\| demosaic \+ gray lightness \(2 images\) \| ([\d.]+) \|"),
    ("rectify", r"\| rectification, own remap \(2 images\) \| ([\d.]+) \|"),
    ("features", r"\| features: [^|]* \| ([\d.]+) \|"),
    ("matching", r"\| matching: [^|]* \| ([\d.]+) \|"),
    ("end-to-end", r"\| \*\*census end-to-end\*\* \(target < 50\) \| \*\*([\d.]+)\*\* \|"),
    ("StereoBM", r"\| cv::StereoBM on the rectified pair, same run \| ([\d.]+) \|"),
    ("/ BM", r"\| census end-to-end / StereoBM \(target < 0.6\) \| ([\d.]+) \|"),
    ("CPU / BM", r"\| CPU time: census end-to-end / StereoBM \| ([\d.]+) \|"),
    ("Aloe ms", r"^\| census \| ([\d.]+) \|"),
    ("Aloe bad-2 inv %", r"^\| census \|(?: [^|]* \|){4} ([\d.]+)% \|"),
    ("SGBM bad-2 inv %", r"^\| opencv-sgbm \|(?: [^|]* \|){4} ([\d.]+)% \|"),
]


def main(paths):
    table = []
    for path in paths:
        text = open(path).read()
        row = []
        for _, pattern in ROWS:
            m = re.search(pattern, text, re.M)
            if not m:
                sys.exit(f"{path}: no match for {pattern!r} (not a bench_stereo output?)")
            row.append(float(m.group(1)))
        table.append(row)
    if not table:
        sys.exit("usage: summary.py RUN.txt ...")
    print("| run | " + " | ".join(name for name, _ in ROWS) + " |")
    print("|---|" + "---:|" * len(ROWS))
    for path, row in zip(paths, table):
        print(f"| {path.rsplit('/', 1)[-1]} | " + " | ".join(f"{v:g}" for v in row) + " |")
    medians = [statistics.median(col) for col in zip(*table)]
    print(f"| **median of {len(table)}** | " + " | ".join(f"**{v:.2f}**" for v in medians) + " |")
    e2e = [row[4] for row in table]
    print(f"\ncensus end-to-end: {min(e2e):.1f}-{max(e2e):.1f} ms, {sum(v < 50 for v in e2e)} of {len(e2e)} runs under 50 ms")


if __name__ == "__main__":
    main(sys.argv[1:])
