//! `run.mcap` for Foxglove (and any MCAP reader): JSON-encoded messages with Foxglove's schema
//! names, so Foxglove's 3D panel draws the scene and its Plot panel plots any signal.
//!
//! - `/tf` (`foxglove.FrameTransform`): `world` -> `payload`, `world` -> `robot{i}`,
//!   `robot{i}` -> `robot{i}/plate` (the piston's length), every [`INTERVAL_S`] and at the end.
//!   A chassis' height is not a plant output: it is placed on the terrain under its centre
//!   (wheel radius plus half the chassis above the ground).
//! - `/scene` (`foxglove.SceneUpdate`), once at t = 0, every entity frame-locked to its frame:
//!   the terrain as triangles coloured by height, each robot's chassis, its piston and plate,
//!   and the payload.
//! - `/signals` (`levelsim.Signals`): one object per [`INTERVAL_S`] with every `run.csv`
//!   column by name (Foxglove plots `/signals.payload_roll_deg`).
//!
//! Times are the simulated time (ns from 0).

use crate::Error;
use crate::scenario::Scenario;
use crate::sim::Row;
use nalgebra::UnitQuaternion;
use plant_ode::Ground;
use serde_json::{Value, json};
use std::collections::BTreeMap;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

/// Time between two samples written \[s\] (20 Hz; the last row is always written).
pub const INTERVAL_S: f64 = 0.05;
/// Terrain cells per side at most in the scene (the heightfield is resampled).
const TERRAIN_CELLS: usize = 120;

const SCHEMA_TRANSFORM: &str = r#"{"title":"foxglove.FrameTransform","type":"object","properties":{"timestamp":{"type":"object","properties":{"sec":{"type":"integer"},"nsec":{"type":"integer"}}},"parent_frame_id":{"type":"string"},"child_frame_id":{"type":"string"},"translation":{"type":"object","properties":{"x":{"type":"number"},"y":{"type":"number"},"z":{"type":"number"}}},"rotation":{"type":"object","properties":{"x":{"type":"number"},"y":{"type":"number"},"z":{"type":"number"},"w":{"type":"number"}}}}}"#;

const SCHEMA_SCENE: &str = r#"{"title":"foxglove.SceneUpdate","type":"object","properties":{"deletions":{"type":"array","items":{"type":"object"}},"entities":{"type":"array","items":{"type":"object","properties":{"timestamp":{"type":"object","properties":{"sec":{"type":"integer"},"nsec":{"type":"integer"}}},"frame_id":{"type":"string"},"id":{"type":"string"},"lifetime":{"type":"object","properties":{"sec":{"type":"integer"},"nsec":{"type":"integer"}}},"frame_locked":{"type":"boolean"},"metadata":{"type":"array","items":{"type":"object"}},"cubes":{"type":"array","items":{"type":"object","properties":{"pose":{"type":"object"},"size":{"type":"object"},"color":{"type":"object"}}}},"triangles":{"type":"array","items":{"type":"object","properties":{"pose":{"type":"object"},"points":{"type":"array","items":{"type":"object"}},"color":{"type":"object"},"colors":{"type":"array","items":{"type":"object"}},"indices":{"type":"array","items":{"type":"integer"}}}}}}}}}}"#;

/// The run's MCAP file being written.
pub struct McapWriter {
    w: mcap::Writer<BufWriter<std::fs::File>>,
    path: PathBuf,
    tf: u16,
    signals: u16,
    seq: u32,
    next_t: f64,
    columns: Vec<String>,
    values: Vec<f64>,
    ground: Option<Ground>,
    /// The robots' geometry (chassis and plate heights).
    robot: plant_ode::RobotSpec,
    messages: u64,
}

fn stamp(t: f64) -> Value {
    let ns = (t.max(0.0) * 1e9).round() as u64;
    json!({"sec": ns / 1_000_000_000, "nsec": ns % 1_000_000_000})
}

fn pose(x: f64, y: f64, z: f64) -> Value {
    json!({"position": {"x": x, "y": y, "z": z}, "orientation": {"x": 0.0, "y": 0.0, "z": 0.0, "w": 1.0}})
}

fn colour(r: f64, g: f64, b: f64) -> Value {
    json!({"r": r, "g": g, "b": b, "a": 1.0})
}

fn cube(x: f64, y: f64, z: f64, size: [f64; 3], c: Value) -> Value {
    json!({"pose": pose(x, y, z), "size": {"x": size[0], "y": size[1], "z": size[2]}, "color": c})
}

impl McapWriter {
    /// Create `path` for `scenario` (its terrain `ground`, if built) and write the scene.
    pub fn create(
        path: &Path,
        scenario: &Scenario,
        ground: Option<Ground>,
        columns: Vec<String>,
    ) -> Result<Self, Error> {
        let err = |e: mcap::McapError| Error::Invalid(format!("{}: {e}", path.display()));
        let file = std::fs::File::create(path).map_err(|e| Error::io(path, e))?;
        let mut w = mcap::Writer::new(BufWriter::new(file)).map_err(err)?;
        let none = BTreeMap::new();
        let s_tf = w
            .add_schema(
                "foxglove.FrameTransform",
                "jsonschema",
                SCHEMA_TRANSFORM.as_bytes(),
            )
            .map_err(err)?;
        let s_scene = w
            .add_schema(
                "foxglove.SceneUpdate",
                "jsonschema",
                SCHEMA_SCENE.as_bytes(),
            )
            .map_err(err)?;
        let props: serde_json::Map<String, Value> = columns
            .iter()
            .map(|c| (c.clone(), json!({"type": "number"})))
            .collect();
        let signals_schema =
            json!({"title": "levelsim.Signals", "type": "object", "properties": props});
        let s_sig = w
            .add_schema(
                "levelsim.Signals",
                "jsonschema",
                signals_schema.to_string().as_bytes(),
            )
            .map_err(err)?;
        let tf = w.add_channel(s_tf, "/tf", "json", &none).map_err(err)?;
        let scene = w
            .add_channel(s_scene, "/scene", "json", &none)
            .map_err(err)?;
        let signals = w
            .add_channel(s_sig, "/signals", "json", &none)
            .map_err(err)?;
        let mut me = Self {
            w,
            path: path.to_path_buf(),
            tf,
            signals,
            seq: 0,
            next_t: 0.0,
            values: Vec::with_capacity(columns.len()),
            columns,
            ground,
            robot: scenario.plant.robot.clone(),
            messages: 0,
        };
        let entities = me.scene(scenario);
        me.write(scene, 0.0, &json!({"deletions": [], "entities": entities}))?;
        Ok(me)
    }

    fn write(&mut self, channel: u16, t: f64, msg: &Value) -> Result<(), Error> {
        let ns = (t.max(0.0) * 1e9).round() as u64;
        self.seq += 1;
        self.w
            .write_to_known_channel(
                &mcap::records::MessageHeader {
                    channel_id: channel,
                    sequence: self.seq,
                    log_time: ns,
                    publish_time: ns,
                },
                msg.to_string().as_bytes(),
            )
            .map_err(|e| Error::Invalid(format!("{}: {e}", self.path.display())))?;
        self.messages += 1;
        Ok(())
    }

    /// The scene's entities (terrain, robots, pistons, plates, payload).
    fn scene(&self, s: &Scenario) -> Vec<Value> {
        let rb = &s.plant.robot;
        let lock = |id: &str, frame: &str, body: Value| {
            let mut e = json!({"timestamp": stamp(0.0), "frame_id": frame, "id": id,
                "lifetime": {"sec": 0, "nsec": 0}, "frame_locked": true, "metadata": []});
            if let (Value::Object(e), Value::Object(b)) = (&mut e, body) {
                e.extend(b);
            }
            e
        };
        let mut v = Vec::new();
        if let Some(t) = self.terrain() {
            v.push(lock("terrain", "world", json!({"triangles": [t]})));
        }
        for i in 1..=s.robots().len() {
            let blue = colour(0.15, 0.35, 0.75);
            v.push(lock(
                &format!("robot{i}"),
                &format!("robot{i}"),
                json!({"cubes": [cube(0.0, 0.0, 0.0, rb.chassis, blue)]}),
            ));
            // the plate, and the piston rod under it (its full length: it slides into the
            // chassis as the piston retracts)
            let rod = rb.stroke + 0.05;
            v.push(lock(
                &format!("robot{i}/plate"),
                &format!("robot{i}/plate"),
                json!({"cubes": [
                    cube(0.0, 0.0, 0.0, [rb.plate[0], rb.plate[0], rb.plate[1]], colour(0.3, 0.3, 0.3)),
                    cube(0.0, 0.0, -rb.plate[1] / 2.0 - rod / 2.0, [0.04, 0.04, rod], colour(0.75, 0.75, 0.78)),
                ]}),
            ));
        }
        v.push(lock(
            "payload",
            "payload",
            json!({"cubes": [cube(0.0, 0.0, 0.0, s.plant.payload.size, colour(0.95, 0.55, 0.1))]}),
        ));
        v
    }

    /// The terrain as a triangle list over its grid (resampled to at most TERRAIN_CELLS per
    /// side), or a 12 x 12 m patch of a plane; coloured by height.
    fn terrain(&self) -> Option<Value> {
        let g = self.ground.as_ref()?;
        let (x0, y0, sx, sy) = match g {
            Ground::Grid(gr) => (
                gr.x0,
                gr.y0,
                gr.dx * (gr.nx - 1) as f64,
                gr.dy * (gr.ny - 1) as f64,
            ),
            _ => (-6.0, -6.0, 12.0, 12.0),
        };
        let k = TERRAIN_CELLS;
        let (nx, ny) = if sx >= sy {
            (k, ((k as f64 * sy / sx).round() as usize).max(1))
        } else {
            (((k as f64 * sx / sy).round() as usize).max(1), k)
        };
        let h: Vec<f64> = (0..=ny)
            .flat_map(|j| {
                (0..=nx).map(move |i| {
                    (
                        x0 + sx * i as f64 / nx as f64,
                        y0 + sy * j as f64 / ny as f64,
                    )
                })
            })
            .map(|(x, y)| g.height(x, y))
            .collect();
        let (lo, hi) = h
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &z| {
                (a.min(z), b.max(z))
            });
        let span = (hi - lo).max(1e-9);
        let mut points = Vec::with_capacity((nx + 1) * (ny + 1));
        let mut colors = Vec::with_capacity(points.capacity());
        for j in 0..=ny {
            for i in 0..=nx {
                let z = h[j * (nx + 1) + i];
                points.push(json!({"x": x0 + sx * i as f64 / nx as f64, "y": y0 + sy * j as f64 / ny as f64, "z": z}));
                let u = (z - lo) / span;
                colors.push(colour(0.15 + 0.7 * u, 0.37 + 0.45 * u, 0.25 + 0.45 * u));
            }
        }
        let mut indices = Vec::with_capacity(6 * nx * ny);
        for j in 0..ny {
            for i in 0..nx {
                let a = (j * (nx + 1) + i) as u64;
                let b = a + 1;
                let c = a + (nx + 1) as u64;
                let d = c + 1;
                indices.extend([a, b, d, a, d, c]);
            }
        }
        Some(
            json!({"pose": pose(0.0, 0.0, 0.0), "points": points, "color": colour(0.5, 0.6, 0.4),
            "colors": colors, "indices": indices}),
        )
    }

    /// Add a row (written every INTERVAL_S and when `last`).
    pub fn row(&mut self, r: &Row<'_>, last: bool) -> Result<(), Error> {
        if r.time + 1e-9 < self.next_t && !last {
            return Ok(());
        }
        self.next_t = (r.time / INTERVAL_S + 1e-9).floor() * INTERVAL_S + INTERVAL_S;
        let t = r.time;
        let p = &r.plant;
        let q =
            UnitQuaternion::from_euler_angles(p.payload_rpy.0, p.payload_rpy.1, p.payload_rpy.2);
        let tf = |parent: &str, child: &str, xyz: [f64; 3], q: &UnitQuaternion<f64>| {
            json!({"timestamp": stamp(t), "parent_frame_id": parent, "child_frame_id": child,
                "translation": {"x": xyz[0], "y": xyz[1], "z": xyz[2]},
                "rotation": {"x": q.i, "y": q.j, "z": q.k, "w": q.w}})
        };
        let payload = tf("world", "payload", p.payload_pos, &q);
        self.write(self.tf, t, &payload)?;
        for (i, rb) in p.robots.iter().enumerate() {
            let z = self.ground.as_ref().map_or(0.0, |g| g.height(rb.x, rb.y))
                + self.robot.chassis_centre_height();
            let q = UnitQuaternion::from_euler_angles(rb.roll, rb.pitch, rb.yaw);
            let name = format!("robot{}", i + 1);
            let m = tf("world", &name, [rb.x, rb.y, z], &q);
            self.write(self.tf, t, &m)?;
            let m = tf(
                &name,
                &format!("{name}/plate"),
                [
                    0.0,
                    0.0,
                    self.robot.plate_centre_above_chassis(rb.piston_length),
                ],
                &UnitQuaternion::identity(),
            );
            self.write(self.tf, t, &m)?;
        }
        crate::output::csv::row_values(r, &mut self.values);
        let obj: serde_json::Map<String, Value> = self
            .columns
            .iter()
            .zip(&self.values)
            .map(|(c, v)| (c.clone(), json!(v)))
            .collect();
        self.write(self.signals, t, &Value::Object(obj))
    }

    /// Write the summary and close the file; returns the number of messages.
    pub fn finish(&mut self) -> Result<u64, Error> {
        self.w
            .finish()
            .map_err(|e| Error::Invalid(format!("{}: {e}", self.path.display())))?;
        Ok(self.messages)
    }
}
