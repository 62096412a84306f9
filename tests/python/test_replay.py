"""`levelsim run --replay`: replay.html opened in headless Chromium (Debian's `chromium`,
installed by scripts/setup): screenshots at two slider positions show the terrain, the
payload and the robots under it (the payload is translucent: the robots, pistons and plates
stay in view), and the scene moved between them; the file needs nothing but itself."""
import pathlib
import re
import shutil
import subprocess

import numpy as np
from PIL import Image

from conftest import levelsim_exe


def screenshot(html: pathlib.Path, out: pathlib.Path, t: float) -> np.ndarray:
    chromium = shutil.which("chromium")
    assert chromium, "chromium is not installed (scripts/setup installs it)"
    subprocess.run(
        [chromium, "--headless=new", "--no-sandbox", "--disable-gpu", "--use-angle=swiftshader",
         "--enable-unsafe-swiftshader", "--window-size=1200,800", "--hide-scrollbars",
         "--virtual-time-budget=4000", f"--screenshot={out}", f"{html.as_uri()}#t={t}&follow=0"],
        check=True, capture_output=True, timeout=120,
    )
    return np.asarray(Image.open(out).convert("RGB")).astype(int)


def test_replay_draws_terrain_and_payload_and_moves(tmp_path):
    subprocess.run(
        [str(levelsim_exe()), "run", "heightmap", "--no-plots", "--replay", "--set", "duration=40",
         "--out", str(tmp_path)],
        check=False, capture_output=True,
    )
    html = tmp_path / "replay.html"
    text = html.read_text()
    # self-contained: no script or stylesheet from elsewhere
    assert not re.search(r'<script[^>]+src=|<link[^>]+href=', text)
    assert "data:text/javascript;base64," in text
    a = screenshot(html, tmp_path / "a.png", 2.0)
    b = screenshot(html, tmp_path / "b.png", 38.0)
    scene_rows = int(a.shape[0] * 0.6)  # the 3D view is the top 62 % of the page
    for img in (a, b):
        view = img[:scene_rows]
        r, g, bl = view[..., 0], view[..., 1], view[..., 2]
        colours = len({tuple(p) for p in view[::4, ::4].reshape(-1, 3)})
        assert colours > 200, f"a blank or flat page: {colours} colours"
        # the translucent payload tints what is behind it orange
        payload = ((r - bl > 80) & (r > g + 20)).sum()
        assert payload > 3000, f"payload (orange-tinted) pixels: {payload}"
        # the robots' blue chassis are seen (under an opaque payload, seen from above, about
        # 90 of these pixels were left at t = 2 s; through the translucent one, 500 and more)
        robots = ((bl > 120) & (bl - r > 60) & (bl > g + 30)).sum()
        assert robots > 300, f"robot (blue) pixels: {robots}: the robots are hidden"
        terrain = ((g > r) & (g > bl) & (g > 80)).sum()
        assert terrain > 20000, f"terrain (green) pixels: {terrain}"
    moved = (np.abs(a[:scene_rows] - b[:scene_rows]).sum(axis=2) > 30).mean()
    assert moved > 0.01, f"only {moved:.4f} of the scene changed between t = 2 s and 38 s"
    # the time cursor moved in the plots too
    assert (np.abs(a[scene_rows:] - b[scene_rows:]).sum(axis=2) > 30).sum() > 100
    # the end of start-up (metrics.json's startup_s) is a dashed grey line in both plots: a
    # column of the plots' strip with a hundred and more neutral mid-grey pixels (without the
    # line the tallest such column has about 20: the axes' text and ticks)
    plots = a[scene_rows:]
    v = plots[..., 0]
    grey = (plots.max(axis=2) - plots.min(axis=2) <= 3) & (v >= 60) & (v <= 145)
    half = plots.shape[1] // 2
    for cols, name in ((grey[:, :half], "tilt"), (grey[:, half:], "pistons")):
        tallest = cols.sum(axis=0).max()
        assert tallest > 80, f"no start-up line in the {name} plot: {tallest} grey pixels in a column"
