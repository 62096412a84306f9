//! `TransportPlant`: the ODE world behind FMI variables, exported through the `fmu` layer.
//!
//! The number of robots fixes the variable table, so an FMU is exported for one configuration:
//! `resources/plant.toml` (a [`PlantConfig`]). The String parameter `scenario` may name another
//! configuration with the same number of robots: a file in `resources/scenarios/<name>.toml`
//! (built-ins are shipped there), or a path (absolute, or relative to `resources/`).
//!
//! Variables (i = 1..N, structured naming): inputs `robot[i].piston_force` [N, + extends],
//! `robot[i].v` [m/s], `robot[i].omega` [rad/s]; outputs `payload_roll`, `payload_pitch` [rad,
//! the IMU's held samples], `payload_imu_yaw` [rad], `payload_roll_rate`, `payload_pitch_rate`,
//! `payload_yaw_rate` [rad/s, body rates, held], `payload_true_roll`, `payload_true_pitch`, `payload_yaw` [rad],
//! `payload_x`, `payload_y`, `payload_z` [m], `robot[i].piston_length` [m],
//! `robot[i].piston_velocity` [m/s], `robot[i].x`, `robot[i].y` [m], `robot[i].yaw`,
//! `robot[i].roll`, `robot[i].pitch` [rad].

use crate::{Plant, PlantConfig};
use fmu::bytes::{Reader, Writer};
use fmu::{
    Error, Log, Model, ModelError, ModelMeta, RealVar, Spec, StepOutcome, Store, StringVar,
    VarTable,
};
use std::path::{Path, PathBuf};

/// Configuration read at instantiation.
#[derive(Debug, Clone)]
pub struct Config {
    /// The default plant.
    pub plant: PlantConfig,
    /// The unpacked `resources/` folder.
    pub resources: Option<PathBuf>,
}

#[derive(Debug, Clone)]
struct RobotVars {
    force: RealVar,
    v: RealVar,
    omega: RealVar,
    length: RealVar,
    velocity: RealVar,
    x: RealVar,
    y: RealVar,
    yaw: RealVar,
    roll: RealVar,
    pitch: RealVar,
}

#[derive(Debug, Clone)]
struct Vars {
    scenario: StringVar,
    roll: RealVar,
    pitch: RealVar,
    imu_yaw: RealVar,
    roll_rate: RealVar,
    pitch_rate: RealVar,
    yaw_rate: RealVar,
    true_roll: RealVar,
    true_pitch: RealVar,
    yaw: RealVar,
    px: RealVar,
    py: RealVar,
    pz: RealVar,
    robots: Vec<RobotVars>,
}

fn build(t: &mut VarTable, n: usize) -> Result<Vars, Error> {
    let f = (None, None);
    let scenario = t.string("scenario", Spec::PARAMETER, "", "Plant configuration: \"\" = resources/plant.toml; a name in resources/scenarios/; or a .toml path (same robot count)")?;
    let mut robots = Vec::new();
    for i in 1..=n {
        let p = |s: &str| format!("robot[{i}].{s}");
        robots.push(RobotVars {
            force: t.real(
                &p("piston_force"),
                Spec::INPUT,
                0.0,
                Some("N"),
                f,
                "Piston force, positive extends",
            )?,
            v: t.real(
                &p("v"),
                Spec::INPUT,
                0.0,
                Some("m/s"),
                f,
                "Body speed command (skid steer)",
            )?,
            omega: t.real(
                &p("omega"),
                Spec::INPUT,
                0.0,
                Some("rad/s"),
                f,
                "Yaw rate command (skid steer)",
            )?,
            length: t.real(
                &p("piston_length"),
                Spec::OUTPUT,
                0.0,
                Some("m"),
                f,
                "Piston length",
            )?,
            velocity: t.real(
                &p("piston_velocity"),
                Spec::OUTPUT,
                0.0,
                Some("m/s"),
                f,
                "Piston velocity, positive extending",
            )?,
            x: t.real(&p("x"), Spec::OUTPUT, 0.0, Some("m"), f, "Chassis x")?,
            y: t.real(&p("y"), Spec::OUTPUT, 0.0, Some("m"), f, "Chassis y")?,
            yaw: t.real(&p("yaw"), Spec::OUTPUT, 0.0, Some("rad"), f, "Chassis yaw")?,
            roll: t.real(
                &p("roll"),
                Spec::OUTPUT,
                0.0,
                Some("rad"),
                f,
                "Chassis roll (REP-103, ZYX)",
            )?,
            pitch: t.real(
                &p("pitch"),
                Spec::OUTPUT,
                0.0,
                Some("rad"),
                f,
                "Chassis pitch (REP-103, ZYX)",
            )?,
        });
    }
    Ok(Vars {
        scenario,
        roll: t.real(
            "payload_roll",
            Spec::OUTPUT,
            0.0,
            Some("rad"),
            f,
            "IMU roll of the payload (held sample)",
        )?,
        pitch: t.real(
            "payload_pitch",
            Spec::OUTPUT,
            0.0,
            Some("rad"),
            f,
            "IMU pitch of the payload (held sample)",
        )?,
        imu_yaw: t.real(
            "payload_imu_yaw",
            Spec::OUTPUT,
            0.0,
            Some("rad"),
            f,
            "IMU yaw of the payload (held sample)",
        )?,
        roll_rate: t.real(
            "payload_roll_rate",
            Spec::OUTPUT,
            0.0,
            Some("rad/s"),
            f,
            "IMU rate about the payload's x axis (held sample)",
        )?,
        pitch_rate: t.real(
            "payload_pitch_rate",
            Spec::OUTPUT,
            0.0,
            Some("rad/s"),
            f,
            "IMU rate about the payload's y axis (held sample)",
        )?,
        yaw_rate: t.real(
            "payload_yaw_rate",
            Spec::OUTPUT,
            0.0,
            Some("rad/s"),
            f,
            "IMU rate about the payload's z axis (held sample)",
        )?,
        true_roll: t.real(
            "payload_true_roll",
            Spec::OUTPUT,
            0.0,
            Some("rad"),
            f,
            "True payload roll",
        )?,
        true_pitch: t.real(
            "payload_true_pitch",
            Spec::OUTPUT,
            0.0,
            Some("rad"),
            f,
            "True payload pitch",
        )?,
        yaw: t.real(
            "payload_yaw",
            Spec::OUTPUT,
            0.0,
            Some("rad"),
            f,
            "True payload yaw",
        )?,
        px: t.real(
            "payload_x",
            Spec::OUTPUT,
            0.0,
            Some("m"),
            f,
            "Payload centre x",
        )?,
        py: t.real(
            "payload_y",
            Spec::OUTPUT,
            0.0,
            Some("m"),
            f,
            "Payload centre y",
        )?,
        pz: t.real(
            "payload_z",
            Spec::OUTPUT,
            0.0,
            Some("m"),
            f,
            "Payload centre z",
        )?,
        robots,
    })
}

/// The model behind `TransportPlant.fmu`.
pub struct TransportPlant {
    cfg: Config,
    v: Vars,
    plant: Option<Plant>,
    scenario: String,
}

/// Parse a plant configuration file.
pub fn read_config(path: &Path) -> Result<PlantConfig, String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
    toml::from_str(&text).map_err(|e| format!("{}: {e}", path.display()))
}

impl TransportPlant {
    fn write_outputs(&self, s: &mut Store) {
        let Some(p) = &self.plant else { return };
        let v = &self.v;
        let (r, q) = p.imu();
        s.set_real(v.roll, r);
        s.set_real(v.pitch, q);
        let [iy, wr, wp, wy] = p.imu_yaw_and_rates();
        s.set_real(v.imu_yaw, iy);
        s.set_real(v.roll_rate, wr);
        s.set_real(v.pitch_rate, wp);
        s.set_real(v.yaw_rate, wy);
        let (tr, tp, ty) = p.payload_orientation();
        s.set_real(v.true_roll, tr);
        s.set_real(v.true_pitch, tp);
        s.set_real(v.yaw, ty);
        let pos = p.payload_position();
        s.set_real(v.px, pos[0]);
        s.set_real(v.py, pos[1]);
        s.set_real(v.pz, pos[2]);
        for (i, rv) in v.robots.iter().enumerate() {
            let r = p.robot(i);
            s.set_real(rv.length, r.piston_length);
            s.set_real(rv.velocity, r.piston_velocity);
            s.set_real(rv.x, r.x);
            s.set_real(rv.y, r.y);
            s.set_real(rv.yaw, r.yaw);
            s.set_real(rv.roll, r.roll);
            s.set_real(rv.pitch, r.pitch);
        }
    }

    fn resolve(&self, name: &str) -> Result<PlantConfig, String> {
        if name.is_empty() {
            return Ok(self.cfg.plant.clone());
        }
        let res = self.cfg.resources.clone().unwrap_or_default();
        let named = res.join("scenarios").join(format!("{name}.toml"));
        let path = if named.is_file() {
            named
        } else if Path::new(name).is_absolute() {
            PathBuf::from(name)
        } else {
            res.join(name)
        };
        read_config(&path)
    }
}

impl Model for TransportPlant {
    const IDENTIFIER: &'static str = "TransportPlant";
    type Config = Config;

    fn config(resources: Option<&Path>) -> Result<Config, ModelError> {
        let res = resources.ok_or_else(|| {
            ModelError::Error("no resource location: resources/plant.toml is needed".into())
        })?;
        let plant = read_config(&res.join("plant.toml")).map_err(ModelError::Error)?;
        Ok(Config {
            plant,
            resources: Some(res.to_path_buf()),
        })
    }

    fn meta(c: &Config) -> ModelMeta {
        ModelMeta {
            model_name: "TransportPlant".into(),
            description: format!(
                "ODE world of the payload-leveling experiment: {} skid-steer robots with pistons and ball-jointed plates carrying a rigid payload; IMU on the payload",
                c.plant.robots.len()
            ),
            default_step: c.plant.physics.step,
            default_stop: 60.0,
        }
    }

    fn table(c: &Config) -> Result<VarTable, Error> {
        let mut t = VarTable::new();
        build(&mut t, c.plant.robots.len())?;
        Ok(t)
    }

    fn new(c: &Config, _t: &VarTable) -> Result<Self, ModelError> {
        let mut t = VarTable::new();
        let v =
            build(&mut t, c.plant.robots.len()).map_err(|e| ModelError::Error(e.to_string()))?;
        Ok(Self {
            cfg: c.clone(),
            v,
            plant: None,
            scenario: String::new(),
        })
    }

    fn initialize(
        &mut self,
        s: &mut Store,
        _time: f64,
        _log: &mut dyn Log,
    ) -> Result<(), ModelError> {
        let name = s.string(self.v.scenario).to_string();
        let cfg = self.resolve(&name).map_err(ModelError::Error)?;
        if cfg.robots.len() != self.v.robots.len() {
            return Err(ModelError::Error(format!(
                "scenario `{name}` has {} robots; this FMU was exported for {}",
                cfg.robots.len(),
                self.v.robots.len()
            )));
        }
        let base = self.cfg.resources.clone();
        let plant =
            Plant::new(cfg, base.as_deref()).map_err(|e| ModelError::Error(e.to_string()))?;
        self.plant = Some(plant);
        self.scenario = name;
        self.write_outputs(s);
        Ok(())
    }

    fn do_step(
        &mut self,
        s: &mut Store,
        _t: f64,
        h: f64,
        _log: &mut dyn Log,
    ) -> Result<StepOutcome, ModelError> {
        let v = self.v.clone();
        let plant = self
            .plant
            .as_mut()
            .ok_or_else(|| ModelError::Error("not initialised".into()))?;
        let dt = plant.config().physics.step;
        let n = (h / dt).round();
        if n < 1.0 || (n * dt - h).abs() > 1e-9 * h.max(1.0) {
            return Err(ModelError::Discard(format!(
                "communicationStepSize {h} s must be a multiple of the physics step {dt} s"
            )));
        }
        for (i, rv) in v.robots.iter().enumerate() {
            plant.set_inputs(i, s.real(rv.force), s.real(rv.v), s.real(rv.omega));
        }
        let r = plant.step(h);
        self.write_outputs(s);
        Ok(match r {
            Ok(()) => StepOutcome::Continue,
            Err(f) => StepOutcome::Terminate(f.to_string()),
        })
    }

    fn save(&self, w: &mut Writer) {
        w.bool(self.plant.is_some());
        w.str(&self.scenario);
        if let Some(p) = &self.plant {
            p.save(w);
        }
    }

    fn restore(&mut self, r: &mut Reader<'_>) -> Result<(), Error> {
        let built = r.bool()?;
        let name = r.str()?.to_string();
        if built {
            if self.plant.is_none() || name != self.scenario {
                // Saved after initialisation: rebuild the same world, then load its state.
                let cfg = self.resolve(&name).map_err(Error::State)?;
                self.plant = Some(
                    Plant::new(cfg, self.cfg.resources.as_deref())
                        .map_err(|e| Error::State(e.to_string()))?,
                );
                self.scenario = name;
            }
            self.plant.as_mut().expect("set").restore(r)?;
        } else {
            self.plant = None;
        }
        Ok(())
    }
}
