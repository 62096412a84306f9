//! `levelsim frontier`: how far each physics setting's run is from a converged one, against
//! how fast it runs.
//!
//! 1. Reference ladder: the scenario at [`LADDER`] (2 ms / 25 iterations, then the physics step
//!    halved and the iterations doubled, to 0.25 ms / 200). Each successive pair is compared
//!    after start-up (from the later of the two runs' start-up ends): largest payload-tilt trace
//!    difference \[deg\], piston-length difference \[mm\], payload-position difference \[mm\]. The
//!    ladder has converged when the tilt differences shrink from pair to pair and the last pair
//!    is within [`CONVERGED_DEG`], [`CONVERGED_LENGTH_MM`] and [`CONVERGED_POSITION_MM`]; the
//!    finest run is then the reference. `reference-N` rows of the CSV show each pair's
//!    differences (row N: level N against level N + 1).
//! 2. Grid: every [`Setting`] is run once (library controllers, no files) and compared with the
//!    reference on its own output times after start-up (the reference interpolated linearly;
//!    from the later of the two start-up ends, as on the ladder): largest payload tilt deviation `|(roll, pitch) - (roll, pitch)_ref|` \[deg\], largest piston-length
//!    deviation over all robots \[mm\], final payload position deviation \[m\], real-time factor.
//! 3. `frontier.csv` (one row per setting and per reference level) and `frontier.png` (real-time
//!    factor against the tilt deviation).

use crate::Error;
use crate::scenario::{ControllerImpl, Scenario};
use crate::sim::{Options, Simulation};
use std::path::Path;
use std::time::Instant;

mod plot;

/// The last pair of the ladder converged when its payload-tilt traces differ by less than this
/// after start-up \[deg\] (half the `default` preset's 0.02 deg budget).
pub const CONVERGED_DEG: f64 = 0.01;
/// ... and its piston lengths by less than this \[mm\].
pub const CONVERGED_LENGTH_MM: f64 = 0.5;
/// ... and its payload positions by less than this \[mm\].
pub const CONVERGED_POSITION_MM: f64 = 5.0;
/// The reference ladder: physics step \[s\] and QuickStep iterations, coarsest first.
pub const LADDER: [(f64, i32); 4] = [(0.002, 25), (0.001, 50), (0.0005, 100), (0.00025, 200)];

/// One physics setting.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Setting {
    /// Physics step \[s\].
    pub physics_step: f64,
    /// QuickStep iterations.
    pub iterations: i32,
    /// Over-relaxation factor.
    pub sor: f64,
    /// Communication step \[s\] (raised to a multiple of the physics step).
    pub step: f64,
    /// ODE's global ERP \[1\].
    pub erp: f64,
    /// ODE's global CFM \[1\].
    pub cfm: f64,
    /// Most contact points per colliding pair (a wheel on the ground).
    pub contacts: usize,
}

impl Setting {
    /// The reference ladder's settings apart from step and iterations: ODE's SOR 1.3 and the
    /// world's ERP 0.2, CFM 1e-7, 8 contacts per pair (the communication step is the
    /// scenario's).
    pub const REFERENCE_START: Setting = Setting {
        physics_step: 0.002,
        iterations: 25,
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
    /// Per row: roll, pitch \[rad\].
    rp: Vec<(f64, f64)>,
    /// Per row: every piston length \[m\].
    len: Vec<Vec<f64>>,
    /// Per row: payload position \[m\].
    pos: Vec<[f64; 3]>,
    /// End of start-up \[s\], if reached.
    startup: Option<f64>,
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
        pos: Vec::new(),
        startup: None,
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
        tr.pos.push(o.payload_pos);
    }
    tr.startup = sim.startup_done;
    tr.end = sim.plant_outputs().payload_pos;
    tr.rtf = duration / wall.elapsed().as_secs_f64().max(1e-9);
    Ok(tr)
}

/// Deviations of `c` from `r` at `c`'s output times from `from` \[s\] on.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
struct Deviation {
    /// Largest payload-tilt difference \[deg\].
    tilt_deg: f64,
    /// Largest piston-length difference \[mm\].
    length_mm: f64,
    /// Largest payload-position difference \[mm\].
    position_mm: f64,
    /// Final payload position difference \[m\].
    end_m: f64,
}

fn deviation(c: &Trace, r: &Trace, from: f64) -> Deviation {
    let (mut tilt, mut len, mut pos) = (0.0f64, 0.0f64, 0.0f64);
    let mut j = 0;
    for (k, &t) in c.t.iter().enumerate() {
        while j + 1 < r.t.len() && r.t[j + 1] < t {
            j += 1;
        }
        if j + 1 >= r.t.len() {
            break;
        }
        if t < from {
            continue;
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
        if let (Some(cp), Some(a), Some(b)) = (c.pos.get(k), r.pos.get(j), r.pos.get(j + 1)) {
            let d = (0..3)
                .map(|i| (cp[i] - lerp(a[i], b[i])).powi(2))
                .sum::<f64>()
                .sqrt();
            pos = pos.max(d);
        }
    }
    let end = (0..3)
        .map(|i| (c.end[i] - r.end[i]).powi(2))
        .sum::<f64>()
        .sqrt();
    Deviation {
        tilt_deg: tilt,
        length_mm: len * 1e3,
        position_mm: pos * 1e3,
        end_m: end,
    }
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
    /// Largest payload-tilt deviation from the reference \[deg\].
    pub max_tilt_dev_deg: f64,
    /// Largest piston-length deviation \[mm\].
    pub max_length_dev_mm: f64,
    /// Final payload position deviation \[m\].
    pub final_pos_dev_m: f64,
    /// Largest payload-position deviation over the trace \[mm\] (after start-up on the ladder).
    pub max_pos_dev_mm: f64,
    /// When this setting's run ended its start-up \[s\] (NaN: it did not).
    pub startup_end_s: f64,
}

/// `x <= limit`, false for NaN.
fn within(x: f64, limit: f64) -> bool {
    x <= limit
}

/// The reference ladder's verdict.
#[derive(Debug, Clone, PartialEq)]
pub struct Ladder {
    /// One row per successive pair (`reference-N`: level N against N + 1).
    pub pairs: Vec<Point>,
    /// The tilt differences shrink and the last pair is within the limits.
    pub converged: bool,
    /// Why not, if not.
    pub reason: String,
}

impl Ladder {
    /// Judge a ladder's pairs against the limits.
    pub fn judge(pairs: Vec<Point>) -> Self {
        let mut why = Vec::new();
        for w in pairs.windows(2) {
            if w[1].max_tilt_dev_deg >= w[0].max_tilt_dev_deg {
                why.push(format!(
                    "the tilt difference grew from {} to {}: {:.4} -> {:.4} deg",
                    w[0].kind, w[1].kind, w[0].max_tilt_dev_deg, w[1].max_tilt_dev_deg
                ));
            }
        }
        if let Some(l) = pairs.last() {
            if !within(l.max_tilt_dev_deg, CONVERGED_DEG) {
                why.push(format!(
                    "last tilt difference {:.4} deg > {CONVERGED_DEG} deg",
                    l.max_tilt_dev_deg
                ));
            }
            if !within(l.max_length_dev_mm, CONVERGED_LENGTH_MM) {
                why.push(format!(
                    "last piston-length difference {:.3} mm > {CONVERGED_LENGTH_MM} mm",
                    l.max_length_dev_mm
                ));
            }
            if !within(l.max_pos_dev_mm, CONVERGED_POSITION_MM) {
                why.push(format!(
                    "last position difference {:.2} mm > {CONVERGED_POSITION_MM} mm",
                    l.max_pos_dev_mm
                ));
            }
        } else {
            why.push("no pair".into());
        }
        Ladder {
            converged: why.is_empty(),
            reason: why.join("; "),
            pairs,
        }
    }
}

/// Run the reference ladder and `settings` on `base`; write `frontier.csv` and `frontier.png`
/// into `out`; `progress` is told each finished row.
/// The ladder runs its first `levels` (2 to 4) levels. `on_ladder` is told the ladder's verdict before the grid runs. A ladder that did not
/// converge is an error, after the grid has run against its finest level and the files are
/// written.
pub fn frontier(
    base: &Scenario,
    settings: &[Setting],
    levels: usize,
    out: &Path,
    mut progress: impl FnMut(&Point),
    mut on_ladder: impl FnMut(&Ladder),
) -> Result<Vec<Point>, Error> {
    std::fs::create_dir_all(out).map_err(|e| Error::io(out, e))?;
    let run_at = |st: &Setting| {
        let mut s = base.clone();
        st.apply(&mut s);
        record(&s)
    };
    let levels: Vec<Setting> = LADDER
        .iter()
        .take(levels.clamp(2, LADDER.len()))
        .map(|&(physics_step, iterations)| Setting {
            physics_step,
            iterations,
            step: base.step,
            ..Setting::REFERENCE_START
        })
        .collect();
    let mut prev = run_at(&levels[0])?;
    let mut pairs = Vec::new();
    for (k, next) in levels.iter().enumerate().skip(1) {
        let tr = run_at(next)?;
        let from = prev.startup.unwrap_or(0.0).max(tr.startup.unwrap_or(0.0));
        let d = deviation(&prev, &tr, from);
        let p = Point {
            kind: format!("reference-{k}"),
            setting: levels[k - 1],
            real_time_factor: prev.rtf,
            max_tilt_dev_deg: d.tilt_deg,
            max_length_dev_mm: d.length_mm,
            final_pos_dev_m: d.end_m,
            max_pos_dev_mm: d.position_mm,
            startup_end_s: prev.startup.unwrap_or(f64::NAN),
        };
        progress(&p);
        pairs.push(p);
        prev = tr;
    }
    let (reference_setting, reference_trace) = (levels[levels.len() - 1], prev);
    let ladder = Ladder::judge(pairs);
    on_ladder(&ladder);
    let mut points = ladder.pairs.clone();
    points.push(Point {
        kind: "reference".into(),
        setting: reference_setting,
        real_time_factor: reference_trace.rtf,
        max_tilt_dev_deg: 0.0,
        max_length_dev_mm: 0.0,
        final_pos_dev_m: 0.0,
        max_pos_dev_mm: 0.0,
        startup_end_s: reference_trace.startup.unwrap_or(f64::NAN),
    });
    for st in settings {
        let tr = run_at(st)?;
        let from = tr
            .startup
            .unwrap_or(0.0)
            .max(reference_trace.startup.unwrap_or(0.0));
        let d = deviation(&tr, &reference_trace, from);
        let p = Point {
            kind: "grid".into(),
            setting: *st,
            real_time_factor: tr.rtf,
            max_tilt_dev_deg: d.tilt_deg,
            max_length_dev_mm: d.length_mm,
            final_pos_dev_m: d.end_m,
            max_pos_dev_mm: d.position_mm,
            startup_end_s: tr.startup.unwrap_or(f64::NAN),
        };
        progress(&p);
        points.push(p);
    }
    write_csv(out, &points)?;
    if !settings.is_empty() {
        plot::frontier_plot(&out.join("frontier.png"), &base.name, base.step, &points)?;
    }
    if !ladder.converged {
        return Err(Error::Invalid(format!(
            "{}: the reference ladder did not converge ({}); see {}",
            base.name,
            ladder.reason,
            out.join("frontier.csv").display()
        )));
    }
    Ok(points)
}

fn write_csv(out: &Path, points: &[Point]) -> Result<(), Error> {
    let mut s = String::from(
        "kind,physics_step,iterations,sor,step,real_time_factor,max_tilt_dev_deg,max_length_dev_mm,final_pos_dev_m,erp,cfm,contacts,max_pos_dev_mm,startup_end_s\n",
    );
    for p in points {
        let st = &p.setting;
        s.push_str(&format!(
            "{},{},{},{},{},{},{},{},{},{},{},{},{},{}\n",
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
            st.contacts,
            p.max_pos_dev_mm,
            p.startup_end_s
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
            pos: t.iter().map(|_| [0.0; 3]).collect(),
            startup: None,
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
        let d = deviation(&c, &r, 0.0);
        assert!((d.tilt_deg - 0.001f64.to_degrees()).abs() < 1e-9, "{d:?}");
        assert_eq!((d.length_mm, d.position_mm, d.end_m), (0.0, 0.0, 0.0));
        // from a time on: the candidate's earlier rows do not count
        let mut c2 = c;
        c2.rp[0].0 += 1.0;
        assert!(deviation(&c2, &r, 0.003).tilt_deg < 0.06);
        assert!(deviation(&c2, &r, 0.0).tilt_deg > 50.0);
    }

    #[test]
    fn communication_steps_become_multiples_of_the_physics_step() {
        assert_eq!(comm_step(0.002, 0.005), 0.005);
        assert_eq!(comm_step(0.002, 0.001), 0.002);
        assert!((comm_step(0.01, 0.004) - 0.012).abs() < 1e-15);
    }
}
