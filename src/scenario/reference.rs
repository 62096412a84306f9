//! Every key a scenario file takes, from the code's own types: the tables' keys with their
//! defaults (each table's `Default`, serialised), the top-level keys (the file type's fields)
//! and every terrain kind's keys. `levelsim scenarios --keys` prints them; the book's key
//! reference (docs/scenario-keys.md) is checked against them, so a key added to the code
//! without its row fails a test (`tests/scenario_reference.rs`).

use super::ControllerSpec;
use plant_ode::config::{FaultSpec, ImuSpec, LookaheadSpec, PayloadSpec, PhysicsSpec, RobotSpec};
use serde_json::Value;

/// One key: its dotted name and its default (compact JSON: `0.05`, `[0.0, 0.0]`, `true`,
/// `"ray"`; `None`: no default, the file must give it, or it depends on other keys).
#[derive(Debug, Clone, PartialEq)]
pub struct Key {
    /// Dotted name (`robot.stage_travel`, `terrain.amplitude`).
    pub key: String,
    /// The default, as compact JSON.
    pub default: Option<String>,
}

/// The top-level keys, with their defaults (`None`: required). `File` (the type serde reads a
/// file into) has exactly these fields and the tables below; `extends` is read before it.
pub const TOP_LEVEL: [(&str, Option<&str>); 14] = [
    ("name", None),
    ("description", Some("\"\"")),
    ("duration", None),
    ("step", Some("0.001")),
    ("exchange", Some("\"gauss-seidel\"")),
    ("plant", Some("\"native\"")),
    ("controller_impl", Some("\"fmu\"")),
    ("seed", Some("1")),
    ("robots", None),
    ("start", Some("[0.0, 0.0, 0.0]")),
    ("initial_length", Some("0.0")),
    ("settle", Some("1.0")),
    ("settle_tolerance_deg", Some("0.25")),
    ("end_after_goal", None),
];

/// The tables with a default each (`[robot]`, ...), their names and default values.
fn tables() -> Vec<(&'static str, Value)> {
    let v = |x: Result<Value, serde_json::Error>| x.expect("a spec serialises");
    vec![
        ("robot", v(serde_json::to_value(RobotSpec::default()))),
        ("payload", v(serde_json::to_value(PayloadSpec::default()))),
        ("imu", v(serde_json::to_value(ImuSpec::default()))),
        (
            "actuator",
            v(serde_json::to_value(plant_ode::ActuatorSpec::default())),
        ),
        (
            "lookahead",
            v(serde_json::to_value(LookaheadSpec::default())),
        ),
        ("physics", v(serde_json::to_value(PhysicsSpec::default()))),
        (
            "controller",
            v(serde_json::to_value(ControllerSpec::default())),
        ),
        ("path", v(serde_json::to_value(super::PathSpec::default()))),
        ("faults", v(serde_json::to_value(FaultSpec::default()))),
        (
            "limits",
            v(serde_json::to_value(plant_ode::Limits::default())),
        ),
    ]
}

/// A minimal `[terrain]` of every kind, for its keys.
const TERRAIN_SNIPPETS: [&str; TERRAIN_KINDS] = [
    "kind = \"flat\"",
    "kind = \"tilted\"\nroll_deg = 0.0\npitch_deg = 0.0",
    "kind = \"planks\"\nplanks = []",
    "kind = \"procedural\"\nsize_x = 4.0\nsize_y = 4.0\namplitude = 0.01\nwavelength = 2.0",
    "kind = \"png\"\npath = \"x.png\"\nsize_x = 4.0\nsize_y = 4.0\nheight = 0.1",
    "kind = \"geotiff\"\npath = \"x.tif\"",
    "kind = \"fractal\"\nsize_x = 4.0\nsize_y = 4.0\nrms = 0.01\ncorrelation_length = 1.0",
    "kind = \"iso8608\"\nsize_x = 4.0\nsize_y = 4.0\nclass = \"C\"",
    "kind = \"slope\"\ngrade_deg = 5.0",
];

/// The terrain kinds: a new one is a compile error in [`kind_index`] until it has a snippet.
const TERRAIN_KINDS: usize = 9;

/// Which of [`TERRAIN_SNIPPETS`] `t` is of (every kind once: the match is exhaustive).
fn kind_index(t: &plant_ode::Terrain) -> usize {
    use plant_ode::Terrain as T;
    match t {
        T::Flat => 0,
        T::Tilted { .. } => 1,
        T::Planks { .. } => 2,
        T::Procedural { .. } => 3,
        T::Png { .. } => 4,
        T::Geotiff { .. } => 5,
        T::Fractal { .. } => 6,
        T::Iso8608 { .. } => 7,
        T::Slope { .. } => 8,
    }
}

fn flatten(prefix: &str, v: &Value, out: &mut Vec<Key>) {
    match v {
        Value::Object(m) if !m.is_empty() => {
            for (k, x) in m {
                flatten(&format!("{prefix}.{k}"), x, out);
            }
        }
        Value::Null => out.push(Key {
            key: prefix.to_string(),
            default: None,
        }),
        x => out.push(Key {
            key: prefix.to_string(),
            default: Some(compact(x)),
        }),
    }
}

/// `x` as compact JSON with a space after each comma (`[0.05, 0.05]`).
pub fn compact(x: &Value) -> String {
    match x {
        Value::Array(a) => format!("[{}]", a.iter().map(compact).collect::<Vec<_>>().join(", ")),
        Value::Object(m) if m.is_empty() => "{}".into(),
        Value::Number(n) if n.is_f64() => {
            let f = n.as_f64().unwrap_or(f64::NAN);
            if f.fract() == 0.0 && f.abs() < 1e15 {
                format!("{f:.1}")
            } else {
                format!("{f}")
            }
        }
        x => x.to_string(),
    }
}

/// Every key of the scenario file: the top level, each table's (with defaults), and each
/// terrain kind's (`terrain.KEY`, the defaults of its optional keys; the ones a kind needs
/// have `None`).
pub fn keys() -> Vec<Key> {
    let mut out: Vec<Key> = TOP_LEVEL
        .iter()
        .map(|(k, d)| Key {
            key: (*k).to_string(),
            default: d.map(str::to_string),
        })
        .collect();
    out.push(Key {
        key: "extends".into(),
        default: None,
    });
    for (table, v) in tables() {
        flatten(table, &v, &mut out);
    }
    // terrain: the union of every kind's keys, each once
    let mut seen = std::collections::BTreeSet::new();
    for (k, s) in TERRAIN_SNIPPETS.iter().enumerate() {
        let t: toml::Table = toml::from_str(s).expect("a snippet");
        let spec: plant_ode::TerrainSpec =
            toml::from_str(s).unwrap_or_else(|e| panic!("terrain snippet {s}: {e}"));
        assert_eq!(
            kind_index(&spec.kind),
            k,
            "TERRAIN_SNIPPETS in kind_index's order"
        );
        let v = serde_json::to_value(&spec).expect("a terrain serialises");
        if let Value::Object(m) = v {
            for (k, x) in m {
                if seen.insert(k.clone()) {
                    out.push(Key {
                        key: format!("terrain.{k}"),
                        // a key the snippet gave is one the kind needs; the rest defaulted
                        default: (!t.contains_key(&k)).then(|| compact(&x)),
                    });
                }
            }
        }
    }
    for k in ["features", "features_area"] {
        out.push(Key {
            key: format!("terrain.{k}"),
            default: None,
        });
    }
    out
}
