#!/usr/bin/env python3
# Summarises the runs of bench/dds/ab_handler.sh: per CPU placement, size and library, the
# median round trips and the median of the per-run ratios icom / ddsperf (a Markdown table).
# Usage: bench/dds/ab_summary.py OUT_DIR [file pattern, default r*_*_*.md]
import glob, os, re, statistics, collections, sys
pattern = sys.argv[2] if len(sys.argv) > 2 else 'r*_*_*.md'
runs = collections.defaultdict(list)  # (pin, ver, size) -> list of (icom, lis, ws)
loads = []
for f in sorted(glob.glob(os.path.join(sys.argv[1], pattern))):
    m = re.search(r'[a-z](\d+)_(pinned|unpinned)_(old|new)\.md', f)
    rnd, pin, ver = m.groups()
    text = open(f).read()
    lm = re.search(r'load ([\d.]+) ([\d.]+) ([\d.]+)', text)
    if lm: loads.append(float(lm.group(1)))
    for line in text.splitlines():
        if not line.startswith('| ') or line.startswith('| size'): continue
        c = [x.strip() for x in line.strip('|').split('|')]
        size = c[0]
        icom = float(c[1].split('/')[0]); lis = float(c[2].split('/')[0]); ws = float(c[4].split('/')[0])
        runs[(pin, ver, size)].append((icom, lis, ws, int(rnd)))
sizes = ['64 B', '4 KiB', '64 KiB', '1.5 MB']
print('load average (1 min) at run starts: %.1f-%.1f' % (min(loads), max(loads)) if loads else '')
print('| CPUs | size | icom | runs | icom rtt (us) | ddsperf listener rtt (us) | ddsperf waitset rtt (us) | icom / ddsperf listener | icom / ddsperf waitset | icom / listener, per run |')
print('|---|---|---|---|---|---|---|---|---|---|')
for pin in ['pinned', 'unpinned']:
    for size in sizes:
        for ver in ['old', 'new']:
            r = sorted(runs.get((pin, ver, size), []), key=lambda x: x[3])
            r = [x for x in r if x[0] > 0 and x[1] > 0]
            if not r: continue
            ratios = [x[0] / x[1] for x in r]
            wratios = [x[0] / x[2] for x in r if x[2] > 0]
            label = 'old' if ver == 'old' else 'new'
            cpus = 'both pinned to CPU 1' if pin == 'pinned' else 'unpinned (2)'
            print('| %s | %s | %s | %d | %.1f | %.1f | %.1f | %.2f | %.2f | %s |' % (
                cpus, size, label, len(r), statistics.median(x[0] for x in r), statistics.median(x[1] for x in r),
                statistics.median(x[2] for x in r), statistics.median(ratios), statistics.median(wratios),
                ', '.join('%.2f' % x for x in ratios)))
