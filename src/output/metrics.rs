//! `metrics.json` ([`Metrics`], keys in the README) and the accumulator that computes them
//! on every step, and the one-line summary.

use crate::sim::Row;
use serde::Serialize;

/// The numbers of one run (`metrics.json`). Tilt = sqrt(roll^2 + pitch^2) of the true payload
/// orientation relative to the desired one, from the end of start-up on.
#[derive(Debug, Clone, Serialize, serde::Deserialize, PartialEq)]
pub struct Metrics {
    /// Scenario name.
    pub scenario: String,
    /// RMS payload tilt after start-up \[deg\]; null if start-up did not end within the run.
    pub tilt_rms_deg: Option<f64>,
    /// Max payload tilt after start-up \[deg\]; null if start-up did not end within the run.
    pub tilt_max_deg: Option<f64>,
    /// Payload tilt from its set-point at the run's end \[deg\] (a standing run's result).
    #[serde(default)]
    pub tilt_final_deg: Option<f64>,
    /// Time with at least one piston target clamped \[s\].
    pub saturated_s: f64,
    /// Time from the end of start-up until the tilt stays below the tolerance \[s\]; null if it
    /// never does.
    pub settling_s: Option<f64>,
    /// Time at which every controller had finished start-up \[s\]; null if never.
    pub startup_s: Option<f64>,
    /// Simulated time \[s\].
    pub sim_s: f64,
    /// Wall time \[s\] (not part of the determinism guarantee).
    pub wall_s: f64,
    /// Simulated seconds per wall second.
    pub real_time_factor: f64,
    /// Communication steps.
    pub steps: u64,
    /// Tilt tolerance used for settling \[deg\].
    pub settle_tolerance_deg: f64,
    /// Distance the payload travelled \[m\].
    pub distance_m: f64,
    /// The team reached the end of its route; null for a scenario without a route.
    pub route_completed: Option<bool>,
    /// From the team's start (start-up and settle over) to the end of the route \[s\]; null if
    /// not reached.
    pub time_to_goal_s: Option<f64>,
    /// Route progress achieved over the route's planned speed (its curvature, wheel-speed and
    /// acceleration limits) integrated over the driving time; null if the team never drove.
    pub mean_speed_ratio: Option<f64>,
    /// 95th percentile over robots and steps of the angle between a robot's heading and its own
    /// velocity (its displacement over the last 0.1 s) while it moves faster than 1 cm/s
    /// (driving backwards is not slip) \[deg\], to 0.01 deg; null if no robot moved.
    pub slip_angle_p95_deg: Option<f64>,
    /// Largest such angle \[deg\]; null if no robot moved.
    pub slip_angle_max_deg: Option<f64>,
    /// 95th percentile over robots and steps after start-up of the horizontal force a plate
    /// transmits to the payload (ball-joint feedback) \[N\], to 0.05 N.
    pub coupling_force_p95_n: Option<f64>,
    /// Largest such force \[N\].
    pub coupling_force_max_n: Option<f64>,
    /// Largest distance of a robot from its slot on the estimated payload after start-up \[m\].
    pub formation_error_max_m: Option<f64>,
    /// Time after start-up while the team drove with the look-ahead's preview missing (a
    /// dropout, a ray that hit nothing, the sensor removed): the levelers ran on feedback
    /// alone \[s\]; null for a scenario without a route.
    #[serde(default)]
    pub preview_fallback_s: Option<f64>,
    /// Time while the team drove with the speed governor holding it below the route's speed
    /// (a piston's rate, or the stroke ahead) \[s\]; null for a scenario without a route.
    #[serde(default)]
    pub governor_limited_s: Option<f64>,
    /// The route's survey before the run ([`crate::scenario::Scenario::route_max_rise`]): the
    /// largest rise of the ground over one wheel radius on any robot's path along the route
    /// \[m\] (above `robot.climb_height` the team stops in front, `impassable`); null for a
    /// scenario without a route.
    #[serde(default)]
    pub route_max_rise_m: Option<f64>,
    /// Where that rise tops out: `robot N at x = .., y = .. m` (world frame); null with it, or
    /// when nothing rises (flat or falling ground).
    #[serde(default)]
    pub route_max_rise_at: Option<String>,
    /// 95th percentile of the payload tilt while the team drives \[deg\], to 0.0001 deg; null if
    /// it never drove.
    #[serde(default)]
    pub tilt_driving_p95_deg: Option<f64>,
    /// Largest payload tilt while the team drives \[deg\]; null if it never drove.
    #[serde(default)]
    pub tilt_driving_max_deg: Option<f64>,
    /// The pistons' mechanical work while the team drives, `sum_i |F_i v_i|` integrated over
    /// the driving time \[J\] (absolute: a motor's drive spends energy whether it pushes or
    /// holds back); null if it never drove.
    #[serde(default)]
    pub piston_energy_j: Option<f64>,
    /// Largest over robots of the 95th percentile, while the team drives, of
    /// `|piston_load - share| / share` (the load's error relative to the robot's static share
    /// of the payload's weight) \[1\], to 0.001; null if it never drove.
    #[serde(default)]
    pub load_share_error_p95: Option<f64>,
    /// Least `piston_load / share` of any robot while the team drives \[1\] (0: a leg lifted
    /// off); null if it never drove.
    #[serde(default)]
    pub min_load_fraction: Option<f64>,
    /// How the run ended: `ok`, `failed` (it stopped on a fault, `fault` says which),
    /// `startup_not_done` (it ended before start-up did) or `route_not_completed` (before the
    /// team reached the end of its route); anything but `ok` exits `levelsim run` with 1.
    #[serde(default)]
    pub status: String,
    /// Why the run stopped early, if it did.
    pub fault: Option<String>,
    /// The controller that ran: its file (or levelsim's library), standard, topology and
    /// whether it ran isolated in a host process.
    #[serde(default)]
    pub controller: String,
    /// The plant that ran: `levelsim's library, in process`, or TransportPlant.fmu's file (or
    /// `exported by levelsim`), in process or isolated in a host process, and its standard.
    #[serde(default)]
    pub plant: String,
    /// The motion model that ran, as `plant` says it (TeamMotion.fmu).
    #[serde(default)]
    pub motion: String,
    /// The ground, in a line (`Terrain::describe`): its kind and what defines it (an ISO 8608
    /// class with its profiles' RMS height, a GeoTIFF's CRS).
    #[serde(default)]
    pub ground: String,
    /// The robot model under the payload: `rigid rods` (the piston's rod holds the plate on
    /// its ball joint: the paper's, and every built-in's) or `compliant stage` (an XY stage under
    /// each plate: the default of a scenario file of one's own), with the key that chose it.
    #[serde(default)]
    pub robot: String,
    /// What levelsim chose where the scenario was silent or could not be followed as written
    /// (a communication step raised to a multiple of the preset's physics step), in words.
    #[serde(default)]
    pub notes: Vec<String>,
    /// The scenario's source: a built-in's name or the file's absolute path (`levelsim replay`
    /// loads it again from there, with `overrides`).
    #[serde(default)]
    pub scenario_source: String,
    /// The `--set` overrides of the run, `KEY=VALUE`, in order.
    #[serde(default)]
    pub overrides: Vec<String>,
}

/// Slip angles use the chassis' displacement over this long \[s\].
pub const SLIP_WINDOW_S: f64 = 0.1;

/// A histogram of non-negative values with fixed bins (bounded memory, exact max): quantiles to
/// the bin width.
#[derive(Debug, Clone)]
struct Histogram {
    width: f64,
    bins: Vec<u64>,
    count: u64,
    max: f64,
}

impl Histogram {
    fn new(width: f64, top: f64) -> Self {
        Self {
            width,
            bins: vec![0; (top / width).ceil() as usize + 1],
            count: 0,
            max: 0.0,
        }
    }

    fn push(&mut self, x: f64) {
        if !x.is_finite() {
            return;
        }
        let k = ((x.max(0.0) / self.width) as usize).min(self.bins.len() - 1);
        self.bins[k] += 1;
        self.count += 1;
        self.max = self.max.max(x);
    }

    /// The `q` quantile (upper edge of its bin, at most the max); None if empty.
    fn quantile(&self, q: f64) -> Option<f64> {
        if self.count == 0 {
            return None;
        }
        let want = (q * self.count as f64).ceil().max(1.0) as u64;
        let mut seen = 0;
        for (k, b) in self.bins.iter().enumerate() {
            seen += b;
            if seen >= want {
                return Some(((k + 1) as f64 * self.width).min(self.max));
            }
        }
        Some(self.max)
    }

    fn max(&self) -> Option<f64> {
        (self.count > 0).then_some(self.max)
    }
}

/// Accumulates the metrics over a run, one row at a time (every communication step).
#[derive(Debug, Clone)]
pub struct MetricsAccumulator {
    h: f64,
    target_deg: (f64, f64),
    settle_tol: f64,
    sum2: f64,
    count: u64,
    max_tilt: f64,
    last_tilt: Option<f64>,
    saturated_s: f64,
    last_violation: Option<f64>,
    start_pos: [f64; 3],
    drives: bool,
    /// Per robot, its chassis (x, y, yaw) over the last [`SLIP_WINDOW_S`] (a ring).
    recent: Vec<std::collections::VecDeque<(f64, f64)>>,
    slip: Histogram,
    coupling: Histogram,
    formation_max: Option<f64>,
    go_time: Option<f64>,
    goal_time: Option<f64>,
    progress_start: f64,
    progress_end: f64,
    planned_integral: f64,
    preview_fallback_s: f64,
    governor_limited_s: f64,
    tilt_driving: Histogram,
    /// `sum |F v| dt` while driving \[J\].
    piston_energy: f64,
    /// Each robot's static share of the payload's weight \[N\] (none: no load metrics).
    shares: Vec<f64>,
    /// Per robot, `|load - share| / share` while driving.
    load_error: Vec<Histogram>,
    min_load_fraction: Option<f64>,
}

impl MetricsAccumulator {
    /// For a run with communication step `h` \[s\], desired roll and pitch \[deg\], settling
    /// tolerance \[deg\], starting with the payload at `start_pos` \[m\]; `drives`: the scenario
    /// has a route.
    pub fn new(
        h: f64,
        target_deg: (f64, f64),
        settle_tol: f64,
        start_pos: [f64; 3],
        drives: bool,
    ) -> Self {
        Self {
            h,
            target_deg,
            settle_tol,
            sum2: 0.0,
            count: 0,
            max_tilt: 0.0,
            last_tilt: None,
            saturated_s: 0.0,
            last_violation: None,
            start_pos,
            drives,
            recent: Vec::new(),
            slip: Histogram::new(0.01, 180.0),
            coupling: Histogram::new(0.05, 5000.0),
            formation_max: None,
            go_time: None,
            goal_time: None,
            progress_start: 0.0,
            progress_end: 0.0,
            planned_integral: 0.0,
            preview_fallback_s: 0.0,
            governor_limited_s: 0.0,
            tilt_driving: Histogram::new(1e-4, 180.0),
            piston_energy: 0.0,
            shares: Vec::new(),
            load_error: Vec::new(),
            min_load_fraction: None,
        }
    }

    /// Judge each robot's piston load against its static share \[N\] while the team drives
    /// (`load_share_error_p95`, `min_load_fraction`).
    pub fn with_shares(mut self, shares: Vec<f64>) -> Self {
        self.load_error = shares.iter().map(|_| Histogram::new(1e-3, 100.0)).collect();
        self.shares = shares;
        self
    }

    /// Add the row after a step; `startup_done` is the end of start-up, if reached.
    pub fn push(&mut self, row: &Row<'_>, startup_done: Option<f64>) {
        if row.ctrl.iter().any(|c| c.saturated) {
            self.saturated_s += self.h;
        }
        let (tr, tp) = self.target_deg;
        let tilt = (row.plant.payload_rpy.0.to_degrees() - tr)
            .hypot(row.plant.payload_rpy.1.to_degrees() - tp);
        self.last_tilt = Some(tilt);
        if let Some(ts) = startup_done
            && row.time > ts
        {
            self.sum2 += tilt * tilt;
            self.count += 1;
            self.max_tilt = self.max_tilt.max(tilt);
            if tilt > self.settle_tol {
                self.last_violation = Some(row.time);
            }
            for rb in &row.plant.robots {
                self.coupling.push(rb.coupling_fx.hypot(rb.coupling_fy));
            }
            let f = row.motion.formation_error_m;
            self.formation_max = Some(self.formation_max.map_or(f, |m: f64| m.max(f)));
        }
        // slip: the chassis' displacement over the last SLIP_WINDOW_S against its heading now
        // (contact chatter of single physics steps is not the robot's motion)
        let window = ((SLIP_WINDOW_S / self.h).round() as usize).max(1);
        self.recent
            .resize_with(row.plant.robots.len(), Default::default);
        for (rb, hist) in row.plant.robots.iter().zip(&mut self.recent) {
            hist.push_back((rb.x, rb.y));
            if hist.len() > window {
                let (x0, y0) = hist.pop_front().expect("non-empty");
                let (dx, dy) = (rb.x - x0, rb.y - y0);
                // a driving figure: a standing robot's creep (a plate settling, a chassis
                // pushed) is no slip of its wheels' rolling
                if row.motion.driving && dx.hypot(dy) > 0.01 * SLIP_WINDOW_S {
                    let a = controller::path::wrap(dy.atan2(dx) - rb.yaw).abs();
                    self.slip.push(a.min(std::f64::consts::PI - a).to_degrees());
                }
            }
        }
        let m = row.motion;
        if m.driving {
            if self.go_time.is_none() {
                // the step that produced this row started at time - h
                self.go_time = Some(row.time - self.h);
                self.progress_start = m.progress_m;
            }
            self.planned_integral += m.planned_speed * self.h;
            self.progress_end = m.progress_m;
            if !m.preview_ok {
                self.preview_fallback_s += self.h;
            }
            if m.governor_limit != 0 {
                self.governor_limited_s += self.h;
            }
            self.tilt_driving.push(tilt);
            self.piston_energy += row
                .ctrl
                .iter()
                .zip(&row.plant.robots)
                .map(|(c, rb)| (c.force * rb.piston_velocity).abs())
                .sum::<f64>()
                * self.h;
            for ((rb, share), hist) in row
                .plant
                .robots
                .iter()
                .zip(&self.shares)
                .zip(&mut self.load_error)
            {
                if *share > 0.0 {
                    let frac = rb.piston_load / share;
                    hist.push((frac - 1.0).abs());
                    self.min_load_fraction =
                        Some(self.min_load_fraction.map_or(frac, |m: f64| m.min(frac)));
                }
            }
        }
        if m.done && self.goal_time.is_none() {
            self.goal_time = Some(row.time - self.h);
            self.progress_end = m.progress_m;
        }
    }

    /// The metrics of the run that ended at `sim_s` with the payload at `end_pos`.
    pub fn finish(
        &self,
        scenario: String,
        startup_done: Option<f64>,
        sim_s: f64,
        end_pos: [f64; 3],
        wall_s: f64,
        fault: Option<String>,
    ) -> Metrics {
        let settling_s = match (startup_done, self.last_violation) {
            (None, _) => None,
            (Some(_), None) => Some(0.0),
            (Some(ts), Some(tv)) if tv < sim_s - 1e-9 => Some(tv - ts),
            _ => None,
        };
        let start = self.start_pos;
        Metrics {
            scenario,
            tilt_rms_deg: (self.count > 0).then(|| (self.sum2 / self.count as f64).sqrt()),
            tilt_max_deg: (self.count > 0).then_some(self.max_tilt),
            tilt_final_deg: self.last_tilt,
            saturated_s: self.saturated_s,
            settling_s,
            startup_s: startup_done,
            sim_s,
            wall_s,
            real_time_factor: sim_s / wall_s.max(1e-9),
            steps: (sim_s / self.h).round() as u64,
            settle_tolerance_deg: self.settle_tol,
            distance_m: (end_pos[0] - start[0]).hypot(end_pos[1] - start[1]),
            route_completed: self.drives.then_some(self.goal_time.is_some()),
            time_to_goal_s: self.goal_time.zip(self.go_time).map(|(g, s)| g - s),
            mean_speed_ratio: (self.planned_integral > 0.0)
                .then(|| (self.progress_end - self.progress_start) / self.planned_integral),
            slip_angle_p95_deg: self.slip.quantile(0.95),
            slip_angle_max_deg: self.slip.max(),
            coupling_force_p95_n: self.coupling.quantile(0.95),
            coupling_force_max_n: self.coupling.max(),
            formation_error_max_m: self.formation_max,
            preview_fallback_s: self.drives.then_some(self.preview_fallback_s),
            governor_limited_s: self.drives.then_some(self.governor_limited_s),
            tilt_driving_p95_deg: self.tilt_driving.quantile(0.95),
            tilt_driving_max_deg: self.tilt_driving.max(),
            piston_energy_j: self
                .go_time
                .map(|_| (self.piston_energy * 1e3).round() / 1e3),
            load_share_error_p95: self
                .load_error
                .iter()
                .filter_map(|h| h.quantile(0.95))
                .reduce(f64::max),
            min_load_fraction: self.min_load_fraction,
            route_max_rise_m: None,
            route_max_rise_at: None,
            status: if fault.is_some() {
                "failed"
            } else if startup_done.is_none() {
                "startup_not_done"
            } else if self.drives && self.goal_time.is_none() {
                "route_not_completed"
            } else {
                "ok"
            }
            .to_string(),
            fault,
            controller: String::new(),
            plant: String::new(),
            motion: String::new(),
            ground: String::new(),
            robot: String::new(),
            notes: Vec::new(),
            scenario_source: String::new(),
            overrides: Vec::new(),
        }
    }
}

/// The one-line summary.
pub fn summary(m: &Metrics) -> String {
    let settle = m.settling_s.map_or("never".into(), |s| format!("{s:.2} s"));
    let tilt = match (m.tilt_rms_deg, m.tilt_max_deg) {
        // a standing run: how fast it leveled (or that it did not) and how level it ended
        (Some(r), Some(x)) if m.route_completed.is_none() => format!(
            "{}, final tilt {} deg; tilt after start-up: rms {r:.3} deg, max {x:.3} deg",
            match m.settling_s {
                Some(s) => format!(
                    "payload leveled in {s:.2} s after start-up (within {} deg)",
                    m.settle_tolerance_deg
                ),
                None => format!(
                    "payload did not level within {} deg",
                    m.settle_tolerance_deg
                ),
            },
            m.tilt_final_deg.map_or("-".into(), |t| format!("{t:.4}"))
        ),
        (Some(r), Some(x)) => {
            format!("payload tilt after start-up: rms {r:.3} deg, max {x:.3} deg")
        }
        _ => format!(
            "start-up not finished within the run ({:.2} s): no tilt after start-up to report",
            m.sim_s
        ),
    };
    let mut s = format!(
        "{}: {tilt}; saturated {:.2} s; settling {settle}; start-up {}; {:.1} s simulated in {:.1} s ({:.1}x real time)",
        m.scenario,
        m.saturated_s,
        m.startup_s.map_or("never".into(), |s| format!("{s:.2} s")),
        m.sim_s,
        m.wall_s,
        m.real_time_factor
    );
    if let Some(done) = m.route_completed {
        let opt = |x: Option<f64>, u: &str| x.map_or("-".into(), |v| format!("{v:.2}{u}"));
        if done {
            s.push_str(&format!(
                "; route completed in {} (speed ratio {})",
                opt(m.time_to_goal_s, " s"),
                opt(m.mean_speed_ratio, "")
            ));
        } else {
            s.push_str("; ROUTE NOT COMPLETED");
        }
        s.push_str(&format!(
            "; slip p95 {} max {}; coupling p95 {} max {}",
            opt(m.slip_angle_p95_deg, " deg"),
            opt(m.slip_angle_max_deg, " deg"),
            opt(m.coupling_force_p95_n, " N"),
            opt(m.coupling_force_max_n, " N")
        ));
        if let Some(x) = m.governor_limited_s.filter(|x| *x > 0.0) {
            s.push_str(&format!("; governor limited {x:.1} s"));
        }
        if let Some(x) = m.preview_fallback_s.filter(|x| *x > 0.0) {
            s.push_str(&format!("; preview missing (feedback only) {x:.1} s"));
        }
        if let (Some(p), Some(x)) = (m.tilt_driving_p95_deg, m.tilt_driving_max_deg) {
            s.push_str(&format!("; tilt driving p95 {p:.4} max {x:.4} deg"));
        }
        if let (Some(e), Some(f)) = (m.load_share_error_p95, m.min_load_fraction) {
            s.push_str(&format!(
                "; load vs share: error p95 {:.1} %, min {:.0} %",
                100.0 * e,
                100.0 * f
            ));
        }
    }
    if !m.controller.is_empty() {
        s.push_str(&format!("; controller: {}", m.controller));
    }
    if !m.robot.is_empty() {
        s.push_str(&format!("; robot: {}", m.robot));
    }
    for n in &m.notes {
        s.push_str(&format!("; note: {n}"));
    }
    if let Some(f) = &m.fault {
        s.push_str(&format!("; STOPPED: {f}"));
    }
    s
}
