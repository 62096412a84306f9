//! Shared by the integration tests: the numeric scenario fields with their valid ranges, a base
//! scenario that has every one of them (and variants for the fields of other terrain kinds and
//! of route legs), a setter for dotted paths, strict mode, the `levelsim` binary, run options
//! and the check that a run's files are complete.
#![allow(dead_code)]

/// (TOML path, the valid range [lo, hi] in [`base`]); paths index arrays with `[k]`. Every
/// field the scenario checks with `check_range` is here or in [`VARIANT_FIELDS`]
/// (`input_safety.rs` reads the checks' source to prove it).
pub const FIELDS: &[(&str, f64, f64)] = &[
    ("duration", 1e-3, 1e9),
    // a multiple of physics.step (1 ms) besides: no value of the bad-number list is one
    ("step", 1e-5, 0.1),
    ("physics.step", 1e-5, 0.01),
    ("physics.sor", 0.1, 2.0),
    // at least the mean length (0.125 m) and initial length
    ("robot.stroke", 0.125, 10.0),
    ("robot.climb_height", 0.0, 1.0),
    ("payload.mass", 1e-3, 1e5),
    // two cells fit in size_y (5 m) and in the wavelength (3 m)
    ("terrain.cell", 1e-3, 1.5),
    ("terrain.size_x", 0.1, 1e5),
    ("terrain.size_y", 0.1, 1e5),
    ("terrain.center_y", -1e6, 1e6),
    ("terrain.flat_center[0]", -1e6, 1e6),
    ("path.corner_radius", 0.0, 1e3),
    ("path.transition", 0.0, 100.0),
    ("path.accel", 1e-4, 10.0),
    ("path.omega_max", 1e-3, 10.0),
    ("path.wheel_max", 1e-3, 10.0),
    ("path.compliance", 0.0, 1.0),
    ("path.compliance_time", 0.0, 100.0),
    ("path.stage_gain", 0.0, 100.0),
    ("path.stage_steer_gain", 0.0, 100.0),
    ("path.heading_gain", 0.0, 100.0),
    ("path.goal_tolerance", 1e-3, 10.0),
    ("path.stall_s", 0.1, 1e6),
    ("path.waypoints[1][1]", -1e6, 1e6),
    ("start[1]", -1e6, 1e6),
    ("robots[1][1]", -1.3, 1.3),
    ("imu.bias[1]", -1.0, 1.0),
    ("lookahead.distances[0]", 0.0, 0.15),
    ("lookahead.dropout[0][0]", 0.0, 2.0),
    ("lookahead.dropout[0][1]", 1.0, 1e9),
    ("faults.imu_dropout[0][0]", 0.0, 2.0),
    ("settle", 0.0, 1e6),
    ("end_after_goal", 0.0, 1e6),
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
    ("controller.load_gain", -1.0, 1.0),
    ("controller.load_offset_max", 0.0, 0.25),
    ("controller.load_floor", 0.0, 1.0),
    ("robot.wheel_slip_longitudinal", 0.0, 10.0),
    ("robot.wheel_slip_lateral", 0.0, 10.0),
    ("robot.rod_mass", 0.001, 1e3),
    ("robot.piston_max_speed", 1e-6, 10.0),
    ("robot.plate[0]", 0.005, 10.0),
    ("robot.plate[1]", 0.001, 1.0),
    ("robot.plate_mass", 0.001, 1e3),
    ("robot.stage_travel[1]", 0.0, 0.16),
    ("robot.stage_stiffness", 0.0, 1e6),
    ("robot.stage_damping", 0.0, 1e4),
    ("robot.stage_mass", 0.001, 1e3),
    ("payload.size[2]", 0.001, 1000.0),
    ("payload.mu", 0.0, 100.0),
    ("imu.rate", 1e-3, 1000.0),
    ("imu.noise", 0.0, 1.0),
    ("imu.bias[0]", -1.0, 1.0),
    ("imu.latency", 0.0, 1.0),
    ("imu.link_delay", 0.0, 1.0),
    ("imu.link_loss", 0.0, 0.99),
    ("imu.filter_time_constant", 1e-3, 1e3),
    ("imu.mahony_kp", 0.0, 100.0),
    ("imu.mahony_ki", 0.0, 100.0),
    ("imu.accel_noise_density", 0.0, 1.0),
    ("imu.accel_random_walk", 0.0, 1.0),
    ("imu.accel_bias_instability", 0.0, 1.0),
    ("imu.gyro_noise_density", 0.0, 0.1),
    ("imu.gyro_random_walk", 0.0, 0.1),
    ("imu.gyro_bias_instability", 0.0, 0.1),
    ("imu.bias_correlation_time", 1e-3, 1e6),
    ("imu.accel_bias[2]", -2.0, 2.0),
    ("imu.gyro_bias[0]", -0.2, 0.2),
    ("imu.accel_scale_error[1]", -0.2, 0.2),
    ("imu.gyro_scale_error[2]", -0.2, 0.2),
    ("robot.command_delay", 0.0, 1.0),
    ("robot.command_loss", 0.0, 0.99),
    ("actuator.stall_force", 1.0, 1e5),
    ("actuator.no_load_speed", 1e-4, 1.0),
    ("actuator.current_limit_force", 0.0, 1e5),
    ("actuator.time_constant", 0.0, 10.0),
    ("actuator.efficiency", 0.01, 1.0),
    ("actuator.holding_force", 0.0, 1e6),
    ("actuator.backlash", 0.0, 0.05),
    ("actuator.latency", 0.0, 1.0),
    ("actuator.encoder_resolution", 0.0, 0.01),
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

/// The tables that replace or extend [`base`]'s for the fields of [`VARIANT_FIELDS`].
pub const TILTED: &str = "[terrain]\nkind = \"tilted\"\nroll_deg = 1.0\npitch_deg = 1.0\n";
pub const PLANKS: &str = "[terrain]\nkind = \"planks\"\nplanks = [{ x = 2.6, y = 0.0, z = 0.05, length = 0.4, width = 4.0, pitch_deg = 0.0, roll_deg = 0.0 }]\n";
pub const PNG: &str = "[terrain]\nkind = \"png\"\npath = \"ground.png\"\nsize_x = 12.0\nsize_y = 5.0\nheight = 0.1\ncenter_x = 0.0\ncenter_y = 0.0\n";
pub const GEOTIFF: &str = "[terrain]\nkind = \"geotiff\"\npath = \"ground.tif\"\nx_range = [-10.0, 10.0]\ny_range = [-10.0, 10.0]\npixel_size = [0.5, 0.5]\norigin = [0.0, 0.0]\nstart = [0.0, 0.0]\nvertical_scale = 1.0\n";
pub const FRACTAL: &str = "[terrain]\nkind = \"fractal\"\nsize_x = 12.0\nsize_y = 5.0\ncell = 0.05\nrms = 0.02\ncorrelation_length = 1.0\nhurst = 0.8\n";
pub const SLOPE: &str = "[terrain]\nkind = \"slope\"\ngrade_deg = 5.0\ndirection_deg = 0.0\n";
pub const ISO: &str = "[terrain]\nkind = \"iso8608\"\nsize_x = 12.0\nsize_y = 5.0\ncell = 0.05\nclass = \"C\"\nwaviness = 2.0\nwavelength_min = 0.2\nwavelength_max = 12.0\nflat_radius = 1.0\n";
pub const ISO_GD: &str =
    "[terrain]\nkind = \"iso8608\"\nsize_x = 12.0\nsize_y = 5.0\ngd_n0 = 1e-4\n";
pub const FEATURES: &str = "[terrain]\nfeatures = [{ kind = \"step\", at = [1.0, 0.0], height = 0.02, direction_deg = 0.0, across = 0.15, length = 2.0 }]\n";
pub const FEATURES_AREA: &str = "[terrain]\nkind = \"flat\"\nfeatures = [{ kind = \"curb\", at = [1.0, 0.0], height = 0.02 }]\nfeatures_area = { x = [-2.0, 4.0], y = [-2.0, 2.0], cell = 0.05 }\n";
pub const LEGS: &str = "[path]\nlegs = [{ line = 1.0 }, { arc = 2.5, angle_deg = 90.0 }, { turn_deg = 90.0 }, { turn_to_deg = 0.0 }]\n";

/// The fields [`base`] does not have: (the tables for [`base_with`], TOML path, valid range).
pub const VARIANT_FIELDS: &[(&str, &str, f64, f64)] = &[
    (TILTED, "terrain.roll_deg", -80.0, 80.0),
    (TILTED, "terrain.pitch_deg", -80.0, 80.0),
    (PLANKS, "terrain.planks[0].x", -1e6, 1e6),
    (PLANKS, "terrain.planks[0].y", -1e6, 1e6),
    (PLANKS, "terrain.planks[0].z", -100.0, 100.0),
    (PLANKS, "terrain.planks[0].length", 0.01, 1e4),
    (PLANKS, "terrain.planks[0].width", 0.01, 1e4),
    (PLANKS, "terrain.planks[0].pitch_deg", -80.0, 80.0),
    (PLANKS, "terrain.planks[0].roll_deg", -80.0, 80.0),
    (PNG, "terrain.size_x", 0.01, 1e5),
    (PNG, "terrain.size_y", 0.01, 1e5),
    (PNG, "terrain.height", 0.0, 1000.0),
    (PNG, "terrain.center_x", -1e6, 1e6),
    (PNG, "terrain.center_y", -1e6, 1e6),
    (GEOTIFF, "terrain.x_range[0]", -1e8, 1e8),
    (GEOTIFF, "terrain.x_range[1]", -1e8, 1e8),
    (GEOTIFF, "terrain.y_range[0]", -1e8, 1e8),
    (GEOTIFF, "terrain.y_range[1]", -1e8, 1e8),
    (GEOTIFF, "terrain.pixel_size[0]", 1e-7, 1e5),
    (GEOTIFF, "terrain.pixel_size[1]", 1e-7, 1e5),
    (GEOTIFF, "terrain.origin[0]", -1e8, 1e8),
    (GEOTIFF, "terrain.origin[1]", -1e8, 1e8),
    (GEOTIFF, "terrain.start[0]", -1e8, 1e8),
    (GEOTIFF, "terrain.start[1]", -1e8, 1e8),
    (GEOTIFF, "terrain.vertical_scale", 0.0, 1e3),
    (FRACTAL, "terrain.rms", 0.0, 100.0),
    (FRACTAL, "terrain.correlation_length", 0.1, 1e5),
    (FRACTAL, "terrain.hurst", 0.0, 1.0),
    (SLOPE, "terrain.grade_deg", -80.0, 80.0),
    (SLOPE, "terrain.direction_deg", -360.0, 360.0),
    (ISO, "terrain.waviness", 1.0, 3.0),
    (ISO, "terrain.wavelength_min", 0.1, 1e5),
    (ISO, "terrain.wavelength_max", 0.2002, 1e6),
    (ISO, "terrain.flat_radius", 0.0, 1e5),
    (ISO_GD, "terrain.gd_n0", 0.0, 1.0),
    (FEATURES, "terrain.features[0].at[0]", -1e6, 1e6),
    (FEATURES, "terrain.features[0].at[1]", -1e6, 1e6),
    (FEATURES, "terrain.features[0].height", -10.0, 10.0),
    (FEATURES, "terrain.features[0].direction_deg", -360.0, 360.0),
    (FEATURES, "terrain.features[0].across", 1e-3, 1e4),
    (FEATURES, "terrain.features[0].length", 1e-3, 1e6),
    (FEATURES_AREA, "terrain.features_area.cell", 0.005, 10.0),
    (FEATURES_AREA, "terrain.features_area.x[0]", -1e6, 1e6),
    (FEATURES_AREA, "terrain.features_area.x[1]", -1.9, 1e6),
    (FEATURES_AREA, "terrain.features_area.y[0]", -1e6, 1e6),
    (FEATURES_AREA, "terrain.features_area.y[1]", -1.9, 1e6),
    (LEGS, "path.legs[0].line", 1e-3, 1e5),
    (LEGS, "path.legs[1].arc", 1e-2, 1e5),
    (LEGS, "path.legs[1].angle_deg", -3600.0, 3600.0),
    (LEGS, "path.legs[2].turn_deg", -3600.0, 3600.0),
    (LEGS, "path.legs[3].turn_to_deg", -360.0, 360.0),
];

/// [`base`] with the tables of `overlay`: a table with a `kind` (terrain) replaces the base's,
/// any other extends it.
pub fn base_with(overlay: &str) -> toml::Table {
    let mut t = base();
    let o: toml::Table = toml::from_str(overlay).unwrap();
    for (k, v) in o {
        match (t.get_mut(&k), v) {
            (Some(toml::Value::Table(a)), toml::Value::Table(b)) if !b.contains_key("kind") => {
                a.extend(b)
            }
            (_, v) => {
                t.insert(k, v);
            }
        }
    }
    t
}

/// The heightmap scenario with a stuck and a slow piston, an IMU dropout and a look-ahead
/// dropout, on a route of 30 cm (a run of it can end at its goal), as a table.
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
        "start = [0.0, 0.0, 0.0]\n[terrain]\nflat_center = [0.0, 0.0]\n[robot]\nchassis = [0.3, 0.2, 0.1]\nplate = [0.16, 0.01]\nstage_travel = [0.0, 0.0]\n[payload]\nsize = [1.6, 2.6, 0.02]\n[imu]\nbias = [0.0, 0.0]\naccel_bias = [0.0, 0.0, 0.0]\ngyro_bias = [0.0, 0.0, 0.0]\naccel_scale_error = [0.0, 0.0, 0.0]\ngyro_scale_error = [0.0, 0.0, 0.0]\n[lookahead]\ndistances = [0.0, 0.15, 0.3, 0.45]\ndropout = [[1.0, 2.0]]\n[path]\nwaypoints = [[0.0, 0.0], [0.3, 0.0]]\n",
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

/// Set `path` (dotted, each part with optional `[k]` indices) in `t` to `v`, creating tables
/// on the way.
pub fn set(t: &mut toml::Table, path: &str, v: toml::Value) {
    fn split(part: &str) -> (&str, Vec<usize>) {
        let mut it = part.split('[');
        let key = it.next().unwrap();
        let idx = it
            .map(|s| s.trim_end_matches(']').parse().unwrap())
            .collect();
        (key, idx)
    }
    fn index<'a>(mut slot: &'a mut toml::Value, idx: &[usize]) -> &'a mut toml::Value {
        for &i in idx {
            slot = &mut slot.as_array_mut().unwrap()[i];
        }
        slot
    }
    let parts: Vec<&str> = path.split('.').collect();
    let mut cur = t;
    for p in &parts[..parts.len() - 1] {
        let (key, idx) = split(p);
        let slot = cur
            .entry(key.to_string())
            .or_insert_with(|| toml::Value::Table(Default::default()));
        cur = index(slot, &idx).as_table_mut().unwrap();
    }
    let (key, idx) = split(parts[parts.len() - 1]);
    if idx.is_empty() {
        cur.insert(key.into(), v);
        return;
    }
    let slot = cur.get_mut(key).unwrap_or_else(|| panic!("no {key}"));
    *index(slot, &idx) = v;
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

/// Run options for a test: files into `out`, no progress line, no plots, the library
/// controllers (the scenario's plant, the defaults of everything else).
pub fn run_options(out: &std::path::Path) -> levelsim::run::RunOptions {
    levelsim::run::RunOptions {
        out: out.to_path_buf(),
        progress: false,
        plots: false,
        output_interval: None,
        format: Default::default(),
        mcap: false,
        replay: false,
        sim: levelsim::sim::Options {
            controller: Some(levelsim::scenario::ControllerImpl::Library),
            ..Default::default()
        },
    }
}

/// [`run_options`] with this controller and plant.
pub fn run_options_with(
    out: &std::path::Path,
    controller: levelsim::scenario::ControllerImpl,
    plant: levelsim::scenario::PlantImpl,
) -> levelsim::run::RunOptions {
    let mut o = run_options(out);
    o.sim.controller = Some(controller);
    o.sim.plant = Some(plant);
    o
}

/// A run.csv's text is complete: it ends with a newline (no torn last line), every row has
/// the header's field count and parses as numbers, and the times increase. Returns the number
/// of rows and the last time [s].
pub fn complete_csv(text: &str) -> (usize, f64) {
    assert!(text.ends_with('\n'), "torn last line");
    let mut lines = text.lines();
    let n = lines.next().expect("the header").split(',').count();
    let (mut rows, mut last) = (0, f64::NEG_INFINITY);
    for l in lines {
        let f: Vec<f64> = l
            .split(',')
            .map(|x| {
                x.parse()
                    .unwrap_or_else(|_| panic!("not a number: {x} in {l}"))
            })
            .collect();
        assert_eq!(f.len(), n, "a torn row: {l}");
        assert!(f[0] > last, "time {} after {last}", f[0]);
        last = f[0];
        rows += 1;
    }
    (rows, last)
}

/// Wait for `child` (its stderr piped), calling `tick` with its pid every `every` while it
/// runs: its exit status and its stderr, or `None` if it ran past `limit` (then it is killed).
pub fn watch(
    mut child: std::process::Child,
    limit: std::time::Duration,
    every: std::time::Duration,
    mut tick: impl FnMut(u32),
) -> Option<(std::process::ExitStatus, String)> {
    use std::io::Read;
    // drained while it runs: a child that writes more than a pipe holds does not block
    let mut pipe = child.stderr.take();
    let reader = std::thread::spawn(move || {
        let mut err = String::new();
        if let Some(e) = pipe.as_mut() {
            let _ = e.read_to_string(&mut err);
        }
        err
    });
    let t0 = std::time::Instant::now();
    let status = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break s;
        }
        if t0.elapsed() > limit {
            let _ = child.kill();
            let _ = child.wait();
            return None;
        }
        tick(child.id());
        std::thread::sleep(every);
    };
    Some((status, reader.join().unwrap_or_default()))
}

/// Write a zip (an FMU, an SSP) at `path` with `entries` (name, bytes), deflated, 0o755.
pub fn write_zip(path: &std::path::Path, entries: &[(&str, &[u8])]) {
    use std::io::Write as _;
    let mut z = zip::ZipWriter::new(std::fs::File::create(path).unwrap());
    let opts = zip::write::SimpleFileOptions::default()
        .compression_method(zip::CompressionMethod::Deflated)
        .unix_permissions(0o755);
    for (name, data) in entries {
        z.start_file(*name, opts).unwrap();
        z.write_all(data).unwrap();
    }
    z.finish().unwrap();
}

/// The pids of the `levelsim fmu-host` processes whose parent is `parent` (from /proc).
pub fn fmu_hosts_of(parent: u32) -> Vec<u32> {
    let Ok(dir) = std::fs::read_dir("/proc") else {
        return Vec::new();
    };
    dir.filter_map(|e| e.ok()?.file_name().to_str()?.parse::<u32>().ok())
        .filter(|pid| {
            let stat = std::fs::read_to_string(format!("/proc/{pid}/stat")).unwrap_or_default();
            // pid (comm) state ppid ...: the fields after the last ')'
            let ppid = stat
                .rsplit_once(')')
                .and_then(|(_, rest)| rest.split_whitespace().nth(1)?.parse::<u32>().ok());
            let cmd = std::fs::read(format!("/proc/{pid}/cmdline")).unwrap_or_default();
            ppid == Some(parent) && cmd.split(|&b| b == 0).any(|a| a == b"fmu-host")
        })
        .collect()
}

/// Whether process `pid` is gone (or a zombie), waiting up to 2 s for it.
pub fn gone(pid: u32) -> bool {
    let t0 = std::time::Instant::now();
    loop {
        let stat = std::fs::read_to_string(format!("/proc/{pid}/stat")).unwrap_or_default();
        let state = stat
            .rsplit_once(')')
            .and_then(|(_, rest)| rest.split_whitespace().next());
        if matches!(state, None | Some("Z")) {
            return true;
        }
        if t0.elapsed() > std::time::Duration::from_secs(2) {
            return false;
        }
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
}
