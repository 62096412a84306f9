//! What the three FMUs declare in `<ModelStructure>` is what they do, found through their own C
//! API in both standards:
//! - the initial dependencies: in Initialization Mode, change one input or parameter at a
//!   time (from a few base points) and see which outputs move; that set must equal the declared
//!   `InitialUnknowns` (FMI 2.0) / `<InitialUnknown>` (FMI 3.0) `dependencies` of each output. A
//!   missing attribute means "on every known" (FMI 2.0, 2.2.8), which a master such as
//!   OMSimulator takes for an algebraic loop through every FMU;
//! - the dependencies at communication points (`Outputs` / `<Output>`): after a step, change
//!   one input and read the outputs without stepping;
//! - outputs valid in Initialization Mode: every output read there equals what it is after
//!   `ExitInitializationMode`;
//! - a clock that drifts as a floating-point sum does, and the sliver it leaves at the end,
//!   are taken by TransportPlant.
use levelsim::export::{self, FmiVersion};
use levelsim::scenario::Scenario;
use modeldescription::Causality;
use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

#[derive(Debug, Clone, Copy, PartialEq)]
enum Ty {
    Real,
    Int,
    Bool,
    Str,
}

#[derive(Debug, Clone)]
struct V {
    name: String,
    vr: u32,
    ty: Ty,
    causality: Causality,
    start: Option<String>,
}

/// Declared dependencies of each output: `None` = attribute missing (on every known).
type Deps = BTreeMap<String, Option<BTreeSet<String>>>;

struct Md {
    vars: Vec<V>,
    initial: Deps,
    step: Deps,
}

impl Md {
    /// The outputs, in the description's order.
    fn outputs(&self) -> Vec<V> {
        self.vars
            .iter()
            .filter(|x| x.causality == Causality::Output)
            .cloned()
            .collect()
    }

    /// Which FMU's description: FMI 2 or 3.
    fn of(path: &Path, v: FmiVersion) -> Md {
        match v {
            FmiVersion::Fmi2 => fmi2_md(path),
            FmiVersion::Fmi3 => fmi3_md(path),
        }
    }
}

fn fmi2_md(path: &Path) -> Md {
    let md = fmi2_import::Fmu::read_description(path).unwrap();
    let all = md.variables();
    let vars: Vec<V> = all
        .iter()
        .map(|v| {
            let (ty, start) = if let Some(r) = &v.real {
                (Ty::Real, r.start.map(|x| x.to_string()))
            } else if let Some(i) = &v.integer {
                (Ty::Int, i.start.map(|x| x.to_string()))
            } else if let Some(b) = &v.boolean {
                (Ty::Bool, b.start.map(|x| (x as u8).to_string()))
            } else {
                (Ty::Str, v.string.as_ref().and_then(|s| s.start.clone()))
            };
            V {
                name: v.name.clone(),
                vr: v.value_reference,
                ty,
                causality: v.causality,
                start,
            }
        })
        .collect();
    let deps = |list: &Option<modeldescription::Unknowns>| -> Deps {
        let mut out = Deps::new();
        for u in list.iter().flat_map(|l| &l.unknowns) {
            let d = u.dependency_indices().unwrap().map(|d| {
                d.iter()
                    .map(|&i| all[i as usize - 1].name.clone())
                    .collect()
            });
            out.insert(all[u.index as usize - 1].name.clone(), d);
        }
        out
    };
    Md {
        initial: deps(&md.model_structure.initial_unknowns),
        step: deps(&md.model_structure.outputs),
        vars,
    }
}

fn fmi3_md(path: &Path) -> Md {
    use fmi3_import::Fmi3Type as T;
    use modeldescription::fmi3_reader::Fmi3Causality as C;
    let md = fmi3_import::Fmu::read_description(path).unwrap();
    let all = md.variables();
    let vars: Vec<V> = all
        .iter()
        .filter(|v| v.causality != C::Independent)
        .map(|v| V {
            name: v.name.clone(),
            vr: v.value_reference,
            ty: match v.var_type {
                T::Float64 => Ty::Real,
                T::Int32 => Ty::Int,
                T::Boolean => Ty::Bool,
                T::String => Ty::Str,
                t => panic!("{}: type {t:?}", v.name),
            },
            causality: v.causality2(),
            start: v.start.clone(),
        })
        .collect();
    let name = |vr: u32| {
        all.iter()
            .find(|v| v.value_reference == vr)
            .unwrap()
            .name
            .clone()
    };
    let deps = |list: &[modeldescription::fmi3_reader::Fmi3Dependency]| -> Deps {
        list.iter()
            .map(|u| {
                (
                    name(u.value_reference),
                    u.value_references()
                        .map(|d| d.into_iter().map(name).collect()),
                )
            })
            .collect()
    };
    Md {
        initial: deps(&md.model_structure.initial_unknowns),
        step: deps(&md.model_structure.outputs),
        vars,
    }
}

/// A value to set.
#[derive(Debug, Clone)]
enum Val {
    Real(f64),
    Int(i32),
    Bool(bool),
    Str(String),
}

enum Inst {
    F2(fmi2_import::Instance),
    F3(fmi3_import::Instance),
}

impl Inst {
    fn new(path: &Path, v: FmiVersion) -> Inst {
        match v {
            FmiVersion::Fmi2 => {
                let f = fmi2_import::Fmu::open(path).unwrap();
                let mut i = f.instantiate("probe", false, false).unwrap();
                i.setup_experiment(0.0, None).unwrap();
                i.enter_initialization_mode().unwrap();
                Inst::F2(i)
            }
            FmiVersion::Fmi3 => {
                let f = fmi3_import::Fmu::open(path).unwrap();
                let mut i = f.instantiate("probe", false, false).unwrap();
                i.enter_initialization_mode(0.0, None).unwrap();
                Inst::F3(i)
            }
        }
    }
    fn set(&mut self, v: &V, x: &Val) {
        let vr = [v.vr];
        let r = match (self, x) {
            (Inst::F2(i), Val::Real(x)) => i.set_real(&vr, &[*x]).map_err(|e| e.to_string()),
            (Inst::F2(i), Val::Int(x)) => i.set_integer(&vr, &[*x]).map_err(|e| e.to_string()),
            (Inst::F2(i), Val::Bool(x)) => i.set_boolean(&vr, &[*x]).map_err(|e| e.to_string()),
            (Inst::F2(i), Val::Str(x)) => i.set_string(&vr, &[x]).map_err(|e| e.to_string()),
            (Inst::F3(i), Val::Real(x)) => i.set::<f64>(&vr, &[*x]).map_err(|e| e.to_string()),
            (Inst::F3(i), Val::Int(x)) => i.set::<i32>(&vr, &[*x]).map_err(|e| e.to_string()),
            (Inst::F3(i), Val::Bool(x)) => i.set_boolean(&vr, &[*x]).map_err(|e| e.to_string()),
            (Inst::F3(i), Val::Str(x)) => i.set_string(&vr, &[x]).map_err(|e| e.to_string()),
        };
        r.unwrap_or_else(|e| panic!("set {} = {x:?}: {e}", v.name));
    }
    /// Every output in `outs`, as f64 (Booleans 0 / 1).
    fn outputs(&mut self, outs: &[V]) -> Vec<f64> {
        outs.iter()
            .map(|v| {
                let vr = [v.vr];
                match (&mut *self, v.ty) {
                    (Inst::F2(i), Ty::Real) => {
                        let mut o = [0.0];
                        i.get_real(&vr, &mut o).unwrap();
                        o[0]
                    }
                    (Inst::F2(i), Ty::Int) => {
                        let mut o = [0];
                        i.get_integer(&vr, &mut o).unwrap();
                        o[0] as f64
                    }
                    (Inst::F2(i), Ty::Bool) => {
                        let mut o = [false];
                        i.get_boolean(&vr, &mut o).unwrap();
                        o[0] as u8 as f64
                    }
                    (Inst::F3(i), Ty::Real) => {
                        let mut o = [0.0];
                        i.get::<f64>(&vr, &mut o).unwrap();
                        o[0]
                    }
                    (Inst::F3(i), Ty::Int) => {
                        let mut o = [0];
                        i.get::<i32>(&vr, &mut o).unwrap();
                        o[0] as f64
                    }
                    (Inst::F3(i), Ty::Bool) => {
                        let mut o = [false];
                        i.get_boolean(&vr, &mut o).unwrap();
                        o[0] as u8 as f64
                    }
                    (_, Ty::Str) => panic!("no String outputs"),
                }
            })
            .collect()
    }
    fn exit(&mut self) {
        match self {
            Inst::F2(i) => i.exit_initialization_mode().unwrap(),
            Inst::F3(i) => i.exit_initialization_mode().unwrap(),
        }
    }
    fn step(&mut self, t: f64, h: f64) -> Result<(), String> {
        match self {
            Inst::F2(i) => match i.do_step(t, h) {
                Ok(true) => Ok(()),
                Ok(false) => Err(format!("discarded: {:?}", i.take_log())),
                Err(e) => Err(e.to_string()),
            },
            Inst::F3(i) => match i.do_step(t, h) {
                Ok(r) if !r.discarded && !r.terminate => Ok(()),
                Ok(r) => Err(format!("{r:?}: {:?}", i.take_log())),
                Err(e) => Err(e.to_string()),
            },
        }
    }
}

/// The three FMUs exported in `v` (TransportPlant and TeamMotion for the heightmap team).
fn fmus(v: FmiVersion) -> &'static [PathBuf; 3] {
    static F2: OnceLock<[PathBuf; 3]> = OnceLock::new();
    static F3: OnceLock<[PathBuf; 3]> = OnceLock::new();
    let cell = if v == FmiVersion::Fmi2 { &F2 } else { &F3 };
    cell.get_or_init(|| {
        let dir = std::env::temp_dir().join(format!(
            "levelsim-structure-{}-{}",
            std::process::id(),
            if v == FmiVersion::Fmi2 { 2 } else { 3 }
        ));
        let s = Scenario::load("heightmap").unwrap();
        [
            export::export_payload_leveler_as(&dir, None, v).unwrap(),
            export::export_transport_plant_as(&dir, &s, None, v).unwrap(),
            export::export_team_motion_as(&dir, &s, None, v).unwrap(),
        ]
    })
}

/// The value `v` is perturbed to from `base` (its start or the base point's value).
fn perturbed(v: &V, base: &Val) -> Val {
    match base {
        Val::Real(x) => Val::Real(x + 0.01 + 0.1 * x.abs()),
        Val::Int(x) => Val::Int(if *x == 0 { 1 } else { 0 }),
        Val::Bool(b) => Val::Bool(!b),
        Val::Str(_) => panic!("{}: a String is perturbed by the case", v.name),
    }
}

fn start_of(v: &V) -> Val {
    let s = v.start.clone().unwrap_or_default();
    match v.ty {
        Ty::Real => Val::Real(s.parse().unwrap_or(0.0)),
        Ty::Int => Val::Int(s.parse().unwrap_or(0)),
        Ty::Bool => Val::Bool(s == "1" || s == "true"),
        Ty::Str => Val::Str(s),
    }
}

fn differs(a: f64, b: f64) -> bool {
    (a - b).abs() > 1e-12 * (1.0 + a.abs().max(b.abs()))
}

/// One model's case: base points (overrides by name) and the perturbations of its String
/// parameters.
struct Case {
    fmu: usize,
    bases: Vec<Vec<(&'static str, Val)>>,
    strings: Vec<(&'static str, Vec<String>)>,
}

/// The measured initial dependencies of every output: union over the base points of the
/// knowns whose change moves it in Initialization Mode. Also checks that every output read
/// in Initialization Mode equals its value after exit.
fn measure_initial(path: &Path, v: FmiVersion, md: &Md, case: &Case) -> Deps {
    let outs = md.outputs();
    let knowns: Vec<V> = md
        .vars
        .iter()
        .filter(|x| matches!(x.causality, Causality::Input | Causality::Parameter))
        .cloned()
        .collect();
    let mut found: BTreeMap<String, BTreeSet<String>> = outs
        .iter()
        .map(|o| (o.name.clone(), BTreeSet::new()))
        .collect();
    for base in &case.bases {
        let at_base = |inst: &mut Inst| {
            for (name, x) in base {
                let var = md.vars.iter().find(|v| v.name == *name).unwrap();
                inst.set(var, x);
            }
        };
        let mut reference = Inst::new(path, v);
        at_base(&mut reference);
        let before = reference.outputs(&outs);
        reference.exit();
        // compared with an instance that was never read in Initialization Mode (so that its
        // exit computes the initial state itself)
        let mut unread = Inst::new(path, v);
        at_base(&mut unread);
        unread.exit();
        let after = unread.outputs(&outs);
        for ((o, a), b) in outs.iter().zip(&before).zip(&after) {
            assert!(
                a.to_bits() == b.to_bits(),
                "{}: `{}` reads {a} in Initialization Mode but {b} after exit",
                path.display(),
                o.name
            );
        }
        for k in &knowns {
            let base_value = base
                .iter()
                .find(|(n, _)| *n == k.name)
                .map_or_else(|| start_of(k), |(_, x)| x.clone());
            let values: Vec<Val> = if k.ty == Ty::Str {
                case.strings
                    .iter()
                    .find(|(n, _)| *n == k.name)
                    .map(|(_, list)| list.iter().cloned().map(Val::Str).collect())
                    .unwrap_or_default()
            } else {
                vec![perturbed(k, &base_value)]
            };
            for x in values {
                let mut inst = Inst::new(path, v);
                at_base(&mut inst);
                inst.set(k, &x);
                let got = inst.outputs(&outs);
                // the perturbed values make a valid model (a plant's world that cannot be
                // built would read as its start values and pass for 'depends on it')
                inst.exit();
                for ((o, a), b) in outs.iter().zip(&before).zip(&got) {
                    if differs(*a, *b) {
                        found.get_mut(&o.name).unwrap().insert(k.name.clone());
                    }
                }
            }
        }
    }
    found.into_iter().map(|(k, s)| (k, Some(s))).collect()
}

/// The measured dependencies at communication points: after a step, which inputs move which
/// outputs without a step in between.
fn measure_step(path: &Path, v: FmiVersion, md: &Md, h: f64) -> Deps {
    let outs = md.outputs();
    let inputs: Vec<&V> = md
        .vars
        .iter()
        .filter(|x| x.causality == Causality::Input)
        .collect();
    let mut inst = Inst::new(path, v);
    inst.exit();
    inst.step(0.0, h).unwrap();
    let mut found: Deps = outs
        .iter()
        .map(|o| (o.name.clone(), Some(BTreeSet::new())))
        .collect();
    for k in inputs {
        let before = inst.outputs(&outs);
        let base = start_of(k);
        inst.set(k, &perturbed(k, &base));
        let got = inst.outputs(&outs);
        for ((o, a), b) in outs.iter().zip(&before).zip(&got) {
            if differs(*a, *b) {
                found
                    .get_mut(&o.name)
                    .unwrap()
                    .as_mut()
                    .unwrap()
                    .insert(k.name.clone());
            }
        }
        inst.set(k, &base);
    }
    found
}

/// Declared vs measured, every difference named.
fn compare(what: &str, declared: &Deps, measured: &Deps) -> Vec<String> {
    let mut bad = Vec::new();
    for (o, m) in measured {
        let d = declared.get(o);
        match d {
            // not an initial unknown: its initial value is its start value
            None if what.starts_with("initial") && m.as_ref().is_some_and(|m| !m.is_empty()) => bad
                .push(format!(
                    "{what} `{o}`: not an initial unknown, yet it moves with {m:?}"
                )),
            None if what.starts_with("initial") => {}
            None => bad.push(format!("{what} `{o}`: not listed")),
            Some(None) => bad.push(format!(
                "{what} `{o}`: no `dependencies` attribute (= on every known), measured {m:?}"
            )),
            Some(Some(d)) if Some(d) != m.as_ref() => bad.push(format!(
                "{what} `{o}`: declared {d:?}, measured {:?}",
                m.as_ref().unwrap()
            )),
            _ => {}
        }
    }
    bad
}

/// Plant configurations that differ from the exported one in where the team starts, the
/// piston lengths, the payload, the IMU's bias, the plate and the look-ahead: every output
/// that depends on the plant's configuration moves under one of them (the last turns the team
/// round on the rough part, so that every robot's look-ahead profile rises).
fn plant_scenarios(plant_fmu: &Path, dir: &Path) -> Vec<String> {
    let base = fmi2_import::read_entry(plant_fmu, "resources/plant.toml", 1 << 20)
        .unwrap()
        .unwrap();
    let edits: [&[(&str, &str)]; 4] = [
        &[
            ("start = [0.0, 0.0, 0.0]", "start = [3.0, 0.7, 25.0]"),
            ("initial_length = 0.0", "initial_length = 0.1"),
        ],
        &[(
            "[lookahead]\nenabled = true",
            "[lookahead]\nenabled = false",
        )],
        &[
            ("bias = [0.0, 0.0]", "bias = [0.01, 0.02]"),
            ("plate_mass = 0.2", "plate_mass = 0.3"),
        ],
        // (the look-ahead profile's rise is 0 where the ground ahead falls: turned round, every
        // robot looks up a slope)
        &[("start = [0.0, 0.0, 0.0]", "start = [5.0, -0.5, 200.0]")],
    ];
    std::fs::create_dir_all(dir).unwrap();
    edits
        .iter()
        .enumerate()
        .map(|(k, list)| {
            let mut text = base.clone();
            for (from, to) in *list {
                assert!(text.contains(from), "plant.toml has no `{from}`");
                text = text.replace(from, to);
            }
            let p = dir.join(format!("perturbed-{k}.toml"));
            std::fs::write(&p, text).unwrap();
            p.to_string_lossy().into_owned()
        })
        .collect()
}

fn cases(paths: &[PathBuf; 3], dir: &Path) -> Vec<Case> {
    vec![
        // PayloadLeveler: the target is the measured length clamped to the stroke, so the
        // stroke shows only from a base point beyond it
        Case {
            fmu: 0,
            bases: vec![vec![], vec![("piston_length", Val::Real(0.3))]],
            strings: vec![],
        },
        Case {
            fmu: 1,
            bases: vec![vec![]],
            strings: vec![("scenario", plant_scenarios(&paths[1], dir))],
        },
        // TeamMotion: also from a driving-ready point (every leveler active, level)
        Case {
            fmu: 2,
            bases: vec![
                vec![],
                vec![("speed", Val::Real(0.2)), ("settle", Val::Real(0.0))],
            ],
            strings: vec![],
        },
    ]
}

fn check_structure(v: FmiVersion) {
    let paths = fmus(v);
    let dir = tempfile::tempdir().unwrap();
    let mut bad = Vec::new();
    for case in cases(paths, dir.path()) {
        let path = &paths[case.fmu];
        let md = Md::of(path, v);
        let initial = measure_initial(path, v, &md, &case);
        bad.extend(compare("initial unknown", &md.initial, &initial));
        let step = measure_step(path, v, &md, 0.002);
        bad.extend(compare("output", &md.step, &step));
        // where something is declared, the measurement saw it (it is not blind)
        let declared: usize = md.initial.values().flatten().map(BTreeSet::len).sum();
        let seen: usize = initial.values().flatten().map(BTreeSet::len).sum();
        assert!(
            declared == 0 || seen > 0,
            "{}: no output moved with any known",
            path.display()
        );
    }
    assert!(bad.is_empty(), "{v:?}:\n{}", bad.join("\n"));
}

#[test]
fn declared_dependencies_are_the_measured_ones_fmi2() {
    check_structure(FmiVersion::Fmi2);
}

#[test]
fn declared_dependencies_are_the_measured_ones_fmi3() {
    check_structure(FmiVersion::Fmi3);
}

/// A master whose clock adds the step in floating point, and whose last step is the sliver
/// left before the stop time: TransportPlant takes both (the sliver without advancing its
/// physics) and ends where a master with an exact clock ends.
#[test]
fn transport_plant_takes_a_drifting_clock_and_its_last_sliver() {
    for v in [FmiVersion::Fmi2, FmiVersion::Fmi3] {
        let path = &fmus(v)[1];
        let md = Md::of(path, v);
        let outs = md.outputs();
        let h = 0.002;
        let stop = 3.0;
        let mut exact = Inst::new(path, v);
        exact.exit();
        for k in 0..1500 {
            exact.step(k as f64 * h, h).unwrap();
        }
        // the clock of OMSimulator's run in issue 35: 1500 additions of 2 ms end at
        // 2.999999999999891, and the last step is the 1.1e-13 s left to the stop time
        let mut drifting = Inst::new(path, v);
        drifting.exit();
        let mut t: f64 = 0.0;
        let mut sliver = None;
        while t < stop {
            let step = h.min(stop - t);
            if step < h {
                sliver = Some(step);
            }
            drifting
                .step(t, step)
                .unwrap_or_else(|e| panic!("{v:?}: step {step} s from {t}: {e}"));
            t += step;
        }
        let sliver = sliver.expect("the clock drifted");
        assert!(
            sliver > 0.0 && sliver < 1e-9,
            "the clock drifted by {sliver}"
        );
        let a = exact.outputs(&outs);
        let b = drifting.outputs(&outs);
        assert_eq!(a, b, "{v:?}: a drifting clock ends elsewhere");
        // a step that is not near the grid is still refused
        let mut off = Inst::new(path, v);
        off.exit();
        let e = off.step(0.0, 0.003).unwrap_err();
        assert!(e.contains("multiple of the physics step"), "{e}");
    }
}
