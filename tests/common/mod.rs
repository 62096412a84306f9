//! Shared by the scenario-input tests: the numeric fields with their valid ranges, a base
//! scenario that has every one of them, and a setter for dotted paths.
#![allow(dead_code)]

/// (TOML path, the valid range [lo, hi]); paths index arrays with `[k]`.
pub const FIELDS: &[(&str, f64, f64)] = &[
    ("duration", 1e-3, 1e9),
    ("settle", 0.0, 1e6),
    ("settle_tolerance_deg", 1e-6, 90.0),
    ("initial_length", 0.0, 0.25),
    ("start[0]", -1e6, 1e6),
    ("start[2]", -360.0, 360.0),
    ("robots[1][0]", -0.8, 0.8),
    ("robot.chassis[1]", 0.01, 10.0),
    ("robot.mass", 0.01, 1e4),
    ("robot.wheel_radius", 0.005, 2.0),
    ("robot.wheel_mass", 0.001, 1e3),
    ("robot.wheelbase", 0.01, 10.0),
    ("robot.track", 0.01, 10.0),
    ("robot.wheel_torque", 0.0, 1e5),
    ("robot.wheel_mu", 0.0, 100.0),
    ("robot.track_factor", 0.1, 10.0),
    ("robot.rod_mass", 0.001, 1e3),
    ("robot.piston_max_speed", 1e-6, 10.0),
    ("robot.plate[0]", 0.005, 10.0),
    ("robot.plate[1]", 0.001, 1.0),
    ("robot.plate_mass", 0.001, 1e3),
    ("payload.size[2]", 0.001, 1000.0),
    ("payload.mu", 0.0, 100.0),
    ("imu.rate", 1e-3, 1000.0),
    ("imu.noise", 0.0, 1.0),
    ("imu.bias[0]", -1.0, 1.0),
    ("physics.contact_kp", 1.0, 1e12),
    ("physics.erp", 0.01, 1.0),
    ("physics.cfm", 0.0, 1.0),
    ("lookahead.rate", 1e-3, 1000.0),
    ("lookahead.noise", 0.0, 1.0),
    ("lookahead.dropout_probability", 0.0, 1.0),
    ("lookahead.distances[1]", 0.0, 0.3),
    ("controller.preview_lead", 0.0, 10.0),
    ("path.governor_margin", 0.01, 1.0),
    ("terrain.direction_deg", -360.0, 360.0),
    ("terrain.direction_spread_deg", 0.0, 180.0),
    ("physics.contact_kd", 0.0, 1e9),
    ("physics.gravity", 0.0, 100.0),
    ("controller.gain", 0.0, 100.0),
    ("controller.kp", 0.0, 1e9),
    ("controller.ki", 0.0, 1e9),
    ("controller.kd", 0.0, 1e9),
    ("controller.force_max", 1e-6, 1e7),
    ("controller.force_bias", -1e7, 1e7),
    ("controller.startup_rate", 1e-6, 10.0),
    ("controller.mean_length", 0.0, 0.25),
    ("controller.max_tilt_error", -1.0, 3.2),
    ("controller.target_roll_deg", -45.0, 45.0),
    ("controller.target_pitch_deg", -45.0, 45.0),
    ("path.speed", 0.0, 1.0),
    ("path.lookahead", 0.01, 100.0),
    ("path.formation_gain", 0.0, 100.0),
    ("path.waypoints[1][0]", -1e6, 1e6),
    ("terrain.center_x", -1e6, 1e6),
    ("terrain.amplitude", 0.0, 100.0),
    ("terrain.wavelength", 0.1, 1e6),
    ("terrain.flat_radius", 0.0, 1e5),
    ("terrain.flat_blend", 0.0, 1e5),
    ("terrain.flat_center[1]", -1e6, 1e6),
    ("faults.slow_piston.max_speed", 1e-6, 10.0),
    ("faults.stuck_piston.at", 0.0, 1e9),
    ("faults.imu_dropout[0][1]", 1.0, 1e9),
];

/// The heightmap scenario with a stuck and a slow piston and an IMU dropout, as a table.
pub fn base() -> toml::Table {
    let text = levelsim::scenario::BUILTIN
        .iter()
        .find(|b| b.0 == "heightmap")
        .unwrap()
        .1;
    let mut t: toml::Table = toml::from_str(text).unwrap();
    let faults: toml::Table = toml::from_str(
        "stuck_piston = { robot = 2, at = 20.0 }\nslow_piston = { robot = 1, max_speed = 0.01 }\nimu_dropout = [[1.0, 2.0]]\n",
    )
    .unwrap();
    t.insert("faults".into(), toml::Value::Table(faults));
    // the arrays the field list indexes, at their defaults
    let extra: toml::Table = toml::from_str(
        "start = [0.0, 0.0, 0.0]\n[terrain]\nflat_center = [0.0, 0.0]\n[robot]\nchassis = [0.3, 0.2, 0.1]\nplate = [0.16, 0.01]\n[payload]\nsize = [1.6, 2.6, 0.02]\n[imu]\nbias = [0.0, 0.0]\n[lookahead]\ndistances = [0.0, 0.15, 0.3, 0.45]\n",
    )
    .unwrap();
    for (k, v) in extra {
        match (t.get_mut(&k), v) {
            (Some(toml::Value::Table(a)), toml::Value::Table(b)) => a.extend(b),
            (_, v) => {
                t.insert(k, v);
            }
        }
    }
    t
}

/// Set `path` (dotted, with `[k]` indices) in `t` to `v`, creating tables on the way.
pub fn set(t: &mut toml::Table, path: &str, v: toml::Value) {
    let parts: Vec<&str> = path.split('.').collect();
    let mut cur = t;
    for p in &parts[..parts.len() - 1] {
        cur = cur
            .entry(p.to_string())
            .or_insert_with(|| toml::Value::Table(Default::default()))
            .as_table_mut()
            .unwrap();
    }
    let last = parts[parts.len() - 1];
    let mut it = last.split('[');
    let key = it.next().unwrap();
    let idx: Vec<usize> = it
        .map(|s| s.trim_end_matches(']').parse().unwrap())
        .collect();
    if idx.is_empty() {
        cur.insert(key.into(), v);
        return;
    }
    let mut slot = cur.get_mut(key).unwrap_or_else(|| panic!("no {key}"));
    for i in idx {
        slot = &mut slot.as_array_mut().unwrap()[i];
    }
    *slot = v;
}

/// Strict mode: every test must run, a missing tool is a failure and not a skip. Under CI
/// (`CI` set) and in `bash tests/run` (which sets `LEVELSIM_STRICT=1` unless
/// `LEVELSIM_ALLOW_SKIP=1`).
pub fn strict() -> bool {
    std::env::var_os("CI").is_some_and(|v| !v.is_empty())
        || std::env::var_os("LEVELSIM_STRICT").is_some_and(|v| !v.is_empty())
}

/// The `levelsim` binary next to this test binary.
pub fn exe() -> std::path::PathBuf {
    std::env::current_exe()
        .unwrap()
        .parent()
        .unwrap()
        .parent()
        .unwrap()
        .join("levelsim")
}
