//! The scenario file as a user writes it: sub-seeds are honoured, `initial_length` is read,
//! `extends` replaces a table whose `kind` changes, and `--fmu-dir` is where the FMUs go.

use levelsim::scenario::{ControllerImpl, Scenario};
use levelsim::sim::{Options, Simulation};
use std::path::Path;

const TILT: &str = include_str!("../scenarios/tilt-0-0.toml");

fn library() -> Options {
    Options {
        controller: Some(ControllerImpl::Library),
        ..Default::default()
    }
}

/// The IMU roll samples of the first `seconds` of `text`.
fn imu_trace(text: &str, seconds: f64) -> Vec<f64> {
    let s = Scenario::from_toml(text, "t.toml").unwrap();
    let mut sim = Simulation::new(s, &library()).unwrap();
    let mut v = Vec::new();
    while sim.time() < seconds {
        sim.step().unwrap();
        v.push(sim.plant_outputs().imu.0);
    }
    v
}

#[test]
fn imu_and_physics_sub_seeds_are_honoured() {
    let noisy = format!("{TILT}\n[imu]\nnoise = 0.001\n");
    let seeded = format!("{TILT}\n[imu]\nnoise = 0.001\nseed = 7\n");
    let s = Scenario::from_toml(&seeded, "t.toml").unwrap();
    assert_eq!(s.plant.imu.seed, 7);
    let d = Scenario::from_toml(&noisy, "t.toml").unwrap();
    assert_ne!(d.plant.imu.seed, 7, "derived from `seed` when not given");
    let a = imu_trace(&noisy, 0.2);
    let b = imu_trace(&seeded, 0.2);
    assert_eq!(a.len(), b.len());
    assert_ne!(a, b, "[imu] seed = 7 must change the IMU noise stream");
    // same seed, same stream
    assert_eq!(b, imu_trace(&seeded, 0.2));
    let p = Scenario::from_toml(&format!("{TILT}\n[physics]\nseed = 11\n"), "t.toml").unwrap();
    assert_eq!(p.plant.physics.seed, 11);
    assert_eq!(
        Scenario::from_toml(TILT, "t.toml")
            .unwrap()
            .plant
            .physics
            .seed,
        1,
        "without [physics] seed, the scenario seed"
    );
}

#[test]
fn initial_length_is_read_and_builds_the_pistons_there() {
    let text = TILT.replace("duration = ", "initial_length = 0.1\nduration = ");
    let s = Scenario::from_toml(&text, "t.toml").unwrap();
    assert_eq!(s.plant.initial_length, 0.1);
    let sim = Simulation::new(s, &library()).unwrap();
    for r in &sim.plant_outputs().robots {
        assert!((r.piston_length - 0.1).abs() < 1e-9, "{}", r.piston_length);
    }
    let e = Scenario::from_toml(
        &TILT.replace("duration = ", "initial_length = 0.3\nduration = "),
        "t.toml",
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("initial_length") && e.contains("stroke"), "{e}");
}

/// A 64 x 32 grayscale ramp (white at +x).
fn write_png(path: &Path) {
    let (w, h) = (64u32, 32u32);
    let f = std::fs::File::create(path).unwrap();
    let mut enc = png::Encoder::new(std::io::BufWriter::new(f), w, h);
    enc.set_color(png::ColorType::Grayscale);
    enc.set_depth(png::BitDepth::Eight);
    let mut wr = enc.write_header().unwrap();
    let px: Vec<u8> = (0..h)
        .flat_map(|_| (0..w).map(|x| (x * 255 / (w - 1)) as u8))
        .collect();
    wr.write_image_data(&px).unwrap();
}

#[test]
fn extends_heightmap_with_a_png_terrain_replaces_the_terrain_table_and_runs() {
    let d = tempfile::tempdir().unwrap();
    write_png(&d.path().join("ramp.png"));
    let file = d.path().join("mine.toml");
    std::fs::write(
        &file,
        "extends = \"heightmap\"\nname = \"mine\"\nduration = 0.5\n\n[terrain]\nkind = \"png\"\npath = \"ramp.png\"\nsize_x = 20.0\nsize_y = 10.0\nheight = 0.05\n",
    )
    .unwrap();
    let s = Scenario::load(file.to_str().unwrap()).unwrap();
    match &s.plant.terrain.kind {
        plant_ode::Terrain::Png { height, .. } => assert_eq!(*height, 0.05),
        t => panic!("terrain not replaced: {t:?}"),
    }
    // the rest of heightmap is kept
    let base = Scenario::load("heightmap").unwrap();
    assert_eq!(s.robots(), base.robots());
    assert_eq!(s.path, base.path);
    let mut sim = Simulation::new(s, &library()).unwrap();
    assert_eq!(sim.run_until(0.5).unwrap(), None);
    // a table whose kind stays merges key by key
    let t = Scenario::from_toml(
        "extends = \"heightmap\"\nname = \"x\"\n[terrain]\nkind = \"procedural\"\namplitude = 0.01\n",
        "x.toml",
    )
    .unwrap();
    match (&t.plant.terrain.kind, &base.plant.terrain.kind) {
        (
            plant_ode::Terrain::Procedural {
                amplitude: a,
                size_x: sx,
                ..
            },
            plant_ode::Terrain::Procedural { size_x: bx, .. },
        ) => {
            assert_eq!(*a, 0.01);
            assert_eq!(sx, bx);
        }
        _ => panic!("not procedural"),
    }
}

#[test]
fn fmu_dir_is_where_the_fmus_are_taken_from_and_exported_to() {
    let d = tempfile::tempdir().unwrap();
    let opts = Options {
        fmu_dir: Some(d.path().to_path_buf()),
        plant: Some(levelsim::scenario::PlantImpl::Fmu),
        controller: Some(ControllerImpl::Fmu),
        exchange: None,
        motion: None,
        step_timeout: None,
        isolate: None,
        external_controller: false,
    };
    let s = Scenario::load("tilt-0-0").unwrap();
    let mut sim = Simulation::new(s.clone(), &opts).unwrap();
    sim.step().unwrap();
    assert!(d.path().join("PayloadLeveler.fmu").is_file());
    assert!(
        d.path()
            .join("tilt-0-0")
            .join("TransportPlant.fmu")
            .is_file()
    );
    // a PayloadLeveler.fmu already there is used as it is: a broken one is refused by name
    let bad = tempfile::tempdir().unwrap();
    std::fs::write(bad.path().join("PayloadLeveler.fmu"), b"not a zip").unwrap();
    let e = Simulation::new(
        s,
        &Options {
            fmu_dir: Some(bad.path().to_path_buf()),
            controller: Some(ControllerImpl::Fmu),
            ..Default::default()
        },
    )
    .err()
    .expect("broken FMU refused")
    .to_string();
    assert!(e.contains("PayloadLeveler.fmu") && e.contains("zip"), "{e}");
}

/// `[physics] fidelity` fills the physics step, iterations and over-relaxation from its preset
/// where the file does not give them, and raises the communication step to a multiple; an
/// explicit value wins; an unknown preset names the known ones.
#[test]
fn fidelity_presets_fill_what_the_file_does_not_give() {
    let fast = Scenario::from_toml(
        "extends = \"heightmap\"\nname = \"f\"\n[physics]\nfidelity = \"fast\"\n",
        "f.toml",
    )
    .unwrap();
    let (_, step, it, sor) = levelsim::scenario::file::FIDELITY[2];
    assert_eq!(fast.plant.physics.step, step);
    assert_eq!(fast.plant.physics.iterations as i64, it);
    assert_eq!(fast.plant.physics.sor, sor);
    // heightmap's 2 ms communication step is raised to a multiple of 5 ms
    assert!((fast.step - 0.005).abs() < 1e-12, "{}", fast.step);
    let own = Scenario::load_with(
        "heightmap",
        &[
            ("physics.fidelity".into(), "\"fast\"".into()),
            ("physics.iterations".into(), "35".into()),
        ],
    )
    .unwrap();
    assert_eq!(own.plant.physics.iterations, 35, "an explicit value wins");
    assert_eq!(own.plant.physics.step, step);
    let e = Scenario::from_toml(
        "extends = \"heightmap\"\nname = \"f\"\n[physics]\nfidelity = \"ultra\"\n",
        "f.toml",
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("`ultra` is not a preset (reference, default, fast)"),
        "{e}"
    );
}
