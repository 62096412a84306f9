//! The scenario file format: flat TOML (the plant's keys `terrain`, `robots`, `[robot]`,
//! `[payload]`, `[imu]`, `[physics]`, `start`, `initial_length`, `[faults]` sit beside the run's
//! keys), `extends`, and the sub-seeds.
//!
//! [`File`] mirrors the file one to one so that serde reports unknown keys and wrong types with
//! their line and column (serde's `flatten` would lose both, and cannot be combined with
//! `deny_unknown_fields`); `File::into_scenario` destructures it exhaustively, so a key added
//! here and forgotten there does not compile.

use super::{BUILTIN, ControllerImpl, ControllerSpec, Exchange, PathSpec, PlantImpl, Scenario};
use crate::Error;
use plant_ode::{
    ActuatorSpec, FaultSpec, ImuSpec, Limits, LookaheadSpec, PayloadSpec, PhysicsSpec, PlantConfig,
    RobotSpec, TerrainSpec,
};
use serde::Deserialize;
use std::path::{Path, PathBuf};

/// One scenario file, as written.
#[derive(Debug, Clone, PartialEq, Deserialize, serde::Serialize)]
#[serde(deny_unknown_fields)]
pub struct File {
    name: String,
    #[serde(default)]
    description: String,
    duration: f64,
    #[serde(default = "default_step")]
    step: f64,
    #[serde(default)]
    exchange: Exchange,
    #[serde(default)]
    plant: PlantImpl,
    #[serde(default)]
    controller_impl: ControllerImpl,
    #[serde(default = "default_seed")]
    seed: u64,
    terrain: TerrainSpec,
    robots: Vec<[f64; 2]>,
    #[serde(default)]
    robot: RobotSpec,
    #[serde(default)]
    payload: PayloadSpec,
    #[serde(default)]
    imu: ImuSpec,
    #[serde(default)]
    actuator: ActuatorSpec,
    #[serde(default)]
    lookahead: LookaheadSpec,
    #[serde(default)]
    physics: PhysicsSpec,
    #[serde(default)]
    start: [f64; 3],
    #[serde(default)]
    initial_length: f64,
    #[serde(default)]
    controller: ControllerSpec,
    #[serde(default)]
    faults: FaultSpec,
    #[serde(default)]
    path: PathSpec,
    #[serde(default = "default_settle")]
    settle: f64,
    #[serde(default = "default_settle_tol")]
    settle_tolerance_deg: f64,
    #[serde(default)]
    end_after_goal: Option<f64>,
    #[serde(default)]
    limits: Limits,
}

/// Which sub-seeds a file sets itself.
#[derive(Debug, Clone, Copy, Default)]
struct SubSeeds {
    imu: bool,
    physics: bool,
    lookahead: bool,
}

impl SubSeeds {
    fn of(table: &toml::Table) -> Self {
        let has = |t: &str| {
            table
                .get(t)
                .and_then(|v| v.as_table())
                .is_some_and(|t| t.contains_key("seed"))
        };
        Self {
            imu: has("imu"),
            physics: has("physics"),
            lookahead: has("lookahead"),
        }
    }
}

/// The IMU noise seed derived from the scenario seed (when `[imu] seed` is not given).
pub fn derived_imu_seed(seed: u64) -> u64 {
    seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) ^ 0x0049_4d55
}

impl File {
    /// The scenario this file describes; `seeds` says which sub-seeds the file set itself.
    fn into_scenario(self, seeds: SubSeeds) -> Scenario {
        let File {
            name,
            description,
            duration,
            step,
            exchange,
            plant,
            controller_impl,
            seed,
            terrain,
            robots,
            robot,
            payload,
            mut imu,
            actuator,
            mut lookahead,
            mut physics,
            start,
            initial_length,
            controller,
            faults,
            path,
            settle,
            settle_tolerance_deg,
            end_after_goal,
            limits,
        } = self;
        if !seeds.physics {
            physics.seed = seed;
        }
        if !seeds.imu {
            imu.seed = derived_imu_seed(seed);
        }
        if !seeds.lookahead {
            lookahead.seed = derived_imu_seed(seed) ^ 0x4c41;
        }
        Scenario {
            notes: Vec::new(),
            name,
            description,
            duration,
            step,
            exchange,
            plant_impl: plant,
            controller_impl,
            seed,
            plant: PlantConfig {
                terrain,
                robots,
                robot,
                payload,
                imu,
                actuator,
                lookahead,
                physics,
                start,
                initial_length,
                faults,
                limits,
            },
            controller,
            path,
            settle,
            settle_tolerance_deg,
            end_after_goal,
            base_dir: None,
            source: String::new(),
            overrides: Vec::new(),
        }
    }
}

/// Parse a scenario text (resolving `extends`, applying `overrides`); not yet validated.
pub(super) fn parse_with(
    text: &str,
    source: &str,
    dir: Option<&Path>,
    overrides: &[(String, String)],
) -> Result<Scenario, Error> {
    let err = |message: String| Error::Scenario {
        source_name: source.to_string(),
        message,
    };
    let table: toml::Table = toml::from_str(text).map_err(|e| err(e.to_string()))?;
    let has_fidelity = table
        .get("physics")
        .and_then(|p| p.as_table())
        .is_some_and(|p| p.contains_key("fidelity"));
    if table.contains_key("extends") || !overrides.is_empty() || has_fidelity {
        let mut merged = resolve_extends(table, source, dir, 0)?;
        for (k, v) in overrides {
            set_dotted(&mut merged, k, v).map_err(|m| err(format!("--set {k}={v}: {m}")))?;
        }
        apply_fidelity(&mut merged).map_err(err)?;
        let seeds = SubSeeds::of(&merged);
        let what = if overrides.is_empty() {
            "`extends`"
        } else {
            "`extends` and --set"
        };
        let given = PhysicsGiven::of(&merged);
        let f: File = toml::Value::Table(merged)
            .try_into()
            .map_err(|e: toml::de::Error| {
                err(format!("{e} (after applying {what}){}", elements(&e, None)))
            })?;
        Ok(given.fill(f.into_scenario(seeds)))
    } else {
        let seeds = SubSeeds::of(&table);
        let given = PhysicsGiven::of(&table);
        // from the text (not the table): serde's errors then carry line and column
        let f: File =
            toml::from_str(text).map_err(|e| err(format!("{e}{}", elements(&e, Some(text)))))?;
        Ok(given.fill(f.into_scenario(seeds)))
    }
}

/// For an array of the wrong length, what its elements are: the key's row of the key reference
/// (docs/scenario-keys.md), found from the error's `in KEY` or, in the file's own `text`, from
/// the line and table the error points at. Empty otherwise.
fn elements(e: &toml::de::Error, text: Option<&str>) -> String {
    let msg = e.message();
    if !msg.contains("expected an array of length") && !msg.contains("expected an array") {
        return String::new();
    }
    let full = e.to_string();
    let key = match (full.split_once("\nin `"), text, e.span()) {
        (Some((_, rest)), _, _) => rest.split('`').next().map(str::to_string),
        (None, Some(t), Some(span)) => {
            let before = &t[..span.start.min(t.len())];
            let line = before.rsplit('\n').next().unwrap_or("");
            let name = line.split('=').next().unwrap_or("").trim();
            let table = before
                .lines()
                .rev()
                .map(str::trim)
                .find(|l| l.starts_with('[') && !l.starts_with("[["))
                .map(|l| l.trim_matches(|c| c == '[' || c == ']').to_string());
            (!name.is_empty()).then(|| match table {
                Some(t) => format!("{t}.{name}"),
                None => name.to_string(),
            })
        }
        _ => None,
    };
    let Some(key) = key else {
        return String::new();
    };
    let row = format!("| `{key}` |");
    include_str!("../../docs/scenario-keys.md")
        .lines()
        .find(|l| l.starts_with(&row))
        .and_then(|l| l.rsplit(" | ").next())
        .map(|m| {
            format!(
                " (`{key}`: {})",
                m.trim_end_matches(" |").trim_end_matches('|').trim()
            )
        })
        .unwrap_or_default()
}

/// The physics presets of `[physics] fidelity` (and `levelsim run --fidelity`): name, physics
/// step \[s\], QuickStep iterations, over-relaxation. Chosen on `levelsim frontier heightmap`
/// (README, "Speed and accuracy").
pub const FIDELITY: [(&str, f64, i64, f64); 3] = {
    let p = plant_ode::config::PRESETS;
    [
        (p[0].0, p[0].1, p[0].2 as i64, p[0].3),
        (p[1].0, p[1].1, p[1].2 as i64, p[1].3),
        (p[2].0, p[2].1, p[2].2 as i64, p[2].3),
    ]
};

/// The preset every scenario gets where it names none (`[physics] fidelity`) and does not set
/// the physics step, iterations or over-relaxation itself.
pub const DEFAULT_FIDELITY: &str = "default";

/// Which of the preset's keys a scenario's `[physics]` table gives itself.
struct PhysicsGiven {
    step: bool,
    iterations: bool,
    sor: bool,
    comm_step: bool,
}

impl PhysicsGiven {
    fn of(t: &toml::Table) -> Self {
        let physics = t.get("physics").and_then(|p| p.as_table());
        let has = |k: &str| physics.is_some_and(|p| p.contains_key(k));
        Self {
            step: has("step"),
            iterations: has("iterations"),
            sor: has("sor"),
            comm_step: t.contains_key("step"),
        }
    }

    /// The [`DEFAULT_FIDELITY`] preset's values where the scenario gave none (a named preset
    /// has already filled them in), the communication step raised to the nearest multiple of
    /// the physics step when the scenario did not set it.
    fn fill(&self, mut s: Scenario) -> Scenario {
        let &(_, step, iterations, sor) = FIDELITY
            .iter()
            .find(|p| p.0 == DEFAULT_FIDELITY)
            .expect("the default preset is in the table");
        let ph = &mut s.plant.physics;
        if !self.step {
            ph.step = step;
        }
        if !self.iterations {
            ph.iterations = iterations as i32;
        }
        if !self.sor {
            ph.sor = sor;
        }
        // (only a valid communication step is raised: a bad one is left for the range check)
        let h = ph.step;
        let k = (s.step / h).round().max(1.0);
        if (!self.comm_step || !self.step)
            && s.step >= super::check::STEP_RANGE.0
            && s.step <= super::check::STEP_RANGE.1
            && (k * h - s.step).abs() > 1e-9 * s.step.max(1.0)
        {
            if self.comm_step {
                s.notes.push(format!(
                    "step = {} s runs as {} s: the communication step is raised to a multiple of the physics step {h} s (physics.fidelity = \"{DEFAULT_FIDELITY}\", which the scenario names no physics.step to replace); set physics.step to keep it",
                    s.step,
                    k * h
                ));
            }
            s.step = k * h;
        }
        s
    }
}

/// Replace `[physics] fidelity` by its preset's `step`, `iterations` and `sor` where the
/// scenario does not give them itself; the communication step is then raised to the nearest
/// multiple of the physics step if it is not one.
fn apply_fidelity(t: &mut toml::Table) -> Result<(), String> {
    let Some(physics) = t.get_mut("physics").and_then(|p| p.as_table_mut()) else {
        return Ok(());
    };
    let Some(f) = physics.remove("fidelity") else {
        return Ok(());
    };
    let name = f.as_str().ok_or("physics.fidelity: must be a string")?;
    let &(_, step, iterations, sor) = FIDELITY.iter().find(|p| p.0 == name).ok_or_else(|| {
        format!(
            "physics.fidelity: `{name}` is not a preset ({})",
            FIDELITY.map(|p| p.0).join(", ")
        )
    })?;
    physics.entry("step").or_insert(toml::Value::Float(step));
    physics
        .entry("iterations")
        .or_insert(toml::Value::Integer(iterations));
    physics.entry("sor").or_insert(toml::Value::Float(sor));
    let h = physics
        .get("step")
        .and_then(|v| v.as_float())
        .unwrap_or(step);
    let comm = t
        .get("step")
        .and_then(|v| v.as_float())
        .unwrap_or_else(default_step);
    let k = (comm / h).round().max(1.0);
    if (k * h - comm).abs() > 1e-9 * comm.max(1.0) {
        t.insert("step".into(), toml::Value::Float(k * h));
    }
    Ok(())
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

/// The most parts a dotted override key may have (`--set`, Python's overrides).
pub const MAX_KEY_PARTS: usize = 16;
/// The longest override key \[characters\].
pub const MAX_KEY_LEN: usize = 256;
/// The deepest an override value may nest arrays and inline tables.
pub const MAX_VALUE_DEPTH: usize = 16;

/// How deep `value` (TOML text) nests `[` and `{`, outside strings (an upper bound: quotes
/// are not unescaped, so a bracket in an odd string may count).
fn nesting(value: &str) -> usize {
    let (mut depth, mut most, mut quote) = (0usize, 0usize, None::<char>);
    for c in value.chars() {
        match (quote, c) {
            (Some(q), c) if c == q => quote = None,
            (Some(_), _) => {}
            (None, '"' | '\'') => quote = Some(c),
            (None, '[' | '{') => {
                depth += 1;
                most = most.max(depth);
            }
            (None, ']' | '}') => depth = depth.saturating_sub(1),
            _ => {}
        }
    }
    most
}

/// Set the dotted `key` (`controller.gain`, `terrain.kind`) of `table` to the TOML value in
/// `value` (`0.4`, `true`, `[1.0, 2.0]`; anything else is taken as a string). Tables on the way
/// are created; a key whose parent is not a table is an error.
pub fn set_dotted(table: &mut toml::Table, key: &str, value: &str) -> Result<(), String> {
    if key.is_empty() || key.split('.').any(str::is_empty) {
        return Err("the key must be dotted names, like controller.gain".into());
    }
    // bounded before anything is built: a key of thousands of parts (or a value nested
    // thousands deep) would build tables that deep, and dropping them overflows the stack
    let parts = key.split('.').count();
    if parts > MAX_KEY_PARTS || key.len() > MAX_KEY_LEN {
        return Err(format!(
            "the key has {parts} parts and {} characters: at most {MAX_KEY_PARTS} parts and {MAX_KEY_LEN} characters (scenario keys are at most 4 deep)",
            key.len()
        ));
    }
    let depth = nesting(value);
    if depth > MAX_VALUE_DEPTH {
        return Err(format!(
            "the value nests {depth} arrays or tables deep: at most {MAX_VALUE_DEPTH}"
        ));
    }
    let parsed: toml::Value = toml::from_str::<toml::Table>(&format!("v = {value}"))
        .ok()
        .and_then(|mut t| t.remove("v"))
        .unwrap_or_else(|| toml::Value::String(value.to_string()));
    let parts: Vec<&str> = key.split('.').collect();
    let mut cur = table;
    for p in &parts[..parts.len() - 1] {
        cur = cur
            .entry(p.to_string())
            .or_insert_with(|| toml::Value::Table(Default::default()))
            .as_table_mut()
            .ok_or_else(|| format!("`{p}` is not a table"))?;
    }
    cur.insert(parts[parts.len() - 1].to_string(), parsed);
    Ok(())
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
            let t = super::read_file(&p, "the `extends` target")
                .map_err(|e| err(format!("extends: `{name}`: {e}")))?;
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

/// Merge `over` into `into` key by key; a table whose `kind` changes is replaced whole (its
/// other keys belong to the old kind).
fn merge(into: &mut toml::Table, over: toml::Table) {
    for (k, v) in over {
        match (into.get_mut(&k), v) {
            (Some(toml::Value::Table(a)), toml::Value::Table(b))
                if b.get("kind").is_none_or(|kind| a.get("kind") == Some(kind)) =>
            {
                merge(a, b)
            }
            (_, v) => {
                into.insert(k, v);
            }
        }
    }
}

/// Line and column (1-based) of the key of `field` (`payload.mass`, `robots[2]`, `imu.rate`,
/// `plant configuration: robots`) in a TOML text, if it is written there.
pub(crate) fn locate(text: &str, field: &str) -> Option<(usize, usize)> {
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

    /// The key reference's top level ([`super::super::reference::TOP_LEVEL`]) is `File`'s
    /// fields but the tables, and its defaults are `File`'s.
    #[test]
    fn the_key_references_top_level_is_the_files() {
        let f: File = toml::from_str(
            "name = \"x\"\nduration = 1.0\nrobots = []\n[terrain]\nkind = \"flat\"\n",
        )
        .unwrap();
        let v = serde_json::to_value(&f).unwrap();
        let tables = [
            "terrain",
            "robot",
            "payload",
            "imu",
            "actuator",
            "lookahead",
            "physics",
            "controller",
            "faults",
            "path",
            "limits",
        ];
        let fields: Vec<&str> = v
            .as_object()
            .unwrap()
            .keys()
            .map(String::as_str)
            .filter(|k| !tables.contains(k))
            .collect();
        let mut want: Vec<&str> = super::super::reference::TOP_LEVEL
            .iter()
            .map(|k| k.0)
            .collect();
        let mut got = fields.clone();
        want.sort();
        got.sort();
        assert_eq!(got, want, "File's top-level fields");
        for (k, d) in super::super::reference::TOP_LEVEL {
            if let Some(d) = d {
                assert_eq!(
                    &super::super::reference::compact(&v[k]),
                    d,
                    "the default of `{k}`"
                );
            }
        }
        assert_eq!(v.as_object().unwrap().len(), fields.len() + tables.len());
    }
}
