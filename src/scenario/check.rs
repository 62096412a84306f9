//! The checks of a whole scenario: the plant's (in `plant-ode`), then the run's own values and
//! what they make together (physics steps, output rows, the IMU against the run length).

use super::Scenario;
use crate::Error;

/// Longest scenario name \[bytes\].
pub const MAX_NAME_LEN: usize = 100;

/// Whether `name` can name a scenario: it becomes one folder or file name under the user's
/// output folder (`out/<name>`, `<fmu-dir>/<name>/`, `<name>.ssp`), so it must be a single,
/// plain path component: 1 to [`MAX_NAME_LEN`] ASCII letters, digits, `-`, `_` or `.`,
/// starting with a letter, a digit or `_` (no `/`, no `..`, no hidden or flag-like name).
/// `Err` says what is wrong, with the name quoted.
pub fn check_name(name: &str) -> Result<(), String> {
    let allowed = |c: char| c.is_ascii_alphanumeric() || matches!(c, '-' | '_' | '.');
    let first_ok = name
        .chars()
        .next()
        .is_some_and(|c| c.is_ascii_alphanumeric() || c == '_');
    if name.is_empty() || name.len() > MAX_NAME_LEN || !first_ok || !name.chars().all(allowed) {
        let shown: String = name.chars().take(MAX_NAME_LEN).collect();
        let more = if shown.len() < name.len() { "..." } else { "" };
        return Err(format!(
            "{shown:?}{more} must be a single file name: 1 to {MAX_NAME_LEN} ASCII letters, digits, '-', '_' or '.', starting with a letter, a digit or '_' (it names the output folder out/<name>)"
        ));
    }
    Ok(())
}

impl Scenario {
    /// The name as a folder or file name under an output folder ([`check_name`] again: a
    /// scenario built in code, not read from a file, has not been through the checks).
    pub fn file_name(&self) -> Result<&str, Error> {
        check_name(&self.name)
            .map(|()| self.name.as_str())
            .map_err(|e| Error::Invalid(format!("scenario name: {e}")))
    }

    /// How long start-up may take \[s\]: the ramp to the mean length at `startup_rate`, a full
    /// stroke at the slowest piston's speed, and 5 s.
    pub fn startup_bound(&self) -> f64 {
        let rb = &self.plant.robot;
        let slowest = self
            .plant
            .faults
            .slow_piston
            .as_ref()
            .map_or(rb.piston_max_speed, |s| {
                s.max_speed.min(rb.piston_max_speed)
            });
        self.controller.mean_length / self.controller.startup_rate + rb.stroke / slowest + 5.0
    }

    /// Why start-up did not end by `t`: the `startup_failed` fault's text.
    pub fn startup_failure(&self, t: f64) -> String {
        let n = self.robots().len() as f64;
        let rb = &self.plant.robot;
        let need =
            (self.plant.payload.mass / n + rb.plate_mass + rb.rod_mass + rb.stage_carriages_mass())
                * self.plant.physics.gravity;
        let fmax = self.controller.force_max;
        let why = if need > fmax {
            format!(
                "the pistons must carry about {need:.0} N each (payload / robots + plate + rod) but force_max is {fmax} N"
            )
        } else {
            format!(
                "the pistons did not settle at the mean length ({} m) although they need about {need:.0} N each of force_max = {fmax} N",
                self.controller.mean_length
            )
        };
        format!(
            "startup_failed: start-up not done after {t:.1} s (bound {:.1} s: mean_length / startup_rate + stroke / slowest piston speed + 5 s); {why}",
            self.startup_bound()
        )
    }

    pub(super) fn validate(&self, source: &str) -> Result<(), Error> {
        self.plant.validate().map_err(|e| Error::Scenario {
            source_name: source.to_string(),
            message: e.to_string(),
        })?;
        self.check().map_err(|message| Error::Scenario {
            source_name: source.to_string(),
            message,
        })
    }

    /// The run's own values and what they make with the plant's; `field: ...` messages.
    fn check(&self) -> Result<(), String> {
        check_name(&self.name).map_err(|e| format!("name: {e}"))?;
        let r = plant_ode::check_range;
        r("duration", self.duration, 1e-3, 1e9, "s")?;
        r("step", self.step, STEP_RANGE.0, STEP_RANGE.1, "s")?;
        // the plant's checks ran first: physics.step is in range here
        let ph = self.plant.physics.step;
        let n = (self.step / ph).round();
        if n < 1.0 || (n * ph - self.step).abs() > 1e-12 {
            return Err(format!(
                "step: {} s must be a multiple of physics.step = {ph} s",
                self.step
            ));
        }
        let lim = &self.plant.limits;
        let steps = self.duration / ph;
        if steps.is_nan() || steps > lim.physics_steps as f64 {
            return Err(format!(
                "duration: {} s at physics.step = {ph} s is {steps:.3e} physics steps, more than limits.physics_steps = {}; raise it in [limits] if you mean it",
                self.duration, lim.physics_steps
            ));
        }
        let rows = self.duration / self.step;
        if rows.is_nan() || rows > lim.output_rows as f64 {
            return Err(format!(
                "duration: {} s at step = {} s is {rows:.3e} output rows, more than limits.output_rows = {}; raise it in [limits] if you mean it",
                self.duration, self.step, lim.output_rows
            ));
        }
        let imu = self.plant.imu.rate;
        if imu > 0.0 && 1.0 / imu > self.duration {
            return Err(format!(
                "imu.rate: {imu} Hz samples every {} s, longer than the run ({} s): the controllers would never see a sample",
                1.0 / imu,
                self.duration
            ));
        }
        r("settle", self.settle, 0.0, 1e6, "s")?;
        if let Some(e) = self.end_after_goal {
            r("end_after_goal", e, 0.0, 1e6, "s")?;
        }
        r(
            "settle_tolerance_deg",
            self.settle_tolerance_deg,
            1e-6,
            90.0,
            "deg",
        )?;
        let c = &self.controller;
        r("controller.gain", c.gain, 0.0, 100.0, "")?;
        r("controller.kp", c.kp, 0.0, 1e9, "N/m")?;
        r("controller.ki", c.ki, 0.0, 1e9, "N/(m s)")?;
        r("controller.kd", c.kd, 0.0, 1e9, "N s/m")?;
        r("controller.force_max", c.force_max, 1e-6, 1e7, "N")?;
        r(
            "controller.force_bias",
            c.force_bias,
            -1e7,
            1e7,
            "N (negative: the static load share)",
        )?;
        r("controller.startup_rate", c.startup_rate, 1e-6, 10.0, "m/s")?;
        r(
            "controller.mean_length",
            c.mean_length,
            0.0,
            self.plant.robot.stroke,
            "m (robot.stroke)",
        )?;
        r(
            "controller.max_tilt_error",
            c.max_tilt_error,
            -1.0,
            3.2,
            "rad (negative: from the piston speed)",
        )?;
        r("controller.preview_lead", c.preview_lead, 0.0, 10.0, "s")?;
        r(
            "controller.target_roll_deg",
            c.target_roll_deg,
            -45.0,
            45.0,
            "deg",
        )?;
        r(
            "controller.target_pitch_deg",
            c.target_pitch_deg,
            -45.0,
            45.0,
            "deg",
        )?;
        r(
            "controller.load_gain",
            c.load_gain,
            -1.0,
            1.0,
            "m/(N s) (negative: automatic)",
        )?;
        r(
            "controller.load_offset_max",
            c.load_offset_max,
            0.0,
            self.plant.robot.stroke,
            "m (robot.stroke)",
        )?;
        r(
            "controller.load_floor",
            c.load_floor,
            0.0,
            1.0,
            "of the equal share",
        )?;
        // a controller FMU of one's own: its map and parameters (the map's keys and the
        // contract itself are checked against the FMU's description when it is opened,
        // `blocks::contract::bind`)
        if c.leveler == super::LevelerKind::Team
            && let Some(f) = &c.fmu
        {
            return Err(format!(
                "controller.leveler = \"team\" is levelsim's TeamLeveler.fmu, and controller.fmu = \"{f}\" names another controller: keep one of them"
            ));
        }
        if c.leveler == super::LevelerKind::Team {
            use controller::team_leveler::{MAX_LEAD, MAX_ROBOTS};
            let n = self.robots().len();
            if n > MAX_ROBOTS {
                return Err(format!(
                    "controller.leveler = \"team\": TeamLeveler serves 3 to {MAX_ROBOTS} robots; the scenario has {n}"
                ));
            }
            let period = 1.0 / self.plant.imu.rate;
            if period < self.step * (1.0 - 1e-9) {
                return Err(format!(
                    "controller.leveler = \"team\": the IMU's period 1 / imu.rate = {period} s is shorter than the communication step {} s; TeamLeveler plans once per IMU period and needs a step of at most that (raise imu.rate's period or lower step)",
                    self.step
                ));
            }
            r(
                "controller.preview_lead",
                c.preview_lead,
                0.0,
                5.0,
                "s (TeamLeveler)",
            )?;
            if c.preview_lead / period > MAX_LEAD as f64 {
                return Err(format!(
                    "controller.preview_lead = {} s is {} IMU periods; TeamLeveler keeps at most {MAX_LEAD}",
                    c.preview_lead,
                    (c.preview_lead / period).round()
                ));
            }
        }
        if c.topology == super::Topology::Team
            && c.fmu.is_none()
            && c.leveler != super::LevelerKind::Team
        {
            return Err(
                "controller.topology = \"team\" (one controller instance for the whole team) needs a team controller: levelsim's, controller.leveler = \"team\" (TeamLeveler.fmu), or one of your own, controller.fmu = \"FILE\" (levelsim's PayloadLeveler serves one robot; docs/controller.md)".into(),
            );
        }
        if let Some(f) = &c.fmu
            && f.trim().is_empty()
        {
            return Err("controller.fmu: an empty path".into());
        }
        for (ours, m) in &c.map {
            let (name, scale, offset) = m
                .resolve()
                .map_err(|e| format!("controller.map.{ours}: {e}"))?;
            if name.is_empty() || name.len() > MAX_NAME_LEN {
                return Err(format!(
                    "controller.map.{ours}: the FMU's name must be 1 to {MAX_NAME_LEN} characters"
                ));
            }
            if !(scale.is_finite() && scale != 0.0 && scale.abs() <= 1e12 && scale.abs() >= 1e-12) {
                return Err(format!(
                    "controller.map.{ours}.scale = {scale}: must be finite, non-zero and within 1e-12..1e12 in size"
                ));
            }
            if !(offset.is_finite() && offset.abs() <= 1e12) {
                return Err(format!(
                    "controller.map.{ours}.offset = {offset}: must be finite, within -1e12..1e12"
                ));
            }
        }
        for (name, v) in &c.parameters {
            if !v.is_finite() {
                return Err(format!(
                    "controller.parameters.{name} = {v}: must be a finite number"
                ));
            }
        }
        // the team must be able to hold the payload at all, before anything runs
        self.load_shares().map_err(|e| format!("robots: {e}"))?;
        let p = &self.path;
        r("path.speed", p.speed, 0.0, 1.0, "m/s")?;
        r("path.lookahead", p.lookahead, 0.01, 100.0, "m")?;
        r("path.formation_gain", p.formation_gain, 0.0, 100.0, "1/s")?;
        for (k, w) in p.waypoints.iter().enumerate() {
            r(&format!("path.waypoints[{k}]"), w[0], -1e6, 1e6, "m")?;
            r(&format!("path.waypoints[{k}]"), w[1], -1e6, 1e6, "m")?;
        }
        r("path.corner_radius", p.corner_radius, 0.0, 1e3, "m")?;
        r("path.transition", p.transition, 0.0, 100.0, "m")?;
        r("path.accel", p.accel, 1e-4, 10.0, "m/s^2")?;
        r("path.omega_max", p.omega_max, 1e-3, 10.0, "rad/s")?;
        r("path.wheel_max", p.wheel_max, 1e-3, 10.0, "m/s")?;
        r("path.compliance", p.compliance, 0.0, 1.0, "m/(s N)")?;
        r("path.compliance_time", p.compliance_time, 0.0, 100.0, "s")?;
        r("path.stage_gain", p.stage_gain, 0.0, 100.0, "1/s")?;
        r(
            "path.stage_steer_gain",
            p.stage_steer_gain,
            0.0,
            100.0,
            "1/s",
        )?;
        r("path.heading_gain", p.heading_gain, 0.0, 100.0, "1/s")?;
        r("path.goal_tolerance", p.goal_tolerance, 1e-3, 10.0, "m")?;
        r("path.stall_s", p.stall_s, 0.1, 1e6, "s")?;
        r("path.governor_margin", p.governor_margin, 0.01, 1.0, "")?;
        for (k, l) in p.legs.iter().enumerate() {
            let f = |name: &str| format!("path.legs[{k}].{name}");
            if let Some(x) = l.line {
                r(&f("line"), x, 1e-3, 1e5, "m")?;
            }
            if let Some(x) = l.arc {
                r(&f("arc"), x, 1e-2, 1e5, "m")?;
            }
            if let Some(x) = l.angle_deg {
                r(&f("angle_deg"), x, -3600.0, 3600.0, "deg")?;
            }
            if let Some(x) = l.turn_deg {
                r(&f("turn_deg"), x, -3600.0, 3600.0, "deg")?;
            }
            if let Some(x) = l.turn_to_deg {
                r(&f("turn_to_deg"), x, -360.0, 360.0, "deg")?;
            }
        }
        if p.drives() {
            self.route()?;
        }
        Ok(())
    }
}

/// The communication step's valid range \[s\].
pub(super) const STEP_RANGE: (f64, f64) = (1e-5, 0.1);
