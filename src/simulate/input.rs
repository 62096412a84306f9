//! The input CSV of `levelsim simulate`, applied as fmpy's `Input` class applies its signals
//! (fmpy 0.3, `fmpy/simulation.py`), so that both give the same inputs at every step:
//! - first column the time \[s\] (non-decreasing; a repeated time is a step change, an event),
//!   then one column per variable, by name: inputs, or tunable parameters;
//! - continuous Float64/Float32 variables are interpolated linearly between rows (at a repeated
//!   time, the value after it); every other variable (discrete or tunable Reals, integers,
//!   Booleans, enumerations, strings) holds the value of the last row at or before `t`;
//! - before the first row the first row's values hold, after the last row the last row's.

use super::slave::{Value, Var};
use crate::Error;
use modeldescription::{Causality, Variability};
use std::path::Path;

/// `math.isclose` with its defaults (relative 1e-9), as fmpy compares times.
pub fn isclose(a: f64, b: f64) -> bool {
    a == b || (a - b).abs() <= 1e-9 * a.abs().max(b.abs())
}

/// The largest input CSV `levelsim simulate` reads \[bytes\].
pub const MAX_INPUT_BYTES: u64 = 256 << 20;

/// `cell` as an error message shows it: at most 60 characters, the rest counted (a 100 MB
/// cell made a 100 MB message).
fn shown(cell: &str) -> String {
    const KEEP: usize = 60;
    match cell.char_indices().nth(KEEP) {
        None => cell.to_string(),
        Some((at, _)) => format!("{}... ({} bytes)", &cell[..at], cell.len()),
    }
}

/// One input column.
#[derive(Debug, Clone)]
struct Column {
    /// Index into the slave's variables.
    var: usize,
    /// Interpolated (continuous float) or held.
    continuous: bool,
    /// One value per row.
    values: Vec<Value>,
}

/// The input table.
#[derive(Debug, Clone, Default)]
pub struct Input {
    t: Vec<f64>,
    columns: Vec<Column>,
    /// Times at which an input jumps (repeated times, changes of discrete columns), sorted.
    events: Vec<f64>,
}

/// Whether `v` is interpolated (a continuous float).
pub fn is_continuous(v: &Var) -> bool {
    v.kind.is_float() && !matches!(v.variability, Variability::Discrete | Variability::Tunable)
}

/// Split one CSV line (RFC 4180 quotes).
fn split_csv(line: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut cur = String::new();
    let mut quoted = false;
    let mut chars = line.chars().peekable();
    while let Some(c) = chars.next() {
        match c {
            '"' if quoted && chars.peek() == Some(&'"') => {
                cur.push('"');
                chars.next();
            }
            '"' => quoted = !quoted,
            ',' if !quoted => out.push(std::mem::take(&mut cur)),
            c => cur.push(c),
        }
    }
    out.push(cur);
    out
}

impl Input {
    /// Read `path` for the variables `vars`.
    pub fn read(path: &Path, vars: &[Var]) -> Result<Self, Error> {
        let size = std::fs::metadata(path)
            .map_err(|e| Error::io(path, e))?
            .len();
        if size > MAX_INPUT_BYTES {
            return Err(Error::Invalid(format!(
                "{}: {size} bytes; an input CSV may have at most {MAX_INPUT_BYTES}",
                path.display()
            )));
        }
        let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
        Self::parse(&text, &path.display().to_string(), vars)
    }

    /// Parse CSV `text` (`name` for errors).
    pub fn parse(text: &str, name: &str, vars: &[Var]) -> Result<Self, Error> {
        let bad = |m: String| Error::Invalid(format!("{name}: {m}"));
        let mut lines = text
            .lines()
            .enumerate()
            .filter(|(_, l)| !l.trim().is_empty());
        let (_, header) = lines.next().ok_or_else(|| bad("empty file".into()))?;
        let header = split_csv(header);
        let mut columns = Vec::new();
        for h in &header[1..] {
            let h = h.trim();
            let hs = shown(h);
            let i = vars.iter().position(|v| v.name == h).ok_or_else(|| {
                bad(format!(
                    "column `{hs}`: the FMU has no variable `{hs}` (input columns name inputs or tunable parameters)"
                ))
            })?;
            let v = &vars[i];
            if v.causality != Causality::Input && v.variability != Variability::Tunable {
                let what = format!("{:?} {:?}", v.variability, v.causality).to_lowercase();
                return Err(bad(format!(
                    "column `{hs}`: `{hs}` is a {what} variable; only inputs and tunable parameters can be set during a run"
                )));
            }
            if columns.iter().any(|c: &Column| c.var == i) {
                return Err(bad(format!("column `{hs}` appears twice")));
            }
            columns.push(Column {
                var: i,
                continuous: is_continuous(v),
                values: Vec::new(),
            });
        }
        let mut t = Vec::new();
        for (ln, line) in lines {
            let cells = split_csv(line);
            if cells.len() != header.len() {
                return Err(bad(format!(
                    "line {}: {} fields, the header has {}",
                    ln + 1,
                    cells.len(),
                    header.len()
                )));
            }
            let time: f64 = cells[0].trim().parse().map_err(|_| {
                bad(format!(
                    "line {}: time `{}` is not a number",
                    ln + 1,
                    shown(&cells[0])
                ))
            })?;
            if !time.is_finite() || t.last().is_some_and(|&p| time < p) {
                return Err(bad(format!(
                    "line {}: time {time} must be finite and not less than the row before",
                    ln + 1
                )));
            }
            t.push(time);
            for (c, cell) in columns.iter_mut().zip(&cells[1..]) {
                let v = &vars[c.var];
                let val = Value::parse(v.kind, cell).ok_or_else(|| {
                    bad(format!(
                        "line {}: column `{}`: `{}` is not a {} value",
                        ln + 1,
                        v.name,
                        shown(cell),
                        v.kind
                    ))
                })?;
                if v.kind.is_float() && !val.as_f64().is_finite() {
                    return Err(bad(format!(
                        "line {}: column `{}`: {} is not finite",
                        ln + 1,
                        v.name,
                        shown(cell)
                    )));
                }
                c.values.push(val);
            }
        }
        if t.is_empty() {
            return Err(bad("no rows".into()));
        }
        // events as fmpy's Input.findEvents: repeated times, changes of discrete columns
        let mut events: Vec<f64> = Vec::new();
        if t.len() >= 2 {
            for k in 0..t.len() - 1 {
                if t[k + 1] == t[k] {
                    events.push(t[k]);
                }
                for c in &columns {
                    let v = &vars[c.var];
                    if matches!(v.variability, Variability::Discrete | Variability::Tunable)
                        && c.values[k + 1] != c.values[k]
                    {
                        events.push(t[k + 1]);
                    }
                }
            }
        }
        events.sort_by(f64::total_cmp);
        events.dedup();
        Ok(Self { t, columns, events })
    }

    /// The next input event after `time` (not close to it), or infinity: a binary search in
    /// the sorted events (a scan from the first one each step made 10^6 events hang).
    pub fn next_event(&self, time: f64) -> f64 {
        let from = self.events.partition_point(|&e| e <= time);
        self.events[from..]
            .iter()
            .copied()
            .find(|&e| !isclose(e, time))
            .unwrap_or(f64::INFINITY)
    }

    /// The (variable index, value) pairs at `time` (values after an event at `time`).
    pub fn values_at(&self, time: f64) -> Vec<(usize, Value)> {
        self.columns
            .iter()
            .map(|c| (c.var, self.value(c, time)))
            .collect()
    }

    /// fmpy's `Input.interpolate(time, t, table, discrete, after_event=True)` for one column.
    fn value(&self, c: &Column, time: f64) -> Value {
        let t = &self.t;
        let n = t.len();
        if n < 2 {
            return c.values[0].clone();
        }
        // numpy.searchsorted (left): the first index with t[i] >= time
        let i0 = t.partition_point(|&x| x < time);
        if i0 == 0 {
            return c.values[0].clone();
        }
        if i0 == n {
            return c.values[n - 1].clone();
        }
        if !c.continuous {
            let mut i = i0 - 1;
            while i + 1 < n && (t[i + 1] < time || isclose(time, t[i + 1])) {
                i += 1;
            }
            return c.values[i].clone();
        }
        let mut i0 = i0;
        if isclose(time, t[i0]) && i0 < n - 1 && isclose(t[i0], t[i0 + 1]) {
            while i0 < n - 1 && isclose(t[i0], t[i0 + 1]) {
                i0 += 1;
            }
            return c.values[i0].clone();
        }
        let (a, b) = (i0 - 1, i0);
        let (t0, t1) = (t[a], t[b]);
        let w0 = (t1 - time) / (t1 - t0);
        let w1 = 1.0 - w0;
        let v = w0 * c.values[a].as_f64() + w1 * c.values[b].as_f64();
        Value::F64(v)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::simulate::slave::Kind;
    use modeldescription::{Causality, Variability};

    fn var(name: &str, kind: Kind, variability: Variability) -> Var {
        Var {
            name: name.into(),
            vr: 0,
            kind,
            causality: Causality::Input,
            variability,
            initial: None,
            has_start: true,
            initial_dependencies: Some(Vec::new()),
        }
    }

    fn vars() -> Vec<Var> {
        vec![
            var("u", Kind::Float64, Variability::Continuous),
            var("n", Kind::Int32, Variability::Discrete),
        ]
    }

    #[test]
    fn reals_interpolate_and_integers_hold() {
        let inp = Input::parse("time,u,n\n0,0,0\n1,2,5\n1,4,6\n3,0,7\n", "t", &vars()).unwrap();
        let at = |t| inp.values_at(t);
        assert_eq!(at(-1.0)[0].1, Value::F64(0.0));
        assert_eq!(at(0.5)[0].1, Value::F64(1.0));
        // weights by distance: a quarter of the way from (0, 0) to (1, 2), three quarters of the
        // way from (3, 0) back to (1, 4)
        assert_eq!(at(0.25)[0].1, Value::F64(0.5));
        assert_eq!(at(1.5)[0].1, Value::F64(3.0));
        assert_eq!(at(0.5)[1].1, Value::I64(0));
        // at the repeated time: the value after it
        assert_eq!(at(1.0)[0].1, Value::F64(4.0));
        assert_eq!(at(1.0)[1].1, Value::I64(6));
        assert_eq!(at(2.0)[0].1, Value::F64(2.0));
        assert_eq!(at(2.9)[1].1, Value::I64(6));
        assert_eq!(at(9.0)[1].1, Value::I64(7));
        assert_eq!(inp.next_event(0.0), 1.0);
        assert_eq!(inp.next_event(1.0), 3.0);
        assert_eq!(inp.next_event(3.0), f64::INFINITY);
    }

    #[test]
    fn bad_files_are_refused_by_name() {
        let e = Input::parse("time,w\n0,1\n", "in.csv", &vars()).unwrap_err();
        assert!(e.to_string().contains("no variable `w`"), "{e}");
        let e = Input::parse("time,n\n0,1.5\n", "in.csv", &vars()).unwrap_err();
        assert!(e.to_string().contains("not a Int32 value"), "{e}");
        let e = Input::parse("time,u\n1,1\n0,1\n", "in.csv", &vars()).unwrap_err();
        assert!(e.to_string().contains("line 3"), "{e}");
        let e = Input::parse("time,u\n0,nan\n", "in.csv", &vars()).unwrap_err();
        assert!(e.to_string().contains("not finite"), "{e}");
    }

    #[test]
    fn a_huge_cell_is_shown_short_and_many_events_are_found_fast() {
        let cell = "x".repeat(100 << 20);
        let e = Input::parse(&format!("time,u\n0,{cell}\n"), "in.csv", &vars())
            .unwrap_err()
            .to_string();
        assert!(
            e.len() < 300 && e.contains("(104857600 bytes)"),
            "{}",
            &e[..e.len().min(300)]
        );
        let e = Input::parse(&format!("time,{cell}\n0,1\n"), "in.csv", &vars())
            .unwrap_err()
            .to_string();
        assert!(e.len() < 400, "{}", e.len());
        // 10^6 rows of discrete changes: every next event found by bisection (a scan from the
        // first event each step took 3.6 s at 10^5 rows)
        let n = 1_000_000;
        let mut text = String::from("time,n\n");
        for k in 0..n {
            text.push_str(&format!("{},{}\n", k as f64 * 1e-3, k % 2));
        }
        let inp = Input::parse(&text, "in.csv", &vars()).unwrap();
        let t0 = std::time::Instant::now();
        let mut t: f64 = 0.0;
        let mut found = 0;
        while t.is_finite() {
            t = inp.next_event(t);
            found += 1;
        }
        assert_eq!(found, n); // n - 1 events, then infinity
        assert!(t0.elapsed().as_secs_f64() < 5.0, "{:?}", t0.elapsed());
        // the same answers as the scan
        let scan = |time: f64| {
            inp.events
                .iter()
                .copied()
                .find(|&e| e > time && !isclose(e, time))
                .unwrap_or(f64::INFINITY)
        };
        for time in [
            -1.0,
            0.0,
            0.0005,
            0.001,
            0.0010000000001,
            500.0,
            999.999,
            1e9,
        ] {
            assert_eq!(
                inp.next_event(time).to_bits(),
                scan(time).to_bits(),
                "{time}"
            );
        }
    }
}
