//! `replay.html`: one self-contained file (no server, works offline) that replays a run in 3D
//! with three.js: the terrain shaded by height, the robots, pistons, plates and payload, a
//! time slider, play/pause and speed, camera orbit and follow, and the payload tilt and piston
//! lengths plotted under the scene with a cursor at the current time. A robot turns red while
//! its piston target is clamped; a fault is shown from its time on.
//!
//! three.js (npm package `three`, pinned in `viewer/package.json`, installed by `scripts/setup`)
//! is inlined when the file is written: its two ES modules and OrbitControls as `data:` URLs in
//! an import map. The run itself is a JSON table sampled every [`FRAME_S`].

use crate::Error;
use crate::scenario::Scenario;
use plant_ode::Ground;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// Time between two frames \[s\].
pub const FRAME_S: f64 = 0.1;
/// Terrain vertices per side at most.
const TERRAIN_CELLS: usize = 160;

/// Payload columns a replay uses, first in every frame (time first).
const PAYLOAD_COLUMNS: [&str; 7] = [
    "time",
    "payload_x",
    "payload_y",
    "payload_z",
    "payload_roll_deg",
    "payload_pitch_deg",
    "payload_yaw_deg",
];
/// Per-robot columns (`r{i}_<name>`), robot by robot after the payload's; `x`, `y` first.
const ROBOT_COLUMNS: [&str; 7] = [
    "x",
    "y",
    "roll_deg",
    "pitch_deg",
    "yaw_deg",
    "length",
    "saturated",
];

/// Robot `i`'s (0-based) x, y in a frame.
fn robot_xy(frame: &[f64], i: usize) -> (f64, f64) {
    let b = PAYLOAD_COLUMNS.len() + ROBOT_COLUMNS.len() * i;
    (frame[b], frame[b + 1])
}

/// The columns of run.csv a replay uses (for `n` robots).
fn wanted(n: usize) -> Vec<String> {
    let mut v: Vec<String> = PAYLOAD_COLUMNS.iter().map(|s| s.to_string()).collect();
    for i in 1..=n {
        v.extend(ROBOT_COLUMNS.iter().map(|k| format!("r{i}_{k}")));
    }
    v
}

/// Frames of a run: the replay's columns every [`FRAME_S`].
#[derive(Debug, Clone, Default)]
pub struct Frames {
    n: usize,
    /// Positions of the wanted columns in a full row.
    pick: Vec<usize>,
    rows: Vec<Vec<f64>>,
    next_t: f64,
}

impl Frames {
    /// Frames taken from rows with these `columns` (run.csv's) for `n` robots.
    pub fn new(columns: &[String], n: usize) -> Result<Self, Error> {
        let pick = wanted(n)
            .iter()
            .map(|w| {
                columns
                    .iter()
                    .position(|c| c == w)
                    .ok_or_else(|| Error::Invalid(format!("replay: run.csv has no column {w}")))
            })
            .collect::<Result<Vec<_>, _>>()?;
        Ok(Self {
            n,
            pick,
            rows: Vec::new(),
            next_t: 0.0,
        })
    }

    /// Add a full row (kept every FRAME_S, and when `last`).
    pub fn push(&mut self, row: &[f64], last: bool) {
        let t = row[0];
        if t + 1e-9 < self.next_t && !last {
            return;
        }
        self.next_t = (t / FRAME_S + 1e-9).floor() * FRAME_S + FRAME_S;
        self.rows.push(self.pick.iter().map(|&k| row[k]).collect());
    }

    /// Frames of a finished run's table (`columns`, then its rows in time order).
    pub fn from_table(columns: &[String], rows: &[Vec<f64>]) -> Result<Self, Error> {
        let n = (1..)
            .take_while(|i| columns.iter().any(|c| *c == format!("r{i}_length")))
            .count();
        let mut f = Self::new(columns, n)?;
        for (k, r) in rows.iter().enumerate() {
            f.push(r, k + 1 == rows.len());
        }
        Ok(f)
    }

    /// Number of frames.
    pub fn len(&self) -> usize {
        self.rows.len()
    }

    /// True without frames.
    pub fn is_empty(&self) -> bool {
        self.rows.is_empty()
    }
}

/// Where three.js was installed: `LEVELSIM_VIEWER_DIR`, the `viewer/` folder of the source
/// tree next to the executable (`target/release/levelsim`), or the one it was built from.
pub fn viewer_dir() -> Result<PathBuf, Error> {
    let mut tried = Vec::new();
    let mut candidates = Vec::new();
    if let Some(d) = std::env::var_os("LEVELSIM_VIEWER_DIR") {
        candidates.push(PathBuf::from(d));
    }
    if let Ok(exe) = std::env::current_exe()
        && let Some(root) = exe.parent().and_then(Path::parent).and_then(Path::parent)
    {
        candidates.push(root.join("viewer"));
    }
    candidates.push(Path::new(env!("CARGO_MANIFEST_DIR")).join("viewer"));
    for c in candidates {
        if c.join("node_modules/three/build/three.core.js").exists() {
            return Ok(c);
        }
        tried.push(c.display().to_string());
    }
    Err(Error::Invalid(format!(
        "replay: three.js is not installed (looked in {}); run `bash scripts/setup` (npm ci in viewer/) or set LEVELSIM_VIEWER_DIR",
        tried.join(", ")
    )))
}

fn data_url(js: &str) -> String {
    use base64_lite::encode;
    format!("data:text/javascript;base64,{}", encode(js.as_bytes()))
}

#[cfg(test)]
#[test]
fn placeholders_are_filled_in_one_pass_and_the_data_cannot_end_its_script() {
    let t = "<title>@@TITLE@@</title><script>@@DATA@@</script>@@OTHER@@ @@";
    let html = fill(
        t,
        &[("TITLE", "@@DATA@@"), ("DATA", "{\"a\":\"@@TITLE@@\"}")],
    );
    assert_eq!(
        html,
        "<title>@@DATA@@</title><script>{\"a\":\"@@TITLE@@\"}</script>@@OTHER@@ @@"
    );
    let nasty = "</script><!--<script>alert(1)</script>& -->";
    let json = format!("{{\"fault\":{}}}", json_str(nasty));
    let safe = script_json(&json);
    assert!(
        !safe.contains('<') && !safe.contains('>') && !safe.contains('&'),
        "{safe}"
    );
    let back: serde_json::Value = serde_json::from_str(&safe).unwrap();
    assert_eq!(back["fault"], nasty);
    for x in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        assert_eq!(num(x), "null");
    }
}

#[cfg(test)]
#[test]
fn numbers_are_valid_json() {
    for x in [
        0.0,
        -0.0,
        1.0,
        0.999_999_9,
        -0.000_000_1,
        1.5,
        1e-7,
        -2.25,
        123.456_789,
    ] {
        let s = num(x);
        let back: f64 = serde_json::from_str(&s).unwrap_or_else(|e| panic!("{x}: {s}: {e}"));
        assert!((back - x).abs() < 1e-5, "{x}: {s}");
    }
}

/// A minimal base64 encoder (RFC 4648, with padding): all a data: URL needs.
mod base64_lite {
    const T: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    pub fn encode(b: &[u8]) -> String {
        let mut s = String::with_capacity(b.len().div_ceil(3) * 4);
        for c in b.chunks(3) {
            let n = (u32::from(c[0]) << 16)
                | (u32::from(*c.get(1).unwrap_or(&0)) << 8)
                | u32::from(*c.get(2).unwrap_or(&0));
            s.push(T[(n >> 18) as usize & 63] as char);
            s.push(T[(n >> 12) as usize & 63] as char);
            s.push(if c.len() > 1 {
                T[(n >> 6) as usize & 63] as char
            } else {
                '='
            });
            s.push(if c.len() > 2 {
                T[n as usize & 63] as char
            } else {
                '='
            });
        }
        s
    }
    #[cfg(test)]
    #[test]
    fn known_vectors() {
        assert_eq!(encode(b""), "");
        assert_eq!(encode(b"f"), "Zg==");
        assert_eq!(encode(b"fo"), "Zm8=");
        assert_eq!(encode(b"foo"), "Zm9v");
        assert_eq!(encode(b"foobar"), "Zm9vYmFy");
    }
}

/// Write `path` (replay.html) for `frames` of `scenario` on `ground`; `fault` is the run's, if
/// it stopped on one. Returns the file's size \[bytes\].
pub fn write_html(
    path: &Path,
    scenario: &Scenario,
    ground: Option<&Ground>,
    frames: &Frames,
    fault: Option<&str>,
    marks: crate::output::plots::Marks,
) -> Result<u64, Error> {
    let dir = viewer_dir()?;
    let read = |p: &str| {
        let f = dir.join("node_modules/three").join(p);
        std::fs::read_to_string(&f).map_err(|e| Error::io(&f, e))
    };
    let core = read("build/three.core.js")?;
    let module = read("build/three.module.js")?.replace("'./three.core.js'", "'three-core'");
    let orbit = read("examples/jsm/controls/OrbitControls.js")?;
    let rb = &scenario.plant.robot;
    // the data: every frame's columns, plus each chassis' height on the terrain
    let mut data = String::with_capacity(frames.rows.len() * 64 * (frames.n + 1));
    data.push_str("{\"columns\":[");
    let mut cols = wanted(frames.n);
    cols.extend((1..=frames.n).map(|i| format!("r{i}_z")));
    for (k, c) in cols.iter().enumerate() {
        let _ = write!(data, "{}\"{c}\"", if k > 0 { "," } else { "" });
    }
    data.push_str("],\"rows\":[");
    for (j, r) in frames.rows.iter().enumerate() {
        data.push_str(if j > 0 { ",[" } else { "[" });
        for (k, x) in r.iter().enumerate() {
            let _ = write!(data, "{}{}", if k > 0 { "," } else { "" }, num(*x));
        }
        for i in 0..frames.n {
            let (x, y) = robot_xy(r, i);
            let z = ground.map_or(0.0, |g| g.height(x, y)) + rb.chassis_centre_height();
            let _ = write!(data, ",{}", num(z));
        }
        data.push(']');
    }
    data.push_str("],");
    let _ = write!(
        data,
        "\"name\":{},\"fault\":{},\"startup_s\":{},\"chassis\":[{},{},{}],\"wheel_radius\":{},\"plate\":[{},{}],\"stroke\":{},\"plate_z0\":{},\"payload\":[{},{},{}],",
        json_str(&scenario.name),
        fault.map_or("null".to_string(), json_str),
        marks.startup_s.map_or("null".to_string(), num),
        rb.chassis[0],
        rb.chassis[1],
        rb.chassis[2],
        rb.wheel_radius,
        rb.plate[0],
        rb.plate[1],
        rb.stroke,
        rb.plate_centre_above_chassis(0.0),
        scenario.plant.payload.size[0],
        scenario.plant.payload.size[1],
        scenario.plant.payload.size[2],
    );
    data.push_str(&terrain_json(ground, frames));
    data.push('}');
    let html = fill(
        TEMPLATE,
        &[
            ("TITLE", &html_escape(&scenario.name)),
            ("THREE_CORE", &data_url(&core)),
            ("THREE", &data_url(&module)),
            ("ORBIT", &data_url(&orbit)),
            ("DATA", &script_json(&data)),
        ],
    );
    std::fs::write(path, &html).map_err(|e| Error::io(path, e))?;
    Ok(html.len() as u64)
}

/// `template` with every `@@KEY@@` of `values` replaced, in one pass: a value that holds a
/// placeholder (a scenario name, a fault text) is not substituted again. Unknown `@@...@@`
/// text is kept as it is.
fn fill(template: &str, values: &[(&str, &str)]) -> String {
    let mut out =
        String::with_capacity(template.len() + values.iter().map(|v| v.1.len()).sum::<usize>());
    let mut rest = template;
    while let Some(i) = rest.find("@@") {
        out.push_str(&rest[..i]);
        let after = &rest[i + 2..];
        let hit = after.find("@@").and_then(|j| {
            let key = &after[..j];
            values
                .iter()
                .find(|(k, _)| *k == key)
                .map(|(_, v)| (v, j + 2))
        });
        match hit {
            Some((v, used)) => {
                out.push_str(v);
                rest = &after[used..];
            }
            None => {
                out.push_str("@@");
                rest = after;
            }
        }
    }
    out.push_str(rest);
    out
}

/// JSON text made safe inside `<script type="application/json">`: `<`, `>` and `&` (which
/// our JSON has only inside strings) as `\u003c`, `\u003e`, `\u0026`, so no `</script>`,
/// `<!--` or `<script` can end or change the element; the parsed value is the same.
fn script_json(json: &str) -> String {
    let mut s = String::with_capacity(json.len());
    for c in json.chars() {
        match c {
            '<' => s.push_str("\\u003c"),
            '>' => s.push_str("\\u003e"),
            '&' => s.push_str("\\u0026"),
            c => s.push(c),
        }
    }
    s
}

/// A number as JSON: NaN and infinities (which JSON has not) are `null`.
fn num(x: f64) -> String {
    if !x.is_finite() {
        return "null".into();
    }
    if x == x.trunc() && x.abs() < 1e9 {
        format!("{x}")
    } else {
        let s = format!("{x:.5}");
        let s = s.trim_end_matches('0').trim_end_matches('.');
        if s == "-0" || s.is_empty() {
            "0".into()
        } else {
            s.to_string()
        }
    }
}

fn json_str(s: &str) -> String {
    serde_json::Value::String(s.to_string()).to_string()
}

fn html_escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

/// The terrain around the tracks (1.5 m beyond them), resampled to at most TERRAIN_CELLS per
/// side: `"terrain":{"nx":..,"ny":..,"x0":..,"y0":..,"dx":..,"dy":..,"h":[..]}`.
fn terrain_json(ground: Option<&Ground>, frames: &Frames) -> String {
    let Some(g) = ground else {
        return "\"terrain\":null".into();
    };
    let n = frames.n;
    let (mut x0, mut x1, mut y0, mut y1) = (
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
    );
    for r in &frames.rows {
        for i in 0..n {
            let (x, y) = robot_xy(r, i);
            (x0, x1, y0, y1) = (x0.min(x), x1.max(x), y0.min(y), y1.max(y));
        }
    }
    if !x0.is_finite() {
        (x0, x1, y0, y1) = (-1.0, 1.0, -1.0, 1.0);
    }
    let m = 1.5;
    (x0, x1, y0, y1) = (x0 - m, x1 + m, y0 - m, y1 + m);
    let (sx, sy) = (x1 - x0, y1 - y0);
    let k = TERRAIN_CELLS as f64;
    let (nx, ny) = if sx >= sy {
        (TERRAIN_CELLS, ((k * sy / sx).round() as usize).max(2))
    } else {
        (((k * sx / sy).round() as usize).max(2), TERRAIN_CELLS)
    };
    let (dx, dy) = (sx / nx as f64, sy / ny as f64);
    let mut s = format!(
        "\"terrain\":{{\"nx\":{},\"ny\":{},\"x0\":{x0},\"y0\":{y0},\"dx\":{dx},\"dy\":{dy},\"h\":[",
        nx + 1,
        ny + 1
    );
    for j in 0..=ny {
        for i in 0..=nx {
            let h = g.height(x0 + i as f64 * dx, y0 + j as f64 * dy);
            let _ = write!(s, "{}{}", if i + j > 0 { "," } else { "" }, num(h));
        }
    }
    s.push_str("]}");
    s
}

const TEMPLATE: &str = include_str!("replay.html");
