//! Makes the blocks of a scenario: the plant (native or TransportPlant.fmu), one leveler per
//! robot (PayloadLeveler.fmu or the library) and the motion block (the library or
//! TeamMotion.fmu, exported per scenario like the plant). FMUs come from one folder:
//! [`Factory::fmu_dir`] (default: a private temporary folder). `PayloadLeveler.fmu` found there
//! is used as it is (so a third-party build can be dropped in), each instance in a host
//! process of its own ([`crate::blocks::isolate`]: an exit, crash or hang of the FMU, `step_timeout`,
//! stops the run) or, with isolation off, on a thread of its own under a watchdog (a hung
//! `fmi2DoStep` stops the run); otherwise it is exported there from the library next to this
//! executable and called directly (isolated only if asked). `TransportPlant.fmu` carries the scenario's plant,
//! so it is exported for every scenario, to `<fmu_dir>/<scenario>/TransportPlant.fmu`, unless
//! the folder holds a `TransportPlant.fmu` itself (as `levelsim export` writes it), which is
//! then used as it is, in this process; the same for `TeamMotion.fmu`. One of ours (it carries
//! `resources/plant.toml` or `resources/motion.toml`) must carry this scenario's plant or route,
//! or it is refused by name. Every FMU may be FMI 2.0 or FMI 3.0 ([`OpenFmu`], by its
//! `fmiVersion`); what levelsim exports itself is FMI 2.0.

use super::Block;
use super::calls::{Description, FmuCalls, OpenFmu};
use super::contract::Serves;
use super::leveler_fmu::FmuLeveler;
use super::leveler_lib::LibLeveler;
use super::motion::Motion;
use super::motion_fmu::FmuMotion;
use super::plant_fmu::FmuPlant;
use super::plant_native::NativePlant;
use crate::Error;
use crate::blocks::isolate::{HostedFmu, Remote};
use crate::scenario::{ControllerImpl, LevelerKind, MotionImpl, PlantImpl, Scenario};
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Duration;

/// The file name of levelsim's leveler a scenario runs: `PayloadLeveler.fmu`, or
/// `TeamLeveler.fmu` with `controller.leveler = "team"`.
pub fn own_leveler(s: &Scenario) -> &'static str {
    match s.controller.leveler {
        LevelerKind::Paper => "PayloadLeveler.fmu",
        LevelerKind::Team => "TeamLeveler.fmu",
    }
}

/// Export the leveler `s` runs into `dir`.
fn export_own_leveler(dir: &Path, s: &Scenario) -> Result<PathBuf, Error> {
    match s.controller.leveler {
        LevelerKind::Paper => crate::export::export_payload_leveler(dir, None),
        LevelerKind::Team => crate::export::export_team_leveler(dir, None),
    }
}

/// Shortest watchdog limit on one `fmi2DoStep` \[s\] (`--step-timeout`).
pub const MIN_STEP_TIMEOUT: f64 = 0.01;
/// Longest watchdog limit on one `fmi2DoStep` \[s\].
pub const MAX_STEP_TIMEOUT: f64 = 1e6;

/// Where FMUs come from, and the FMUs opened so far.
pub struct Factory {
    dir: PathBuf,
    _tmp: Option<tempfile::TempDir>,
    leveler: Option<OpenFmu>,
    /// True if PayloadLeveler.fmu was found in the folder (not exported by us): its calls then
    /// run under the watchdog.
    external: bool,
    /// The watchdog's limit on one fmi2DoStep of an external FMU.
    step_timeout: Duration,
    /// Host processes for PayloadLeveler.fmu: `None` for external FMUs only (the default),
    /// `Some(true)` for every one, `Some(false)` for none.
    isolate: Option<bool>,
    /// PayloadLeveler.fmu, to run isolated (set up once).
    hosted: Option<Arc<HostedFmu>>,
    /// The plant's and the motion's FMUs when isolated (their unpack folders live as long).
    hosts: Vec<HostedFmu>,
    /// The folder was given (not a temporary one): files in it that no block used are named
    /// in a warning.
    given: bool,
    /// File names in the folder that blocks took.
    used: std::collections::BTreeSet<String>,
}

impl Factory {
    /// FMUs in `dir`, or in a temporary folder removed with the factory; an FMU found in
    /// `dir` (not exported by us) gets `step_timeout` \[s\] per step.
    pub fn new(dir: Option<&Path>, step_timeout: f64) -> Result<Self, Error> {
        let dir_given = dir.is_some();
        // below 10 ms a normal step looks like a hang; above 1e6 s (11.6 days) it is no
        // bound (and 1e308 s overflows the timer)
        plant_ode::check_range(
            "--step-timeout",
            step_timeout,
            MIN_STEP_TIMEOUT,
            MAX_STEP_TIMEOUT,
            "s",
        )
        .map_err(Error::Invalid)?;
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
            external: false,
            step_timeout: Duration::from_secs_f64(step_timeout),
            isolate: None,
            hosted: None,
            hosts: Vec::new(),
            given: dir_given,
            used: Default::default(),
        })
    }

    /// Which FMU instances (PayloadLeveler.fmu, TransportPlant.fmu, TeamMotion.fmu) run in
    /// host processes: `None` the ones found in the folder (not exported for this run; the
    /// default), `Some(true)` all, `Some(false)` none.
    pub fn with_isolation(mut self, isolate: Option<bool>) -> Self {
        self.isolate = isolate;
        self
    }

    /// The controller FMU's path and whether it is foreign (not exported by levelsim):
    /// `controller.fmu` (relative to the scenario's folder), else `<fmu_dir>/PayloadLeveler.fmu`
    /// (foreign if it was there before levelsim exported one).
    fn controller_path(&self, s: &Scenario) -> (PathBuf, bool) {
        match &s.controller.fmu {
            Some(f) => {
                let p = Path::new(f);
                let p = match &s.base_dir {
                    Some(b) if p.is_relative() => b.join(p),
                    _ => p.to_path_buf(),
                };
                (p, true)
            }
            None => {
                let p = self.dir.join(own_leveler(s));
                let there = p.exists();
                (p, there)
            }
        }
    }

    /// The controller FMU set up for host processes, if its instances are to run isolated
    /// (exported first if it is ours and not in the folder).
    fn hosted_leveler(&mut self, s: &Scenario) -> Result<Option<Arc<HostedFmu>>, Error> {
        if let Some(h) = &self.hosted {
            return Ok(Some(Arc::clone(h)));
        }
        if self.isolate == Some(false) || self.leveler.is_some() {
            return Ok(None);
        }
        let (path, external) = self.controller_path(s);
        if !(external || self.isolate == Some(true)) {
            return Ok(None);
        }
        if !external {
            export_own_leveler(&self.dir, s)?;
        }
        self.external = external;
        self.note_used(&path);
        let h = Arc::new(HostedFmu::new(&path, None, self.step_timeout)?);
        self.hosted = Some(Arc::clone(&h));
        Ok(Some(h))
    }

    /// Remember that `path` was taken (for the unused-file warning).
    fn note_used(&mut self, path: &Path) {
        let canon = |p: &Path| std::fs::canonicalize(p).unwrap_or_else(|_| p.to_path_buf());
        if path.parent().map(canon) == Some(canon(&self.dir))
            && let Some(n) = path.file_name()
        {
            self.used.insert(n.to_string_lossy().into_owned());
        }
    }

    /// The `.fmu` files in a folder the user gave that no block took, as a warning.
    pub fn unused_warning(&self) -> Option<String> {
        if !self.given {
            return None;
        }
        let mut unused: Vec<String> = std::fs::read_dir(&self.dir)
            .ok()?
            .flatten()
            .filter_map(|e| {
                let n = e.file_name().to_string_lossy().into_owned();
                (n.ends_with(".fmu") && !self.used.contains(&n)).then_some(n)
            })
            .collect();
        if unused.is_empty() {
            return None;
        }
        unused.sort();
        Some(format!(
            "{} in --fmu-dir {} {} not used by this run: levelsim takes PayloadLeveler.fmu (TeamLeveler.fmu with controller.leveler = \"team\"), TransportPlant.fmu and TeamMotion.fmu from it by those names (when the run uses FMUs: --controller, --plant, --motion); a controller FMU of your own is `controller.fmu = \"FILE\"` in the scenario (or --set controller.fmu=FILE; docs/controller.md)",
            unused.join(", "),
            self.dir.display(),
            if unused.len() == 1 { "is" } else { "are" }
        ))
    }

    /// The FMU folder.
    pub fn fmu_dir(&self) -> &Path {
        &self.dir
    }

    /// The controller FMU, opened once.
    pub fn payload_leveler(&mut self, s: &Scenario) -> Result<OpenFmu, Error> {
        if let Some(f) = &self.leveler {
            return Ok(f.clone());
        }
        let (path, external) = self.controller_path(s);
        if external {
            self.external = true;
        } else {
            export_own_leveler(&self.dir, s)?;
        }
        self.note_used(&path);
        let f = OpenFmu::open(&path)?;
        self.leveler = Some(f.clone());
        Ok(f)
    }

    /// `<fmu_dir>/<file>` if it is there, after checking that its `resources/<resource>` (if
    /// it has one: an FMU levelsim exported) is `want` (nothing of it is loaded here).
    fn found(
        &self,
        file: &str,
        resource: &str,
        want: &str,
        s: &Scenario,
    ) -> Result<Option<PathBuf>, Error> {
        let path = self.dir.join(file);
        if !path.exists() {
            return Ok(None);
        }
        let entry = format!("resources/{resource}");
        let limit = modeldescription::MAX_DESCRIPTION_BYTES;
        if let Some(has) = fmi2_import::read_entry(&path, &entry, limit)?
            && has != want
        {
            return Err(Error::Invalid(format!(
                "{}: its {entry} is not scenario {}'s (it was exported for another scenario); export it for this one (`levelsim export --scenario {} --out {}`) or remove it",
                path.display(),
                s.name,
                s.name,
                self.dir.display()
            )));
        }
        Ok(Some(path))
    }

    /// TransportPlant.fmu: the one in the folder (foreign: `true`), or exported for `s`.
    fn transport_plant(&mut self, s: &Scenario) -> Result<(PathBuf, bool), Error> {
        let want = crate::export::transport_plant_toml(s)?;
        if let Some(p) = self.found("TransportPlant.fmu", "plant.toml", &want, s)? {
            self.used.insert("TransportPlant.fmu".into());
            return Ok((p, true));
        }
        let dir = self.dir.join(s.file_name()?);
        Ok((crate::export::export_transport_plant(&dir, s, None)?, false))
    }

    /// An instance `name` of the plant or motion FMU at `path` and its description: in a host
    /// process of its own if the FMU is `foreign` (found in the folder, not exported for this
    /// run) or every FMU is to be isolated, unless isolation is off; else in this process.
    fn instance(
        &mut self,
        path: &Path,
        foreign: bool,
        name: &str,
    ) -> Result<(Box<dyn FmuCalls>, Description, String), Error> {
        let label = |isolated: bool| {
            format!(
                "{}, {}",
                if foreign {
                    format!("from {}", path.display())
                } else {
                    "exported by levelsim".into()
                },
                if isolated { "isolated" } else { "in process" }
            )
        };
        if self.isolate.unwrap_or(foreign) {
            let h = HostedFmu::new(path, None, self.step_timeout)?;
            let inst = Remote::start(&h, name)?;
            let md = h.description.clone();
            self.hosts.push(h);
            return Ok((Box::new(inst), md, label(true)));
        }
        let fmu = OpenFmu::open(path)?;
        // (raw: the block's errors are prefixed with the file once, by the caller)
        Ok((fmu.instantiate_raw(name)?, fmu.description(), label(false)))
    }

    /// The plant block.
    pub fn plant(&mut self, s: &Scenario, which: PlantImpl) -> Result<Box<dyn Block>, Error> {
        Ok(match which {
            PlantImpl::Native => Box::new(NativePlant::new(
                plant_ode::Plant::new(s.plant.clone(), s.base_dir.as_deref())
                    .map_err(|e| Error::Invalid(e.to_string()))?,
            )),
            PlantImpl::Fmu => {
                let (path, foreign) = self.transport_plant(s)?;
                let (inst, md, what) = self.instance(&path, foreign, "plant")?;
                let std = md.standard();
                let b = FmuPlant::new(inst, &md, s.robots().len())
                    .map_err(|e| super::calls::named(&path, std, e))?;
                Box::new(b.described(format!("TransportPlant.fmu {what}, {std}")))
            }
        })
    }

    /// Robot `i`'s leveler block, or with `serves = Serves::Team(n)` the team's one
    /// controller (`i` = 0; `controller.topology = "team"`).
    pub fn leveler(
        &mut self,
        s: &Scenario,
        i: usize,
        serves: Serves,
        which: ControllerImpl,
    ) -> Result<Box<dyn Block>, Error> {
        let topology = match serves {
            Serves::Robot => "per robot".to_string(),
            Serves::Team(n) => format!("one for the team of {n}"),
        };
        Ok(match which {
            ControllerImpl::Fmu => {
                if let Some(h) = self.hosted_leveler(s)? {
                    let what = if self.external {
                        format!(
                            "{} from {}, {}, {topology}, isolated",
                            h.identifier(),
                            h.path.display(),
                            h.description.standard()
                        )
                    } else {
                        format!(
                            "{} exported by levelsim, {}, {topology}, isolated",
                            own_leveler(s),
                            h.description.standard()
                        )
                    };
                    return Ok(Box::new(
                        FmuLeveler::isolated(&h, s, i, serves)?.described(what),
                    ));
                }
                let fmu = self.payload_leveler(s)?;
                let watch = self.external.then_some(self.step_timeout);
                let what = if self.external {
                    format!(
                        "{} from {}, {}, {topology}, in process",
                        fmu.description().identifier(),
                        fmu.path().display(),
                        fmu.standard()
                    )
                } else {
                    format!(
                        "{} exported by levelsim, {}, {topology}, in process",
                        own_leveler(s),
                        fmu.standard()
                    )
                };
                Box::new(FmuLeveler::new(&fmu, s, i, serves, watch)?.described(what))
            }
            ControllerImpl::Library => {
                if s.controller.leveler == LevelerKind::Team {
                    return Err(Error::Invalid(
                        "controller.leveler = \"team\" runs as TeamLeveler.fmu, but the controller implementation is `library` (the paper's law called directly, from --controller library or the scenario's controller_impl): drop that, or controller.leveler".into(),
                    ));
                }
                if let Some(f) = &s.controller.fmu {
                    return Err(Error::Invalid(format!(
                        "controller.fmu = \"{f}\" names a controller FMU, but the controller implementation is `library` (levelsim's own law called directly, from --controller library or the scenario's controller_impl): drop that, or controller.fmu"
                    )));
                }
                Box::new(LibLeveler::new(s, i)?)
            }
        })
    }

    /// TeamMotion.fmu: the one in the folder (foreign: `true`), or exported for `s`.
    fn team_motion(&mut self, s: &Scenario) -> Result<(PathBuf, bool), Error> {
        let want = crate::export::team_motion_toml(s)?;
        if let Some(p) = self.found("TeamMotion.fmu", "motion.toml", &want, s)? {
            self.used.insert("TeamMotion.fmu".into());
            return Ok((p, true));
        }
        let dir = self.dir.join(s.file_name()?);
        Ok((crate::export::export_team_motion(&dir, s, None)?, false))
    }

    /// The motion block.
    pub fn motion(&mut self, s: &Scenario, which: MotionImpl) -> Result<Box<dyn Block>, Error> {
        Ok(match which {
            MotionImpl::Library => Box::new(Motion::new(s)?),
            MotionImpl::Fmu => {
                let (path, foreign) = self.team_motion(s)?;
                let (inst, md, what) = self.instance(&path, foreign, "motion")?;
                let std = md.standard();
                let b = FmuMotion::new(inst, &md, s.robots().len())
                    .map_err(|e| super::calls::named(&path, std, e))?;
                Box::new(b.described(format!("TeamMotion.fmu {what}, {std}")))
            }
        })
    }
}
