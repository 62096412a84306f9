//! Scenario files (TOML): terrain, team, controller, leader path, run settings.
//!
//! Unknown keys and bad values are errors with line and column. Built-in scenarios are the files
//! in `scenarios/` (compiled in); each also has a `<name>-uncontrolled` variant with the pistons
//! held at the mean length (leveling gain 0) as the baseline.

use crate::Error;
use plant_ode::{ImuSpec, PayloadSpec, PhysicsSpec, PlantConfig, RobotSpec, Terrain};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// Built-in scenario files (each also as `<name>-uncontrolled`, which `extends` it).
pub const BUILTIN: &[(&str, &str)] = &[
    ("plank", include_str!("../scenarios/plank.toml")),
    (
        "plank-uncontrolled",
        include_str!("../scenarios/plank-uncontrolled.toml"),
    ),
    ("planks", include_str!("../scenarios/planks.toml")),
    (
        "planks-uncontrolled",
        include_str!("../scenarios/planks-uncontrolled.toml"),
    ),
    ("heightmap", include_str!("../scenarios/heightmap.toml")),
    (
        "heightmap-uncontrolled",
        include_str!("../scenarios/heightmap-uncontrolled.toml"),
    ),
    ("rough", include_str!("../scenarios/rough.toml")),
    (
        "rough-uncontrolled",
        include_str!("../scenarios/rough-uncontrolled.toml"),
    ),
    ("tilt-0-0", include_str!("../scenarios/tilt-0-0.toml")),
    (
        "tilt-0-0-uncontrolled",
        include_str!("../scenarios/tilt-0-0-uncontrolled.toml"),
    ),
    ("tilt-5-0", include_str!("../scenarios/tilt-5-0.toml")),
    (
        "tilt-5-0-uncontrolled",
        include_str!("../scenarios/tilt-5-0-uncontrolled.toml"),
    ),
    ("tilt-0-5", include_str!("../scenarios/tilt-0-5.toml")),
    (
        "tilt-0-5-uncontrolled",
        include_str!("../scenarios/tilt-0-5-uncontrolled.toml"),
    ),
    ("tilt-5-5", include_str!("../scenarios/tilt-5-5.toml")),
    (
        "tilt-5-5-uncontrolled",
        include_str!("../scenarios/tilt-5-5-uncontrolled.toml"),
    ),
];

/// Order of exchange within a communication step.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum Exchange {
    /// Plant outputs at t -> controllers step [t, t+h] -> their outputs -> plant steps [t, t+h].
    #[default]
    GaussSeidel,
    /// All blocks step [t, t+h] on the outputs of t; the plant uses the controller outputs of
    /// the previous step.
    Jacobi,
}

/// Which plant implementation.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum PlantImpl {
    /// plant-ode linked in.
    #[default]
    Native,
    /// TransportPlant.fmu through the importer.
    Fmu,
}

/// Which controller implementation.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum ControllerImpl {
    /// PayloadLeveler.fmu through the importer (one instance per robot).
    #[default]
    Fmu,
    /// The same model called as a Rust library.
    Library,
}

/// Leveling mode.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum Mode {
    /// L = L_prev + dL.
    #[default]
    Paper,
    /// L = L_measured + dL.
    Measured,
}

/// Controller settings (the PayloadLeveler parameters).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ControllerSpec {
    /// false: pistons held at the mean length (leveling gain 0), the uncontrolled baseline.
    pub leveling: bool,
    /// Leveling mode.
    pub mode: Mode,
    /// Gain on dL [1].
    pub gain: f64,
    /// PID gains.
    pub kp: f64,
    /// [N/(m s)].
    pub ki: f64,
    /// [N s/m].
    pub kd: f64,
    /// Force limit [N].
    pub force_max: f64,
    /// Feed-forward force [N]; negative: the static load share, computed.
    pub force_bias: f64,
    /// Start-up ramp [m/s].
    pub startup_rate: f64,
    /// Mean length [m].
    pub mean_length: f64,
    /// Correct about the formation centroid (keeps the mean length).
    pub centroid: bool,
    /// Largest tilt error per update [rad]; negative: piston speed * IMU period / (gain *
    /// largest lever arm), so targets never outrun the pistons; 0: no limit.
    pub max_tilt_error: f64,
    /// Desired payload roll [deg].
    pub target_roll_deg: f64,
    /// Desired payload pitch [deg].
    pub target_pitch_deg: f64,
}

impl Default for ControllerSpec {
    fn default() -> Self {
        let p = controller::Pid::default();
        Self {
            leveling: true,
            mode: Mode::Paper,
            gain: 0.3,
            kp: p.kp,
            ki: p.ki,
            kd: p.kd,
            force_max: p.force_max,
            force_bias: -1.0,
            startup_rate: 0.02,
            mean_length: 0.125,
            centroid: true,
            max_tilt_error: -1.0,
            target_roll_deg: 0.0,
            target_pitch_deg: 0.0,
        }
    }
}

/// The leader's path.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PathSpec {
    /// Waypoints (x, y) [m] of the payload centre, in order; empty: stand still.
    pub waypoints: Vec<[f64; 2]>,
    /// Speed [m/s].
    pub speed: f64,
    /// Pure-pursuit look-ahead [m].
    pub lookahead: f64,
    /// Formation gain [1/s].
    pub formation_gain: f64,
}

impl Default for PathSpec {
    fn default() -> Self {
        Self {
            waypoints: Vec::new(),
            speed: 0.08,
            lookahead: 0.6,
            formation_gain: 1.0,
        }
    }
}

/// A whole scenario.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// Name.
    pub name: String,
    /// What it shows.
    #[serde(default)]
    pub description: String,
    /// Simulated time [s].
    pub duration: f64,
    /// Communication step [s].
    #[serde(default = "default_step")]
    pub step: f64,
    /// Exchange order.
    #[serde(default)]
    pub exchange: Exchange,
    /// Plant implementation.
    #[serde(default)]
    pub plant: PlantImpl,
    /// Controller implementation.
    #[serde(default)]
    pub controller_impl: ControllerImpl,
    /// Seed of everything random (IMU noise, QuickStep ordering); overrides the sub-seeds.
    #[serde(default = "default_seed")]
    pub seed: u64,
    /// Terrain.
    pub terrain: Terrain,
    /// Robot positions (x, y) [m] in the payload frame; the first is the leader.
    pub robots: Vec<[f64; 2]>,
    /// Robot geometry.
    #[serde(default)]
    pub robot: RobotSpec,
    /// Payload.
    #[serde(default)]
    pub payload: PayloadSpec,
    /// IMU.
    #[serde(default)]
    pub imu: ImuSpec,
    /// Solver.
    #[serde(default)]
    pub physics: PhysicsSpec,
    /// Start pose of the payload centre: x, y [m], yaw [deg].
    #[serde(default)]
    pub start: [f64; 3],
    /// Controller.
    #[serde(default)]
    pub controller: ControllerSpec,
    /// Injected faults (stuck or slow piston, IMU dropout; IMU noise and bias are in `[imu]`).
    #[serde(default)]
    pub faults: plant_ode::FaultSpec,
    /// Leader path.
    #[serde(default)]
    pub path: PathSpec,
    /// Seconds after start-up before the team moves.
    #[serde(default = "default_settle")]
    pub settle: f64,
    /// Tilt below which the payload counts as settled [deg].
    #[serde(default = "default_settle_tol")]
    pub settle_tolerance_deg: f64,
    /// Folder of the file (for relative paths); not part of the file.
    #[serde(skip)]
    pub base_dir: Option<PathBuf>,
}

fn default_step() -> f64 {
    0.001
}
fn default_seed() -> u64 {
    1
}
fn default_settle() -> f64 {
    1.0
}
fn default_settle_tol() -> f64 {
    0.25
}

impl Scenario {
    /// Parse TOML; `source` names the file in errors.
    pub fn from_toml(text: &str, source: &str) -> Result<Self, Error> {
        Self::from_toml_in(text, source, None)
    }

    /// As [`Scenario::from_toml`]; `dir` resolves a relative `extends` path.
    ///
    /// `extends = "<built-in name or file>"` starts from that scenario and overrides it key by key
    /// (tables are merged, other values replaced).
    pub fn from_toml_in(text: &str, source: &str, dir: Option<&Path>) -> Result<Self, Error> {
        let err = |message: String| Error::Scenario {
            source_name: source.to_string(),
            message,
        };
        let table: toml::Table = toml::from_str(text).map_err(|e| err(e.to_string()))?;
        let mut s: Scenario = if table.contains_key("extends") {
            let merged = resolve_extends(table, source, dir, 0)?;
            toml::Value::Table(merged)
                .try_into()
                .map_err(|e: toml::de::Error| err(format!("{e} (after applying `extends`)")))?
        } else {
            toml::from_str(text).map_err(|e| err(e.to_string()))?
        };
        s.physics.seed = s.seed;
        s.imu.seed = s.seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) ^ 0x0049_4d55;
        s.validate(source).map_err(|e| match e {
            Error::Scenario {
                source_name,
                message,
            } => {
                // Point at the offending key: `field: ...` -> its line and column in the file.
                let field = message
                    .split(": ")
                    .find(|p| *p != "plant configuration")
                    .unwrap_or_default()
                    .to_string();
                let at = locate(text, &field)
                    .map(|(l, c)| format!(" (line {l}, column {c})"))
                    .unwrap_or_default();
                Error::Scenario {
                    source_name,
                    message: format!("{message}{at}"),
                }
            }
            other => other,
        })?;
        Ok(s)
    }

    /// A built-in scenario by name (`heightmap`, `heightmap-uncontrolled`, ...), or a file.
    pub fn load(name_or_path: &str) -> Result<Self, Error> {
        if let Some((name, text)) = BUILTIN.iter().find(|(n, _)| *n == name_or_path) {
            return Self::from_toml(text, &format!("scenarios/{name}.toml"));
        }
        let path = Path::new(name_or_path);
        if !path.exists() {
            return Err(Error::Invalid(format!(
                "`{name_or_path}` is neither a built-in scenario ({}) nor a file",
                Self::builtin_names().join(", ")
            )));
        }
        let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
        let mut s = Self::from_toml_in(&text, &path.display().to_string(), path.parent())?;
        s.base_dir = path.parent().map(Path::to_path_buf);
        Ok(s)
    }

    /// Names of all built-ins, with the uncontrolled variants.
    pub fn builtin_names() -> Vec<String> {
        BUILTIN.iter().map(|(n, _)| n.to_string()).collect()
    }

    /// Turn leveling off: pistons held at the mean length.
    pub fn make_uncontrolled(&mut self) {
        self.name = format!("{}-uncontrolled", self.name);
        self.controller.leveling = false;
        // Paper mode with gain 0: the target stays at the mean length (measured mode with gain
        // 0 would follow the piston wherever the load pushes it).
        self.controller.mode = Mode::Paper;
        self.description = format!(
            "{} (baseline: pistons held at the mean length)",
            self.description
        );
    }

    fn validate(&self, source: &str) -> Result<(), Error> {
        let bad = |field: &str, m: String| {
            Err(Error::Scenario {
                source_name: source.to_string(),
                message: format!("{field}: {m}"),
            })
        };
        if !(self.duration > 0.0 && self.duration.is_finite()) {
            return bad("duration", format!("{} s must be > 0", self.duration));
        }
        if !(self.step > 0.0 && self.step <= 0.1) {
            return bad("step", format!("{} s must be in (0, 0.1]", self.step));
        }
        let n = (self.step / self.physics.step).round();
        if n < 1.0 || (n * self.physics.step - self.step).abs() > 1e-12 {
            return bad(
                "step",
                format!(
                    "{} s must be a multiple of physics.step = {} s",
                    self.step, self.physics.step
                ),
            );
        }
        if self.path.speed < 0.0 || self.path.speed > 1.0 {
            return bad(
                "path.speed",
                format!("{} m/s must be in [0, 1]", self.path.speed),
            );
        }
        if self.robot.stroke.is_nan() || self.robot.stroke <= 0.0 {
            return bad(
                "robot.stroke",
                format!("{} m must be > 0", self.robot.stroke),
            );
        }
        if self.controller.mean_length < 0.0 || self.controller.mean_length > self.robot.stroke {
            return bad(
                "controller.mean_length",
                format!(
                    "{} m must be in [0, robot.stroke = {}]",
                    self.controller.mean_length, self.robot.stroke
                ),
            );
        }
        self.plant_config().validate().map_err(|e| Error::Scenario {
            source_name: source.to_string(),
            message: e.to_string(),
        })
    }

    /// The plant part.
    pub fn plant_config(&self) -> PlantConfig {
        PlantConfig {
            terrain: self.terrain.clone(),
            robots: self.robots.clone(),
            robot: self.robot.clone(),
            payload: self.payload.clone(),
            imu: self.imu.clone(),
            physics: self.physics.clone(),
            start: self.start,
            initial_length: 0.0,
            faults: self.faults.clone(),
        }
    }

    /// Whether the terrain asks more of the pistons than the formation can give: with a level
    /// payload robot i needs `L_i = c - h_i` (h = ground height under it), so along the path
    /// (every 5 cm, formation turned to the path heading; or at the start pose) the spread
    /// `max h_i - min h_i` must stay within the stroke. `Some(message)` with the numbers if not.
    pub fn envelope_warning(&self) -> Option<String> {
        let ground = self.terrain.ground(self.base_dir.as_deref()).ok()?;
        let pts: Vec<(f64, f64)> = self.robots.iter().map(|p| (p[0], p[1])).collect();
        let env = controller::Envelope::of(&pts, self.robot.stroke);
        let mut poses = vec![(self.start[0], self.start[1], self.start[2].to_radians())];
        for w in self.path.waypoints.windows(2) {
            let (dx, dy) = (w[1][0] - w[0][0], w[1][1] - w[0][1]);
            let len = dx.hypot(dy);
            let yaw = dy.atan2(dx);
            let n = (len / 0.05).ceil().max(1.0) as usize;
            for k in 0..=n {
                let f = k as f64 / n as f64;
                poses.push((w[0][0] + f * dx, w[0][1] + f * dy, yaw));
            }
        }
        let mut worst = (0.0f64, 0.0, 0.0);
        for &(x, y, yaw) in &poses {
            let (c, s) = (yaw.cos(), yaw.sin());
            let h: Vec<f64> = self
                .robots
                .iter()
                .map(|p| ground.height(x + c * p[0] - s * p[1], y + s * p[0] + c * p[1]))
                .collect();
            let spread = h.iter().cloned().fold(f64::NEG_INFINITY, f64::max)
                - h.iter().cloned().fold(f64::INFINITY, f64::min);
            if spread > worst.0 {
                worst = (spread, x, y);
            }
        }
        // Piston travel left for the robots' own tilt and the start-up position.
        (worst.0 > self.robot.stroke).then(|| {
            format!(
                "the terrain needs a piston spread of {:.3} m (at x = {:.2}, y = {:.2} m) but the stroke is {} m \
                 (envelope on flat ground: roll {:.1} deg, pitch {:.1} deg): expect saturation",
                worst.0,
                worst.1,
                worst.2,
                self.robot.stroke,
                env.roll_max.to_degrees(),
                env.pitch_max.to_degrees()
            )
        })
    }
}

/// The table of `extends` (recursively, at most 8 deep) with `table` merged over it.
fn resolve_extends(
    mut table: toml::Table,
    source: &str,
    dir: Option<&Path>,
    depth: usize,
) -> Result<toml::Table, Error> {
    let err = |message: String| Error::Scenario {
        source_name: source.to_string(),
        message,
    };
    let Some(ext) = table.remove("extends") else {
        return Ok(table);
    };
    if depth >= 8 {
        return Err(err("extends: more than 8 levels (a cycle?)".into()));
    }
    let name = ext
        .as_str()
        .ok_or_else(|| err("extends: must be a string (a built-in name or a file)".into()))?;
    let (base_text, base_source, base_dir) = match BUILTIN.iter().find(|(n, _)| *n == name) {
        Some((_, t)) => ((*t).to_string(), format!("scenarios/{name}.toml"), None),
        None => {
            let p = match dir {
                Some(d) if Path::new(name).is_relative() => d.join(name),
                _ => PathBuf::from(name),
            };
            let t =
                std::fs::read_to_string(&p).map_err(|e| err(format!("extends: `{name}`: {e}")))?;
            (
                t,
                p.display().to_string(),
                p.parent().map(Path::to_path_buf),
            )
        }
    };
    let base: toml::Table = toml::from_str(&base_text).map_err(|e| Error::Scenario {
        source_name: base_source.clone(),
        message: e.to_string(),
    })?;
    let mut merged = resolve_extends(base, &base_source, base_dir.as_deref(), depth + 1)?;
    merge(&mut merged, table);
    Ok(merged)
}

fn merge(into: &mut toml::Table, over: toml::Table) {
    for (k, v) in over {
        match (into.get_mut(&k), v) {
            (Some(toml::Value::Table(a)), toml::Value::Table(b)) => merge(a, b),
            (_, v) => {
                into.insert(k, v);
            }
        }
    }
}

/// Line and column (1-based) of the key of `field` (`payload.mass`, `robots[2]`, `imu.rate`,
/// `plant configuration: robots`) in a TOML text, if it is written there.
fn locate(text: &str, field: &str) -> Option<(usize, usize)> {
    let field = field.rsplit(": ").next().unwrap_or(field).trim();
    let path: Vec<&str> = field
        .split('.')
        .map(|p| p.split('[').next().unwrap_or(p))
        .collect();
    let (table, key) = match path.as_slice() {
        [k] => ("", *k),
        [t, k] => (*t, *k),
        [t, .., k] => (*t, *k),
        [] => return None,
    };
    let mut current = String::new();
    for (i, line) in text.lines().enumerate() {
        let t = line.trim_start();
        if let Some(h) = t.strip_prefix('[') {
            current = h
                .trim_start_matches('[')
                .split(']')
                .next()
                .unwrap_or("")
                .trim()
                .to_string();
            continue;
        }
        if current == table
            && let Some(rest) = t.strip_prefix(key)
            && rest.trim_start().starts_with('=')
        {
            return Some((i + 1, line.len() - t.len() + 1));
        }
    }
    // a key given as a whole table: [payload] for payload.size etc.
    text.lines()
        .position(|l| l.trim() == format!("[{table}]"))
        .map(|i| (i + 1, 1))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn uncontrolled_files_extend_their_base() {
        let base = Scenario::load("heightmap").unwrap();
        let u = Scenario::load("heightmap-uncontrolled").unwrap();
        assert!(!u.controller.leveling && base.controller.leveling);
        assert_eq!(u.terrain, base.terrain);
        assert_eq!(u.robots, base.robots);
        assert_eq!(u.duration, base.duration);
        let mut b = base.clone();
        b.make_uncontrolled();
        assert_eq!(b.controller, u.controller);
        // unknown keys are still refused after merging
        let e = Scenario::from_toml(
            "extends = \"tilt-0-0\"\nname = \"x\"\nbogus = 1\n",
            "x.toml",
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("bogus"), "{e}");
        let e = Scenario::from_toml("extends = \"nope\"\n", "x.toml")
            .unwrap_err()
            .to_string();
        assert!(e.contains("extends") && e.contains("nope"), "{e}");
    }

    #[test]
    fn all_builtins_parse() {
        for name in Scenario::builtin_names() {
            let s = Scenario::load(&name).unwrap_or_else(|e| panic!("{name}: {e}"));
            assert_eq!(s.name, name);
        }
    }

    #[test]
    fn unknown_keys_and_bad_values_name_line_and_column() {
        let text = BUILTIN.iter().find(|b| b.0 == "heightmap").unwrap().1;
        let e = Scenario::from_toml(&format!("{text}\nbogus = 1\n"), "x.toml")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("x.toml") && e.contains("line") && e.contains("bogus"),
            "{e}"
        );
        let e = Scenario::from_toml(
            &text.replace("duration = ", "duration = \"long\" #"),
            "x.toml",
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("line") && e.contains("column"), "{e}");
        let e = Scenario::from_toml(&text.replace("duration = ", "duration = -5 #"), "x.toml")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("duration") && e.contains("> 0") && e.contains("line 3, column 1"),
            "{e}"
        );
    }

    #[test]
    fn out_of_range_values_name_the_field_the_range_and_the_line() {
        let text = BUILTIN.iter().find(|b| b.0 == "tilt-5-0").unwrap().1;
        let bad = |t: &str| Scenario::from_toml(t, "t.toml").unwrap_err().to_string();
        let e = bad(&format!("{text}\n[payload]\nmass = -5.0\n"));
        assert!(
            e.contains("payload.mass") && e.contains("> 0") && e.contains("line 1"),
            "{e}"
        );
        let layout = "robots = [[-0.5, 1.0], [-0.5, -1.0], [0.5, 0.5]]";
        let e = bad(&text.replace(layout, "robots = [[-0.5, 1.0], [-0.5, -1.0], [0.5, 5.0]]"));
        assert!(
            e.contains("robots[2]") && e.contains("outside the payload") && e.contains("line 5"),
            "{e}"
        );
        let e = bad(&text.replace(layout, "robots = [[0.0, 0.0], [0.2, 0.2], [0.4, 0.4]]"));
        assert!(e.contains("one line") && e.contains("line 5"), "{e}");
        let e = bad(&format!("{text}\n[imu]\nrate = 5000.0\n"));
        assert!(e.contains("imu.rate") && e.contains("(0, 1000]"), "{e}");
        let e = bad(&format!("{text}\n[robot]\nstroke = -0.1\n"));
        assert!(e.contains("robot") && e.contains("> 0"), "{e}");
        let e = bad(&text.replace("step = 0.001", "step = 0.0015"));
        assert!(e.contains("multiple of physics.step"), "{e}");
    }
}
