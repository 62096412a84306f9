//! The plant as `TransportPlant.fmu`, behind the same [`PlantBlock`] interface as the native one.

use crate::Error;
use crate::importer::{Fmu, Instance};
use crate::scenario::Scenario;
use crate::sim::{PlantBlock, PlantOutputs};
use modeldescription::VarType;
use plant_ode::RobotSensors;
use std::path::Path;

/// TransportPlant.fmu through the importer.
pub struct FmuPlant {
    inst: Instance,
    n: usize,
    /// Per robot: force, v, omega (flattened, the order of `inputs`).
    vr_in: Vec<u32>,
    /// In the order of `plant_ode::fmu_model::output_names`.
    vr_out: Vec<u32>,
    out: Vec<f64>,
    inputs: Vec<f64>,
    _dir: tempfile::TempDir,
}

impl FmuPlant {
    /// Export TransportPlant.fmu for `scenario` (into a private folder) and instantiate it.
    pub fn new(scenario: &Scenario, _fmu_dir: &Path) -> Result<Self, Error> {
        let dir = tempfile::tempdir().map_err(|e| Error::io(&std::env::temp_dir(), e))?;
        let path = crate::export::export_transport_plant(dir.path(), scenario, None)?;
        let fmu = Fmu::open(&path)?;
        let mut inst = fmu.instantiate("plant", false, false)?;
        inst.setup_experiment(0.0, None)?;
        inst.enter_initialization_mode()?;
        inst.exit_initialization_mode()?;
        let n = scenario.robots.len();
        let r = |name: &str| fmu.vr(name, VarType::Real);
        let mut vr_in = Vec::new();
        for i in 1..=n {
            for k in ["piston_force", "v", "omega"] {
                vr_in.push(r(&format!("robot[{i}].{k}"))?);
            }
        }
        let vr_out = plant_ode::fmu_model::output_names(n)
            .iter()
            .map(|name| r(name))
            .collect::<Result<Vec<_>, _>>()?;
        Ok(Self {
            inst,
            n,
            vr_in,
            vr_out,
            inputs: vec![0.0; 3 * n],
            out: vec![0.0; 12 + 7 * n],
            _dir: dir,
        })
    }
}

impl PlantBlock for FmuPlant {
    fn set_inputs(&mut self, i: usize, force: f64, v: f64, omega: f64) -> Result<(), Error> {
        self.inputs[3 * i..3 * i + 3].copy_from_slice(&[force, v, omega]);
        Ok(())
    }

    fn step(&mut self, t: f64, h: f64) -> Result<Option<String>, Error> {
        self.inst.set_real(&self.vr_in, &self.inputs)?;
        if self.inst.do_step(t, h)? {
            Ok(None)
        } else {
            Ok(Some(self.inst.terminated_reason().unwrap_or_else(|| {
                format!("TransportPlant discarded the step at t = {t}")
            })))
        }
    }

    fn outputs(&mut self) -> Result<PlantOutputs, Error> {
        self.inst.get_real(&self.vr_out, &mut self.out)?;
        let o = &self.out;
        // the layout of plant_ode::fmu_model::output_values
        let robots = (0..self.n)
            .map(|i| {
                let b = 12 + 7 * i;
                RobotSensors {
                    piston_length: o[b],
                    piston_velocity: o[b + 1],
                    x: o[b + 2],
                    y: o[b + 3],
                    yaw: o[b + 4],
                    roll: o[b + 5],
                    pitch: o[b + 6],
                }
            })
            .collect();
        Ok(PlantOutputs {
            imu: (o[0], o[1]),
            payload_rpy: (o[6], o[7], o[8]),
            payload_pos: [o[9], o[10], o[11]],
            robots,
        })
    }
}
