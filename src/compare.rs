//! `levelsim compare DIR_A DIR_B`: two finished runs side by side: their payload tilt and piston
//! lengths overlaid (`compare_tilt.png`, `compare_pistons.png`) and their metrics in one table
//! (printed, and written as `compare.md`).

use crate::Error;
use std::path::{Path, PathBuf};

/// One run's table and metrics, read back from its folder.
pub struct RunData {
    /// The run's folder.
    pub dir: PathBuf,
    /// Scenario name (from metrics.json).
    pub name: String,
    /// Column names of run.csv.
    pub columns: Vec<String>,
    /// Rows (every `stride`-th of run.csv).
    pub rows: Vec<Vec<f64>>,
    /// metrics.json.
    pub metrics: serde_json::Map<String, serde_json::Value>,
}

/// Rows kept for the plots at most (run.csv is read whole, then thinned).
const MAX_ROWS: usize = 20_000;

impl RunData {
    /// Read `dir/run.csv` and `dir/metrics.json` (for the command `what`, named in a refusal).
    pub fn read(dir: &Path, what: &str) -> Result<Self, Error> {
        let mpath = dir.join("metrics.json");
        let text = std::fs::read_to_string(&mpath).map_err(|e| Error::io(&mpath, e))?;
        let metrics: serde_json::Map<String, serde_json::Value> = serde_json::from_str(&text)
            .map_err(|e| Error::Invalid(format!("{}: {e}", mpath.display())))?;
        let cpath = dir.join("run.csv");
        if !cpath.exists() && dir.join("run.arrow").exists() {
            return Err(Error::Invalid(format!(
                "{}: levelsim {what} reads run.csv; this run wrote run.arrow only (run it again with --format csv, the default, or read run.arrow with pandas.read_feather or polars.read_ipc: docs/outputs.md)",
                dir.display()
            )));
        }
        let text = std::fs::read_to_string(&cpath).map_err(|e| Error::io(&cpath, e))?;
        let mut lines = text.lines();
        let columns: Vec<String> = lines
            .next()
            .ok_or_else(|| Error::Invalid(format!("{}: empty", cpath.display())))?
            .split(',')
            .map(str::to_string)
            .collect();
        let all: Vec<&str> = lines.collect();
        let stride = all.len().div_ceil(MAX_ROWS).max(1);
        let mut rows = Vec::with_capacity(all.len() / stride + 1);
        for (k, l) in all.iter().enumerate().step_by(stride) {
            let r: Result<Vec<f64>, _> = l.split(',').map(str::parse::<f64>).collect();
            let r =
                r.map_err(|e| Error::Invalid(format!("{}: row {}: {e}", cpath.display(), k + 1)))?;
            if r.len() != columns.len() {
                return Err(Error::Invalid(format!(
                    "{}: row {} has {} values for {} columns",
                    cpath.display(),
                    k + 1,
                    r.len(),
                    columns.len()
                )));
            }
            rows.push(r);
        }
        let name = metrics
            .get("scenario")
            .and_then(|v| v.as_str())
            .unwrap_or("run")
            .to_string();
        Ok(Self {
            dir: dir.to_path_buf(),
            name,
            columns,
            rows,
            metrics,
        })
    }

    /// The points (time, column `name`), if the column exists.
    pub fn series(&self, name: &str) -> Option<Vec<(f64, f64)>> {
        let t = self.columns.iter().position(|c| c == "time")?;
        let k = self.columns.iter().position(|c| c == name)?;
        Some(self.rows.iter().map(|r| (r[t], r[k])).collect())
    }

    /// Number of robots (columns `r{i}_length`).
    pub fn robots(&self) -> usize {
        (1..)
            .take_while(|i| self.columns.iter().any(|c| *c == format!("r{i}_length")))
            .count()
    }
}

/// The metrics of `a` and `b` as a Markdown table (every key of either, in `a`'s order).
pub fn metrics_table(a: &RunData, b: &RunData) -> String {
    let mut keys: Vec<&String> = a.metrics.keys().collect();
    keys.extend(b.metrics.keys().filter(|k| !a.metrics.contains_key(*k)));
    let show = |v: Option<&serde_json::Value>| match v {
        None | Some(serde_json::Value::Null) => "-".to_string(),
        Some(serde_json::Value::Number(n)) => {
            let x = n.as_f64().unwrap_or(f64::NAN);
            if x == x.trunc() && x.abs() < 1e12 {
                format!("{x}")
            } else {
                format!("{x:.4}")
            }
        }
        Some(serde_json::Value::String(s)) => s.clone(),
        Some(v) => v.to_string(),
    };
    let mut s = format!(
        "| metric | A: {} ({}) | B: {} ({}) |\n|---|---|---|\n",
        a.name,
        a.dir.display(),
        b.name,
        b.dir.display()
    );
    for k in keys {
        s.push_str(&format!(
            "| {k} | {} | {} |\n",
            show(a.metrics.get(k)),
            show(b.metrics.get(k))
        ));
    }
    s
}

/// Compare the runs in `a` and `b`: writes `compare_tilt.png`, `compare_pistons.png` and
/// `compare.md` into `out`; returns the metrics table.
pub fn compare(a: &Path, b: &Path, out: &Path) -> Result<String, Error> {
    let (ra, rb) = (RunData::read(a, "compare")?, RunData::read(b, "compare")?);
    // run A's end of start-up (metrics.json `startup_s`)
    let marks = crate::output::plots::Marks {
        startup_s: ra
            .metrics
            .get("startup_s")
            .and_then(serde_json::Value::as_f64),
    };
    std::fs::create_dir_all(out).map_err(|e| Error::io(out, e))?;
    let label = |r: &RunData, tag: &str| format!("{tag} {}", r.name);
    let mut tilt = Vec::new();
    for (r, tag) in [(&ra, "A"), (&rb, "B")] {
        for (col, what) in [("payload_roll_deg", "roll"), ("payload_pitch_deg", "pitch")] {
            if let Some(s) = r.series(col) {
                tilt.push((format!("{} {what}", label(r, tag)), s));
            }
        }
    }
    crate::output::plots::overlay_plot(
        &out.join("compare_tilt.png"),
        &format!(
            "Payload roll and pitch: A {} against B {}",
            ra.name, rb.name
        ),
        "angle [deg]",
        &tilt,
        marks,
    )?;
    let mut pistons = Vec::new();
    for (r, tag) in [(&ra, "A"), (&rb, "B")] {
        for i in 1..=r.robots() {
            if let Some(s) = r.series(&format!("r{i}_length")) {
                pistons.push((format!("{} robot {i}", label(r, tag)), s));
            }
        }
    }
    crate::output::plots::overlay_plot(
        &out.join("compare_pistons.png"),
        &format!("Piston lengths: A {} against B {}", ra.name, rb.name),
        "length [m]",
        &pistons,
        marks,
    )?;
    let table = metrics_table(&ra, &rb);
    let md = out.join("compare.md");
    std::fs::write(&md, &table).map_err(|e| Error::io(&md, e))?;
    Ok(table)
}
