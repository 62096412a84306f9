//! `levelsim frontier`: how far each physics setting's run is from a converged one, against
//! how fast it runs.
//!
//! 1. Reference: the run at 1 ms / 50 iterations, then with the physics step halved and the
//!    iterations doubled, until two successive runs differ by less than [`CONVERGED_DEG`] in the
//!    payload-tilt trace, or until that difference stops shrinking (the floor of QuickStep's own
//!    noise: refining further moves the trace no less); at most [`MAX_LEVELS`] refinements. The
//!    coarser run of the last pair is the reference. `reference-N` rows of the CSV show each
//!    pair's difference: the last one is the reference's own uncertainty.
//! 2. Grid: every [`Setting`] is run once (library controllers, no files) and compared with the
//!    reference on its own output times (the reference interpolated linearly): largest payload
//!    tilt deviation `|(roll, pitch) - (roll, pitch)_ref|` [deg], largest piston-length
//!    deviation over all robots [mm], final payload position deviation [m], real-time factor.
//! 3. `frontier.csv` (one row per setting and per reference level) and `frontier.png` (real-time
//!    factor against the tilt deviation).

use crate::Error;
use crate::scenario::{ControllerImpl, Scenario};
use crate::sim::{Options, Simulation};
use std::path::Path;
use std::time::Instant;

/// Two reference levels closer than this in the tilt trace count as converged [deg] (a fifth of
/// the `default` preset's 0.05 deg budget; below about 0.008 deg the traces stop shrinking:
/// QuickStep's own noise).
pub const CONVERGED_DEG: f64 = 0.01;
/// Most refinement levels of the reference.
pub const MAX_LEVELS: usize = 4;

/// One physics setting.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Setting {
    /// Physics step [s].
    pub physics_step: f64,
    /// QuickStep iterations.
    pub iterations: i32,
    /// Over-relaxation factor.
    pub sor: f64,
    /// Communication step [s] (raised to a multiple of the physics step).
    pub step: f64,
    /// ODE's global ERP [1].
    pub erp: f64,
    /// ODE's global CFM [1].
    pub cfm: f64,
    /// Most contact points per colliding pair (a wheel on the ground).
    pub contacts: usize,
}

impl Setting {
    /// Where the reference ladder starts: 1 ms, 50 iterations, ODE's SOR 1.3 and the world's
    /// ERP 0.2, CFM 1e-7, 8 contacts per pair (the communication step is the scenario's).
    pub const REFERENCE_START: Setting = Setting {
        physics_step: 0.001,
        iterations: 50,
        sor: 1.3,
        step: 0.002,
        erp: 0.2,
        cfm: 1e-7,
        contacts: 8,
    };

    fn apply(&self, s: &mut Scenario) {
        s.plant.physics.step = self.physics_step;
        s.plant.physics.iterations = self.iterations;
        s.plant.physics.sor = self.sor;
        s.plant.physics.erp = self.erp;
        s.plant.physics.cfm = self.cfm;
        s.plant.physics.contacts = self.contacts;
        s.step = comm_step(self.step, self.physics_step);
    }
}

/// `step` raised to the nearest multiple (at least one) of `physics_step`.
pub fn comm_step(step: f64, physics_step: f64) -> f64 {
    (step / physics_step).round().max(1.0) * physics_step
}

/// The grid `levelsim frontier` runs (`quick`: three settings, for tests).
pub fn grid(quick: bool) -> Vec<Setting> {
    let s = |physics_step, iterations, sor, step| Setting {
        physics_step,
        iterations,
        sor,
        step,
        ..Setting::REFERENCE_START
    };
    // the `default` preset with one of ERP, CFM, contacts per pair changed
    let d = |erp, cfm, contacts| Setting {
        erp,
        cfm,
        contacts,
        ..s(0.002, 20, 1.6, 0.002)
    };
    if quick {
        return vec![
            s(0.001, 50, 1.3, 0.002),
            s(0.002, 20, 1.3, 0.002),
            s(0.005, 20, 1.3, 0.005),
        ];
    }
    vec![
        s(0.001, 50, 1.3, 0.002),
        s(0.001, 20, 1.3, 0.002),
        s(0.002, 50, 1.3, 0.002),
        s(0.002, 30, 1.3, 0.002),
        s(0.002, 20, 1.3, 0.002),
        s(0.002, 20, 1.0, 0.002),
        s(0.002, 20, 1.6, 0.002),
        s(0.002, 20, 1.3, 0.004),
        s(0.002, 10, 1.3, 0.002),
        s(0.004, 20, 1.3, 0.004),
        s(0.004, 20, 1.6, 0.004),
        s(0.005, 20, 1.3, 0.005),
        s(0.005, 20, 1.6, 0.005),
        s(0.005, 10, 1.3, 0.005),
        s(0.005, 20, 1.3, 0.01),
        s(0.01, 20, 1.3, 0.01),
        d(0.1, 1e-7, 8),
        d(0.4, 1e-7, 8),
        d(0.2, 1e-5, 8),
        d(0.2, 1e-7, 4),
        d(0.2, 1e-7, 2),
    ]
}

/// A run's traces.
struct Trace {
    t: Vec<f64>,
    /// Per row: roll, pitch [rad].
    rp: Vec<(f64, f64)>,
    /// Per row: every piston length [m].
    len: Vec<Vec<f64>>,
    end: [f64; 3],
    rtf: f64,
}

fn record(s: &Scenario) -> Result<Trace, Error> {
    let opts = Options {
        controller: Some(ControllerImpl::Library),
        ..Default::default()
    };
    let duration = s.duration;
    let wall = Instant::now();
    let mut sim = Simulation::new(s.clone(), &opts)?;
    let mut tr = Trace {
        t: Vec::new(),
        rp: Vec::new(),
        len: Vec::new(),
        end: [0.0; 3],
        rtf: 0.0,
    };
    while sim.time() < duration - 1e-9 {
        if let Some(f) = sim.step()? {
            return Err(Error::Invalid(format!(
                "{}: physics step {} s, {} iterations: the run stopped: {f}",
                s.name, s.plant.physics.step, s.plant.physics.iterations
            )));
        }
        let o = sim.plant_outputs();
        tr.t.push(sim.time());
        tr.rp.push((o.payload_rpy.0, o.payload_rpy.1));
        tr.len
            .push(o.robots.iter().map(|r| r.piston_length).collect());
    }
    tr.end = sim.plant_outputs().payload_pos;
    tr.rtf = duration / wall.elapsed().as_secs_f64().max(1e-9);
    Ok(tr)
}

/// Deviations of `c` from `r`: (tilt [deg], piston length [mm], final position [m]).
fn deviation(c: &Trace, r: &Trace) -> (f64, f64, f64) {
    let (mut tilt, mut len) = (0.0f64, 0.0f64);
    let mut j = 0;
    for (k, &t) in c.t.iter().enumerate() {
        while j + 1 < r.t.len() && r.t[j + 1] < t {
            j += 1;
        }
        if j + 1 >= r.t.len() {
            break;
        }
        let (t0, t1) = (r.t[j], r.t[j + 1]);
        let f = ((t - t0) / (t1 - t0)).clamp(0.0, 1.0);
        let lerp = |a: f64, b: f64| a + f * (b - a);
        let (rr, rp) = (
            lerp(r.rp[j].0, r.rp[j + 1].0),
            lerp(r.rp[j].1, r.rp[j + 1].1),
        );
        tilt = tilt.max((c.rp[k].0 - rr).hypot(c.rp[k].1 - rp).to_degrees());
        for (i, l) in c.len[k].iter().enumerate() {
            len = len.max((l - lerp(r.len[j][i], r.len[j + 1][i])).abs());
        }
    }
    let end = (0..3)
        .map(|i| (c.end[i] - r.end[i]).powi(2))
        .sum::<f64>()
        .sqrt();
    (tilt, len * 1e3, end)
}

/// One row of `frontier.csv`.
#[derive(Debug, Clone, PartialEq)]
pub struct Point {
    /// `reference-N` for the reference ladder, `grid` for the settings.
    pub kind: String,
    /// The setting.
    pub setting: Setting,
    /// Simulated seconds per wall second.
    pub real_time_factor: f64,
    /// Largest payload-tilt deviation from the reference [deg].
    pub max_tilt_dev_deg: f64,
    /// Largest piston-length deviation [mm].
    pub max_length_dev_mm: f64,
    /// Final payload position deviation [m].
    pub final_pos_dev_m: f64,
}

/// Run the reference ladder and `settings` on `base`; write `frontier.csv` and `frontier.png`
/// into `out`; `progress` is told each finished row.
pub fn frontier(
    base: &Scenario,
    settings: &[Setting],
    out: &Path,
    mut progress: impl FnMut(&Point),
) -> Result<Vec<Point>, Error> {
    std::fs::create_dir_all(out).map_err(|e| Error::io(out, e))?;
    let mut points = Vec::new();
    let mut level = Setting {
        step: base.step,
        ..Setting::REFERENCE_START
    };
    let run_at = |st: &Setting| {
        let mut s = base.clone();
        st.apply(&mut s);
        record(&s)
    };
    let mut prev = run_at(&level)?;
    let mut reference = None;
    let mut last_change = None;
    for k in 1..=MAX_LEVELS {
        let next = Setting {
            physics_step: level.physics_step / 2.0,
            iterations: level.iterations * 2,
            ..level
        };
        let tr = run_at(&next)?;
        let (dt, dl, dp) = deviation(&prev, &tr);
        let p = Point {
            kind: format!("reference-{k}"),
            setting: level,
            real_time_factor: prev.rtf,
            max_tilt_dev_deg: dt,
            max_length_dev_mm: dl,
            final_pos_dev_m: dp,
        };
        progress(&p);
        points.push(p);
        // converged: the coarser of the pair is within CONVERGED_DEG of the finer; or the
        // change stopped shrinking (QuickStep's own noise floor): refining buys nothing more
        let floor = last_change.is_some_and(|c: f64| dt >= c);
        if dt < CONVERGED_DEG || floor {
            reference = Some((level, prev));
            break;
        }
        last_change = Some(dt);
        level = next;
        prev = tr;
    }
    let Some((reference_setting, reference_trace)) = reference else {
        let _ = write_csv(out, &points);
        return Err(Error::Invalid(format!(
            "{}: the reference did not converge within {MAX_LEVELS} refinements (last change {:.4} deg, \
             more than {CONVERGED_DEG} deg); see {}",
            base.name,
            points.last().map_or(f64::NAN, |p| p.max_tilt_dev_deg),
            out.join("frontier.csv").display()
        )));
    };
    points.push(Point {
        kind: "reference".into(),
        setting: reference_setting,
        real_time_factor: reference_trace.rtf,
        max_tilt_dev_deg: 0.0,
        max_length_dev_mm: 0.0,
        final_pos_dev_m: 0.0,
    });
    for st in settings {
        let tr = run_at(st)?;
        let (dt, dl, dp) = deviation(&tr, &reference_trace);
        let p = Point {
            kind: "grid".into(),
            setting: *st,
            real_time_factor: tr.rtf,
            max_tilt_dev_deg: dt,
            max_length_dev_mm: dl,
            final_pos_dev_m: dp,
        };
        progress(&p);
        points.push(p);
    }
    write_csv(out, &points)?;
    crate::output::plots::frontier_plot(&out.join("frontier.png"), &base.name, base.step, &points)?;
    Ok(points)
}

fn write_csv(out: &Path, points: &[Point]) -> Result<(), Error> {
    let mut s = String::from(
        "kind,physics_step,iterations,sor,step,real_time_factor,max_tilt_dev_deg,max_length_dev_mm,final_pos_dev_m,erp,cfm,contacts\n",
    );
    for p in points {
        let st = &p.setting;
        s.push_str(&format!(
            "{},{},{},{},{},{},{},{},{},{},{},{}\n",
            p.kind,
            st.physics_step,
            st.iterations,
            st.sor,
            comm_step(st.step, st.physics_step),
            p.real_time_factor,
            p.max_tilt_dev_deg,
            p.max_length_dev_mm,
            p.final_pos_dev_m,
            st.erp,
            st.cfm,
            st.contacts
        ));
    }
    let path = out.join("frontier.csv");
    std::fs::write(&path, s).map_err(|e| Error::io(&path, e))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn trace(t: &[f64], roll: &[f64]) -> Trace {
        Trace {
            t: t.to_vec(),
            rp: roll.iter().map(|&r| (r, 0.0)).collect(),
            len: t.iter().map(|_| vec![0.1]).collect(),
            end: [0.0; 3],
            rtf: 1.0,
        }
    }

    #[test]
    fn deviation_interpolates_the_reference_at_the_candidates_times() {
        // reference: a ramp sampled every 1 ms; candidate every 2 ms, 0.001 rad above it
        let rt: Vec<f64> = (1..=10).map(|k| k as f64 * 0.001).collect();
        let r = trace(&rt, &rt.iter().map(|t| 10.0 * t).collect::<Vec<_>>());
        let ct: Vec<f64> = (1..=5).map(|k| k as f64 * 0.002).collect();
        let c = trace(
            &ct,
            &ct.iter().map(|t| 10.0 * t + 0.001).collect::<Vec<_>>(),
        );
        let (dt, dl, dp) = deviation(&c, &r);
        assert!((dt - 0.001f64.to_degrees()).abs() < 1e-9, "{dt}");
        assert_eq!((dl, dp), (0.0, 0.0));
    }

    #[test]
    fn communication_steps_become_multiples_of_the_physics_step() {
        assert_eq!(comm_step(0.002, 0.005), 0.005);
        assert_eq!(comm_step(0.002, 0.001), 0.002);
        assert!((comm_step(0.01, 0.004) - 0.012).abs() < 1e-15);
    }
}
