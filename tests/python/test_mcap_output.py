"""`levelsim run --mcap`: run.mcap read back with the `mcap` package: its topics, schemas and
message counts, the scene, and transforms against run.csv."""
import json
import math
import subprocess

import numpy as np
import pandas as pd
from mcap.reader import make_reader

from conftest import levelsim_exe

DURATION = 20.0


def quat_to_rpy(q):
    x, y, z, w = q["x"], q["y"], q["z"], q["w"]
    roll = math.atan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y))
    pitch = math.asin(max(-1.0, min(1.0, 2 * (w * y - z * x))))
    yaw = math.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))
    return roll, pitch, yaw


def test_mcap_topics_schemas_counts_and_transforms(tmp_path):
    subprocess.run(
        [str(levelsim_exe()), "run", "s-bend", "--no-plots", "--mcap", "--set", f"duration={DURATION}",
         "--out", str(tmp_path)],
        check=False, capture_output=True,
    )
    csv = pd.read_csv(tmp_path / "run.csv", float_precision="round_trip")
    with open(tmp_path / "run.mcap", "rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        topics = {c.topic: (summary.schemas[c.schema_id].name, c.message_encoding,
                            summary.statistics.channel_message_counts[cid])
                  for cid, c in summary.channels.items()}
        messages = [(ch.topic, m.log_time, json.loads(m.data)) for _, ch, m in reader.iter_messages()]
    # 20 Hz samples from the first row to the last: 400 after t = 0, the first row included
    samples = topics["/signals"][2]
    assert samples in (400, 401, 402), samples
    n = 3
    assert topics == {
        "/tf": ("foxglove.FrameTransform", "json", samples * (1 + 2 * n)),
        "/scene": ("foxglove.SceneUpdate", "json", 1),
        "/signals": ("levelsim.Signals", "json", samples),
    }
    scene = next(d for t, _, d in messages if t == "/scene")
    ids = {e["id"] for e in scene["entities"]}
    assert ids == {"terrain", "payload"} | {f"robot{i}" for i in (1, 2, 3)} | {f"robot{i}/plate" for i in (1, 2, 3)}
    terrain = next(e for e in scene["entities"] if e["id"] == "terrain")["triangles"][0]
    assert len(terrain["indices"]) % 3 == 0 and len(terrain["indices"]) > 10000
    assert max(terrain["indices"]) < len(terrain["points"]) == len(terrain["colors"])
    # one signal sample equals its run.csv row exactly
    sig = [(lt, d) for t, lt, d in messages if t == "/signals"]
    lt, d = sig[len(sig) // 2]
    row = csv.loc[(csv["time"] - lt / 1e9).abs().idxmin()]
    assert abs(row["time"] - lt / 1e9) < 1e-9
    assert sorted(d) == sorted(csv.columns)
    assert all(d[k] == row[k] for k in csv.columns)
    # transforms at that time: the payload's and robot 2's against run.csv
    at = {(dd["parent_frame_id"], dd["child_frame_id"]): dd for t, l, dd in messages if t == "/tf" and l == lt}
    p = at[("world", "payload")]
    assert np.allclose([p["translation"][k] for k in "xyz"], [row["payload_x"], row["payload_y"], row["payload_z"]], atol=1e-12)
    r, q, y = quat_to_rpy(p["rotation"])
    assert np.allclose(np.degrees([r, q, y]), [row["payload_roll_deg"], row["payload_pitch_deg"], row["payload_yaw_deg"]], atol=1e-9)
    r2 = at[("world", "robot2")]
    assert np.allclose([r2["translation"]["x"], r2["translation"]["y"]], [row["r2_x"], row["r2_y"]], atol=1e-12)
    r, q, y = quat_to_rpy(r2["rotation"])
    assert np.allclose(np.degrees([r, q, y]), [row["r2_roll_deg"], row["r2_pitch_deg"], row["r2_yaw_deg"]], atol=1e-9)
    plate = at[("robot2", "robot2/plate")]
    # the plate rides the piston: its offset grows with the length one for one
    assert abs(plate["translation"]["z"] - row["r2_length"] - 0.085) < 1e-12
