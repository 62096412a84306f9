//! `run.csv`: one row per communication step (columns in the README), numbers in Rust's
//! shortest round-trip form so that the same run gives the same bytes.

use crate::sim::Row;

/// CSV header for `n` robots.
pub fn csv_header(n: usize) -> String {
    columns(n).join(",")
}

/// Column names of `run.csv` (and `run.arrow`) for `n` robots, in order.
pub fn columns(n: usize) -> Vec<String> {
    let mut h = vec![
        "time".to_string(),
        "payload_roll_deg".into(),
        "payload_pitch_deg".into(),
    ];
    for i in 1..=n {
        for k in [
            "length",
            "target",
            "force",
            "roll_deg",
            "pitch_deg",
            "x",
            "y",
            "yaw_deg",
        ] {
            h.push(format!("r{i}_{k}"));
        }
    }
    h.push("imu_roll_deg".into());
    h.push("imu_pitch_deg".into());
    h.push("payload_x".into());
    h.push("payload_y".into());
    h.push("payload_z".into());
    for i in 1..=n {
        h.push(format!("r{i}_saturated"));
    }
    for i in 1..=n {
        for k in [
            "cmd_v",
            "cmd_omega",
            "wheel_left",
            "wheel_right",
            "coupling_n",
            "plate_slide_m",
        ] {
            h.push(format!("r{i}_{k}"));
        }
    }
    h.push("payload_yaw_deg".into());
    h.push("route_progress_m".into());
    for k in [
        "preview_ok",
        "preview_roll_rate_dps",
        "preview_pitch_rate_dps",
        "governor_speed_mps",
        "governor_limit",
    ] {
        h.push(k.into());
    }
    for i in 1..=n {
        for k in ["load_n", "share_n"] {
            h.push(format!("r{i}_{k}"));
        }
    }
    h
}

/// One row's values in the order of [`csv_header`]: the one source of `run.csv` and
/// `run.arrow` (flags are 0/1).
pub fn row_values(r: &Row<'_>, v: &mut Vec<f64>) {
    let d = f64::to_degrees;
    v.clear();
    v.extend([r.time, d(r.plant.payload_rpy.0), d(r.plant.payload_rpy.1)]);
    for (rb, c) in r.plant.robots.iter().zip(r.ctrl) {
        v.extend([
            rb.piston_length,
            c.target,
            c.force,
            d(rb.roll),
            d(rb.pitch),
            rb.x,
            rb.y,
            d(rb.yaw),
        ]);
    }
    let p = &r.plant;
    v.extend([
        d(p.imu.0),
        d(p.imu.1),
        p.payload_pos[0],
        p.payload_pos[1],
        p.payload_pos[2],
    ]);
    v.extend(r.ctrl.iter().map(|c| if c.saturated { 1.0 } else { 0.0 }));
    for (k, rb) in r.plant.robots.iter().enumerate() {
        let (cv, cw) = r.motion.cmd.get(k).copied().unwrap_or((0.0, 0.0));
        v.extend([
            cv,
            cw,
            rb.wheel_left,
            rb.wheel_right,
            rb.coupling_fx.hypot(rb.coupling_fy),
            rb.plate_slide,
        ]);
    }
    let m = &r.motion;
    v.extend([
        d(r.plant.payload_rpy.2),
        m.progress_m,
        if m.preview_ok { 1.0 } else { 0.0 },
        d(m.preview_rate.0),
        d(m.preview_rate.1),
        m.governor_speed,
        f64::from(m.governor_limit),
    ]);
    for (k, rb) in r.plant.robots.iter().enumerate() {
        v.extend([rb.piston_load, r.shares.get(k).copied().unwrap_or(0.0)]);
    }
}

/// One CSV line (shortest round-trip formatting: same numbers, same bytes; a flag's 0/1 prints
/// as `0`/`1`).
pub fn csv_row(r: &Row<'_>) -> String {
    let mut v = Vec::with_capacity(128);
    row_values(r, &mut v);
    let mut s = Vec::with_capacity(16 * v.len());
    for (k, x) in v.iter().enumerate() {
        if k > 0 {
            s.push(b',');
        }
        push_number(&mut s, *x);
    }
    // (only ASCII digits, signs, points and `NaN`/`inf` were written: no copy)
    String::from_utf8(s).unwrap_or_else(|e| String::from_utf8_lossy(e.as_bytes()).into_owned())
}

/// Append `x` as `format!("{x}")` prints it: the shortest digits that read back as `x`, never
/// an exponent, `1` not `1.0`. Through `zmij` (about 4x faster than `std::fmt`, the main job's
/// largest cost after the physics), falling back to `std::fmt` for the magnitudes where zmij
/// would print an exponent. One difference: where two shortest strings lie exactly as close to
/// `x` (a value with few mantissa bits, `1.0728836059570313e-5`), zmij rounds the last digit
/// half to even and `std::fmt` half up; both read back as the same `x`.
pub fn push_number(buf: &mut Vec<u8>, x: f64) {
    // zmij prints fixed notation from 1e-5 up to 1e16 (its `FIXED_DEC_EXP`, -5..=15)
    let mut b = zmij::Buffer::new();
    let fast = (x == 0.0 || (1e-5..1e15).contains(&x.abs())).then(|| b.format_finite(x));
    // (and should a later zmij narrow that range, its exponent is not written)
    if let Some(s) = fast.filter(|s| !s.as_bytes().contains(&b'e')) {
        buf.extend_from_slice(s.strip_suffix(".0").unwrap_or(s).as_bytes());
    } else {
        use std::io::Write as _;
        // writing into a Vec cannot fail (NaN and the infinities print as `NaN`, `inf`)
        let _ = write!(buf, "{x}");
    }
}

/// `run.csv` written in whole rows: rows are buffered and written in large blocks; when a
/// write fails (a full disk, a vanished folder) the file is cut back to its last complete row,
/// so the rows written so far stay intact and readable, and the error says how far they go.
pub struct CsvWriter {
    file: std::fs::File,
    path: std::path::PathBuf,
    buf: Vec<u8>,
    committed: u64,
    rows: u64,
}

impl CsvWriter {
    /// Create (truncate) `path` and write the header.
    pub fn create(path: &std::path::Path, header: &str) -> Result<Self, crate::Error> {
        Self::create_as(path, path, header)
    }

    /// As [`CsvWriter::create`], writing to `file` (a temporary name, see
    /// [`crate::output::Staged`]) while messages name `path` (the file it becomes).
    pub fn create_as(
        file: &std::path::Path,
        path: &std::path::Path,
        header: &str,
    ) -> Result<Self, crate::Error> {
        let file = std::fs::File::create(file).map_err(|e| crate::Error::io(path, e))?;
        let mut w = Self {
            file,
            path: path.to_path_buf(),
            buf: Vec::with_capacity(1 << 20),
            committed: 0,
            rows: 0,
        };
        w.buf.extend_from_slice(header.as_bytes());
        w.buf.push(b'\n');
        Ok(w)
    }

    /// Append one row (without its newline).
    pub fn row(&mut self, line: &str) -> Result<(), crate::Error> {
        self.buf.extend_from_slice(line.as_bytes());
        self.buf.push(b'\n');
        self.rows += 1;
        if self.buf.len() >= 1 << 20 {
            self.flush()?;
        }
        Ok(())
    }

    /// Append one row of values (as [`csv_row`] formats them: shortest round-trip), straight
    /// into the buffer.
    pub fn values(&mut self, v: &[f64]) -> Result<(), crate::Error> {
        for (k, x) in v.iter().enumerate() {
            if k > 0 {
                self.buf.push(b',');
            }
            push_number(&mut self.buf, *x);
        }
        self.buf.push(b'\n');
        self.rows += 1;
        if self.buf.len() >= 1 << 20 {
            self.flush()?;
        }
        Ok(())
    }

    /// Write what is buffered.
    pub fn flush(&mut self) -> Result<(), crate::Error> {
        use std::io::Write;
        match self.file.write_all(&self.buf) {
            Ok(()) => {
                self.committed += self.buf.len() as u64;
                self.buf.clear();
                Ok(())
            }
            Err(e) => {
                // keep what reached the file up to its last complete row
                let len = self
                    .file
                    .metadata()
                    .map(|m| m.len())
                    .unwrap_or(self.committed);
                let written = len.saturating_sub(self.committed) as usize;
                let cut = self.buf[..written.min(self.buf.len())]
                    .iter()
                    .rposition(|&b| b == b'\n')
                    .map_or(0, |i| i + 1);
                let keep = self.committed + cut as u64;
                let _ = self.file.set_len(keep);
                let last_row = self.buf[..cut]
                    .split(|&b| b == b'\n')
                    .rev()
                    .find(|l| !l.is_empty())
                    .map(|l| String::from_utf8_lossy(l).into_owned());
                self.committed = keep;
                self.buf.clear();
                let upto = last_row
                    .as_deref()
                    .and_then(|l| l.split(',').next())
                    .map_or_else(|| "the header".to_string(), |t| format!("t = {t} s"));
                Err(crate::Error::Invalid(format!(
                    "{}: {e}; the file keeps its complete rows, up to {upto}",
                    self.path.display()
                )))
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::push_number;

    /// The fast path prints what `Display` prints: integers without `.0`, the signed zero,
    /// the non-finite, the magnitudes where zmij would use an exponent, and three million values
    /// (any bit pattern; the magnitudes a run writes; dyadic values with few mantissa bits,
    /// where two shortest strings can tie): the same bytes, or (a tie) a string of the same
    /// length, differing only in its last digit, that reads back as the same bits.
    #[test]
    fn numbers_print_as_display_prints_them() {
        let mut xs = vec![
            0.0,
            -0.0,
            1.0,
            -1.0,
            0.1,
            1e-5,
            1.5e-5,
            9.99e-6,
            1e-7,
            -3.2e-9,
            1e15,
            1e16,
            1.2345e17,
            1e300,
            5e-324,
            f64::MAX,
            f64::MIN_POSITIVE,
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
            115.002,
            0.002,
        ];
        let mut s: u64 = 0x9E37_79B9_7F4A_7C15;
        for _ in 0..1_000_000 {
            // xorshift: any bit pattern, then a finite value of a run's magnitudes
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            let x = f64::from_bits(s);
            xs.push(x);
            let m = (s >> 11) as f64 / (1u64 << 53) as f64;
            xs.push((m - 0.5) * 10f64.powi((s % 24) as i32 - 12));
            let bits = 1 + (s % 53) as u32;
            xs.push(
                ((s >> 11) & ((1u64 << bits) - 1)) as f64 * 2f64.powi(-(((s >> 3) % 64) as i32)),
            );
        }
        let (mut buf, mut ties) = (Vec::new(), 0);
        for x in xs {
            buf.clear();
            push_number(&mut buf, x);
            let (got, want) = (std::str::from_utf8(&buf).unwrap(), format!("{x}"));
            if got != want {
                ties += 1;
                // a tie: the same digits but the last, zmij's even and std's one above it
                let (g, w) = (got.as_bytes(), want.as_bytes());
                let (gl, wl) = (g[g.len() - 1], w[w.len() - 1]);
                assert!(
                    g.len() == w.len()
                        && g[..g.len() - 1] == w[..w.len() - 1]
                        && gl.is_ascii_digit()
                        && (gl - b'0').is_multiple_of(2)
                        && wl == gl + 1
                        && got.parse::<f64>().unwrap().to_bits() == x.to_bits(),
                    "{got} against {want} ({:#x})",
                    x.to_bits()
                );
            }
        }
        // (the dyadic values do tie, so the comparison above is exercised)
        assert!(ties > 0);
    }
}
