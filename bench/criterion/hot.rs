//! Criterion benches of the hot paths: one FMU step through the C ABI, one controller update,
//! one world step. `cargo bench --bench hot` (release).

use criterion::{Criterion, criterion_group, criterion_main};
use std::hint::black_box;

fn fmu_step(c: &mut Criterion) {
    let dir = tempfile::tempdir().unwrap();
    let path = levelsim::export::export_payload_leveler(dir.path(), None)
        .expect("build the workspace first");
    let fmu = fmi2_import::Fmu::open(&path).unwrap();
    let r = |n| fmu.vr(n, modeldescription::VarType::Real).unwrap();
    let vin = [
        r("payload_roll"),
        r("payload_pitch"),
        r("piston_length"),
        r("piston_velocity"),
    ];
    let vout = [r("piston_force")];
    let mut inst = fmu.instantiate("bench", false, false).unwrap();
    inst.setup_experiment(0.0, None).unwrap();
    inst.enter_initialization_mode().unwrap();
    inst.exit_initialization_mode().unwrap();
    let mut t = 0.0;
    let mut out = [0.0];
    c.bench_function(
        "PayloadLeveler.fmu: set 4 inputs + fmi2DoStep + get 1 output",
        |b| {
            b.iter(|| {
                inst.set_real(&vin, &[0.01, -0.02, 0.125, 0.0]).unwrap();
                inst.do_step(t, 0.001).unwrap();
                inst.get_real(&vout, &mut out).unwrap();
                t += 0.001;
                black_box(out[0])
            })
        },
    );
}

fn controller_update(c: &mut Criterion) {
    use controller::leveling::{Leveler, LevelerConfig, LevelerInput};
    let cfg = LevelerConfig {
        robot_x: 0.5,
        robot_y: 0.5,
        ..Default::default()
    };
    let mut lev = Leveler::new();
    let mut pid = controller::Pid::default();
    let mut t = 0.0;
    c.bench_function("controller: leveler step + PID update", |b| {
        b.iter(|| {
            let x = LevelerInput {
                payload_roll: 0.01,
                payload_pitch: -0.02,
                piston_length: 0.125,
                ..Default::default()
            };
            let target = lev.step(&cfg, t, 0.001, black_box(&x));
            t += 0.001;
            black_box(pid.update(target, 0.125, 0.0, 0.001))
        })
    });
}

fn world_step(c: &mut Criterion) {
    let s = levelsim::scenario::Scenario::load("heightmap").unwrap();
    let mut plant = plant_ode::Plant::new(s.plant.clone(), None).unwrap();
    c.bench_function(
        "plant: one 1 ms world step (3 robots, procedural heightfield)",
        |b| {
            b.iter(|| {
                for i in 0..3 {
                    plant.set_inputs(i, 25.0, 0.0, 0.0);
                }
                plant.step(0.001).unwrap();
            })
        },
    );
}

criterion_group!(benches, fmu_step, controller_update, world_step);
criterion_main!(benches);
