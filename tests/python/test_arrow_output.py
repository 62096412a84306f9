"""`levelsim run --format arrow`: run.arrow (Arrow IPC file) read by pandas, polars and pyarrow
holds exactly run.csv's columns and numbers, in several record batches."""
import subprocess

import numpy as np
import pandas as pd
import polars as pl
import pyarrow.ipc as ipc

from conftest import levelsim_exe


def run(out, *extra):
    subprocess.run(
        [str(levelsim_exe()), "run", "s-bend", "--no-plots", "--set", "duration=40", "--out", str(out), *extra],
        check=False,
        capture_output=True,
    )


def test_arrow_equals_csv_in_pandas_polars_and_pyarrow(tmp_path):
    run(tmp_path / "csv")
    run(tmp_path / "arrow", "--format", "arrow")
    assert not (tmp_path / "arrow" / "run.csv").exists()
    # shortest round-trip numbers parse back exactly
    c = pd.read_csv(tmp_path / "csv" / "run.csv", float_precision="round_trip")
    a = pd.read_feather(tmp_path / "arrow" / "run.arrow")
    assert list(a.columns) == list(c.columns)
    assert a.shape == c.shape and a.shape[0] == 20000
    assert np.array_equal(a.to_numpy(), c.to_numpy().astype(float))
    p = pl.read_ipc(tmp_path / "arrow" / "run.arrow")
    assert p.columns == list(c.columns)
    assert np.array_equal(p["payload_pitch_deg"].to_numpy(), c["payload_pitch_deg"].to_numpy())
    f = ipc.open_file(tmp_path / "arrow" / "run.arrow")
    # 8192 rows per batch: bounded memory however long the run
    assert f.num_record_batches == 3
    assert all(str(fl.type) == "double" for fl in f.schema)
    # the metrics do not depend on the format
    ma = (tmp_path / "arrow" / "metrics.json").read_text()
    mc = (tmp_path / "csv" / "metrics.json").read_text()
    strip = lambda s: [l for l in s.splitlines() if "wall_s" not in l and "real_time_factor" not in l]
    assert strip(ma) == strip(mc)
