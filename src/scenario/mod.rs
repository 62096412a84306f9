//! Scenario files (TOML): terrain, team, controller, leader path, run settings.
//!
//! Unknown keys and bad values are errors with line and column. Built-in scenarios are the files
//! in `scenarios/` (compiled in); each also has a `<name>-uncontrolled` variant with the pistons
//! held at the mean length (leveling gain 0) as the baseline.

use crate::Error;
mod check;
pub use check::{MAX_NAME_LEN, check_name};
pub mod file;
pub mod reference;

use plant_ode::PlantConfig;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// Largest scenario (or sweep) file read \[bytes\]: 16 MiB, far above any real one.
pub const MAX_FILE_BYTES: u64 = 16 << 20;

/// The text of a scenario (or sweep) file: a regular file (after symlinks; not a folder, a
/// FIFO or a device, which could block or never end) of at most [`MAX_FILE_BYTES`]; `what`
/// names it in errors.
pub fn read_file(path: &Path, what: &str) -> Result<String, Error> {
    use std::io::Read;
    let meta = std::fs::metadata(path).map_err(|e| Error::io(path, e))?;
    let kind = if meta.is_dir() {
        "a folder"
    } else {
        "a FIFO, socket or device"
    };
    if !meta.is_file() {
        return Err(Error::Invalid(format!(
            "{}: {what} must be a regular file, not {kind}",
            path.display()
        )));
    }
    let too_big = |n: u64| {
        Error::Invalid(format!(
            "{}: {what} of {n} bytes or more must be at most {MAX_FILE_BYTES} bytes (16 MiB)",
            path.display()
        ))
    };
    if meta.len() > MAX_FILE_BYTES {
        return Err(too_big(meta.len()));
    }
    let f = std::fs::File::open(path).map_err(|e| Error::io(path, e))?;
    let mut bytes = Vec::new();
    // at most one byte more than the cap, in case it grows while being read
    f.take(MAX_FILE_BYTES + 1)
        .read_to_end(&mut bytes)
        .map_err(|e| Error::io(path, e))?;
    if bytes.len() as u64 > MAX_FILE_BYTES {
        return Err(too_big(bytes.len() as u64));
    }
    String::from_utf8(bytes).map_err(|e| {
        Error::Invalid(format!(
            "{}: {what} is not UTF-8 text (at byte {})",
            path.display(),
            e.utf8_error().valid_up_to()
        ))
    })
}

/// The `[limits]` keys a `--limits FILE` may hold.
pub const LIMIT_KEYS: [&str; 4] = ["terrain_cells", "robots", "physics_steps", "output_rows"];

/// `--limits FILE`: its `[limits]` table as `limits.KEY` overrides (applied over the scenario,
/// checked like the scenario's own); none without a file. Only a `[limits]` table with
/// [`LIMIT_KEYS`] is accepted.
pub fn limits_file(path: Option<&Path>) -> Result<Vec<(String, String)>, Error> {
    let Some(path) = path else {
        return Ok(Vec::new());
    };
    let text = read_file(path, "a limits file")?;
    let bad = |m: String| Error::Invalid(format!("{}: {m}", path.display()));
    let table: toml::Table = toml::from_str(&text).map_err(|e| bad(format!("{e}")))?;
    let mut out = Vec::new();
    for (k, v) in &table {
        let toml::Value::Table(t) = v else {
            return Err(bad(format!("`{k}`: expected only a [limits] table")));
        };
        if k != "limits" {
            return Err(bad(format!("[{k}]: expected only a [limits] table")));
        }
        for (key, value) in t {
            if !LIMIT_KEYS.contains(&key.as_str()) {
                return Err(bad(format!(
                    "limits.{key}: unknown (expected one of {})",
                    LIMIT_KEYS.join(", ")
                )));
            }
            out.push((format!("limits.{key}"), value.to_string()));
        }
    }
    Ok(out)
}

/// Built-in scenario files (each also as `<name>-uncontrolled`, which `extends` it).
pub const BUILTIN: &[(&str, &str)] = &[
    ("plank", include_str!("../../scenarios/plank.toml")),
    (
        "plank-uncontrolled",
        include_str!("../../scenarios/plank-uncontrolled.toml"),
    ),
    ("square", include_str!("../../scenarios/square.toml")),
    (
        "square-uncontrolled",
        include_str!("../../scenarios/square-uncontrolled.toml"),
    ),
    ("hexagon", include_str!("../../scenarios/hexagon.toml")),
    (
        "hexagon-uncontrolled",
        include_str!("../../scenarios/hexagon-uncontrolled.toml"),
    ),
    ("planks", include_str!("../../scenarios/planks.toml")),
    (
        "planks-uncontrolled",
        include_str!("../../scenarios/planks-uncontrolled.toml"),
    ),
    ("heightmap", include_str!("../../scenarios/heightmap.toml")),
    (
        "heightmap-uncontrolled",
        include_str!("../../scenarios/heightmap-uncontrolled.toml"),
    ),
    ("rough", include_str!("../../scenarios/rough.toml")),
    (
        "rough-uncontrolled",
        include_str!("../../scenarios/rough-uncontrolled.toml"),
    ),
    ("rugged", include_str!("../../scenarios/rugged.toml")),
    (
        "rugged-feedback",
        include_str!("../../scenarios/rugged-feedback.toml"),
    ),
    (
        "rugged-uncontrolled",
        include_str!("../../scenarios/rugged-uncontrolled.toml"),
    ),
    ("s-bend", include_str!("../../scenarios/s-bend.toml")),
    (
        "s-bend-uncontrolled",
        include_str!("../../scenarios/s-bend-uncontrolled.toml"),
    ),
    ("u-turn", include_str!("../../scenarios/u-turn.toml")),
    (
        "u-turn-uncontrolled",
        include_str!("../../scenarios/u-turn-uncontrolled.toml"),
    ),
    (
        "turn-in-place",
        include_str!("../../scenarios/turn-in-place.toml"),
    ),
    (
        "turn-in-place-uncontrolled",
        include_str!("../../scenarios/turn-in-place-uncontrolled.toml"),
    ),
    (
        "figure-eight",
        include_str!("../../scenarios/figure-eight.toml"),
    ),
    (
        "figure-eight-uncontrolled",
        include_str!("../../scenarios/figure-eight-uncontrolled.toml"),
    ),
    ("tilt-0-0", include_str!("../../scenarios/tilt-0-0.toml")),
    (
        "tilt-0-0-uncontrolled",
        include_str!("../../scenarios/tilt-0-0-uncontrolled.toml"),
    ),
    ("tilt-5-0", include_str!("../../scenarios/tilt-5-0.toml")),
    (
        "tilt-5-0-uncontrolled",
        include_str!("../../scenarios/tilt-5-0-uncontrolled.toml"),
    ),
    ("tilt-0-5", include_str!("../../scenarios/tilt-0-5.toml")),
    (
        "tilt-0-5-uncontrolled",
        include_str!("../../scenarios/tilt-0-5-uncontrolled.toml"),
    ),
    ("tilt-5-5", include_str!("../../scenarios/tilt-5-5.toml")),
    (
        "tilt-5-5-uncontrolled",
        include_str!("../../scenarios/tilt-5-5-uncontrolled.toml"),
    ),
];

/// Order of exchange within a communication step.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default, clap::ValueEnum)]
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
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default, clap::ValueEnum)]
#[serde(rename_all = "kebab-case")]
pub enum PlantImpl {
    /// plant-ode linked in.
    #[default]
    Native,
    /// TransportPlant.fmu through the importer.
    Fmu,
}

/// Which implementation of the team's motion.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default, clap::ValueEnum)]
#[serde(rename_all = "kebab-case")]
pub enum MotionImpl {
    /// The team-motion model called as a Rust library (a feed-through block).
    #[default]
    Library,
    /// TeamMotion.fmu through the importer (a stepped block).
    Fmu,
}

/// Which controller implementation.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default, clap::ValueEnum)]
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
    /// Gain on dL \[1\].
    pub gain: f64,
    /// PID gains.
    pub kp: f64,
    /// [N/(m s)].
    pub ki: f64,
    /// [N s/m].
    pub kd: f64,
    /// Force limit \[N\].
    pub force_max: f64,
    /// Feed-forward force \[N\]; negative: the static load share, computed.
    pub force_bias: f64,
    /// Start-up ramp [m/s].
    pub startup_rate: f64,
    /// Mean length \[m\].
    pub mean_length: f64,
    /// Correct about the formation centroid (keeps the mean length).
    pub centroid: bool,
    /// Largest tilt error per update \[rad\]; negative: piston speed * IMU period / (gain *
    /// largest lever arm), so targets never outrun the pistons; 0: no limit.
    pub max_tilt_error: f64,
    /// Preview feed-forward from the look-ahead sensor ([`controller::preview`]); with it off
    /// (or the sensor removed) the levelers run on feedback alone.
    pub preview: bool,
    /// How far ahead in time the preview reads the ground \[s\] (the piston's tracking lag).
    pub preview_lead: f64,
    /// Desired payload roll \[deg\].
    pub target_roll_deg: f64,
    /// Desired payload pitch \[deg\].
    pub target_pitch_deg: f64,
    /// Load sharing: admittance gain of the leveler's load term [m/(N s)]
    /// ([`controller::leveling`]); negative: automatic, [`DEFAULT_LOAD_GAIN`] for more than
    /// three robots and 0 (off) for three, whose loads the lever rule fixes; 0: off.
    pub load_gain: f64,
    /// Largest offset the load term may give a piston's length target \[m\].
    pub load_offset_max: f64,
    /// Least share of the payload's weight any robot is given, as a fraction of the equal
    /// share `W / n` \[1\] (teams of more than three; [`controller::sharing`]).
    pub load_floor: f64,
    /// A controller FMU of your own (FMI 2.0 or 3.0, any model identifier and variable names;
    /// relative to the scenario file's folder): it replaces PayloadLeveler.fmu, one instance
    /// per robot, isolated in a host process unless `--no-isolate` (docs/controller.md; the
    /// contract: [`crate::blocks::contract`]).
    pub fmu: Option<String>,
    /// How the controller FMU is instantiated: `robot` (one instance per robot, the paper's
    /// decentralised scheme) or `team` (one instance for the whole team: a centralised
    /// controller; its per-robot signals by names with the robot's number, `F{i}`).
    pub topology: Topology,
    /// levelsim's own leveler: `paper` (PayloadLeveler.fmu, the paper's plane law per robot)
    /// or `team` (TeamLeveler.fmu, one constrained model-predictive leveler for the team;
    /// implies `topology = "team"`). Not with `fmu`.
    pub leveler: LevelerKind,
    /// levelsim's signal names (the PayloadLeveler variables) to the FMU's own, each with an
    /// optional linear conversion: the FMU's value = levelsim's (SI) x `scale` + `offset`.
    pub map: std::collections::BTreeMap<String, SignalMap>,
    /// The FMU's own parameters (Real, Integer or Boolean, by its names), set before
    /// initialisation after levelsim's.
    pub parameters: std::collections::BTreeMap<String, f64>,
}

/// Which of levelsim's levelers runs (`controller.leveler`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum LevelerKind {
    /// PayloadLeveler.fmu: the paper's plane law with the preview and the load term, one per
    /// robot.
    #[default]
    Paper,
    /// TeamLeveler.fmu: one model-predictive leveler for the team (a QP per update over the
    /// stroke and speed limits and the preview).
    Team,
}

impl ControllerSpec {
    /// One controller instance serves the whole team: `topology = "team"` or levelsim's
    /// TeamLeveler.
    pub fn serves_team(&self) -> bool {
        self.topology == Topology::Team || self.leveler == LevelerKind::Team
    }
}

/// How a controller FMU is instantiated (`controller.topology`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum Topology {
    /// One instance per robot.
    #[default]
    Robot,
    /// One instance for the whole team (a controller FMU of one's own: `controller.fmu`).
    Team,
}

/// One entry of `controller.map`: the FMU's name for a levelsim signal, as a bare name or
/// with a conversion (`{ name = "roll_deg", unit = "deg" }`, `{ name = "z", scale = 1000 }`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum SignalMap {
    /// The FMU's variable name, no conversion.
    Name(String),
    /// The name and a conversion.
    Converted {
        /// The FMU's variable name.
        name: String,
        /// `deg` (radians to degrees) or `mm` (metres to millimetres): a scale by name.
        #[serde(default)]
        unit: Option<String>,
        /// FMU value per levelsim value (default 1, or the unit's).
        #[serde(default)]
        scale: Option<f64>,
        /// Added after the scale, in the FMU's units (default 0).
        #[serde(default)]
        offset: Option<f64>,
    },
}

impl SignalMap {
    /// The named unit, if one is given.
    pub fn unit(&self) -> Option<&str> {
        match self {
            SignalMap::Name(_) => None,
            SignalMap::Converted { unit, .. } => unit.as_deref(),
        }
    }

    /// The FMU's name, scale and offset; `Err` names a unit it does not know.
    pub fn resolve(&self) -> Result<(String, f64, f64), String> {
        match self {
            SignalMap::Name(n) => Ok((n.clone(), 1.0, 0.0)),
            SignalMap::Converted {
                name,
                unit,
                scale,
                offset,
            } => {
                let by_unit = match unit.as_deref() {
                    None => 1.0,
                    Some("deg") => 180.0 / std::f64::consts::PI,
                    Some("mm") => 1000.0,
                    Some(u) => {
                        return Err(format!(
                            "unit `{u}` is not one of `deg` (from radians), `mm` (from metres); give scale = NUMBER instead"
                        ));
                    }
                };
                Ok((
                    name.clone(),
                    scale.unwrap_or(1.0) * by_unit,
                    offset.unwrap_or(0.0),
                ))
            }
        }
    }
}

/// The load term's admittance gain [m/(N s)] for teams of more than three robots when the
/// scenario does not set one (`controller.load_gain < 0`).
pub const DEFAULT_LOAD_GAIN: f64 = 2e-3;

impl ControllerSpec {
    /// The load term's gain for a team of `n` robots (see [`ControllerSpec::load_gain`]); 0
    /// with leveling off.
    pub fn load_gain_for(&self, n: usize) -> f64 {
        if !self.leveling {
            0.0
        } else if self.load_gain < 0.0 {
            if n > 3 { DEFAULT_LOAD_GAIN } else { 0.0 }
        } else {
            self.load_gain
        }
    }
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
            preview: true,
            preview_lead: 0.5,
            target_roll_deg: 0.0,
            target_pitch_deg: 0.0,
            load_gain: -1.0,
            load_offset_max: 0.05,
            load_floor: 0.25,
            fmu: None,
            topology: Topology::Robot,
            leveler: LevelerKind::Paper,
            map: Default::default(),
            parameters: Default::default(),
        }
    }
}

pub use team_motion::{LegSpec, MotionLaw, PathSpec};

/// A whole scenario: the plant it builds ([`PlantConfig`]) and how the master runs it.
///
/// Read from the flat file format (see [`file`](mod@file)); every plant key of the file lands in
/// [`Scenario::plant`].
#[derive(Debug, Clone, PartialEq)]
pub struct Scenario {
    /// Name.
    pub name: String,
    /// What it shows.
    pub description: String,
    /// Simulated time \[s\].
    pub duration: f64,
    /// Communication step \[s\].
    pub step: f64,
    /// Exchange order.
    pub exchange: Exchange,
    /// Plant implementation (file key `plant`).
    pub plant_impl: PlantImpl,
    /// Controller implementation.
    pub controller_impl: ControllerImpl,
    /// Seed of everything random; `[imu] seed` and `[physics] seed`, where a file sets them,
    /// win over the seeds derived from this one.
    pub seed: u64,
    /// The world: terrain, robots (payload-frame positions \[m\]; the first is the leader), robot
    /// geometry, payload, IMU, solver, start pose, initial piston length, injected faults.
    pub plant: PlantConfig,
    /// Controller.
    pub controller: ControllerSpec,
    /// Leader path.
    pub path: PathSpec,
    /// Seconds after start-up before the team moves.
    pub settle: f64,
    /// Tilt below which the payload counts as settled \[deg\].
    pub settle_tolerance_deg: f64,
    /// End the run this long after the team reaches the end of its route \[s\] (`None`, the
    /// default: run to `duration`). Sweeps and the suite save the time a finished team would
    /// stand.
    pub end_after_goal: Option<f64>,
    /// What the loader chose where the file was silent or could not be followed as written
    /// (the communication step raised to a multiple of the physics step), in words: the run's
    /// summary and metrics.json (`notes`) say them.
    pub notes: Vec<String>,
    /// Where it was loaded from: a built-in's name or the file's absolute path ("" when built
    /// from text); with `overrides`, what `levelsim replay` loads the run's scenario again from
    /// (metrics.json `scenario_source`, `overrides`).
    pub source: String,
    /// The `--set` overrides it was loaded with (`KEY`, `VALUE` as TOML text), in order.
    pub overrides: Vec<(String, String)>,
    /// Folder of the file (for relative paths); not part of the file.
    pub base_dir: Option<PathBuf>,
}

impl Scenario {
    /// Parse TOML; `source` names the file in errors.
    pub fn from_toml(text: &str, source: &str) -> Result<Self, Error> {
        Self::from_toml_in(text, source, None)
    }

    /// As [`Scenario::from_toml`]; `dir` resolves a relative `extends` path.
    ///
    /// `extends = "<built-in name or file>"` starts from that scenario and overrides it key by key
    /// (tables are merged, other values replaced; a table whose `kind` changes is replaced
    /// whole, so `[terrain] kind = "png"` over a procedural terrain starts a fresh terrain).
    pub fn from_toml_in(text: &str, source: &str, dir: Option<&Path>) -> Result<Self, Error> {
        Self::from_toml_with(text, source, dir, &[])
    }

    /// As [`Scenario::from_toml_in`], with `overrides` (dotted key, TOML value text: `--set
    /// controller.gain=0.4`) applied over the file (and its `extends`) before it is read; they go
    /// through the same checks, and an error about one of them names it.
    pub fn from_toml_with(
        text: &str,
        source: &str,
        dir: Option<&Path>,
        overrides: &[(String, String)],
    ) -> Result<Self, Error> {
        let s = file::parse_with(text, source, dir, overrides)?;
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
                // the last override of a key is the one applied
                let set = overrides.iter().rev().find(|(k, _)| {
                    let f = field.split('[').next().unwrap_or(&field);
                    k == f || field.starts_with(&format!("{k}["))
                });
                let at = match set {
                    Some((k, v)) => format!(" (from --set {k}={v})"),
                    None => file::locate(text, &field)
                        .map(|(l, c)| format!(" (line {l}, column {c})"))
                        .unwrap_or_default(),
                };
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
        Self::load_with(name_or_path, &[])
    }

    /// The override `--fidelity PRESET` stands for (`physics.fidelity = "PRESET"`).
    pub fn fidelity_override(preset: &str) -> (String, String) {
        ("physics.fidelity".into(), format!("\"{preset}\""))
    }

    /// As [`Scenario::load`], with `--set` overrides (see [`Scenario::from_toml_with`]).
    pub fn load_with(name_or_path: &str, overrides: &[(String, String)]) -> Result<Self, Error> {
        if let Some((name, text)) = BUILTIN.iter().find(|(n, _)| *n == name_or_path) {
            let mut s =
                Self::from_toml_with(text, &format!("scenarios/{name}.toml"), None, overrides)?;
            s.source = name.to_string();
            s.overrides = overrides.to_vec();
            return Ok(s);
        }
        let path = Path::new(name_or_path);
        if !path.exists() {
            return Err(Error::Invalid(format!(
                "`{name_or_path}` is neither a built-in scenario ({}) nor a file",
                Self::builtin_names().join(", ")
            )));
        }
        let text = read_file(path, "a scenario file")?;
        let mut s =
            Self::from_toml_with(&text, &path.display().to_string(), path.parent(), overrides)?;
        s.base_dir = path.parent().map(Path::to_path_buf);
        s.source = std::fs::canonicalize(path)
            .unwrap_or_else(|_| path.to_path_buf())
            .display()
            .to_string();
        s.overrides = overrides.to_vec();
        Ok(s)
    }

    /// `Some(message)` if the scenario raises a `[limits]` bound above its default (it may then
    /// allocate or run far more than the defaults allow): the CLI says so on stderr.
    pub fn limits_warning(&self) -> Option<String> {
        let raised = self.raised_limits();
        (!raised.is_empty()).then(|| {
            let list: Vec<_> = raised
                .iter()
                .map(|(name, v, def)| format!("limits.{name} = {v} (default {def})"))
                .collect();
            format!(
                "the scenario raises {}: it may take that much more memory and time",
                list.join(", ")
            )
        })
    }

    /// The `[limits]` bounds above their defaults: name, value, default.
    fn raised_limits(&self) -> Vec<(&'static str, u64, u64)> {
        let (l, d) = (&self.plant.limits, plant_ode::Limits::default());
        [
            ("terrain_cells", l.terrain_cells, d.terrain_cells),
            ("robots", l.robots as u64, d.robots as u64),
            ("physics_steps", l.physics_steps, d.physics_steps),
            ("output_rows", l.output_rows, d.output_rows),
        ]
        .into_iter()
        .filter(|(_, v, def)| v > def)
        .collect()
    }

    /// For `levelsim run`: a `[limits]` bound above its default is refused unless the command
    /// line raised it (`overrides` holds a `limits.KEY` override: `--set` or `--limits FILE`);
    /// a scenario file cannot raise its own bounds (one from elsewhere could make the run take
    /// any memory and time). `Ok(Some(warning))` names the bounds the command line raised.
    pub fn check_raised_limits(
        &self,
        overrides: &[(String, String)],
    ) -> Result<Option<String>, Error> {
        let given = |name: &str| {
            overrides
                .iter()
                .any(|(k, _)| k == &format!("limits.{name}"))
        };
        if let Some((name, v, def)) = self
            .raised_limits()
            .into_iter()
            .find(|(name, _, _)| !given(name))
        {
            return Err(Error::Invalid(format!(
                "{}: the scenario raises limits.{name} = {v} above its default {def} itself; a scenario may not raise its own [limits] (it could make the run take any memory and time): give the bound on the command line, `--limits FILE` (a [limits] table) or `--set limits.{name}={v}`",
                self.name
            )));
        }
        Ok(self.limits_warning())
    }

    /// Names of all built-ins, with the uncontrolled variants.
    pub fn builtin_names() -> Vec<String> {
        BUILTIN.iter().map(|(n, _)| n.to_string()).collect()
    }

    /// Turn leveling off: pistons held at the mean length.
    pub fn make_uncontrolled(&mut self) {
        self.name = format!("{}-uncontrolled", self.name);
        self.controller.leveling = false;
        // the baseline drives as the paper's team did: no preview, no governor
        self.controller.preview = false;
        self.path.governor = false;
        // Paper mode with gain 0: the target stays at the mean length (measured mode with gain
        // 0 would follow the piston wherever the load pushes it).
        self.controller.mode = Mode::Paper;
        self.description = format!(
            "{} (baseline: pistons held at the mean length)",
            self.description
        );
    }

    /// The route of the payload centre, a point every 5 cm \[m\] (empty for a standing
    /// team, or a route that cannot be built): what `path.png` draws.
    pub fn route_points(&self) -> Vec<(f64, f64)> {
        match self.route() {
            Ok(r) if self.path.drives() => route_poses(&r).map(|(_, (x, y, _))| (x, y)).collect(),
            _ => Vec::new(),
        }
    }

    /// The route of the payload centre ([`controller::path`]); `Err` names the leg.
    pub fn route(&self) -> Result<controller::Route, String> {
        self.motion_config().route()
    }

    /// The team-motion model's configuration: `[path]`, the robots, the start pose, the
    /// robot's effective track and `settle`.
    pub fn motion_config(&self) -> team_motion::MotionConfig {
        let rb = &self.plant.robot;
        team_motion::MotionConfig {
            path: self.path.clone(),
            robots: self.plant.robots.clone(),
            start: self.plant.start,
            track: rb.track * rb.track_factor,
            settle: self.settle,
            lookahead: self.plant.lookahead.distances,
            preview_lead: self.controller.preview_lead,
            piston: [rb.piston_max_speed, rb.stroke],
            settle_tolerance_deg: self.settle_tolerance_deg,
            wait_level: self.controller.leveling,
            target_deg: [
                self.controller.target_roll_deg,
                self.controller.target_pitch_deg,
            ],
            climb: [
                rb.climb_height(),
                rb.wheelbase / 2.0 + rb.wheel_radius + 0.05,
            ],
        }
    }

    /// Robot positions in the payload frame \[m\] (`plant.robots`).
    pub fn robots(&self) -> &[[f64; 2]] {
        &self.plant.robots
    }

    /// Each robot's static share of the payload's weight \[N\] ([`controller::sharing`]): the
    /// lever rule for three robots, the minimum-norm distribution with a floor of
    /// `controller.load_floor * W / n` for more. The payload's centre is the payload frame's
    /// origin. An error for a team that cannot hold the payload (collinear, or the centre
    /// outside its polygon).
    pub fn load_shares(&self) -> Result<Vec<f64>, controller::ShareError> {
        let n = self.robots().len();
        let w = self.plant.payload.mass * self.plant.physics.gravity;
        let floor = if n > 3 {
            self.controller.load_floor * w / n as f64
        } else {
            0.0
        };
        controller::shares(self.robots(), [0.0, 0.0], w, floor)
    }

    /// A start or a route that leaves the ground, refused before the run: on sampled ground
    /// (grids: `procedural`, `fractal`, `iso8608`, `png`, `geotiff`) every robot's footprint
    /// (a circle of half the chassis' diagonal plus a wheel radius around its joint) must stay
    /// on the grid at the start pose and along the route (every 5 cm, the formation turned with
    /// the payload); off it there is nothing to stand on. The message names the first pose that
    /// leaves, the robot, and the ground's extent (world frame, and the map's for a GeoTIFF).
    pub fn check_route_on_ground(&self) -> Result<(), String> {
        let Some([x0, x1, y0, y1]) = self
            .plant
            .terrain
            .extent(self.base_dir.as_deref(), &self.plant.limits)
            .map_err(|e| e.to_string())?
        else {
            return Ok(());
        };
        let rb = &self.plant.robot;
        let r = 0.5 * rb.chassis[0].hypot(rb.chassis[1]) + rb.wheel_radius;
        let start = (
            self.plant.start[0],
            self.plant.start[1],
            self.plant.start[2].to_radians(),
        );
        let route = self.route().map_err(|e| format!("path: {e}"))?;
        let poses = std::iter::once((None, start))
            .chain(route_poses(&route).map(|(u, pose)| (Some(u), pose)));
        let map = match &self.plant.terrain.kind {
            plant_ode::Terrain::Geotiff { start, .. } => match start {
                Some([sx, sy]) => format!(
                    " (map x {:.3} to {:.3}, y {:.3} to {:.3}: the world origin is the map point terrain.start)",
                    x0 + sx,
                    x1 + sx,
                    y0 + sy,
                    y1 + sy
                ),
                None => " (the world origin is the window's centre)".to_string(),
            },
            _ => String::new(),
        };
        for (at, (x, y, yaw)) in poses {
            let (c, s) = (yaw.cos(), yaw.sin());
            for (i, p) in self.plant.robots.iter().enumerate() {
                let (px, py) = (x + c * p[0] - s * p[1], y + s * p[0] + c * p[1]);
                if !(px - r >= x0 && px + r <= x1 && py - r >= y0 && py + r <= y1) {
                    let when = match at {
                        None => "at the start pose".to_string(),
                        Some(u) => format!("{u:.2} m along the route"),
                    };
                    return Err(format!(
                        "the team leaves the ground {when}: robot {} (its footprint {r:.2} m around x = {px:.2}, y = {py:.2} m) is off the terrain, which spans x {x0:.2} to {x1:.2} m, y {y0:.2} to {y1:.2} m{map}; move `start` or the route inside it, or enlarge the terrain",
                        i + 1
                    ));
                }
            }
        }
        Ok(())
    }

    /// The robot model under the payload, with the key that chose it (metrics.json `robot`).
    pub fn robot_model(&self) -> String {
        let [x, y] = self.plant.robot.stage_travel;
        if x > 0.0 || y > 0.0 {
            format!(
                "compliant stage (robot.stage_travel = [{x}, {y}] m: the default of a scenario file of one's own; [0, 0] gives the paper's rigid rods)"
            )
        } else {
            "rigid rods (robot.stage_travel = [0, 0]: the paper's, as every built-in sets it; a file that extends one keeps them)".to_string()
        }
    }

    /// The route's survey (from the scenario alone, the same before or after the run: metrics.json
    /// has it): the largest rise of the ground over one wheel radius
    /// (a height less the lowest within a wheel radius before it, as the look-ahead measures it
    /// ahead of a chassis) on any robot's path along the route, every 1 cm of the route (the
    /// formation turned with the payload), on the slot's own line and on lines up to
    /// [`SURVEY_CORRIDOR`] to either side of it (where a robot may drive before the formation
    /// gate slows the team), and where it tops out: `(rise [m], robot (1-based), x, y [m])`;
    /// robot 0 and no place when nothing rises (flat or falling ground).
    /// `None` for a scenario without a route (or ground that cannot be read). metrics.json
    /// `route_max_rise_m`: above `robot.climb_height` the team is expected to stop in front
    /// (`impassable`); the suite counts such a route impassable.
    pub fn route_max_rise(&self) -> Option<(f64, usize, f64, f64)> {
        if !self.motion_config().path.drives() {
            return None;
        }
        let ground = self
            .plant
            .terrain
            .ground_limited(self.base_dir.as_deref(), &self.plant.limits)
            .ok()?;
        let route = self.route().ok()?;
        let w = (self.plant.robot.wheel_radius / controller::path::DU)
            .round()
            .max(1.0) as usize;
        let mut best = (0.0f64, 0, f64::NAN, f64::NAN);
        for (i, p) in self.plant.robots.iter().enumerate() {
            // the slot's path (world frame) and, at each sample, the unit normal to the slot's
            // own direction of motion (none where it stands)
            let line: Vec<(f64, f64)> = route
                .samples()
                .iter()
                .map(|q| {
                    let (c, s) = (q.yaw.cos(), q.yaw.sin());
                    (q.c.x + c * p[0] - s * p[1], q.c.y + s * p[0] + c * p[1])
                })
                .collect();
            let normal: Vec<(f64, f64)> = (0..line.len())
                .map(|j| {
                    let (a, b) = (line[j.saturating_sub(1)], line[(j + 1).min(line.len() - 1)]);
                    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
                    let d = dx.hypot(dy);
                    if d > 1e-9 {
                        (-dy / d, dx / d)
                    } else {
                        (0.0, 0.0)
                    }
                })
                .collect();
            for k in -SURVEY_LINES..=SURVEY_LINES {
                let off = SURVEY_CORRIDOR * k as f64 / SURVEY_LINES as f64;
                let at = |j: usize| (line[j].0 + off * normal[j].0, line[j].1 + off * normal[j].1);
                let h: Vec<f64> = (0..line.len())
                    .map(|j| {
                        let (x, y) = at(j);
                        ground.height(x, y)
                    })
                    .collect();
                let (rise, j) = plant_ode::largest_rise(&h, w);
                if rise > best.0 {
                    let (x, y) = at(j);
                    best = (rise, i + 1, x, y);
                }
            }
        }
        Some(best)
    }

    /// Whether the terrain asks more of the pistons than the formation can give: with a level
    /// payload robot i needs `L_i = c - h_i` (h = ground height under it), so along the route
    /// (every 5 cm, formation turned with the payload; and at the start pose) the spread
    /// `max h_i - min h_i` must stay within the stroke. `Some(message)` with the numbers if not.
    pub fn envelope_warning(&self) -> Option<String> {
        let ground = self.plant.terrain.ground(self.base_dir.as_deref()).ok()?;
        let pts: Vec<(f64, f64)> = self.plant.robots.iter().map(|p| (p[0], p[1])).collect();
        let env = controller::Envelope::of(&pts, self.plant.robot.stroke);
        let mut poses = vec![(
            self.plant.start[0],
            self.plant.start[1],
            self.plant.start[2].to_radians(),
        )];
        // along the route every 5 cm, the formation turned with the payload
        if let Ok(route) = self.route() {
            poses.extend(route_poses(&route).map(|(_, pose)| pose));
        }
        let mut worst = (0.0f64, 0.0, 0.0);
        for &(x, y, yaw) in &poses {
            let (c, s) = (yaw.cos(), yaw.sin());
            let h: Vec<f64> = self
                .plant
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
        (worst.0 > self.plant.robot.stroke).then(|| {
            format!(
                "the terrain needs a piston spread of {:.3} m (at x = {:.2}, y = {:.2} m) but the stroke is {} m \
                 (envelope on flat ground: roll {:.1} deg, pitch {:.1} deg): expect saturation",
                worst.0,
                worst.1,
                worst.2,
                self.plant.robot.stroke,
                env.roll_max.to_degrees(),
                env.pitch_max.to_degrees()
            )
        })
    }
}

/// How far to either side of a slot's path the route's survey looks \[m\]
/// ([`Scenario::route_max_rise`]): the formation gate's 2 cm, where it starts slowing the team
/// for a robot off its seat.
pub const SURVEY_CORRIDOR: f64 = controller::team::SEAT_DEADBAND;
/// Lines the survey follows to either side of a slot's path (1 cm apart at 2 cm).
const SURVEY_LINES: i32 = 2;

/// The payload's poses along `route` every 5 cm: (how far along \[m\], (x, y \[m\], yaw
/// \[rad\])); what the ground checks before a run look at.
fn route_poses(route: &controller::Route) -> impl Iterator<Item = (f64, (f64, f64, f64))> + '_ {
    let every = (0.05 / controller::path::DU).round().max(1.0) as usize;
    route
        .samples()
        .iter()
        .enumerate()
        .step_by(every)
        .map(|(k, s)| (k as f64 * controller::path::DU, (s.c.x, s.c.y, s.yaw)))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn uncontrolled_files_extend_their_base() {
        let base = Scenario::load("heightmap").unwrap();
        let u = Scenario::load("heightmap-uncontrolled").unwrap();
        assert!(!u.controller.leveling && base.controller.leveling);
        assert_eq!(u.plant.terrain, base.plant.terrain);
        assert_eq!(u.robots(), base.robots());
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
            e.contains("duration")
                && e.contains("must be in [0.001, ")
                && e.contains("line 3, column 1"),
            "{e}"
        );
    }

    #[test]
    fn out_of_range_values_name_the_field_the_range_and_the_line() {
        let text = BUILTIN.iter().find(|b| b.0 == "tilt-5-0").unwrap().1;
        let bad = |t: &str| Scenario::from_toml(t, "t.toml").unwrap_err().to_string();
        let e = bad(&format!("{text}\n[payload]\nmass = -5.0\n"));
        assert!(
            e.contains("payload.mass") && e.contains("must be in [0.001, ") && e.contains("line 1"),
            "{e}"
        );
        let layout = "robots = [[-0.5, 1.0], [-0.5, -1.0], [0.5, 0.5]]";
        let e = bad(&text.replace(layout, "robots = [[-0.5, 1.0], [-0.5, -1.0], [0.5, 5.0]]"));
        assert!(
            e.contains("robots[2]") && e.contains("on the payload") && e.contains("line 5"),
            "{e}"
        );
        let e = bad(&text.replace(layout, "robots = [[0.0, 0.0], [0.2, 0.2], [0.4, 0.4]]"));
        assert!(e.contains("one line") && e.contains("line 5"), "{e}");
        // up to the physics rate: 500 Hz at the default preset's 2 ms
        let e = bad(&format!("{text}\n[imu]\nrate = 5000.0\n"));
        assert!(
            e.contains("imu.rate") && e.contains("5000 Hz") && e.contains(", 500]"),
            "{e}"
        );
        let e = bad(&text.replace("[robot]\n", "[robot]\nstroke = -0.1\n"));
        assert!(
            e.contains("robot.stroke") && e.contains("must be in [0.001, 10]"),
            "{e}"
        );
        // a communication step that is no multiple of a physics step the file gives itself (with
        // the preset's, the communication step is raised to the next multiple)
        let e = bad(&format!(
            "{}\n[physics]\nstep = 0.001\n",
            text.replace("step = 0.001", "step = 0.0015")
        ));
        assert!(e.contains("multiple of physics.step"), "{e}");
        let s =
            Scenario::from_toml(&text.replace("step = 0.001", "step = 0.0015"), "t.toml").unwrap();
        assert_eq!((s.step, s.plant.physics.step), (0.002, 0.002));
    }
}
