#!/usr/bin/env python3
"""Draws the plots of docs/benchmarks.md from saved benchmark outputs.

    bench/plot_benchmarks.py [--out docs/images] [RESULT_DIR ...]

A RESULT_DIR is what bench/run_benchmarks.sh writes: one folder per machine and day
(bench/results/<date>-<cpu>-<isa>/) holding each benchmark's raw output, headed by
`# key: value` lines (command, machine, isa, started). Without RESULT_DIR: the newest folder of
each machine under bench/results/. Every figure drawn is one the benchmark printed; a plot shows
its floors and peers of the same run next to it. Writes bench-icom-latency.png,
bench-icom-throughput.png, bench-dds.png and bench-stereo.png (each only when some folder has
its outputs; --require-all makes a missing one an error) and prints the files it wrote.

Needs Debian's python3-matplotlib (scripts/setup installs it).
"""
import argparse
import glob
import os
import re
import statistics
import sys

import matplotlib

matplotlib.use('Agg')
import matplotlib.pyplot as plt  # noqa: E402  (after the backend is chosen)
import matplotlib.ticker  # noqa: E402

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
PAYLOAD_ORDER = ['64 B', '4 KiB', '64 KiB', '1.5 MB', '1.6 MB', '9 MiB', '9.4 MB']


class Output:
    """One saved output: its `# key: value` header and its Markdown tables."""

    def __init__(self, path):
        self.path = path
        self.meta = {}
        self.tables = []  # (header cells, [row cells])
        header, rows = None, []
        with open(path, encoding='utf-8') as f:
            lines = f.read().splitlines()
        for line in lines + ['']:
            m = re.match(r'# (\w+): (.*)', line)
            if m and m.group(1) not in self.meta:
                self.meta[m.group(1)] = m.group(2)
            if line.startswith('|'):
                cells = [c.strip().replace('**', '') for c in line.strip().strip('|').split('|')]
                if header is None:
                    header = cells
                elif not all(re.fullmatch(r':?-*:?', c) for c in cells):
                    rows.append(cells)
                continue
            if header is not None:
                self.tables.append((header, rows))
                header, rows = None, []

    def table(self, first_header, with_column=None):
        """Rows (as dicts by header) of the first table whose first column is first_header (and
        which has a column with_column)."""
        for header, rows in self.tables:
            if header and header[0] == first_header and (with_column is None or with_column in header):
                return [dict(zip(header, r)) for r in rows]
        return []


class Machine:
    """The outputs of one result folder."""

    def __init__(self, folder):
        self.folder = folder
        self.outputs = {os.path.basename(p): Output(p) for p in sorted(glob.glob(os.path.join(folder, '*')))
                        if not p.endswith('.stderr') and os.path.isfile(p)}
        name = os.path.basename(folder.rstrip('/'))
        m = re.match(r'(\d{4}-\d{2}-\d{2})-(.*)-([a-z0-9_]+)$', name)
        self.date, cpu, self.isa = m.groups() if m else ('?', name, '?')
        cpu = {'amd-epyc': 'AMD EPYC', 'intel-xeon': 'Intel Xeon'}.get(cpu, cpu)
        self.label = f'{cpu}, {self.isa.upper()}, {self.date}'

    def matching(self, pattern):
        return [o for n, o in sorted(self.outputs.items()) if re.fullmatch(pattern, n)]

    def titled(self, *outputs):
        """The machine's label with the load average the outputs started under."""
        loads = []
        for output in outputs:
            m = re.search(r'load ([\d.]+)(?:-([\d.]+))?', output.meta.get('started', ''))
            if m:
                loads += [float(v) for v in m.groups() if v]
        if not loads:
            return self.label
        low, high = min(loads), max(loads)
        return f'{self.label}, load {low:g}' + (f'-{high:g}' if high != low else '')


def number(text):
    m = re.match(r'-?[\d.]+', text.strip())
    return float(m.group(0)) if m else None


def payload_key(name):
    return PAYLOAD_ORDER.index(name) if name in PAYLOAD_ORDER else len(PAYLOAD_ORDER)


def newest_per_machine(results):
    newest = {}
    for folder in sorted(glob.glob(os.path.join(results, '*/'))):
        m = re.match(r'(\d{4}-\d{2}-\d{2})-(.*)$', os.path.basename(folder.rstrip('/')))
        if m:
            newest[m.group(2)] = folder  # sorted by date: the last one wins
    return sorted(newest.values())


def save(fig, out, name, written, layout=True):
    path = os.path.join(out, name)
    if layout:
        fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)
    written.append(path)


def plot_icom_latency(machines, out, written):
    """One-way latency per payload: icom's wait strategies, the raw floors, iceoryx (shm)."""
    have = [(m, m.outputs['icom.txt'].table('transport', 'wait')) for m in machines if 'icom.txt' in m.outputs]
    have = [(m, rows) for m, rows in have if rows]
    if not have:
        return
    fig, axes = plt.subplots(len(have), 2, figsize=(11, 3.4 * len(have) + 0.8), squeeze=False, sharey=True)
    styles = {'block': ('tab:blue', 'o'), 'spin_then_block': ('tab:green', 's'),
              'busy_poll': ('tab:red', '^'), 'busy_poll, timestamps off': ('tab:orange', 'v')}
    for row_axes, (machine, rows) in zip(axes, have):
        for ax, transport in zip(row_axes, ['inproc', 'shm']):
            cells = [r for r in rows if r['transport'] == transport]
            payloads = sorted({r['payload'] for r in cells}, key=payload_key)
            x = range(len(payloads))
            for wait, (color, marker) in styles.items():
                by = {r['payload']: r for r in cells if r['wait'] == wait}
                if not by:
                    continue
                ax.plot(x, [number(by[p]['median']) for p in payloads], marker=marker, color=color,
                        label=f'icom {wait}')
                if wait in ('block', 'busy_poll'):
                    ax.plot(x, [number(by[p]['floor']) for p in payloads], linestyle=':', color=color,
                            label=f'raw {"futex" if wait == "block" else "spin"} floor')
                peer = [number(by[p]['iceoryx median']) for p in payloads]
                if wait in ('block', 'busy_poll') and any(v for v in peer):
                    ax.plot(x, peer, linestyle='--', marker=marker, mfc='none', color=color,
                            label=f'iceoryx {"WaitSet" if wait == "block" else "polling"}')
            ax.set_yscale('log')
            ax.set_xticks(list(x), payloads)
            ax.set_title(f'{transport}: {machine.titled(machine.outputs["icom.txt"])}', fontsize=10)
            ax.grid(True, which='both', alpha=0.3)
        row_axes[0].set_ylabel('one-way median (us)')
    handles, labels = axes[-1][1].get_legend_handles_labels()
    fig.legend(handles, labels, loc='lower center', ncol=4, fontsize=8)
    fig.tight_layout(rect=(0, 0.7 / (3.4 * len(have) + 0.8), 1, 1))
    save(fig, out, 'bench-icom-latency.png', written, layout=False)


def plot_icom_throughput(machines, out, written):
    """Frames/s of a depth-2 topic per payload, next to the raw depth-2 ring and one memcpy."""
    have = []
    for m in machines:
        if 'icom.txt' in m.outputs:
            rows = m.outputs['icom.txt'].table('transport', 'frames/s')
            if rows:
                have.append((m, rows))
    if not have:
        return
    fig, axes = plt.subplots(1, len(have), figsize=(5.5 * len(have), 3.8), squeeze=False, sharey=True)
    for ax, (machine, rows) in zip(axes[0], have):
        payloads = sorted({r['payload'] for r in rows}, key=payload_key)
        x = range(len(payloads))
        for transport, color in (('inproc', 'tab:blue'), ('shm', 'tab:red')):
            by = {r['payload']: r for r in rows if r['transport'] == transport}
            ax.plot(x, [number(by[p]['frames/s']) for p in payloads], marker='o', color=color,
                    label=f'icom {transport}')
            ax.plot(x, [number(by[p]['floor frames/s']) for p in payloads], linestyle=':', color=color,
                    label=f'raw depth-2 ring, {"threads" if transport == "inproc" else "processes"}')
        by = {r['payload']: r for r in rows if r['transport'] == 'inproc'}
        ax.plot(x, [number(by[p]['copy-bound frames/s']) for p in payloads], linestyle='--', color='grey',
                label='one memcpy per frame')
        ax.set_yscale('log')
        ax.set_xticks(list(x), payloads)
        ax.set_ylabel('frames/s (best of 3)')
        ax.set_title(machine.titled(machine.outputs['icom.txt']), fontsize=10)
        ax.grid(True, which='both', alpha=0.3)
        ax.legend(fontsize=7)
    save(fig, out, 'bench-icom-throughput.png', written)


def plot_dds(machines, out, written):
    """icom over DDS against ddsperf, pair by pair: the round-trip and the throughput ratios."""
    have = []
    for m in machines:
        if 'dds.txt' not in m.outputs:
            continue
        tables = [[dict(zip(h, r)) for r in rows] for h, rows in m.outputs['dds.txt'].tables
                  if h and h[0] == 'size']
        if tables:
            have.append((m, tables))
    if not have:
        return
    fig, axes = plt.subplots(1, 2, figsize=(11, 3.8))
    for k, (machine, tables) in enumerate(have):
        for ax, rows, title, target in zip(axes, tables, ['round trip: icom / ddsperf listener',
                                                           'throughput: ddsperf / icom'], [1.1, 1.0]):
            sizes = [r['size'] for r in rows]
            ratio_col = next(c for c in rows[0] if "median of the pairs' ratios" in c)
            med = [number(r[ratio_col]) for r in rows]
            lo = [number(r['its range (min - max)'].split('-')[0]) for r in rows]
            hi = [number(r['its range (min - max)'].split('-')[1]) for r in rows]
            x = [i + 0.15 * (k - (len(have) - 1) / 2) for i in range(len(sizes))]
            ax.errorbar(x, med, yerr=[[a - b for a, b in zip(med, lo)], [b - a for a, b in zip(med, hi)]],
                        fmt='o', capsize=4,
                        label=f'{machine.titled(machine.outputs["dds.txt"])} (median, min-max of the pairs)')
            ax.set_xticks(range(len(sizes)), sizes)
            ax.axhline(target, color='grey', linestyle='--', linewidth=1)
            ax.set_yscale('log')  # a pair caught in a retransmission is 10x off either way
            ax.yaxis.set_major_formatter(matplotlib.ticker.FormatStrFormatter('%g'))
            ax.set_title(title + f' (line: {target})', fontsize=10)
            ax.grid(True, which='both', alpha=0.3)
    axes[0].set_ylabel('ratio (below the line: icom ahead)')
    axes[0].legend(fontsize=7)
    save(fig, out, 'bench-dds.png', written)


STAGES = [('demosaic', 'tab:purple'), ('rectify', 'tab:blue'), ('features', 'tab:green'),
          ('matching', 'tab:orange')]
STAGE_ROWS = {'demosaic': 'demosaic', 'rectify': 'rectification', 'features': 'features',
              'matching': 'matching', 'end-to-end': 'census end-to-end (target',
              'StereoBM': 'cv::StereoBM', '/ BM': 'census end-to-end / StereoBM',
              'CPU / BM': 'CPU time: census end-to-end / StereoBM'}
# bench_stereo's row names start so; summary.py names its columns by the keys


def stereo_medians(machine):
    """The median over the runs of each stage, census end-to-end and StereoBM, in ms."""
    summary = machine.outputs.get('stereo-summary.md')
    if summary:  # a bench/stereo/summary.py table (the runs themselves were not kept)
        rows = summary.table('run')
        median = [r for r in rows if r['run'].startswith('median')][0]
        return {k: number(median[k]) for k in STAGE_ROWS}, len(rows) - 1, [summary]
    runs, outputs = [], machine.matching(r'stereo-\d+\.txt')
    for output in outputs:
        rows = output.table('stage')
        run = {}
        for key, prefix in STAGE_ROWS.items():
            run[key] = next((number(r['ms']) for r in rows if r['stage'].startswith(prefix)), None)
        if None not in run.values():
            runs.append(run)
    if not runs:
        return None, 0, []
    return {k: statistics.median(r[k] for r in runs) for k in STAGE_ROWS}, len(runs), outputs


def plot_stereo(machines, out, written):
    """Census per stage (median of the runs) next to cv::StereoBM of the same runs."""
    have = [(m,) + stereo_medians(m) for m in machines]
    have = [h for h in have if h[1]]
    if not have:
        return
    fig, ax = plt.subplots(figsize=(10, 1.2 + 1.3 * len(have)))
    labels = []
    for i, (machine, med, runs, outputs) in enumerate(have):
        y_census, y_bm = 2 * i, 2 * i + 0.8
        left = 0.0
        for key, color in STAGES:
            ax.barh(y_census, med[key], left=left, height=0.7, color=color, label=key if i == 0 else None)
            left += med[key]
        ax.text(left + 1, y_census, f'{med["end-to-end"]:.1f} ms end-to-end', va='center', fontsize=8)
        cpu = f', in CPU time {med["CPU / BM"]:.2f}' if med.get('CPU / BM') else ''
        ax.barh(y_bm, med['StereoBM'], height=0.7, color='grey', label='cv::StereoBM' if i == 0 else None)
        ax.text(med['StereoBM'] + 1, y_bm,
                f'{med["StereoBM"]:.1f} ms (census / BM {med["/ BM"]:.2f}{cpu})',
                va='center', fontsize=8)
        title = machine.titled(*outputs).replace(', load', '\nload')
        labels += [(y_census, f'census, {title}, median of {runs} runs'), (y_bm, 'StereoBM, same runs')]
    ax.axvline(50, color='black', linestyle='--', linewidth=1, label='target: 50 ms')
    ax.set_yticks([y for y, _ in labels], [t for _, t in labels], fontsize=7)
    ax.invert_yaxis()
    ax.set_xlabel('ms per frame, 1440x1080, 128 disparities, 2 threads')
    ax.set_xlim(0, 1.8 * max(max(m['StereoBM'], m['end-to-end']) for _, m, _, _ in have))
    ax.legend(fontsize=7, loc='upper right')
    ax.grid(True, axis='x', alpha=0.3)
    save(fig, out, 'bench-stereo.png', written)


def main():
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    parser.add_argument('folders', nargs='*', help='result folders (default: the newest per machine)')
    parser.add_argument('--out', default=os.path.join(ROOT, 'docs', 'images'))
    parser.add_argument('--require-all', action='store_true',
                        help='exit 1 unless every plot was drawn (the bench_plots test)')
    args = parser.parse_args()
    folders = args.folders or newest_per_machine(os.path.join(HERE, 'results'))
    if not folders:
        sys.exit('plot_benchmarks: no result folders (run bench/run_benchmarks.sh first)')
    for folder in folders:
        if not os.path.isdir(folder):
            sys.exit(f'plot_benchmarks: {folder}: not a folder')
    machines = [Machine(f) for f in folders]
    os.makedirs(args.out, exist_ok=True)
    written = []
    plots = (plot_icom_latency, plot_icom_throughput, plot_dds, plot_stereo)
    for plot in plots:
        plot(machines, args.out, written)
    for path in written:
        print(path)
    if args.require_all and len(written) < len(plots):
        sys.exit(f'plot_benchmarks: {len(plots) - len(written)} of {len(plots)} plots had no outputs to draw '
                 f'from in {", ".join(folders)}')


if __name__ == '__main__':
    main()
