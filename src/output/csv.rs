//! `run.csv`: one row per communication step (columns in the README), numbers in Rust's
//! shortest round-trip form so that the same run gives the same bytes.

use crate::sim::Row;

/// CSV header for `n` robots.
pub fn csv_header(n: usize) -> String {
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
    h.join(",")
}

/// One CSV line (shortest round-trip formatting: same numbers, same bytes).
pub fn csv_row(r: &Row<'_>) -> String {
    use std::fmt::Write as _;
    let d = f64::to_degrees;
    let mut s = String::with_capacity(512);
    let _ = write!(
        s,
        "{},{},{}",
        r.time,
        d(r.plant.payload_rpy.0),
        d(r.plant.payload_rpy.1)
    );
    for (rb, c) in r.plant.robots.iter().zip(r.ctrl) {
        let _ = write!(
            s,
            ",{},{},{},{},{},{},{},{}",
            rb.piston_length,
            c.target,
            c.force,
            d(rb.roll),
            d(rb.pitch),
            rb.x,
            rb.y,
            d(rb.yaw)
        );
    }
    let p = &r.plant;
    let _ = write!(
        s,
        ",{},{},{},{},{}",
        d(p.imu.0),
        d(p.imu.1),
        p.payload_pos[0],
        p.payload_pos[1],
        p.payload_pos[2]
    );
    for c in r.ctrl {
        let _ = write!(s, ",{}", c.saturated as u8);
    }
    s
}
