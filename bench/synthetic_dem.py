"""Synthetic "real DEM"-like GeoTIFFs for driving with default settings (issue 24): float32,
uncompressed, north-up, UTM-like metres (pixel 0.05 m, corner at 500000 E, 4100006 N), 14 x 6 m
of hillslope + ridges/channels + fine roughness (relief about 0.2 m), and a scenario file for
each (the heightmap team, 7.5 m along +x from map point (500003, 4100003)).

    python bench/synthetic_dem.py DIR   then   levelsim run DIR/pasture.toml
"""
import pathlib
import sys

import numpy as np

sys.path.insert(0, str(pathlib.Path(__file__).parent))
from geotiff import scenario, write  # noqa: E402
out = pathlib.Path(sys.argv[1])
out.mkdir(parents=True, exist_ok=True)
px = 0.05; w, h = 280, 120  # 14 x 6 m
x = np.arange(w) * px + px / 2; y = np.arange(h) * px + px / 2
X, Y = np.meshgrid(x, y)  # Y from the northern edge, metres
def rough(seed, lc):
    r = np.random.default_rng(seed); z = np.zeros_like(X)
    for k in range(60):
        kk = r.uniform(0.5, 12) ; a = r.uniform(0, np.pi); ph = r.uniform(0, 2*np.pi)
        z += kk ** -1.8 * np.cos(kk * (X * np.cos(a) + Y * np.sin(a)) + ph)
    return z / z.std()
dems = {
  # a field edge: 2 % cross slope, a 6 cm furrow ridge across the route, fine roughness
  'cross_slope': 0.02 * Y + 0.06 * np.exp(-((X - 8) / 0.6) ** 2) + 0.008 * rough(1, 1),
  # a track between two banks: 3 % climb along x, a shallow channel and two mounds
  'channel': 0.012 * X - 0.05 * np.exp(-((Y - 3.4) / 0.8) ** 2) + 0.05 * np.exp(-((X - 6) ** 2 + (Y - 2.2) ** 2) / 0.8) + 0.04 * np.exp(-((X - 10) ** 2 + (Y - 3.8) ** 2) / 1.2) + 0.01 * rough(2, 1),
  # rolling pasture: rougher spectrum scaled to the relief asked
  'pasture': 0.025 * rough(3, 1) + 0.008 * X,
}
for name, z in dems.items():
    z = z - z.min()
    write(str(out / ('%s.tif' % name)), z.astype(np.float32), 500000.0, 4100006.0, px)
    (out / ('%s.toml' % name)).write_text(scenario(
        'dem-' + name, name + '.tif',
        'A synthetic DEM (%s, bench/synthetic_dem.py), default settings.' % name))
    print(name, 'relief %.3f m' % (z.max() - z.min()))
