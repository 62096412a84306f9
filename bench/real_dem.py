"""Real topography, scaled to these robots (issue 24): windows of the USGS DEM that matplotlib
ships as sample data (`jacksboro_fault_dem.npz`: 3 arc-second SRTM-like heights of the
Jacksboro fault, Tennessee, 344 x 403 samples, about 90 m apart, relief 840 m), each written as
a float32 GeoTIFF (140 x 60 samples at 0.1 m: 14 x 6 m, one of the 8 flips/turns of the window)
with its heights scaled to a relief class, and a scenario with every key at its default (the
heightmap team, 7.5 m straight along +x). Nothing was tuned on these windows.

    python bench/real_dem.py DIR              write DIR/<class>-<k>.tif and .toml
    python bench/real_dem.py DIR --run [--levelsim PATH] [--jobs 2] [--seed K] [--set KEY=VALUE ...]
                                              ... and run them, printing a table and DIR/summary.json
"""
import argparse
import concurrent.futures
import json
import os
import pathlib
import subprocess
import sys

import numpy as np

sys.path.insert(0, str(pathlib.Path(__file__).parent))
from geotiff import scenario, write  # noqa: E402

DESCRIPTION = ('Real topography (USGS DEM of the Jacksboro fault, matplotlib sample data), window '
               '{k} at rows {r}, columns {c}, flip {f}, scaled to {relief} m of relief '
               '(bench/real_dem.py); every other key the default.')
CLASSES = {'r15': 0.15, 'r25': 0.25}
W, H, PX = 140, 60, 0.1


def dem():
    import matplotlib.cbook as cbook
    f = cbook.get_sample_data('jacksboro_fault_dem.npz')  # an NpzFile
    return np.asarray(f['elevation'], dtype=float)


def windows(z, n, seed=0):
    """`n` windows (rows, cols, flip) drawn once from a fixed seed."""
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(n):
        f = int(rng.integers(8))
        h, w = (W, H) if f >= 4 else (H, W)  # a transposed window is cut the other way
        r = int(rng.integers(0, z.shape[0] - h))
        c = int(rng.integers(0, z.shape[1] - w))
        out.append((r, c, f, h, w))
    return out


def cut(z, r, c, f, h, w):
    a = z[r:r + h, c:c + w]
    if f >= 4:
        a = a.T
    a = np.rot90(a, 2 * (f % 4 // 2))
    return np.flip(a, 1) if f % 2 else a


def make(out, n, seed=0):
    z = dem()
    out.mkdir(parents=True, exist_ok=True)
    names = []
    for k, (r, c, f, h, w) in enumerate(windows(z, n, seed)):
        a = cut(z, r, c, f, h, w)
        assert a.shape == (H, W), a.shape
        for cls, relief in CLASSES.items():
            name = '%s-%02d' % (cls, k)
            s = (a - a.min()) * (relief / (a.max() - a.min()))
            write(str(out / (name + '.tif')), s.astype(np.float32), 500000.0, 4100006.0, PX)
            (out / (name + '.toml')).write_text(scenario(
                'real-' + name, name + '.tif',
                DESCRIPTION.format(k=k, r=r, c=c, f=f, relief=relief)))
            names.append(name)
    return names


def run_one(levelsim, out, name, sets):
    res = out / ('out-' + name)
    extra = [x for kv in sets for x in ('--set', kv)]
    p = subprocess.run([levelsim, 'run', str(out / (name + '.toml')), '--no-plots', '--out',
                        str(res)] + extra, capture_output=True, text=True)
    m = json.loads((res / 'metrics.json').read_text()) if (res / 'metrics.json').exists() else {}
    return name, p.returncode, m


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument('dir')
    ap.add_argument('--windows', type=int, default=12)
    ap.add_argument('--seed', type=int, default=0,
                    help='which windows (0: the set the docs measured first)')
    ap.add_argument('--run', action='store_true')
    ap.add_argument('--levelsim', default='target/release/levelsim')
    ap.add_argument('--jobs', type=int, default=2)
    ap.add_argument('--set', action='append', default=[], metavar='KEY=VALUE',
                    help='passed to every `levelsim run` (e.g. robot.stage_travel=[0.05,0.05])')
    a = ap.parse_args()
    out = pathlib.Path(a.dir)
    names = make(out, a.windows, a.seed)
    if not a.run:
        print('wrote %d scenarios in %s' % (len(names), out))
        return
    ls = os.path.abspath(a.levelsim)
    with concurrent.futures.ThreadPoolExecutor(a.jobs) as ex:
        rows = list(ex.map(lambda n: run_one(ls, out, n, a.set), names))
    print('%-8s %4s %-22s %6s %8s %8s %8s' % ('run', 'exit', 'status', 'ratio', 'tilt_drv', 'slipmax',
                                             'to_goal'))
    for name, rc, m in rows:
        print('%-8s %4d %-22s %6.2f %8.4f %8.1f %8s' % (
            name, rc, m.get('status', '?'), m.get('mean_speed_ratio') or 0,
            m.get('tilt_driving_max_deg') or float('nan'), m.get('slip_angle_max_deg') or 0,
            m.get('time_to_goal_s')))
    for cls in CLASSES:
        ms = [m for n, rc, m in rows if n.startswith(cls)]
        ok = [m for m in ms if m.get('route_completed')]
        fast = [m for m in ok if (m.get('mean_speed_ratio') or 0) >= 0.6
                and (m.get('tilt_driving_max_deg') or 9) <= 0.5]
        print('%s: %d/%d completed, %d/%d completed at >= 0.6 of the speed with tilt while driving '
              '<= 0.5 deg'
              % (cls, len(ok), len(ms), len(fast), len(ms)))
    (out / 'summary.json').write_text(json.dumps(
        [{'run': n, 'exit': rc, **m} for n, rc, m in rows], indent=1))


if __name__ == '__main__':
    main()
