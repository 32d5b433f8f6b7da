#!/usr/bin/env python3
"""Time per step against resolution from sbd_cloth_bench's JSON lines (docs/results.md, "Speed").

    sbd_cloth_bench --n 25,50,100,150,200 --hang corner --seconds 1 --threads 1,2 --peer bullet --json > speed.json
    scripts/plot_speed.py speed.json docs/img/speed_vs_n.png

Per engine (sbd_cloth one thread, Bullet) the median process CPU time per 1/60 s step against n (n x n
vertices), which a loaded machine disturbs least, and per sbd_cloth thread count the fastest wall time per step
(dashed), log-log, with the 60 Hz budget of 16.7 ms drawn in. Also prints the numbers as a markdown table (wall median, wall minimum and CPU
median per step, max stretch, degenerate triangles).
"""
import json
import sys

import matplotlib
from PIL import Image

matplotlib.use('Agg')
import matplotlib.pyplot as plt  # noqa: E402


def main():
    if len(sys.argv) != 3:
        sys.exit('usage: plot_speed.py BENCH_JSON OUT_PNG')
    series = {}
    rows = []
    with open(sys.argv[1]) as lines:
        for line in lines:
            line = line.strip()
            if not line.startswith('{'):
                continue
            row = json.loads(line)
            if row.get('engine') not in ('sbd_cloth', 'bullet'):
                continue
            label = ('sbd_cloth, %d thread%s' % (row['threads'], '' if row['threads'] == 1 else 's')
                     if row['engine'] == 'sbd_cloth' else 'Bullet btSoftBody')
            if row['threads'] == 1 and 'cpu_ms_per_step' in row:
                series.setdefault(label + ', CPU median', []).append((row['n'], row['cpu_ms_per_step']))
            if row['engine'] == 'sbd_cloth':
                series.setdefault(label + ', wall minimum', []).append((row['n'], row['ms_per_step_min']))
            rows.append((row['n'], label, row))
    if not series:
        sys.exit('plot_speed.py: no sbd_cloth or bullet rows in %s' % sys.argv[1])
    print('| n | engine | ms/step median | ms/step min | CPU ms/step median | max stretch | degenerate |')
    print('|---|---|---|---|---|---|---|')
    for n, label, row in sorted(rows, key=lambda r: (r[0], r[1])):
        print('| %d | %s | %.2f | %.2f | %.2f | %.3f | %d |' % (n, label, row['ms_per_step'], row['ms_per_step_min'],
                                                            row.get('cpu_ms_per_step', float('nan')),
                                                            row['max_stretch'], row['degenerate']))
    figure, axes = plt.subplots(figsize=(5.5, 3.6), dpi=100)
    for label, points in sorted(series.items()):
        points.sort()
        axes.plot([n for n, _ in points], [ms for _, ms in points], marker='o', label=label,
                  linestyle='--' if 'wall' in label else '-')
    axes.axhline(1e3 / 60.0, color='grey', linestyle='--', linewidth=1, label='60 Hz budget')
    axes.set_xscale('log')
    axes.set_yscale('log')
    axes.set_xlabel('n (n x n vertices)')
    axes.set_ylabel('ms per 1/60 s step')
    axes.set_title('hang corner, lod bending, 10 substeps', fontsize=10)
    axes.grid(True, which='both', alpha=0.3)
    axes.legend(fontsize=8)
    figure.tight_layout()
    figure.savefig(sys.argv[2])
    # 256 colours, as plot_results.py: a few tens of kB in the repository.
    Image.open(sys.argv[2]).convert('RGB').quantize(256, dither=Image.Dither.NONE).save(sys.argv[2], optimize=True)


if __name__ == '__main__':
    main()
