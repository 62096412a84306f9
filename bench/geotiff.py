"""A minimal GeoTIFF writer for the bench scripts: float32, uncompressed, one strip, north-up,
ModelPixelScale + ModelTiepoint (pixel-is-area), projected metres. No GDAL needed. And the
scenario both DEM scripts drive on it."""
import struct

# Every key the default but the team, the route and where it starts on the map: the heightmap
# team, 7.5 m along +x from map point (500003, 4100003), 140 s.
SCENARIO = '''name = "{name}"
description = "{description}"
duration = 140.0
robots = [[-0.5, 1.0], [-0.5, -1.0], [0.5, 0.5]]

[terrain]
kind = "geotiff"
path = "{tif}"
start = [500003.0, 4100003.0]

[path]
waypoints = [[0.0, 0.0], [7.5, 0.0]]
speed = 0.08
'''


def scenario(name, tif, description):
    """The scenario text for DEM file `tif` (next to the scenario file)."""
    return SCENARIO.format(name=name, tif=tif, description=description)


def write(path, z, x0, y0, px):
    """Write heights `z` (rows from the northern edge) with the upper-left corner at map point
    (`x0`, `y0`) [m] and square pixels of `px` [m]."""
    h, w = z.shape
    data = z.astype('<f4').tobytes()
    tags = []  # (tag, type, count, value-bytes)
    S, L, D = 3, 4, 12

    def t(tag, typ, vals):
        fmt = {S: 'H', L: 'I', D: 'd'}[typ]
        tags.append((tag, typ, len(vals), struct.pack('<%d%s' % (len(vals), fmt), *vals)))

    off_data = 8
    t(256, L, [w]); t(257, L, [h]); t(258, S, [32]); t(259, S, [1]); t(262, S, [1])
    t(273, L, [off_data]); t(277, S, [1]); t(278, L, [h]); t(279, L, [len(data)]); t(339, S, [3])
    t(33550, D, [px, px, 0.0]); t(33922, D, [0, 0, 0, x0, y0, 0])
    t(34735, S, [1, 1, 0, 1, 1025, 0, 1, 1])
    tags.sort()
    ifd_off = off_data + len(data)
    ifd_off += ifd_off % 2
    extra_off = ifd_off + 2 + 12 * len(tags) + 4
    ifd = struct.pack('<H', len(tags))
    extra = b''
    for tag, typ, n, vb in tags:
        if len(vb) <= 4:
            ifd += struct.pack('<HHI', tag, typ, n) + vb.ljust(4, b'\0')
        else:
            ifd += struct.pack('<HHII', tag, typ, n, extra_off + len(extra))
            extra += vb
    ifd += struct.pack('<I', 0)
    out = b'II*\0' + struct.pack('<I', ifd_off) + data
    out = out.ljust(ifd_off, b'\0') + ifd + extra
    with open(path, 'wb') as f:
        f.write(out)
