//! Makes the blocks of a scenario: the plant (native or TransportPlant.fmu), one leveler per
//! robot (PayloadLeveler.fmu or the library) and the motion block. FMUs come from one folder:
//! [`Factory::fmu_dir`] (default: a private temporary folder). `PayloadLeveler.fmu` found there
//! is used as it is (so a third-party build can be dropped in); otherwise it is exported there
//! from the library next to this executable. `TransportPlant.fmu` carries the scenario's plant,
//! so it is exported for every scenario, to `<fmu_dir>/<scenario>/TransportPlant.fmu`.

use super::Block;
use super::leveler_fmu::FmuLeveler;
use super::leveler_lib::LibLeveler;
use super::motion::Motion;
use super::plant_fmu::FmuPlant;
use super::plant_native::NativePlant;
use crate::Error;
use crate::scenario::{ControllerImpl, PlantImpl, Scenario};
use fmi2_import::Fmu;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// Where FMUs come from, and the FMUs opened so far.
pub struct Factory {
    dir: PathBuf,
    _tmp: Option<tempfile::TempDir>,
    leveler: Option<Arc<Fmu>>,
}

impl Factory {
    /// FMUs in `dir`, or in a temporary folder removed with the factory.
    pub fn new(dir: Option<&Path>) -> Result<Self, Error> {
        let (dir, tmp) = match dir {
            Some(d) => {
                std::fs::create_dir_all(d).map_err(|e| Error::io(d, e))?;
                (d.to_path_buf(), None)
            }
            None => {
                let t = tempfile::Builder::new()
                    .prefix("levelsim-fmus-")
                    .tempdir()
                    .map_err(|e| Error::io(&std::env::temp_dir(), e))?;
                (t.path().to_path_buf(), Some(t))
            }
        };
        Ok(Self {
            dir,
            _tmp: tmp,
            leveler: None,
        })
    }

    /// The FMU folder.
    pub fn fmu_dir(&self) -> &Path {
        &self.dir
    }

    /// PayloadLeveler.fmu, opened once.
    pub fn payload_leveler(&mut self) -> Result<Arc<Fmu>, Error> {
        if let Some(f) = &self.leveler {
            return Ok(Arc::clone(f));
        }
        let path = self.dir.join("PayloadLeveler.fmu");
        if !path.exists() {
            crate::export::export_payload_leveler(&self.dir, None)?;
        }
        let f = Fmu::open(&path)?;
        self.leveler = Some(Arc::clone(&f));
        Ok(f)
    }

    /// TransportPlant.fmu exported for `s`.
    pub fn transport_plant(&mut self, s: &Scenario) -> Result<Arc<Fmu>, Error> {
        let dir = self.dir.join(&s.name);
        let path = crate::export::export_transport_plant(&dir, s, None)?;
        Ok(Fmu::open(&path)?)
    }

    /// The plant block.
    pub fn plant(&mut self, s: &Scenario, which: PlantImpl) -> Result<Box<dyn Block>, Error> {
        Ok(match which {
            PlantImpl::Native => Box::new(NativePlant::new(
                plant_ode::Plant::new(s.plant.clone(), s.base_dir.as_deref())
                    .map_err(|e| Error::Invalid(e.to_string()))?,
            )),
            PlantImpl::Fmu => {
                let fmu = self.transport_plant(s)?;
                Box::new(FmuPlant::new(&fmu, s.robots().len())?)
            }
        })
    }

    /// Robot `i`'s leveler block.
    pub fn leveler(
        &mut self,
        s: &Scenario,
        i: usize,
        which: ControllerImpl,
    ) -> Result<Box<dyn Block>, Error> {
        Ok(match which {
            ControllerImpl::Fmu => {
                let fmu = self.payload_leveler()?;
                Box::new(FmuLeveler::new(&fmu, s, i)?)
            }
            ControllerImpl::Library => Box::new(LibLeveler::new(s, i)?),
        })
    }

    /// The motion block.
    pub fn motion(&mut self, s: &Scenario) -> Box<dyn Block> {
        Box::new(Motion::new(s))
    }
}
