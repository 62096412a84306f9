//! One leveler for the whole team: a constrained model-predictive controller over the payload's
//! plane model, the pistons' stroke and speed limits and the look-ahead's preview.
//!
//! # The model
//!
//! `n` pistons at `p_i = (x_i, y_i)` (payload frame) hold a rigid payload. To first order the
//! plane through the piston tops is `s_i = h + roll (y_i - y_c) - pitch (x_i - x_c)` ([`crate::frame`];
//! `(x_c, y_c)` the pistons' centroid), so with the support heights `s = g + l` (ground and
//! chassis `g`, piston lengths `l`) the least-squares plane is `(h, roll, pitch) = (A^T A)^-1 A^T s`
//! with `A = [1, y_i - y_c, -(x_i - x_c)]` (`n x 3`; exact for three robots). The tilt's part is
//! `theta = M s` (`M`: the last two rows, `2 x n`): a piston change `dl` tilts the payload by
//! `M dl`. The ground the team drives over adds a tilt rate `w`, which the look-ahead
//! ([`crate::preview`]) measures before the payload feels it: its rate, announced
//! `preview_lead` seconds ahead, is kept, and each step `j` of the horizon takes the ground rate
//! `w_j` announced for it (`preview_lead - j T` ago).
//!
//! Each piston tracks its length target through its PID ([`crate::pid`]); the controller models
//! that loop as a first-order lag of time constant `tau` (`tracking_time_constant`), sampled at
//! the update period `T`: `l_{k+1} = a l_k + (1 - a) u_k`, `a = exp(-T / tau)`, `u_k` the
//! target held over update `k`. The predicted tilt over the horizon is then
//!
//! `theta_k = theta_0 + M (l_k - l_0) + T (w_0 + .. + w_{k-1})`, `k = 1..N`,
//!
//! linear in the targets `u_0 .. u_{N-1}`: `theta_0` is the IMU's tilt and `l_0` the measured
//! lengths, so the feedback is the measurement, every update.
//!
//! # The QP (one per update)
//!
//! minimise over `u = (u_0, .., u_{N-1})` (`n N` targets, in mm about `mean_length`):
//!
//! `sum_k |R (theta_k - theta_d)|^2 q + c sum_k (mean_i u_k,i)^2 + r sum_k |u_k - u_{k-1}|^2`
//!
//! (`R` the pistons' rms lever arm, so the tilt error counts as the length it is at a typical
//! robot; `q = tilt_weight`, `c = centre_weight`: keeps the mean stroke centred, `r =
//! move_weight`: smooth targets, `u_{-1}` the target now) subject to
//!
//! - the stroke: `margin <= u_k,i <= stroke - margin` (every robot, every step);
//! - the speed: `|u_k,i - l_k,i| <= v_max T / (1 - a)`, i.e. the lag model's piston speed
//!   averaged over an update, `(1 - a)(u - l) / T`, stays within `piston_max_speed` (at the
//!   update's start the lag moves `(u - l) / tau`, up to 1.2 times that at the defaults; the
//!   slider's own speed limit takes the rest).
//!
//! The Hessian and the constraint matrix depend on the geometry and the gains only: they are
//! built once ([`osqp`], sparse ADMM; its step starts from the same value at every solve and
//! adapts at a fixed iteration interval, so that every solve is a pure function of its data);
//! each update changes the linear cost and the speed bounds, and
//! is warm-started from the last plan shifted by one step (the plan is in the state, so a
//! restored controller solves bit for bit as the saved one would). The first target goes to
//! the pistons; the rest of the plan is the next update's starting point.
//!
//! What it gives that the per-robot plane law ([`crate::leveling`]) cannot: the team's height
//! is a free direction of the tilt, so when one robot runs out of stroke the others take the
//! correction (the plane law's robot clamps and the others move only their own rows' share);
//! the speed limit is known, so targets do not run far ahead of what the pistons can follow; the preview is planned over the
//! horizon, not fed forward as one rate.
//!
//! Start-up and load sharing are as the plane law's: the targets ramp to `mean_length` at
//! `startup_rate`, leveling starts once every piston is within `startup_tolerance` of it (plus
//! its load offset); with more than three robots each target carries the load term's offset
//! (the directions that change no tilt and no height: [`crate::leveling`]'s load sharing),
//! outside the QP, in start-up too (the touch-down).
//!
//! Units: SI at the interface; the QP works in millimetres (its tolerances are then 1 um).

use crate::pid::Pid;
use nalgebra::{DMatrix, DVector, Matrix3};
use std::time::Duration;

/// Most robots one team leveler serves.
pub const MAX_ROBOTS: usize = 8;
/// Longest horizon \[updates\].
pub const MAX_HORIZON: usize = 50;
/// Longest preview lead \[updates\] (the announcements kept).
pub const MAX_LEAD: usize = 1000;

/// Parameters of the team leveler.
#[derive(Debug, Clone, PartialEq)]
pub struct TeamLevelerConfig {
    /// The pistons in the payload frame \[m\] (3 to [`MAX_ROBOTS`]).
    pub robots: Vec<[f64; 2]>,
    /// Piston stroke \[m\].
    pub stroke: f64,
    /// The length the pistons work about \[m\].
    pub mean_length: f64,
    /// Time between two updates (the IMU period) \[s\].
    pub update_period: f64,
    /// Speed of the start-up ramp [m/s].
    pub startup_rate: f64,
    /// Leveling starts when every piston is within this of `mean_length` plus its load
    /// offset \[m\].
    pub startup_tolerance: f64,
    /// The pistons' speed limit [m/s].
    pub piston_max_speed: f64,
    /// The piston loop's time constant, as the model sees it \[s\].
    pub tracking_time_constant: f64,
    /// Horizon \[updates\].
    pub horizon: usize,
    /// Weight on the tilt error (as length at the rms lever arm) \[1\].
    pub tilt_weight: f64,
    /// Weight on the mean target's distance from `mean_length` \[1\].
    pub centre_weight: f64,
    /// Weight on target changes between updates \[1\].
    pub move_weight: f64,
    /// Targets stay this far inside the stroke \[m\].
    pub stroke_margin: f64,
    /// Gain on the preview \[1\] (0: feedback alone).
    pub preview_gain: f64,
    /// How far ahead in time the preview's rate is \[s\] (the look-ahead reads the ground
    /// `preview_lead` seconds ahead, `controller.preview_lead`): the rate announced now is the
    /// ground's at `t + preview_lead`, so the plan keeps the announcements of the last
    /// `preview_lead` seconds and takes, for each step of its horizon, the one that is due.
    pub preview_lead: f64,
    /// false: the pistons hold `mean_length` after start-up (the uncontrolled team).
    pub leveling: bool,
    /// Each robot's static share of the payload's weight \[N\] (the load term's goal).
    pub load_share: Vec<f64>,
    /// Admittance gain of the load term [m/(N s)]; 0: off.
    pub load_gain: f64,
    /// Largest offset the load term may give a target \[m\].
    pub load_offset_max: f64,
}

impl Default for TeamLevelerConfig {
    fn default() -> Self {
        Self {
            robots: vec![[-0.5, 1.0], [-0.5, -1.0], [0.5, 0.0]],
            stroke: 0.25,
            mean_length: 0.125,
            update_period: 0.02,
            startup_rate: 0.05,
            startup_tolerance: 0.002,
            piston_max_speed: 0.03,
            tracking_time_constant: 0.05,
            horizon: 10,
            tilt_weight: 1.0,
            centre_weight: 0.001,
            move_weight: 0.05,
            stroke_margin: 0.001,
            preview_gain: 1.0,
            preview_lead: 0.5,
            leveling: true,
            load_share: vec![0.0; 3],
            load_gain: 0.0,
            load_offset_max: 0.05,
        }
    }
}

/// Why a team leveler cannot be built from a configuration.
#[derive(Debug, Clone, PartialEq)]
pub struct ConfigError(pub String);

impl std::fmt::Display for ConfigError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for ConfigError {}

fn in_range(name: &str, x: f64, min: f64, max: f64, unit: &str) -> Result<(), ConfigError> {
    if !(x >= min && x <= max) {
        return Err(ConfigError(format!(
            "{name} = {x} {unit}: must be in [{min}, {max}] {unit}"
        )));
    }
    Ok(())
}

impl TeamLevelerConfig {
    /// Check every field and the fields together (NaN fails).
    pub fn check(&self) -> Result<(), ConfigError> {
        let n = self.robots.len();
        if !(3..=MAX_ROBOTS).contains(&n) {
            return Err(ConfigError(format!(
                "robots = {n}: a team leveler serves 3 to {MAX_ROBOTS} robots"
            )));
        }
        if self.load_share.len() != n {
            return Err(ConfigError(format!(
                "{} load shares for {n} robots",
                self.load_share.len()
            )));
        }
        for (i, p) in self.robots.iter().enumerate() {
            for (axis, v) in ["x", "y"].iter().zip(p) {
                in_range(&format!("robot {} {axis}", i + 1), *v, -100.0, 100.0, "m")?;
            }
            in_range(
                &format!("robot {} load_share", i + 1),
                self.load_share[i],
                -1e6,
                1e6,
                "N",
            )?;
        }
        in_range("stroke", self.stroke, 1e-3, 10.0, "m")?;
        in_range("mean_length", self.mean_length, 0.0, self.stroke, "m")?;
        in_range("update_period", self.update_period, 1e-4, 1.0, "s")?;
        in_range("startup_rate", self.startup_rate, 1e-6, 10.0, "m/s")?;
        in_range(
            "startup_tolerance",
            self.startup_tolerance,
            0.0,
            self.stroke,
            "m",
        )?;
        in_range("piston_max_speed", self.piston_max_speed, 1e-6, 10.0, "m/s")?;
        in_range(
            "tracking_time_constant",
            self.tracking_time_constant,
            1e-4,
            10.0,
            "s",
        )?;
        if !(1..=MAX_HORIZON).contains(&self.horizon) {
            return Err(ConfigError(format!(
                "horizon = {} updates: must be in [1, {MAX_HORIZON}]",
                self.horizon
            )));
        }
        in_range("tilt_weight", self.tilt_weight, 1e-6, 1e6, "")?;
        in_range("centre_weight", self.centre_weight, 0.0, 1e6, "")?;
        in_range("move_weight", self.move_weight, 1e-9, 1e6, "")?;
        in_range(
            "stroke_margin",
            self.stroke_margin,
            0.0,
            0.25 * self.stroke,
            "m",
        )?;
        in_range("preview_gain", self.preview_gain, 0.0, 10.0, "")?;
        in_range("preview_lead", self.preview_lead, 0.0, 5.0, "s")?;
        if self.preview_lead / self.update_period > MAX_LEAD as f64 {
            return Err(ConfigError(format!(
                "preview_lead = {} s is {} update periods; at most {MAX_LEAD}",
                self.preview_lead,
                (self.preview_lead / self.update_period).round()
            )));
        }
        in_range("load_gain", self.load_gain, 0.0, 1.0, "m/(N s)")?;
        in_range(
            "load_offset_max",
            self.load_offset_max,
            0.0,
            self.stroke,
            "m",
        )?;
        if !(self.stroke_margin <= self.mean_length
            && self.mean_length <= self.stroke - self.stroke_margin)
        {
            return Err(ConfigError(format!(
                "mean_length = {} m must lie inside the stroke's margins [{}, {}] m",
                self.mean_length,
                self.stroke_margin,
                self.stroke - self.stroke_margin
            )));
        }
        tilt_map(&self.robots)?;
        Ok(())
    }

    /// The lag model's factor per update, `a = exp(-T / tau)`.
    pub fn lag(&self) -> f64 {
        (-self.update_period / self.tracking_time_constant).exp()
    }

    /// The preview lead in updates.
    pub fn lead_updates(&self) -> usize {
        (self.preview_lead / self.update_period).round() as usize
    }

    /// The largest distance of a target from its predicted length, `v_max T / (1 - a)` \[m\].
    pub fn gap(&self) -> f64 {
        self.piston_max_speed * self.update_period / (1.0 - self.lag())
    }
}

/// The tilt map `M` (2 x n: roll, pitch per metre of each piston) and the rms lever arm \[m\];
/// refused for supports on one line.
pub fn tilt_map(robots: &[[f64; 2]]) -> Result<(DMatrix<f64>, f64), ConfigError> {
    let n = robots.len();
    let cx = robots.iter().map(|p| p[0]).sum::<f64>() / n as f64;
    let cy = robots.iter().map(|p| p[1]).sum::<f64>() / n as f64;
    let a = DMatrix::from_fn(n, 3, |i, j| match j {
        0 => 1.0,
        1 => robots[i][1] - cy,
        _ => -(robots[i][0] - cx),
    });
    let ata: Matrix3<f64> = Matrix3::from_iterator((a.transpose() * &a).iter().copied());
    let lever2 = robots
        .iter()
        .map(|p| (p[0] - cx).powi(2) + (p[1] - cy).powi(2))
        .sum::<f64>()
        / n as f64;
    // collinear supports: A^T A is singular (relative to the team's size)
    let inv = ata
        .try_inverse()
        .filter(|_| ata.determinant().abs() > 1e-9 * (n as f64 * lever2).powi(2) * n as f64)
        .ok_or_else(|| {
            ConfigError("the robots lie on one line: no plane through their pistons".into())
        })?;
    let inv = DMatrix::from_iterator(3, 3, inv.iter().copied());
    let pinv = inv * a.transpose();
    Ok((pinv.rows(1, 2).into_owned(), lever2.sqrt()))
}

/// Where the team leveler is in its life.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum TeamPhase {
    /// No update yet.
    #[default]
    Idle,
    /// Targets ramping to the mean length.
    Startup,
    /// The QP runs.
    Leveling,
}

impl TeamPhase {
    /// The state's encoding.
    pub fn code(self) -> u64 {
        match self {
            Self::Idle => 0,
            Self::Startup => 1,
            Self::Leveling => 2,
        }
    }
    /// From the state's encoding.
    pub fn from_code(c: u64) -> Option<Self> {
        match c {
            0 => Some(Self::Idle),
            1 => Some(Self::Startup),
            2 => Some(Self::Leveling),
            _ => None,
        }
    }
}

/// The team's inputs of one step.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct TeamInput {
    /// Payload roll, pitch from the IMU \[rad\].
    pub tilt: [f64; 2],
    /// Desired roll, pitch \[rad\].
    pub target_tilt: [f64; 2],
    /// The tilt rate the ground ahead is about to cause, roll and pitch [rad/s].
    pub preview_rate: [f64; 2],
    /// Each piston's measured length \[m\].
    pub length: Vec<f64>,
    /// Each piston's measured velocity [m/s].
    pub velocity: Vec<f64>,
    /// Each piston's measured load \[N\].
    pub load: Vec<f64>,
}

/// What the last QP did.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct SolveReport {
    /// OSQP's own time for the solve \[s\] (the first solve of an instance includes the
    /// solver's setup).
    pub time: Duration,
    /// ADMM iterations.
    pub iterations: u32,
    /// Solved to the tolerances (false: the plan was its best iterate, clamped to the limits).
    pub solved: bool,
}

/// The team leveler's state (plain data but for the solver, which is rebuilt from the config).
pub struct TeamLeveler {
    cfg: TeamLevelerConfig,
    /// Phase.
    pub phase: TeamPhase,
    /// The plane targets now \[m\] (without the load offsets).
    pub target: Vec<f64>,
    /// The load term's offsets \[m\].
    pub offset: Vec<f64>,
    /// Each robot's target was held at a stroke limit by the last update.
    pub saturated: Vec<bool>,
    /// Time of the next update \[s\].
    pub next_update: f64,
    /// When leveling started \[s\] (NaN before).
    pub leveling_since: f64,
    /// Updates done.
    pub updates: u64,
    /// Updates whose QP was not solved to its tolerances.
    pub failures: u64,
    /// The last plan (mm, `n N`) and its constraint multipliers (`2 n N`): the warm start.
    pub plan: Vec<f64>,
    /// The last plan's multipliers.
    pub duals: Vec<f64>,
    /// The preview rates announced at the last updates (gain applied, oldest first; at most
    /// `lead_updates() + 1`) [rad/s].
    pub previews: Vec<[f64; 2]>,
    /// The piston PIDs.
    pub pid: Vec<Pid>,
    /// The last update's solve.
    pub last: SolveReport,
    qp: Option<Qp>,
}

impl Clone for TeamLeveler {
    fn clone(&self) -> Self {
        // the solver's workspace is rebuilt from the config at the next update (every solve is
        // warm-started from `plan` and `duals`, so the clone solves as the original would)
        Self {
            cfg: self.cfg.clone(),
            phase: self.phase,
            target: self.target.clone(),
            offset: self.offset.clone(),
            saturated: self.saturated.clone(),
            next_update: self.next_update,
            leveling_since: self.leveling_since,
            updates: self.updates,
            failures: self.failures,
            plan: self.plan.clone(),
            duals: self.duals.clone(),
            previews: self.previews.clone(),
            pid: self.pid.clone(),
            last: self.last,
            qp: None,
        }
    }
}

impl std::fmt::Debug for TeamLeveler {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("TeamLeveler")
            .field("phase", &self.phase)
            .field("target", &self.target)
            .field("offset", &self.offset)
            .field("updates", &self.updates)
            .finish_non_exhaustive()
    }
}

/// The QP's fixed parts and its solver.
struct Qp {
    n: usize,
    h: usize,
    /// `a^k`, k = 0..=N.
    powers: Vec<f64>,
    /// Tilt error per target (2N x nN), scaled by R sqrt(q).
    e: DMatrix<f64>,
    /// Tilt per metre of each piston (2 x n), scaled by R sqrt(q) and to mm.
    m: DMatrix<f64>,
    gap_mm: f64,
    lo_mm: f64,
    hi_mm: f64,
    /// A tilt \[rad\] as the QP's error: mm at the rms lever, times sqrt(tilt_weight).
    tilt_scale: f64,
    move_weight: f64,
    solver: osqp::Problem,
}

/// `a` as OSQP's compressed columns, its entries where `keep(row, column)` (and not zero).
fn csc_of(a: &DMatrix<f64>, keep: impl Fn(usize, usize) -> bool) -> osqp::CscMatrix<'static> {
    let (m, n) = a.shape();
    let mut indptr = Vec::with_capacity(n + 1);
    let mut indices = Vec::new();
    let mut data = Vec::new();
    indptr.push(0);
    for j in 0..n {
        for i in 0..m {
            let v = a[(i, j)];
            if v != 0.0 && keep(i, j) {
                indices.push(i);
                data.push(v);
            }
        }
        indptr.push(indices.len());
    }
    osqp::CscMatrix {
        nrows: m,
        ncols: n,
        indptr: indptr.into(),
        indices: indices.into(),
        data: data.into(),
    }
}

/// The QP's matrices for a configuration: `(P, A, E, M)` (dense; tests read them): the
/// Hessian, the constraints (box, then the speed rows), the tilt errors per target and the
/// scaled tilt map (mm of error per mm of piston).
fn matrices(cfg: &TeamLevelerConfig) -> (DMatrix<f64>, DMatrix<f64>, DMatrix<f64>, DMatrix<f64>) {
    let n = cfg.robots.len();
    let h = cfg.horizon;
    let nv = n * h;
    let a = cfg.lag();
    let (m, lever) = tilt_map(&cfg.robots).expect("checked");
    // tilt [rad] per mm, as mm at the rms lever, times sqrt(q)
    let m = m * (lever * cfg.tilt_weight.sqrt());
    // lengths l_1..l_N from targets: block (k, j) = a^(k-j) (1 - a) I, j <= k
    let mut lam = DMatrix::zeros(nv, nv);
    for k in 0..h {
        for j in 0..=k {
            let c = a.powi((k - j) as i32) * (1.0 - a);
            for i in 0..n {
                lam[(k * n + i, j * n + i)] = c;
            }
        }
    }
    // tilt errors of k = 1..N
    let mut e = DMatrix::zeros(2 * h, nv);
    for k in 0..h {
        let rows = &m * lam.rows(k * n, n);
        e.rows_mut(2 * k, 2).copy_from(&rows);
    }
    // centring: the mean of each step's targets
    let mut c = DMatrix::zeros(h, nv);
    for k in 0..h {
        for i in 0..n {
            c[(k, k * n + i)] = 1.0 / n as f64;
        }
    }
    // moves: u_k - u_{k-1}
    let mut d = DMatrix::zeros(nv, nv);
    for r in 0..nv {
        d[(r, r)] = 1.0;
        if r >= n {
            d[(r, r - n)] = -1.0;
        }
    }
    let p = (e.transpose() * &e
        + c.transpose() * &c * cfg.centre_weight
        + d.transpose() * &d * cfg.move_weight)
        * 2.0;
    // constraints: the box, then u_k - l_k (l_0 for k = 0)
    let mut s = DMatrix::identity(nv, nv);
    for k in 1..h {
        for col in 0..nv {
            for i in 0..n {
                s[(k * n + i, col)] -= lam[((k - 1) * n + i, col)];
            }
        }
    }
    let mut amat = DMatrix::zeros(2 * nv, nv);
    amat.rows_mut(0, nv).copy_from(&DMatrix::identity(nv, nv));
    amat.rows_mut(nv, nv).copy_from(&s);
    (p, amat, e, m)
}

/// OSQP's ADMM step at the start of every solve.
const RHO: f64 = 0.1;

fn settings() -> osqp::Settings {
    // the step adapts every 10 iterations (a fixed interval: OSQP's default times it by the
    // setup's wall time) and starts from RHO at every solve; no time limit; quiet: each
    // solve a function of its data and its warm start alone
    osqp::Settings::default()
        .verbose(false)
        .adaptive_rho(true)
        .adaptive_rho_interval(Some(10))
        .rho(RHO)
        .eps_abs(1e-4)
        .eps_rel(1e-4)
        .max_iter(4000)
        .polish(true)
        .warm_start(true)
}

impl Qp {
    fn new(cfg: &TeamLevelerConfig) -> Result<Self, ConfigError> {
        let nv = cfg.robots.len() * cfg.horizon;
        let (p, amat, e, m) = matrices(cfg);
        let (_, lever) = tilt_map(&cfg.robots)?;
        let lo_mm = (cfg.stroke_margin - cfg.mean_length) * 1000.0;
        let hi_mm = (cfg.stroke - cfg.stroke_margin - cfg.mean_length) * 1000.0;
        let gap_mm = cfg.gap() * 1000.0;
        let mut l = vec![lo_mm; 2 * nv];
        let mut u = vec![hi_mm; 2 * nv];
        for k in nv..2 * nv {
            l[k] = -gap_mm;
            u[k] = gap_mm;
        }
        let solver = osqp::Problem::new(
            csc_of(&p, |i, j| i <= j),
            &vec![0.0; nv],
            csc_of(&amat, |_, _| true),
            &l,
            &u,
            &settings(),
        )
        .map_err(|e| ConfigError(format!("the team leveler's QP cannot be set up: {e:?}")))?;
        let a = cfg.lag();
        Ok(Self {
            n: cfg.robots.len(),
            h: cfg.horizon,
            powers: (0..=cfg.horizon).map(|k| a.powi(k as i32)).collect(),
            e,
            m,
            gap_mm,
            lo_mm,
            hi_mm,
            tilt_scale: 1000.0 * lever * cfg.tilt_weight.sqrt(),
            move_weight: cfg.move_weight,
            solver,
        })
    }

    /// The linear cost and the bounds for a state, lengths in mm about the mean: `l0` the
    /// lengths (inside the box), `now` the targets now, `err0` the tilt error \[rad\], `w` the
    /// ground's tilt rate over each step of the horizon [rad/s], `period` \[s\].
    fn data(
        &self,
        l0: &[f64],
        now: &[f64],
        err0: [f64; 2],
        w: &[[f64; 2]],
        period: f64,
    ) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
        let (n, h) = (self.n, self.h);
        let nv = n * h;
        let ml0 = &self.m * DVector::from_column_slice(l0);
        // the tilt errors of a plan of zeros (the mean length held from now)
        let mut f = DVector::zeros(2 * h);
        let mut ground = [0.0; 2];
        for k in 1..=h {
            for r in 0..2 {
                ground[r] += w[k - 1][r] * period;
                f[2 * (k - 1) + r] =
                    self.tilt_scale * (err0[r] + ground[r]) + ml0[r] * (self.powers[k] - 1.0);
            }
        }
        let mut q = self.e.transpose() * &f * 2.0;
        for i in 0..n {
            q[i] -= 2.0 * self.move_weight * now[i];
        }
        let mut lo = vec![self.lo_mm; 2 * nv];
        let mut hi = vec![self.hi_mm; 2 * nv];
        for k in 0..h {
            for i in 0..n {
                let c = self.powers[k] * l0[i];
                lo[nv + k * n + i] = c - self.gap_mm;
                hi[nv + k * n + i] = c + self.gap_mm;
            }
        }
        (q.as_slice().to_vec(), lo, hi)
    }
}

/// One QP's data, for a reference solve in tests: minimise `x^T P x / 2 + q^T x` subject to
/// `lo <= A x <= hi` (x in mm about `mean_length`).
#[derive(Debug, Clone)]
pub struct QpData {
    /// Hessian (dense, symmetric).
    pub p: DMatrix<f64>,
    /// Linear cost.
    pub q: Vec<f64>,
    /// Constraint matrix.
    pub a: DMatrix<f64>,
    /// Lower bounds.
    pub lo: Vec<f64>,
    /// Upper bounds.
    pub hi: Vec<f64>,
}

impl TeamLeveler {
    /// A fresh team leveler for a checked configuration, with one PID per robot.
    pub fn new(cfg: TeamLevelerConfig, pid: Pid, force_bias: &[f64]) -> Result<Self, ConfigError> {
        cfg.check()?;
        let n = cfg.robots.len();
        if force_bias.len() != n {
            return Err(ConfigError(format!(
                "{} force biases for {n} robots",
                force_bias.len()
            )));
        }
        let nv = n * cfg.horizon;
        Ok(Self {
            phase: TeamPhase::Idle,
            target: vec![cfg.mean_length; n],
            offset: vec![0.0; n],
            saturated: vec![false; n],
            next_update: 0.0,
            leveling_since: f64::NAN,
            updates: 0,
            failures: 0,
            plan: vec![0.0; nv],
            duals: vec![0.0; 2 * nv],
            previews: Vec::new(),
            pid: force_bias
                .iter()
                .map(|&b| Pid {
                    force_bias: b,
                    ..pid
                })
                .collect(),
            last: SolveReport::default(),
            qp: None,
            cfg,
        })
    }

    /// The configuration.
    pub fn config(&self) -> &TeamLevelerConfig {
        &self.cfg
    }

    /// The team's size.
    pub fn robots(&self) -> usize {
        self.cfg.robots.len()
    }

    /// The QP the next update would solve for `input` (lengths clamped into the box, as the
    /// update does).
    pub fn qp_data(&self, input: &TeamInput) -> QpData {
        let (p, a, _, _) = matrices(&self.cfg);
        let qp = Qp::new(&self.cfg).expect("checked config");
        let (l0, now, err, w) = self.state_mm(input);
        let (q, lo, hi) = qp.data(&l0, &now, err, &w, self.cfg.update_period);
        QpData { p, q, a, lo, hi }
    }

    /// The ground's tilt rate over each step of the horizon [rad/s]: step `j` (from `t + j T`)
    /// takes the announcement made `lead - j` updates ago (the one due then), `now` this
    /// update's; past the lead, the latest; an announcement from before leveling started: 0.
    fn rates(&self, now: [f64; 2]) -> Vec<[f64; 2]> {
        let lead = self.cfg.lead_updates();
        let len = self.previews.len() + 1;
        let at = |back: usize| -> [f64; 2] {
            if back == 0 {
                now
            } else if back < len {
                self.previews[len - 1 - back]
            } else {
                [0.0; 2]
            }
        };
        (0..self.cfg.horizon)
            .map(|j| at(lead.saturating_sub(j)))
            .collect()
    }

    /// The QP's state from the inputs, mm about the mean (lengths without the load offsets,
    /// clamped into the box), the tilt error and the ground's rates over the horizon.
    fn state_mm(&self, input: &TeamInput) -> (Vec<f64>, Vec<f64>, [f64; 2], Vec<[f64; 2]>) {
        let c = &self.cfg;
        let lo = c.stroke_margin;
        let hi = c.stroke - c.stroke_margin;
        let l0 = (0..self.robots())
            .map(|i| ((input.length[i] - self.offset[i]).clamp(lo, hi) - c.mean_length) * 1000.0)
            .collect();
        let now = self
            .target
            .iter()
            .map(|t| (t - c.mean_length) * 1000.0)
            .collect();
        let err = [
            input.tilt[0] - input.target_tilt[0],
            input.tilt[1] - input.target_tilt[1],
        ];
        let g = c.preview_gain;
        let w = self.rates([g * input.preview_rate[0], g * input.preview_rate[1]]);
        (l0, now, err, w)
    }

    /// Solve one update's QP (warm-started from the last plan shifted by one step) and take
    /// its first targets.
    fn update(&mut self, input: &TeamInput) -> Result<(), ConfigError> {
        if self.qp.is_none() {
            self.qp = Some(Qp::new(&self.cfg)?);
        }
        let (l0, now, err, w) = self.state_mm(input);
        let (n, h) = (self.robots(), self.cfg.horizon);
        let nv = n * h;
        let qp = self.qp.as_mut().expect("built above");
        let (q, lo, hi) = qp.data(&l0, &now, err, &w, self.cfg.update_period);
        // this update's announcement joins the ones kept
        let g = self.cfg.preview_gain;
        self.previews
            .push([g * input.preview_rate[0], g * input.preview_rate[1]]);
        let keep = self.cfg.lead_updates() + 1;
        if self.previews.len() > keep {
            self.previews.drain(..self.previews.len() - keep);
        }
        // the last plan, one step on (its last step repeated)
        let shift = |v: &[f64], blocks: usize| -> Vec<f64> {
            let mut out = Vec::with_capacity(v.len());
            for b in 0..blocks {
                let seg = &v[b * nv..(b + 1) * nv];
                out.extend_from_slice(&seg[n..]);
                out.extend_from_slice(&seg[nv - n..]);
            }
            out
        };
        let x0 = shift(&self.plan, 1);
        let y0 = shift(&self.duals, 2);
        qp.solver.update_rho(RHO);
        qp.solver.update_lin_cost(&q);
        qp.solver.update_bounds(&lo, &hi);
        qp.solver.warm_start(&x0, &y0);
        let status = qp.solver.solve();
        let mut report = SolveReport {
            time: status.run_time(),
            iterations: status.iter(),
            solved: matches!(status, osqp::Status::Solved(_)),
        };
        let (x, y) = match status {
            osqp::Status::Solved(s)
            | osqp::Status::SolvedInaccurate(s)
            | osqp::Status::MaxIterationsReached(s) => (s.x().to_vec(), s.y().to_vec()),
            _ => {
                // cannot happen for this QP (holding the lengths is feasible): hold them
                report.solved = false;
                let mut x = Vec::with_capacity(nv);
                for _ in 0..h {
                    x.extend_from_slice(&l0);
                }
                (x, vec![0.0; 2 * nv])
            }
        };
        // a plan that is not a number (cannot happen for finite inputs): hold the lengths and
        // start the next solve cold
        let (x, y) = if x.iter().chain(&y).all(|v| v.is_finite()) {
            (x, y)
        } else {
            report.solved = false;
            let mut hold = Vec::with_capacity(nv);
            for _ in 0..h {
                hold.extend_from_slice(&l0);
            }
            (hold, vec![0.0; 2 * nv])
        };
        if !report.solved {
            self.failures += 1;
        }
        self.last = report;
        let c = &self.cfg;
        let (box_lo, box_hi) = (qp.lo_mm, qp.hi_mm);
        for i in 0..n {
            // the first step within the limits even when the solve stopped early
            let u = x[i]
                .clamp(l0[i] - qp.gap_mm, l0[i] + qp.gap_mm)
                .clamp(box_lo, box_hi);
            self.saturated[i] = u <= box_lo + 1e-3 || u >= box_hi - 1e-3;
            self.target[i] = c.mean_length + u / 1000.0;
        }
        self.plan = x;
        self.duals = y;
        self.updates += 1;
        Ok(())
    }

    /// Advance over `[t, t + dt]` with inputs sampled at `t`: the targets (at the update
    /// period), the load offsets and the PIDs. Returns each piston's force \[N\]; the targets
    /// tracked are [`TeamLeveler::targets`].
    pub fn step(&mut self, t: f64, dt: f64, input: &TeamInput) -> Result<Vec<f64>, ConfigError> {
        let n = self.robots();
        for (name, v) in [
            ("length", &input.length),
            ("velocity", &input.velocity),
            ("load", &input.load),
        ] {
            if v.len() != n {
                return Err(ConfigError(format!(
                    "{} piston {name}s for {n} robots",
                    v.len()
                )));
            }
        }
        // a non-finite input would reach the solver (whose bounds must be ordered): refused
        let bad = input
            .tilt
            .iter()
            .chain(&input.target_tilt)
            .chain(&input.preview_rate)
            .chain(&input.length)
            .chain(&input.velocity)
            .chain(&input.load)
            .find(|x| !x.is_finite());
        if let Some(x) = bad {
            return Err(ConfigError(format!(
                "an input is {x} at t = {t} s: the team leveler takes finite inputs only"
            )));
        }
        if dt > self.cfg.update_period * (1.0 + 1e-9) {
            return Err(ConfigError(format!(
                "a step of {dt} s is longer than the update period {} s: the plan's model counts in update periods (step at most that)",
                self.cfg.update_period
            )));
        }
        let c = self.cfg.clone();
        let eps = 1e-9 * c.update_period;
        if self.phase == TeamPhase::Idle {
            for i in 0..n {
                self.target[i] = input.length[i].clamp(0.0, c.stroke);
            }
            self.phase = TeamPhase::Startup;
        }
        // the load term, in start-up too (a touch-down, as the plane law's): an unloaded plate
        // rises to the payload instead of sliding under it
        if c.load_gain > 0.0 {
            for i in 0..n {
                let rate = c.load_gain * (c.load_share[i] - input.load[i]);
                self.offset[i] = crate::leveling::load_offset_step(
                    self.offset[i],
                    rate * dt,
                    self.target[i],
                    c.load_offset_max,
                    c.stroke,
                );
            }
        }
        match self.phase {
            TeamPhase::Idle | TeamPhase::Startup => self.startup(&c, t, dt, input),
            TeamPhase::Leveling => {
                if t + eps >= self.next_update {
                    if c.leveling {
                        self.update(input)?;
                    } else {
                        self.updates += 1;
                    }
                    while self.next_update <= t + eps {
                        self.next_update += c.update_period;
                    }
                }
            }
        }
        let targets = self.targets();
        Ok((0..n)
            .map(|i| self.pid[i].update(targets[i], input.length[i], input.velocity[i], dt))
            .collect())
    }

    /// The length each piston tracks \[m\]: the plan's target plus the load offset, in the
    /// stroke.
    pub fn targets(&self) -> Vec<f64> {
        (0..self.robots())
            .map(|i| (self.target[i] + self.offset[i]).clamp(0.0, self.cfg.stroke))
            .collect()
    }

    fn startup(&mut self, c: &TeamLevelerConfig, t: f64, dt: f64, input: &TeamInput) {
        let goal = c.mean_length;
        let max_move = c.startup_rate * dt;
        let mut ready = true;
        for i in 0..self.robots() {
            let d = (goal - self.target[i]).clamp(-max_move, max_move);
            self.target[i] += d;
            if (goal - self.target[i]).abs() <= 1e-12 {
                self.target[i] = goal;
            }
            // (the piston tracks the ramp plus the load term's offset)
            let want = (goal + self.offset[i]).clamp(0.0, c.stroke);
            ready &=
                self.target[i] == goal && (input.length[i] - want).abs() <= c.startup_tolerance;
            self.saturated[i] = false;
        }
        if ready {
            self.phase = TeamPhase::Leveling;
            self.leveling_since = t + dt;
            let k = ((t + dt) / c.update_period - 1e-9).ceil();
            self.next_update = k * c.update_period;
            // the plan starts at the mean length, every multiplier at zero, no announcement
            self.plan.iter_mut().for_each(|x| *x = 0.0);
            self.duals.iter_mut().for_each(|x| *x = 0.0);
            self.previews.clear();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::leveling::{Leveler, LevelerConfig, LevelerInput};

    /// Pistons under a rigid payload on ground of heights `g` (a plane fit's tilt): each
    /// piston a first-order lag on its target, at most `v_max` fast.
    struct Rig {
        m: DMatrix<f64>,
        g: Vec<f64>,
        l: Vec<f64>,
        tau: f64,
        v_max: f64,
        stroke: f64,
    }

    impl Rig {
        fn new(cfg: &TeamLevelerConfig, g: Vec<f64>) -> Self {
            Self {
                m: tilt_map(&cfg.robots).unwrap().0,
                l: vec![cfg.mean_length; cfg.robots.len()],
                g,
                tau: cfg.tracking_time_constant,
                v_max: cfg.piston_max_speed,
                stroke: cfg.stroke,
            }
        }
        fn tilt(&self) -> [f64; 2] {
            let s: Vec<f64> = self.g.iter().zip(&self.l).map(|(g, l)| g + l).collect();
            let t = &self.m * DVector::from_vec(s);
            [t[0], t[1]]
        }
        fn follow(&mut self, targets: &[f64], dt: f64) {
            for (l, t) in self.l.iter_mut().zip(targets) {
                let v = ((t - *l) / self.tau).clamp(-self.v_max, self.v_max);
                *l = (*l + v * dt).clamp(0.0, self.stroke);
            }
        }
        fn input(&self) -> TeamInput {
            TeamInput {
                tilt: self.tilt(),
                length: self.l.clone(),
                velocity: vec![0.0; self.l.len()],
                load: vec![0.0; self.l.len()],
                ..Default::default()
            }
        }
    }

    /// The team at rest, every piston at the mean length, nothing tilted.
    fn at_rest(cfg: &TeamLevelerConfig) -> TeamInput {
        let n = cfg.robots.len();
        TeamInput {
            length: vec![cfg.mean_length; n],
            velocity: vec![0.0; n],
            load: vec![0.0; n],
            ..Default::default()
        }
    }

    fn leveling(cfg: &TeamLevelerConfig) -> TeamLeveler {
        let n = cfg.robots.len();
        let mut t = TeamLeveler::new(cfg.clone(), Pid::default(), &vec![0.0; n]).unwrap();
        t.step(0.0, 0.001, &at_rest(cfg)).unwrap();
        assert_eq!(t.phase, TeamPhase::Leveling);
        t
    }

    /// Run the team leveler on a rig for `seconds`: the tilt's norm at the end \[rad\] and
    /// when it first fell below 1e-3 rad \[s\].
    fn run_team(cfg: &TeamLevelerConfig, rig: &mut Rig, seconds: f64) -> (f64, Option<f64>) {
        let mut lev = leveling(cfg);
        let mut level = None;
        let dt = 0.002;
        let mut t = dt;
        while t < seconds {
            let [r, p] = rig.tilt();
            if r.hypot(p) < 1e-3 && level.is_none() {
                level = Some(t);
            }
            lev.step(t, dt, &rig.input()).unwrap();
            rig.follow(&lev.targets(), dt);
            t += dt;
        }
        let [r, p] = rig.tilt();
        (r.hypot(p), level)
    }

    #[test]
    fn the_tilt_map_undoes_a_plane() {
        // ground tilted as a plane (roll 0.02, pitch -0.01): the map reads that tilt back
        let cfg = TeamLevelerConfig {
            robots: vec![[-0.5, 1.0], [-0.5, -1.0], [0.5, 0.5], [0.7, -0.3]],
            load_share: vec![0.0; 4],
            ..Default::default()
        };
        let (m, _) = tilt_map(&cfg.robots).unwrap();
        let (cx, cy) = (0.05, 0.05);
        let s: Vec<f64> = cfg
            .robots
            .iter()
            .map(|p| 0.3 + 0.02 * (p[1] - cy) + 0.01 * (p[0] - cx))
            .collect();
        let t = &m * DVector::from_vec(s);
        assert!(
            (t[0] - 0.02).abs() < 1e-12 && (t[1] + 0.01).abs() < 1e-12,
            "{t}"
        );
        assert!(tilt_map(&[[0.0, 0.0], [1.0, 1.0], [2.0, 2.0]]).is_err());
    }

    #[test]
    fn the_team_levels_a_tilted_ground() {
        let cfg = TeamLevelerConfig::default();
        // ground heights that tilt the payload 1.5 deg in roll and 1 deg in pitch
        let g: Vec<f64> = cfg
            .robots
            .iter()
            .map(|p| 0.026 * p[1] + 0.017 * (p[0] + 1.0 / 6.0))
            .collect();
        let mut rig = Rig::new(&cfg, g);
        let before = {
            let [r, p] = rig.tilt();
            r.hypot(p)
        };
        let (after, _) = run_team(&cfg, &mut rig, 3.0);
        assert!(before > 0.02, "{before}");
        assert!(after < 1e-5, "tilt {after} rad after 3 s (from {before})");
    }

    #[test]
    fn with_one_robot_at_its_stroke_end_the_others_take_the_correction() {
        // robot 3 (in front) stands in a dip 0.2 m deep: levelling needs it 0.2 m longer than
        // the others, more than the stroke above the mean (0.125 m) allows; its share of the
        // centroid law's correction (2/3 of it, 0.133 m) already does
        let cfg = TeamLevelerConfig::default();
        let g = vec![0.0, 0.0, -0.2];
        // the per-robot plane law: robot 3 clamps at the stroke, robots 1 and 2 go on with
        // their own rows' share
        let mut rig = Rig::new(&cfg, g.clone());
        let (cx, cy) = (-1.0 / 6.0, 0.0);
        let lcfgs: Vec<LevelerConfig> = cfg
            .robots
            .iter()
            .map(|p| LevelerConfig {
                robot_x: p[0],
                robot_y: p[1],
                centroid_x: cx,
                centroid_y: cy,
                gain: 0.3,
                // as a scenario sets it: targets never run ahead of the pistons
                max_error: cfg.piston_max_speed * cfg.update_period / (0.3 * 1.0541),
                ..Default::default()
            })
            .collect();
        let mut levs: Vec<Leveler> = vec![Leveler::new(); 3];
        let dt = 0.002;
        let mut t: f64 = 0.0;
        let mut per_robot_level = None;
        while t < 10.0 {
            let [r, p] = rig.tilt();
            if r.hypot(p) < 1e-3 && per_robot_level.is_none() {
                per_robot_level = Some(t);
            }
            let targets: Vec<f64> = (0..3)
                .map(|i| {
                    levs[i].step(
                        &lcfgs[i],
                        t,
                        dt,
                        &LevelerInput {
                            payload_roll: r,
                            payload_pitch: p,
                            piston_length: rig.l[i],
                            ..Default::default()
                        },
                    )
                })
                .collect();
            rig.follow(&targets, dt);
            t += dt;
        }
        let [r, p] = rig.tilt();
        let per_robot = r.hypot(p);
        // the team leveler lowers robots 1 and 2 at their full speed meanwhile (measured: level
        // within 1e-3 rad in 3.45 s against the per-robot law's 7.87 s, whose robots 1 and 2
        // move only their own rows' share once robot 3 is at its stroke end)
        let mut rig = Rig::new(&cfg, g);
        let (team, team_level) = run_team(&cfg, &mut rig, 10.0);
        let (Some(tp), Some(tt)) = (per_robot_level, team_level) else {
            panic!("not level: per-robot {per_robot_level:?}, team {team_level:?}");
        };
        assert!(per_robot < 1e-4 && team < 1e-4, "{per_robot} {team}");
        assert!(
            tt < 0.6 * tp,
            "the team levelled in {tt} s, the per-robot law in {tp} s; lengths {:?}",
            rig.l
        );
        assert!(rig.l[0] < cfg.mean_length - 0.02 && rig.l[1] < cfg.mean_length - 0.02);
    }

    /// A random team state: tilt, lengths, targets now and preview, from a seed.
    fn state(cfg: &TeamLevelerConfig, seed: u64) -> (TeamInput, Vec<f64>) {
        let mut x = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        let mut next = move || {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            (x >> 11) as f64 / (1u64 << 53) as f64
        };
        let n = cfg.robots.len();
        let tilt = [(next() - 0.5) * 0.2, (next() - 0.5) * 0.2];
        let input = TeamInput {
            tilt,
            preview_rate: [(next() - 0.5) * 0.1, (next() - 0.5) * 0.1],
            length: (0..n).map(|_| next() * cfg.stroke).collect(),
            velocity: vec![0.0; n],
            load: vec![0.0; n],
            ..Default::default()
        };
        let now = (0..n).map(|_| next() * cfg.stroke).collect();
        (input, now)
    }

    /// `a` as Clarabel's compressed columns, its entries where `keep(row, column)`.
    fn clarabel_csc(
        a: &DMatrix<f64>,
        keep: impl Fn(usize, usize) -> bool,
    ) -> clarabel::algebra::CscMatrix<f64> {
        let (m, n) = a.shape();
        let (mut colptr, mut rowval, mut nzval) = (vec![0], vec![], vec![]);
        for j in 0..n {
            for i in 0..m {
                if a[(i, j)] != 0.0 && keep(i, j) {
                    rowval.push(i);
                    nzval.push(a[(i, j)]);
                }
            }
            colptr.push(rowval.len());
        }
        clarabel::algebra::CscMatrix::new(m, n, colptr, rowval, nzval)
    }

    /// The QP solved by Clarabel (an interior-point method): `lo <= A x <= hi` as
    /// `[A; -A] x + s = [hi; -lo]`, `s >= 0`.
    fn reference(qp: &QpData) -> (Vec<f64>, f64) {
        use clarabel::solver::*;
        let a2 = {
            let mut m = DMatrix::zeros(2 * qp.a.nrows(), qp.a.ncols());
            m.rows_mut(0, qp.a.nrows()).copy_from(&qp.a);
            m.rows_mut(qp.a.nrows(), qp.a.nrows()).copy_from(&(-&qp.a));
            m
        };
        let b: Vec<f64> = qp
            .hi
            .iter()
            .copied()
            .chain(qp.lo.iter().map(|l| -l))
            .collect();
        let settings = DefaultSettingsBuilder::default()
            .verbose(false)
            .tol_gap_abs(1e-10)
            .tol_gap_rel(1e-10)
            .tol_feas(1e-10)
            .build()
            .unwrap();
        let cones = [NonnegativeConeT(b.len())];
        let mut solver = DefaultSolver::new(
            &clarabel_csc(&qp.p, |i, j| i <= j),
            &qp.q,
            &clarabel_csc(&a2, |_, _| true),
            &b,
            &cones,
            settings,
        )
        .unwrap();
        solver.solve();
        assert_eq!(solver.solution.status, SolverStatus::Solved);
        let x = solver.solution.x.clone();
        (x.clone(), objective(qp, &x))
    }

    fn objective(qp: &QpData, x: &[f64]) -> f64 {
        let xv = DVector::from_column_slice(x);
        0.5 * (xv.transpose() * &qp.p * &xv)[0] + DVector::from_column_slice(&qp.q).dot(&xv)
    }

    #[test]
    fn the_plan_is_the_reference_solvers_answer() {
        // states with and without active limits, teams of 3 and 5, short and long horizons
        let five = TeamLevelerConfig {
            robots: vec![
                [-0.6, 0.9],
                [-0.6, -0.9],
                [0.4, -0.7],
                [0.6, 0.2],
                [0.3, 0.8],
            ],
            load_share: vec![0.0; 5],
            horizon: 20,
            ..Default::default()
        };
        let (mut active, mut most) = (0, 0);
        for (cfg, seeds) in [(TeamLevelerConfig::default(), 0..40u64), (five, 40..70)] {
            for seed in seeds {
                let mut lev = leveling(&cfg);
                let (input, now) = state(&cfg, seed);
                lev.target = now;
                let qp = lev.qp_data(&input);
                lev.next_update = 0.0;
                lev.step(0.02, 0.002, &input).unwrap();
                assert!(
                    lev.last.solved,
                    "seed {seed}: OSQP did not converge: {:?}",
                    lev.last
                );
                most = most.max(lev.last.iterations);
                let (x, best) = reference(&qp);
                let ours = objective(&qp, &lev.plan);
                let scale = best.abs().max(1.0);
                assert!(
                    (ours - best).abs() <= 1e-6 * scale,
                    "seed {seed}: objective {ours} against the reference's {best}"
                );
                let diff = |k: usize| (x[k] - lev.plan[k]).abs();
                let n = cfg.robots.len();
                // the targets sent (the plan's first step) to 5 um (OSQP stops at 1e-4 in mm;
                // the drive's encoder is 100 um). The plan's late steps in the directions that
                // change no tilt are weighed by the move weight alone: there the two plans
                // differ by up to 0.3 mm at the same objective, so only the objective is
                // compared for them
                let first = (0..n).map(diff).fold(0.0, f64::max);
                assert!(
                    first < 5e-3,
                    "seed {seed}: first targets differ by {first} mm"
                );
                // feasible to the solver's tolerance
                let ax = &qp.a * DVector::from_column_slice(&lev.plan);
                for r in 0..ax.len() {
                    // to OSQP's tolerance, 1e-4 mm + 1e-4 of the largest row (the targets sent
                    // are clamped to the limits besides)
                    let tol = 1e-4 * (1.0 + ax.amax());
                    assert!(
                        ax[r] >= qp.lo[r] - tol && ax[r] <= qp.hi[r] + tol,
                        "seed {seed}: row {r}: {} not in [{}, {}]",
                        ax[r],
                        qp.lo[r],
                        qp.hi[r]
                    );
                    active += usize::from(ax[r] - qp.lo[r] < 1e-6 || qp.hi[r] - ax[r] < 1e-6);
                }
            }
        }
        // the random states do reach the limits (else this would test the unconstrained case)
        assert!(active > 50, "only {active} active constraints");
        // (measured: at most 1225 iterations on these extreme states; a run's updates take 25 at
        // p99, bench team-leveler)
        assert!(most > 0);
    }

    proptest::proptest! {
        #![proptest_config(proptest::prelude::ProptestConfig::with_cases(64))]
        /// From any state, over a few updates, every target stays inside the stroke's margins
        /// and no farther from its piston than the speed limit allows over one update (through
        /// the lag model), and every force inside the force limit.
        #[test]
        fn every_command_is_inside_the_stroke_and_speed_limits(seed in 0u64..1_000_000, steps in 1usize..6) {
            let cfg = TeamLevelerConfig::default();
            let mut lev = leveling(&cfg);
            let (mut input, now) = state(&cfg, seed);
            lev.target = now;
            let gap = cfg.gap();
            let mut t = 0.02;
            for k in 0..steps {
                lev.next_update = t;
                let forces = lev.step(t, 0.002, &input).unwrap();
                for (i, force) in forces.iter().enumerate() {
                    let u = lev.target[i];
                    let l = input.length[i].clamp(cfg.stroke_margin, cfg.stroke - cfg.stroke_margin);
                    // the plan itself (before the first step is clamped as a safeguard), to
                    // OSQP's tolerance (1e-4 mm + 1e-4 of the largest row, about 0.15 m: 15 um)
                    let planned = cfg.mean_length + lev.plan[i] / 1000.0;
                    proptest::prop_assert!((planned - l).abs() <= gap + 2e-5, "step {k}: planned {planned}, length {l}, gap {gap}");
                    proptest::prop_assert!(planned >= cfg.stroke_margin - 2e-5 && planned <= cfg.stroke - cfg.stroke_margin + 2e-5, "step {k}: planned {planned}");
                    proptest::prop_assert!(u >= cfg.stroke_margin - 1e-12 && u <= cfg.stroke - cfg.stroke_margin + 1e-12, "step {k}: target {u}");
                    proptest::prop_assert!((u - l).abs() <= gap + 1e-12, "step {k}: target {u}, length {l}, gap {gap}");
                    proptest::prop_assert!(force.abs() <= Pid::default().force_max);
                }
                // the pistons move part of the way; the tilt follows
                for i in 0..cfg.robots.len() {
                    input.length[i] += 0.5 * (lev.target[i] - input.length[i]);
                }
                input.tilt[0] *= 0.7;
                t += 0.02;
            }
        }
    }

    #[test]
    fn each_step_of_the_horizon_takes_the_preview_announced_for_it() {
        // lead 3 updates, horizon 6: at update u, step j takes the rate announced at u - 3 + j
        // (the ground's at t + j T); past the lead, the latest
        let cfg = TeamLevelerConfig {
            preview_lead: 0.06,
            horizon: 6,
            ..Default::default()
        };
        let mut lev = leveling(&cfg);
        let mut input = at_rest(&cfg);
        for u in 0..5 {
            input.preview_rate = [u as f64, -(u as f64)];
            lev.next_update = 0.0;
            lev.step(0.02 * (u + 1) as f64, 0.002, &input).unwrap();
        }
        // announced so far: 0..4; now 5
        assert_eq!(lev.previews.len(), 4, "lead + 1 kept");
        let w = lev.rates([5.0, -5.0]);
        let roll: Vec<f64> = w.iter().map(|r| r[0]).collect();
        assert_eq!(roll, [2.0, 3.0, 4.0, 5.0, 5.0, 5.0]);
        assert_eq!(w[0][1], -2.0);
        // right after start-up nothing was announced: the ground is taken as not changing
        let fresh = leveling(&cfg);
        let w = fresh.rates([7.0, 0.0]);
        assert_eq!(
            w.iter().map(|r| r[0]).collect::<Vec<_>>(),
            [0.0, 0.0, 0.0, 7.0, 7.0, 7.0]
        );
    }

    #[test]
    fn a_non_finite_input_is_refused_before_the_solver_sees_it() {
        let cfg = TeamLevelerConfig::default();
        let mut lev = leveling(&cfg);
        let mut input = at_rest(&cfg);
        for bad in [f64::NAN, f64::INFINITY] {
            input.tilt[0] = bad;
            lev.next_update = 0.0;
            let e = lev.step(0.02, 0.002, &input).unwrap_err();
            assert!(e.0.contains("finite inputs only"), "{e}");
        }
        // and it goes on from a good one
        input.tilt[0] = 0.01;
        lev.step(0.02, 0.002, &input).unwrap();
        assert!(lev.last.solved);
    }
}
