//! Packaging: `levelsim export` zips a model's `modelDescription.xml` (written from its variable
//! table) with its shared library into an `.fmu`: FMI 2.0 (`binaries/linux64/`, the default) or
//! FMI 3.0 (`--fmi-version 3`: `binaries/x86_64-linux/`). One library serves both: it exports the
//! fmi2 and the fmi3 functions.

use crate::Error;
use modeldescription::ModelDescription;
use modeldescription::fmi3::Fmi3ModelDescription;
use std::io::Write;
use std::path::{Path, PathBuf};

static LIBRARY_DIR: std::sync::OnceLock<PathBuf> = std::sync::OnceLock::new();

/// Make [`find_library`] look in `dir` first (once per process; the Python package points it at
/// the libraries its wheel ships). Later calls are ignored; returns whether this one took.
pub fn set_library_dir(dir: PathBuf) -> bool {
    LIBRARY_DIR.set(dir).is_ok()
}

/// Where to look for `lib<identifier>.so`: `lib_dir`, the folder given to [`set_library_dir`],
/// `$LEVELSIM_FMU_LIB_DIR`, then the folder of the running executable and its parent (so it
/// works from `target/<profile>/` and from `target/<profile>/deps/` in tests).
pub fn find_library(identifier: &str, lib_dir: Option<&Path>) -> Result<PathBuf, Error> {
    let file = format!("lib{identifier}.so");
    let mut dirs: Vec<PathBuf> = Vec::new();
    if let Some(d) = lib_dir {
        dirs.push(d.to_path_buf());
    }
    if let Some(d) = LIBRARY_DIR.get() {
        dirs.push(d.clone());
    }
    if let Some(d) = std::env::var_os("LEVELSIM_FMU_LIB_DIR") {
        dirs.push(PathBuf::from(d));
    }
    if let Ok(exe) = std::env::current_exe()
        && let Some(d) = exe.parent()
    {
        dirs.push(d.to_path_buf());
        if let Some(p) = d.parent() {
            dirs.push(p.to_path_buf());
        }
    }
    match dirs.iter().map(|d| d.join(&file)).find(|p| p.is_file()) {
        Some(p) => Ok(p),
        None => Err(Error::LibraryNotFound {
            file,
            searched: dirs,
        }),
    }
}

/// `generationDateAndTime` (xs:dateTime, UTC): `$SOURCE_DATE_EPOCH` if set (reproducible
/// builds), else now.
pub fn generation_date_and_time() -> String {
    let secs = std::env::var("SOURCE_DATE_EPOCH")
        .ok()
        .and_then(|s| s.trim().parse::<i64>().ok())
        .unwrap_or_else(|| {
            std::time::SystemTime::now()
                .duration_since(std::time::UNIX_EPOCH)
                .map_or(0, |d| d.as_secs() as i64)
        });
    xs_date_time(secs)
}

/// Unix seconds as `YYYY-MM-DDThh:mm:ssZ`.
fn xs_date_time(secs: i64) -> String {
    let (days, rem) = (secs.div_euclid(86_400), secs.rem_euclid(86_400));
    // civil from days (H. Hinnant's algorithm)
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097);
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = yoe + era * 400 + i64::from(m <= 2);
    format!(
        "{y:04}-{m:02}-{d:02}T{:02}:{:02}:{:02}Z",
        rem / 3600,
        rem % 3600 / 60,
        rem % 60
    )
}

/// The FMI version of an export.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum FmiVersion {
    /// FMI 2.0 Co-Simulation (the default; what the SSP export references).
    #[default]
    Fmi2,
    /// FMI 3.0 Co-Simulation.
    Fmi3,
}

impl FmiVersion {
    /// From the `--fmi-version` number (2 or 3).
    pub fn from_number(n: u8) -> Result<Self, Error> {
        match n {
            2 => Ok(FmiVersion::Fmi2),
            3 => Ok(FmiVersion::Fmi3),
            _ => Err(Error::Invalid(format!(
                "--fmi-version {n}: levelsim exports FMI 2 (2.0) or FMI 3 (3.0)"
            ))),
        }
    }
}

/// A model description of either version, as `write_fmu` packs it.
#[derive(Debug, Clone)]
pub enum Description {
    /// FMI 2.0 (both boxed: they are large).
    Fmi2(Box<ModelDescription>),
    /// FMI 3.0.
    Fmi3(Box<Fmi3ModelDescription>),
}

impl Description {
    /// The model description of `M` for `config` in `version`.
    pub fn of<M: fmu::Model>(config: &M::Config, version: FmiVersion) -> Result<Self, Error> {
        let e = |e: fmu::Error| Error::Invalid(e.to_string());
        Ok(match version {
            FmiVersion::Fmi2 => Description::Fmi2(Box::new(fmu::describe::<M>(config).map_err(e)?)),
            FmiVersion::Fmi3 => Description::Fmi3(Box::new(
                fmu::fmi3::describe::describe::<M>(config).map_err(e)?,
            )),
        })
    }

    fn identifier(&self) -> Result<&str, Error> {
        match self {
            Description::Fmi2(md) => md
                .co_simulation
                .as_ref()
                .map(|c| c.model_identifier.as_str())
                .ok_or_else(|| Error::Invalid("model description without CoSimulation".into())),
            Description::Fmi3(md) => Ok(&md.co_simulation.model_identifier),
        }
    }

    /// `binaries/<platform>/`: `linux64` (FMI 2.0), `x86_64-linux` (FMI 3.0).
    fn platform(&self) -> &'static str {
        match self {
            Description::Fmi2(_) => "linux64",
            Description::Fmi3(_) => fmu::fmi3::types::PLATFORM_TUPLE,
        }
    }

    /// The XML, with `generationDateAndTime` filled in if unset.
    fn xml(&self) -> Result<String, Error> {
        let date = generation_date_and_time();
        match self {
            Description::Fmi2(md) => {
                let mut md = md.clone();
                md.generation_date_and_time.get_or_insert(date);
                md.to_xml()
            }
            Description::Fmi3(md) => {
                let mut md = md.clone();
                md.generation_date_and_time.get_or_insert(date);
                md.to_xml()
            }
        }
        .map_err(|e| Error::Invalid(e.to_string()))
    }
}

/// Write `<out_dir>/<identifier>.fmu` (mode 0644, as the SSP's). Entries have fixed timestamps,
/// so the same inputs give the same bytes (with `SOURCE_DATE_EPOCH` set: the model
/// description's `generationDateAndTime` is otherwise the time of export).
pub fn write_fmu(
    out_dir: &Path,
    md: &ModelDescription,
    library: &Path,
    extra_binaries: &[(String, Vec<u8>)],
    resources: &[(String, Vec<u8>)],
) -> Result<PathBuf, Error> {
    write_fmu_of(
        out_dir,
        &Description::Fmi2(Box::new(md.clone())),
        library,
        extra_binaries,
        resources,
    )
}

/// [`write_fmu`] for a description of either version (FMI 3.0: `binaries/x86_64-linux/`).
pub fn write_fmu_of(
    out_dir: &Path,
    md: &Description,
    library: &Path,
    extra_binaries: &[(String, Vec<u8>)],
    resources: &[(String, Vec<u8>)],
) -> Result<PathBuf, Error> {
    let identifier = md.identifier()?;
    let platform = md.platform();
    std::fs::create_dir_all(out_dir).map_err(|e| Error::io(out_dir, e))?;
    let path = out_dir.join(format!("{identifier}.fmu"));
    // Written to a unique temporary file in the same folder and renamed at the end: readers
    // never see a half-written FMU, and concurrent exports do not collide.
    let partial = tempfile::Builder::new()
        .prefix(&format!(".{identifier}.fmu."))
        .tempfile_in(out_dir)
        .map_err(|e| Error::io(out_dir, e))?;
    let tmp = partial.path().to_path_buf();
    let file = partial.reopen().map_err(|e| Error::io(&tmp, e))?;
    let mut zip = zip::ZipWriter::new(file);
    // deflate's fastest level: every run exports the FMUs it loads, and the default level
    // spent 3 % of the main job's time packing the libraries
    let opts = zip::write::SimpleFileOptions::default()
        .compression_method(zip::CompressionMethod::Deflated)
        .compression_level(Some(1))
        .last_modified_time(zip::DateTime::default())
        .unix_permissions(0o644);
    let zerr = |e: zip::result::ZipError| Error::Invalid(format!("writing {}: {e}", tmp.display()));
    zip.start_file("modelDescription.xml", opts).map_err(zerr)?;
    let xml = md.xml()?;
    zip.write_all(xml.as_bytes())
        .map_err(|e| Error::io(&tmp, e))?;
    let so = std::fs::read(library).map_err(|e| Error::io(library, e))?;
    zip.start_file(
        format!("binaries/{platform}/{identifier}.so"),
        opts.unix_permissions(0o755),
    )
    .map_err(zerr)?;
    zip.write_all(&so).map_err(|e| Error::io(&tmp, e))?;
    for (name, bytes) in extra_binaries {
        zip.start_file(
            format!("binaries/{platform}/{name}"),
            opts.unix_permissions(0o755),
        )
        .map_err(zerr)?;
        zip.write_all(bytes).map_err(|e| Error::io(&tmp, e))?;
    }
    for (name, bytes) in resources {
        zip.start_file(format!("resources/{name}"), opts)
            .map_err(zerr)?;
        zip.write_all(bytes).map_err(|e| Error::io(&tmp, e))?;
    }
    zip.finish().map_err(zerr)?;
    {
        use std::os::unix::fs::PermissionsExt;
        std::fs::set_permissions(&tmp, std::fs::Permissions::from_mode(0o644))
            .map_err(|e| Error::io(&tmp, e))?;
    }
    partial
        .persist(&path)
        .map_err(|e| Error::io(&path, e.error))?;
    Ok(path)
}

/// Export `PayloadLeveler.fmu` (FMI 2.0) into `out_dir`.
pub fn export_payload_leveler(out_dir: &Path, lib_dir: Option<&Path>) -> Result<PathBuf, Error> {
    export_payload_leveler_as(out_dir, lib_dir, FmiVersion::Fmi2)
}

/// Export `PayloadLeveler.fmu` in `version` into `out_dir`.
pub fn export_payload_leveler_as(
    out_dir: &Path,
    lib_dir: Option<&Path>,
    version: FmiVersion,
) -> Result<PathBuf, Error> {
    let md = Description::of::<payload_leveler::PayloadLeveler>(&(), version)?;
    let lib = find_library("PayloadLeveler", lib_dir)?;
    write_fmu_of(out_dir, &md, &lib, &[], &[])
}

/// Export `TeamLeveler.fmu` (FMI 2.0) into `out_dir`.
pub fn export_team_leveler(out_dir: &Path, lib_dir: Option<&Path>) -> Result<PathBuf, Error> {
    export_team_leveler_as(out_dir, lib_dir, FmiVersion::Fmi2)
}

/// Export `TeamLeveler.fmu` in `version` into `out_dir`.
pub fn export_team_leveler_as(
    out_dir: &Path,
    lib_dir: Option<&Path>,
    version: FmiVersion,
) -> Result<PathBuf, Error> {
    let md = Description::of::<team_leveler::TeamLevelerModel>(&(), version)?;
    let lib = find_library("TeamLeveler", lib_dir)?;
    write_fmu_of(out_dir, &md, &lib, &[], &[])
}

/// The shared libraries `library` loads from outside the system's base (here: ODE and libccd),
/// found with `ldd`, as (file name, bytes) to ship beside it.
fn bundled_dependencies(library: &Path, names: &[&str]) -> Result<Vec<(String, Vec<u8>)>, Error> {
    let out = std::process::Command::new("ldd")
        .arg(library)
        .output()
        .map_err(|e| Error::io(Path::new("ldd"), e))?;
    let text = String::from_utf8_lossy(&out.stdout);
    let mut found = Vec::new();
    for name in names {
        let path = text
            .lines()
            .filter_map(|l| l.split_once("=>"))
            .find(|(lhs, _)| lhs.trim() == *name)
            .and_then(|(_, rhs)| rhs.split_whitespace().next())
            .filter(|p| p.starts_with('/'))
            .ok_or_else(|| {
                Error::Invalid(format!(
                    "{}: `ldd` does not resolve {name} (is libode-dev installed?)",
                    library.display()
                ))
            })?;
        let bytes = std::fs::read(path).map_err(|e| Error::io(Path::new(path), e))?;
        found.push((name.to_string(), bytes));
    }
    Ok(found)
}

/// Export `TransportPlant.fmu` for `scenario` into `out_dir`: the plant configuration goes to
/// `resources/plant.toml`, every built-in scenario with the same number of robots to
/// `resources/scenarios/<name>.toml`, and `libode.so.8` + `libccd.so.2` beside the binary.
pub fn export_transport_plant(
    out_dir: &Path,
    scenario: &crate::scenario::Scenario,
    lib_dir: Option<&Path>,
) -> Result<PathBuf, Error> {
    export_transport_plant_as(out_dir, scenario, lib_dir, FmiVersion::Fmi2)
}

/// [`export_transport_plant`] in `version`.
pub fn export_transport_plant_as(
    out_dir: &Path,
    scenario: &crate::scenario::Scenario,
    lib_dir: Option<&Path>,
    version: FmiVersion,
) -> Result<PathBuf, Error> {
    use transport_plant::{Config, TransportPlant};
    let (plant, terrain) = packaged_plant(scenario);
    let mut resources = Vec::new();
    if let Some((full, name)) = terrain {
        let bytes = std::fs::read(&full).map_err(|e| Error::io(&full, e))?;
        resources.push((name, bytes));
    }
    let cfg = Config {
        plant: plant.clone(),
        resources: None,
    };
    let md = Description::of::<TransportPlant>(&cfg, version)?;
    resources.push(("plant.toml".into(), plant_toml(&plant)?.into_bytes()));
    for name in crate::scenario::Scenario::builtin_names() {
        let s = crate::scenario::Scenario::load(&name)?;
        if s.robots().len() == plant.robots.len() {
            resources.push((
                format!("scenarios/{name}.toml"),
                plant_toml(&s.plant)?.into_bytes(),
            ));
        }
    }
    let lib = find_library("TransportPlant", lib_dir)?;
    let deps = bundled_dependencies(&lib, &["libode.so.8", "libccd.so.2"])?;
    write_fmu_of(out_dir, &md, &lib, &deps, &resources)
}

/// The plant TransportPlant.fmu carries for `scenario`: its terrain file (if any) renamed to
/// `terrain-<file name>` in `resources/`, with (the file, that name).
fn packaged_plant(
    scenario: &crate::scenario::Scenario,
) -> (plant_ode::PlantConfig, Option<(PathBuf, String)>) {
    let mut plant = scenario.plant.clone();
    let mut terrain = None;
    if let Some(path) = plant.terrain.file_path_mut() {
        let full = match &scenario.base_dir {
            Some(b) if path.is_relative() => b.join(&*path),
            _ => path.clone(),
        };
        let name = format!(
            "terrain-{}",
            full.file_name()
                .map(|n| n.to_string_lossy().into_owned())
                .unwrap_or_default()
        );
        *path = PathBuf::from(&name);
        terrain = Some((full, name));
    }
    (plant, terrain)
}

fn plant_toml(p: &plant_ode::PlantConfig) -> Result<String, Error> {
    toml::to_string(p).map_err(|e| Error::Invalid(format!("plant configuration to TOML: {e}")))
}

/// The `resources/plant.toml` TransportPlant.fmu carries for `scenario` (what a run compares a
/// TransportPlant.fmu found in `--fmu-dir` with).
pub fn transport_plant_toml(scenario: &crate::scenario::Scenario) -> Result<String, Error> {
    plant_toml(&packaged_plant(scenario).0)
}

/// The `resources/motion.toml` TeamMotion.fmu carries for `scenario`.
pub fn team_motion_toml(scenario: &crate::scenario::Scenario) -> Result<String, Error> {
    toml::to_string(&scenario.motion_config())
        .map_err(|e| Error::Invalid(format!("motion configuration to TOML: {e}")))
}

/// Export `TeamMotion.fmu` for `scenario` (its `[path]`, robots, start pose, track and settle
/// in `resources/motion.toml`) into `out_dir`.
pub fn export_team_motion(
    out_dir: &Path,
    scenario: &crate::scenario::Scenario,
    lib_dir: Option<&Path>,
) -> Result<PathBuf, Error> {
    export_team_motion_as(out_dir, scenario, lib_dir, FmiVersion::Fmi2)
}

/// [`export_team_motion`] in `version`.
pub fn export_team_motion_as(
    out_dir: &Path,
    scenario: &crate::scenario::Scenario,
    lib_dir: Option<&Path>,
    version: FmiVersion,
) -> Result<PathBuf, Error> {
    let cfg = scenario.motion_config();
    let md = Description::of::<team_motion::TeamMotionFmu>(&cfg, version)?;
    let text = team_motion_toml(scenario)?;
    let lib = find_library("TeamMotion", lib_dir)?;
    write_fmu_of(
        out_dir,
        &md,
        &lib,
        &[],
        &[("motion.toml".into(), text.into_bytes())],
    )
}

#[cfg(test)]
mod tests {
    #[test]
    fn unix_seconds_become_an_xs_date_time_in_utc() {
        for (secs, want) in [
            (1_797_450_005_i64, "2026-12-16T19:40:05Z"),
            (951_782_400, "2000-02-29T00:00:00Z"),
            (0, "1970-01-01T00:00:00Z"),
        ] {
            assert_eq!(super::xs_date_time(secs), want);
        }
    }
}
