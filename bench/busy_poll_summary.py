#!/usr/bin/env python3
"""Aggregates the busy-poll cells of several `bench_icom ... --only busy_poll` outputs.

    for i in $(seq 1 12); do build/bin/bench_icom 10000 --only busy_poll > /tmp/bp/run$i.txt; done
    bench/busy_poll_summary.py /tmp/bp/run*.txt

Per transport and wait row: the median, minimum and maximum of the cells' xfloor (icom's median
over the spin floor measured right before the cell), how many cells are within 2x, and the
median of icom's medians.
"""
import collections
import re
import statistics
import sys

ROW = re.compile(r'\| (inproc|shm) \| (busy_poll[^|]*?) \| ([^|]+) \| ([0-9.]+) \| [0-9.]+ \| [0-9.]+ \| '
                 r'([0-9.]+) \| ([0-9.]+) \|')


def main(paths):
    xfloor = collections.defaultdict(list)
    median_us = collections.defaultdict(list)
    for path in paths:
        with open(path, encoding='utf-8') as f:
            for line in f:
                m = ROW.match(line)
                if m:
                    key = (m.group(1), m.group(2))
                    xfloor[key].append(float(m.group(6)))
                    median_us[key].append(float(m.group(4)))
    if not xfloor:
        sys.exit('busy_poll_summary: no busy-poll cells found in ' + ', '.join(paths))
    print('| transport | wait | cells | xfloor median | xfloor min .. max | cells within 2x | icom median us |')
    print('|---|---|---:|---:|---|---:|---:|')
    for key in sorted(xfloor):
        v = xfloor[key]
        print(f'| {key[0]} | {key[1]} | {len(v)} | {statistics.median(v):.2f} | {min(v):.2f} .. {max(v):.2f} | '
              f'{sum(x <= 2 for x in v)} | {statistics.median(median_us[key]):.2f} |')


if __name__ == '__main__':
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    main(sys.argv[1:])
