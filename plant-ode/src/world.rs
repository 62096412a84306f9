//! The physical world of the experiment: terrain, skid-steer robots with pistons and ball-jointed
//! plates, the payload, and the IMU on it.

use crate::PlantError;
use crate::config::{LOOKAHEAD_POINTS, PlantConfig, WheelContact};
use crate::ode::{BodyId, JointId, Ode, RayWheel, Surface, WheelSurface};
use crate::rng::Rng;
use crate::state::PlantState;
use crate::terrain::Ground;
use controller::frame::{euler_rotation, roll_pitch, yaw};
use controller::kinematics::SkidSteer;
use nalgebra::{Isometry3, Matrix2, Rotation3, Translation3, UnitQuaternion, Vector2, Vector3};

/// Per-robot sensor readings.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct RobotSensors {
    /// Piston length \[m\].
    pub piston_length: f64,
    /// Piston velocity [m/s], + extending.
    pub piston_velocity: f64,
    /// Chassis x, y \[m\].
    pub x: f64,
    /// Chassis y \[m\].
    pub y: f64,
    /// Chassis yaw, roll, pitch \[rad\].
    pub yaw: f64,
    /// Roll \[rad\].
    pub roll: f64,
    /// Pitch \[rad\].
    pub pitch: f64,
    /// Chassis velocity x, y [m/s], world frame.
    pub vx: f64,
    /// Chassis velocity y [m/s], world frame.
    pub vy: f64,
    /// Mean rate of the two left wheels [rad/s] (positive drives forward).
    pub wheel_left: f64,
    /// Mean rate of the two right wheels [rad/s].
    pub wheel_right: f64,
    /// Horizontal force the robot's plate pushes the payload with, x \[N\], world frame (the
    /// ball joint's force on the plate over the last physics step).
    pub coupling_fx: f64,
    /// The same, y \[N\], world frame.
    pub coupling_fy: f64,
    /// Ball joint (where the plate holds the payload) x \[m\], world frame.
    pub ball_x: f64,
    /// Ball joint y \[m\], world frame.
    pub ball_y: f64,
    /// How far the plate has slid from where it started under the payload \[m\] (payload frame,
    /// horizontal).
    pub plate_slide: f64,
    /// Look-ahead sensor: ground height [m, world z] at `lookahead.distances[k]` ahead of the
    /// chassis centre along its heading (behind it while the robot reverses), held between
    /// samples; the last good reading while `lookahead_ok` is false.
    pub lookahead: [f64; LOOKAHEAD_POINTS],
    /// The last look-ahead sample was good (false: no sensor, a dropout, or a ray missed).
    pub lookahead_ok: bool,
    /// Look-ahead profile: the largest rise of the ground \[m\] within one wheel radius along
    /// the look-ahead line (from the chassis centre to the farthest look-ahead distance, every
    /// [`PROBE_SPACING`]), what a wheel would have to climb there; held like the heights.
    pub lookahead_rise: f64,
    /// Where that rise tops out \[m\] ahead of the chassis centre.
    pub lookahead_rise_at: f64,
    /// The payload's load on this robot's piston \[N\], along the piston's axis (the chassis'
    /// z): the ball joint's force on the plate over the last physics step, less the plate's
    /// own weight. Positive pushes the piston in; 0 when the payload has lifted off the plate.
    pub piston_load: f64,
    /// The compliant stage's deflection \[m\], world frame, horizontal (x, y): where the plate
    /// holds the payload less where the ball joint is; 0 without a stage
    /// (`robot.stage_travel`). `ball_x + stage[0]` is where the plate holds the payload.
    pub stage: [f64; 2],
}

/// What stopped a run.
#[derive(Debug, Clone, PartialEq)]
pub enum Fault {
    /// NaN/inf or a runaway speed.
    BlowUp(String),
    /// The payload fell off or touched the ground.
    PayloadFell(String),
    /// A robot tipped over.
    RobotTipped(usize, String),
    /// The payload slid on robot `.0`'s plate (0-based).
    PayloadSliding(usize, String),
    /// ODE reported an error (its message); the world is no longer usable.
    Ode(String),
}

impl std::fmt::Display for Fault {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Fault::BlowUp(m) => write!(f, "physics blew up: {m}"),
            Fault::Ode(m) => write!(f, "ODE failed: {m}"),
            Fault::PayloadFell(m) => write!(f, "payload fell: {m}"),
            Fault::RobotTipped(i, m) => write!(f, "robot {} tipped over: {m}", i + 1),
            Fault::PayloadSliding(i, m) => {
                write!(
                    f,
                    "payload_sliding: the payload slid on robot {}'s plate: {m}",
                    i + 1
                )
            }
        }
    }
}

/// A robot's four wheels (0, 2 left, 1, 3 right; 0, 1 at the front).
enum Wheels {
    /// Sphere bodies on hinge velocity motors (`wheel_contact` `smooth` or `mesh`).
    Bodies {
        bodies: [BodyId; 4],
        joints: [JointId; 4],
    },
    /// Sphere geoms on the chassis, each its `Ode` ray wheel index (`wheel_contact = "ray"`).
    Ray([usize; 4]),
}

/// Wheel centres in the chassis frame \[m\]: (+-wheelbase/2, +-track/2) at the chassis' bottom.
fn wheel_offsets(spec: &crate::config::RobotSpec) -> [Vector3<f64>; 4] {
    let (a, b, z) = (
        spec.wheelbase / 2.0,
        spec.track / 2.0,
        -spec.chassis[2] / 2.0,
    );
    [
        Vector3::new(a, b, z),
        Vector3::new(a, -b, z),
        Vector3::new(-a, b, z),
        Vector3::new(-a, -b, z),
    ]
}

/// The chassis of a robot with ray wheels: the chassis box and the four wheel spheres as one
/// rigid body: its mass \[kg\] and inertia about its centre of mass [kg m2] (I11, I22, I33,
/// I12, I13, I23, chassis frame). ODE puts a body's centre of mass at its origin, the chassis
/// centre: the true one lies `4 m_w / (m + 4 m_w)` of half the chassis height lower (6.9 mm
/// with the defaults), which this leaves out.
fn chassis_with_wheels(spec: &crate::config::RobotSpec) -> (f64, [f64; 6]) {
    let [x, y, z] = spec.chassis;
    let (m, mw) = (spec.mass, spec.wheel_mass);
    let total = m + 4.0 * mw;
    let offsets = wheel_offsets(spec);
    let zc = 4.0 * mw * offsets[0].z / total;
    let own = 0.4 * mw * spec.wheel_radius * spec.wheel_radius;
    let mut i = [
        m / 12.0 * (y * y + z * z) + m * zc * zc,
        m / 12.0 * (x * x + z * z) + m * zc * zc,
        m / 12.0 * (x * x + y * y),
        0.0,
        0.0,
        0.0,
    ];
    for o in offsets {
        let d = o - Vector3::new(0.0, 0.0, zc);
        i[0] += own + mw * (d.y * d.y + d.z * d.z);
        i[1] += own + mw * (d.x * d.x + d.z * d.z);
        i[2] += own + mw * (d.x * d.x + d.y * d.y);
        i[3] -= mw * d.x * d.y;
        i[4] -= mw * d.x * d.z;
        i[5] -= mw * d.y * d.z;
    }
    (total, i)
}

struct Robot {
    chassis: BodyId,
    rod: BodyId,
    plate: BodyId,
    wheels: Wheels,
    slider: JointId,
    force: f64,
    v: f64,
    omega: f64,
    /// Length \[m\] at which a stuck piston is locked (`faults.stuck_piston`), once it is.
    locked: Option<f64>,
    /// The ball joint (plate or the stage's first carriage, rod); its force feedback is the
    /// coupling force.
    ball: JointId,
    /// The compliant stage's guides along the plate's x and y (upper body, lower), where
    /// `robot.stage_travel` gives that axis travel.
    stage: [Option<JointId>; 2],
    /// Where the stage's brake holds its carriages (x, y deflection \[m\]) while the robot is
    /// commanded to stand or its plate is unloaded (`robot.stage_brake`, see `apply_inputs`);
    /// `None`: released.
    stage_lock: Option<[f64; 2]>,
    /// Where the plate sits under the payload: payload frame x, y \[m\].
    home: [f64; 2],
    /// Held look-ahead heights \[m\] and whether the last sample was good.
    lookahead: ([f64; LOOKAHEAD_POINTS], bool),
    /// Held look-ahead rise and where it tops out \[m\].
    rise: [f64; 2],
}

/// Ground under the payload at the start must stay this far below its underside \[m\]: the
/// robots are built 5 mm above the ground under their wheels and settle onto it, the contacts
/// give a few millimetres more.
pub const START_CLEARANCE: f64 = 0.01;

/// How far a ball joint may settle from where the team's others put it, relative to the team's
/// mean, at the start, as a fraction of half the plate \[1\] (the run's `payload_sliding` limit
/// is the whole half plate; measured on the suite's DEM windows: see `check_start`).
pub const START_SHIFT: f64 = 0.5;

/// A plate that carries less than this fraction of its even share of the payload's weight
/// counts as unloaded \[1\]: its stage's brake holds while it is (`robot.stage_brake`).
pub const UNLOADED_SHARE: f64 = 0.2;

/// The horizontal shift of a ball joint \[m\] (world x, y) once its chassis settles onto the
/// ground under its four wheels (`under`: the wheels' ground points, world): the chassis tilts
/// with the least-squares plane through them, and the ball, at `ball_z` (world z \[m\]), swings
/// down its slope by its height over the wheels' mean ground times the sine of the tilt (an
/// estimate: the chassis is built above the highest of them, so the height errs high, by up
/// to the wheels' spread in height, and the check with it errs strict).
fn ball_shift(under: &[Vector3<f64>; 4], ball_z: f64) -> Vector2<f64> {
    let c = under.iter().fold(Vector3::zeros(), |a, q| a + q / 4.0);
    let (mut a, mut b) = (Matrix2::zeros(), Vector2::zeros());
    for q in under {
        let d = Vector2::new(q.x - c.x, q.y - c.y);
        a += d * d.transpose();
        b += d * (q.z - c.z);
    }
    let g = a.try_inverse().map_or(Vector2::zeros(), |ai| ai * b);
    -(ball_z - c.z) * g / (1.0 + g.norm_squared()).sqrt()
}

/// Refuse a start no run can begin from: ground under the team whose heights differ by more than
/// the stroke (`stands`: the highest ground under each robot's wheels; no piston lengths level
/// the payload, which rests tilted on the highest plates and slides), or ground under the
/// payload that reaches within [`START_CLEARANCE`] of its underside once it rests on the plates
/// (`plate_tops`, world z \[m\]: the payload comes to rest on the plane through them, fitted by
/// least squares over the robots' slots, exact for three), before start-up lifts it: the run
/// ended `payload fell` within 0.2 s; or ground under one robot's wheels that tilts its chassis
/// so unequally that the ball joints (`balls`: each one's [`ball_shift`], world x, y \[m\])
/// spread more than [`START_SHIFT`] of half a plate from the team's mean (a stage's brake
/// holds it while the team stands): the payload slid off a plate within 3 s (the suite's DEM
/// windows).
fn check_start(
    cfg: &PlantConfig,
    ground: &Ground,
    r0: &Rotation3<f64>,
    stands: &[f64],
    plate_tops: &[f64],
    balls: &[Vector2<f64>],
) -> Result<(), PlantError> {
    let (lo, hi) = stands.iter().enumerate().fold(
        ((0, f64::INFINITY), (0, f64::NEG_INFINITY)),
        |(lo, hi), (i, &h)| {
            (
                if h < lo.1 { (i, h) } else { lo },
                if h > hi.1 { (i, h) } else { hi },
            )
        },
    );
    if hi.1 - lo.1 > cfg.robot.stroke {
        return Err(PlantError::Config(format!(
            "start: the ground under the team at its start pose differs by {:.3} m (robot {} stands at {:.3} m, robot {} at {:.3} m), more than the stroke {} m: no piston lengths level the payload there (it would rest tilted on the highest plates and slide); start on gentler ground or give the pistons more stroke",
            hi.1 - lo.1,
            hi.0 + 1,
            hi.1,
            lo.0 + 1,
            lo.1,
            cfg.robot.stroke
        )));
    }
    let nb = balls.len().max(1) as f64;
    let mean = balls.iter().fold(Vector2::zeros(), |a, b| a + b / nb);
    let limit = START_SHIFT * cfg.robot.plate[0] / 2.0;
    // the spread: the farthest ball from the team's mean (a NaN distance counts as too far)
    let spread = balls
        .iter()
        .map(|b| (b - mean).norm())
        .fold(0.0_f64, |m, d| {
            if d.is_nan() || m.is_nan() {
                f64::NAN
            } else {
                m.max(d)
            }
        });
    if spread.is_nan() || spread > limit {
        // named: the robot whose chassis tilts most (the farthest from the mean may be a level
        // one when the others tilt alike)
        let (i, swing) = balls
            .iter()
            .map(|b| b.norm())
            .enumerate()
            .max_by(|a, b| a.1.total_cmp(&b.1))
            .unwrap_or((0, f64::NAN));
        return Err(PlantError::Config(format!(
            "start: the ground under the team's wheels at its start pose tilts the chassis unequally: robot {}'s ball joint swings {swing:.3} m as its chassis settles, and the balls spread {spread:.3} m from the team's mean, more than {limit:.3} m ({START_SHIFT} of half the {} m plate): the payload would slide off a plate before start-up levels it; move `start` (on GeoTIFF ground `terrain.start`), turn the team, or give the robots larger plates",
            i + 1,
            cfg.robot.plate[0],
        )));
    }
    // the plane through the plate tops, payload frame: z = z0 + g . (r - r_c)
    let slots: Vec<(f64, f64)> = cfg.robots.iter().map(|p| (p[0], p[1])).collect();
    let n = slots.len() as f64;
    let (cx, cy) = slots
        .iter()
        .fold((0.0, 0.0), |a, s| (a.0 + s.0 / n, a.1 + s.1 / n));
    let z0 = plate_tops.iter().sum::<f64>() / n;
    let g = controller::PlaneFit::new(&slots)
        .map(|fit| fit.gradient(|i| plate_tops[i]))
        .unwrap_or_default();
    let underside = |x: f64, y: f64| z0 + g.x * (x - cx) + g.y * (y - cy);
    let [sx, sy, _] = cfg.payload.size;
    let (nx, ny) = (
        (sx / 0.02).ceil().max(1.0) as usize,
        (sy / 0.02).ceil().max(1.0) as usize,
    );
    // (clearance, ground height, where, underside there): the least clearance
    let mut worst = (f64::INFINITY, 0.0, 0.0, 0.0, 0.0);
    for j in 0..=ny {
        for i in 0..=nx {
            let (lx, ly) = (
                -sx / 2.0 + sx * i as f64 / nx as f64,
                -sy / 2.0 + sy * j as f64 / ny as f64,
            );
            let q = Vector3::new(cfg.start[0], cfg.start[1], 0.0) + r0 * Vector3::new(lx, ly, 0.0);
            let (h, u) = (ground.height(q.x, q.y), underside(lx, ly));
            if u - h < worst.0 {
                worst = (u - h, h, q.x, q.y, u);
            }
        }
    }
    if worst.0 <= START_CLEARANCE {
        return Err(PlantError::Config(format!(
            "start: the ground under the payload at its start pose rises to {:.3} m (at x = {:.2}, y = {:.2} m), within {START_CLEARANCE} m of its underside there ({:.3} m) once it rests on the plates with the pistons at initial_length = {} m (the robots settle onto their wheels from 5 mm above the ground): the payload would rest on the ground; raise initial_length or start elsewhere",
            worst.1, worst.2, worst.3, worst.4, cfg.initial_length
        )));
    }
    Ok(())
}

/// Robot `rb`'s stage guides' stops: where its brake holds them, else the `travel` \[m\].
fn set_stage_stops(ode: &mut Ode, rb: &Robot, travel: [f64; 2]) {
    for (k, j) in rb.stage.into_iter().enumerate() {
        if let Some(j) = j {
            let t = travel[k];
            let (lo, hi) = rb.stage_lock.map_or((-t, t), |l| (l[k], l[k]));
            ode.set_slider_stops(j, lo, hi);
        }
    }
}

/// The largest rise along a profile of heights `h` \[m\]: a sample less the lowest of the
/// `window` samples before it, and that sample's index; `(0, 0)` where nothing rises. What the
/// look-ahead reports ahead of a chassis (`window` = a wheel radius of samples) and what the
/// route's survey before a run measures along each robot's path.
pub fn largest_rise(h: &[f64], window: usize) -> (f64, usize) {
    let mut best = (0.0, 0);
    for b in 1..h.len() {
        let low = h[b.saturating_sub(window)..b]
            .iter()
            .copied()
            .fold(f64::INFINITY, f64::min);
        if h[b] - low > best.0 {
            best = (h[b] - low, b);
        }
    }
    best
}

/// Spacing of the look-ahead profile's samples \[m\] (the ground's own heights along the
/// look-ahead line, noise-free: what a profile sensor would see).
pub const PROBE_SPACING: f64 = 0.01;

/// Look-ahead rays start this far above the chassis centre \[m\] and reach this far down.
const RAY_RISE: f64 = 1.0;
const RAY_LENGTH: f64 = 3.0;

const TERRAIN: u64 = 1;
const WHEEL: u64 = 2;
const CHASSIS: u64 = 4;
const PLATE: u64 = 8;
const PAYLOAD: u64 = 16;

/// The world.
pub struct Plant {
    ode: Ode,
    cfg: PlantConfig,
    ground: Ground,
    robots: Vec<Robot>,
    payload: BodyId,
    kin: SkidSteer,
    time: f64,
    steps: u64,
    imu_every: u64,
    imu_held: (f64, f64),
    /// Held IMU yaw \[rad\] and body rates about the payload's x, y, z [rad/s].
    imu_extra: [f64; 4],
    imu_rng: Rng,
    /// The IMU device beyond the paper's sensor (its MEMS model, delays, link).
    imu_dev: crate::imu::Imu,
    /// Every robot's drive (`actuator.model = "dc-screw"`; empty for the ideal drive).
    drives: Vec<crate::drive::Drive>,
    /// The motion commands' radio link (`robot.command_delay`, `robot.command_loss`), if any.
    link: Option<CommandLink>,
    surf_terrain: usize,
    surf_payload: usize,
    /// The terrain's geoms (what look-ahead rays hit) and the ray they are cast with.
    terrain_geoms: Vec<crate::ode::GeomId>,
    ray: crate::ode::GeomId,
    lookahead_every: u64,
    lookahead_rng: Rng,
}

impl Plant {
    /// Build the world. `base` resolves relative terrain paths.
    pub fn new(cfg: PlantConfig, base: Option<&std::path::Path>) -> Result<Self, PlantError> {
        cfg.validate()?;
        let ground = cfg.terrain.ground_limited(base, &cfg.limits)?;
        let ph = &cfg.physics;
        let mut ode = Ode::new(ph.gravity, ph.iterations, ph.step, ph.seed);
        ode.set_sor(ph.sor);
        ode.set_erp_cfm(ph.erp, ph.cfm);
        ode.set_max_contacts(ph.contacts);
        let soft = |mu: f64| Surface {
            mu,
            kp: ph.contact_kp,
            kd: ph.contact_kd,
            wheel: None,
        };
        let surf_terrain = ode.add_surface(soft(1.0));
        let surf_wheel = ode.add_surface(Surface {
            wheel: Some(WheelSurface {
                radius: cfg.robot.wheel_radius,
                longitudinal: cfg.robot.wheel_slip_longitudinal,
                lateral: cfg.robot.wheel_slip_lateral,
                normal_force: cfg.static_wheel_load(),
            }),
            ..soft(cfg.robot.wheel_mu)
        });
        let surf_body = ode.add_surface(soft(0.5));
        let surf_plate = ode.add_surface(soft(cfg.payload.mu));
        let surf_payload = ode.add_surface(soft(cfg.payload.mu));
        let mut terrain_geoms = Vec::new();
        match &ground {
            Ground::Plane { n } => {
                terrain_geoms.push(ode.add_plane(
                    *n,
                    0.0,
                    surf_terrain,
                    TERRAIN,
                    WHEEL | CHASSIS | PAYLOAD | PLATE,
                ));
            }
            Ground::Planks(planks) => {
                terrain_geoms.push(ode.add_plane(
                    Vector3::z(),
                    0.0,
                    surf_terrain,
                    TERRAIN,
                    WHEEL | CHASSIS | PAYLOAD | PLATE,
                ));
                for p in planks {
                    let r = p.rotation();
                    let t = 0.2;
                    let c = Vector3::new(p.x, p.y, p.z) + r * Vector3::new(0.0, 0.0, -t / 2.0);
                    terrain_geoms.push(ode.add_box(
                        None,
                        [p.length, p.width, t],
                        c,
                        &r,
                        surf_terrain,
                        TERRAIN,
                        WHEEL | CHASSIS | PAYLOAD | PLATE,
                    ));
                }
            }
            Ground::Grid(g) => {
                let sx = g.dx * (g.nx - 1) as f64;
                let sy = g.dy * (g.ny - 1) as f64;
                let field = ode.add_heightfield(
                    &g.h,
                    g.nx,
                    g.ny,
                    sx,
                    sy,
                    [g.x0 + sx / 2.0, g.y0 + sy / 2.0],
                    surf_terrain,
                    TERRAIN,
                    WHEEL | CHASSIS | PAYLOAD | PLATE,
                );
                let bound = crate::terrain::HeightBound::new(g);
                ode.set_ground_bound(
                    field,
                    std::sync::Arc::new(move |x0, x1, y0, y1| bound.max_over(x0, x1, y0, y1)),
                );
                if ph.wheel_contact != WheelContact::Mesh {
                    let grid = std::sync::Arc::new(g.clone());
                    ode.set_smooth_ground(
                        field,
                        std::sync::Arc::new(move |x, y| grid.height_and_slope(x, y)),
                    );
                }
                terrain_geoms.push(field);
            }
        }
        let ray = ode.add_ray(RAY_LENGTH);
        let spec = cfg.robot.clone();
        let yaw0 = cfg.start[2].to_radians();
        let r0 = euler_rotation(0.0, 0.0, yaw0);
        let chh = spec.chassis[2];
        let rod_len = 0.05;
        let mut robots = Vec::new();
        let mut plate_top_max: f64 = f64::NEG_INFINITY;
        // the highest ground under each robot's wheels at the start pose
        let mut stands: Vec<f64> = Vec::with_capacity(cfg.robots.len());
        // each plate's top (world z) at the start: the plane the payload comes to rest on
        let mut plate_tops: Vec<f64> = Vec::with_capacity(cfg.robots.len());
        // where each ball joint goes once its chassis settles onto the ground under its wheels
        let mut balls: Vec<Vector2<f64>> = Vec::with_capacity(cfg.robots.len());
        for p in &cfg.robots {
            let c_xy =
                Vector3::new(cfg.start[0], cfg.start[1], 0.0) + r0 * Vector3::new(p[0], p[1], 0.0);
            let wheel_off = wheel_offsets(&spec);
            let under = wheel_off.map(|w| {
                let q = c_xy + r0 * Vector3::new(w.x, w.y, 0.0);
                Vector3::new(q.x, q.y, ground.height(q.x, q.y))
            });
            let ground_max = under.iter().map(|q| q.z).fold(f64::NEG_INFINITY, f64::max);
            stands.push(ground_max);
            // chassis bottom at the wheel centres, wheels 5 mm above the highest ground under them
            let cz = ground_max + spec.wheel_radius + 0.005 + chh / 2.0;
            let cpos = Vector3::new(c_xy.x, c_xy.y, cz);
            let ray = ph.wheel_contact == WheelContact::Ray;
            let chassis = if ray {
                let (mass, inertia) = chassis_with_wheels(&spec);
                ode.add_body_inertia(mass, inertia, cpos, &r0)
            } else {
                ode.add_body_box(spec.mass, spec.chassis, cpos, &r0)
            }
            .map_err(PlantError::Ode)?;
            ode.add_box(
                Some(chassis),
                spec.chassis,
                cpos,
                &r0,
                surf_body,
                CHASSIS,
                TERRAIN | PAYLOAD | CHASSIS,
            );
            let wheels = if ray {
                Wheels::Ray(wheel_off.map(|w| {
                    let g = ode.add_sphere_at(
                        chassis,
                        spec.wheel_radius,
                        w,
                        surf_wheel,
                        WHEEL,
                        TERRAIN,
                    );
                    ode.add_ray_wheel(g)
                }))
            } else {
                let mut bodies = [BodyId(0); 4];
                let mut joints = [JointId(0); 4];
                let axis = r0 * Vector3::y();
                for (k, w) in wheel_off.iter().enumerate() {
                    let wp = cpos + r0 * w;
                    let wb = ode
                        .add_body_sphere(spec.wheel_mass, spec.wheel_radius, wp, &r0)
                        .map_err(PlantError::Ode)?;
                    ode.add_sphere(wb, spec.wheel_radius, surf_wheel, WHEEL, TERRAIN);
                    joints[k] = ode.add_hinge(wb, chassis, wp, axis);
                    ode.set_hinge_motor(joints[k], 0.0, spec.wheel_torque);
                    bodies[k] = wb;
                }
                Wheels::Bodies { bodies, joints }
            };
            // rod: a 4 x 4 cm column whose top is the ball joint; slider position 0 = retracted
            let up = r0 * Vector3::z();
            let top0 = cz + chh / 2.0;
            let rod_pos = Vector3::new(cpos.x, cpos.y, top0 + rod_len / 2.0 - 0.02);
            let rod = ode
                .add_body_box(spec.rod_mass, [0.04, 0.04, rod_len], rod_pos, &r0)
                .map_err(PlantError::Ode)?;
            let slider = ode.add_slider(rod, chassis, up, 0.0, spec.stroke);
            // The slider's zero is where the rod is when the joint is made (retracted); an
            // initial length is set by moving the rod up after that.
            let rod_top = rod_pos.z + rod_len / 2.0 + cfg.initial_length;
            if cfg.initial_length > 0.0 {
                let mut s = ode.body_state(rod);
                s[2] += cfg.initial_length;
                ode.set_body_state(rod, &s);
            }
            // the compliant stage, between the ball joint and the plate: a carriage per axis with
            // travel, the first on the ball joint; the plate's x guide on it, then (with both
            // axes) a second carriage and the y guide. The guides are end-stopped sliders in the
            // plate's plane (level while the payload is: the payload's weight has no part along
            // them), their springs and dampers act in `apply_inputs`.
            let axes: Vec<usize> = (0..2).filter(|k| spec.stage_travel[*k] > 0.0).collect();
            let carriages: Vec<BodyId> = axes
                .iter()
                .map(|_| {
                    ode.add_body_box(
                        spec.stage_mass,
                        [0.04, 0.04, 0.01],
                        Vector3::new(cpos.x, cpos.y, rod_top),
                        &r0,
                    )
                })
                .collect::<Result<_, _>>()
                .map_err(PlantError::Ode)?;
            let plate_c = Vector3::new(cpos.x, cpos.y, rod_top + spec.plate[1] / 2.0);
            let plate = ode
                .add_body_box(
                    spec.plate_mass,
                    [spec.plate[0], spec.plate[0], spec.plate[1]],
                    plate_c,
                    &r0,
                )
                .map_err(PlantError::Ode)?;
            ode.add_box(
                Some(plate),
                [spec.plate[0], spec.plate[0], spec.plate[1]],
                plate_c,
                &r0,
                surf_plate,
                PLATE,
                PAYLOAD | TERRAIN,
            );
            let mut stage = [None; 2];
            for (n, &k) in axes.iter().enumerate() {
                let upper = carriages.get(n + 1).copied().unwrap_or(plate);
                let travel = spec.stage_travel[k];
                let axis = r0 * [Vector3::x(), Vector3::y()][k];
                stage[k] = Some(ode.add_slider(upper, carriages[n], axis, -travel, travel));
            }
            let on_ball = carriages.first().copied().unwrap_or(plate);
            let ball = ode.add_ball(on_ball, rod, Vector3::new(cpos.x, cpos.y, rod_top));
            ode.enable_feedback(ball);
            plate_top_max = plate_top_max.max(rod_top + spec.plate[1]);
            plate_tops.push(rod_top + spec.plate[1]);
            balls.push(ball_shift(&under, rod_top));
            robots.push(Robot {
                chassis,
                rod,
                plate,
                wheels,
                slider,
                force: 0.0,
                v: 0.0,
                omega: 0.0,
                locked: None,
                stage_lock: None,
                ball,
                stage,
                home: *p,
                lookahead: ([0.0; LOOKAHEAD_POINTS], false),
                rise: [0.0; 2],
            });
        }
        let pz = plate_top_max + 0.002 + cfg.payload.size[2] / 2.0;
        check_start(&cfg, &ground, &r0, &stands, &plate_tops, &balls)?;
        let ppos = Vector3::new(cfg.start[0], cfg.start[1], pz);
        let payload = ode
            .add_body_box(cfg.payload.mass, cfg.payload.size, ppos, &r0)
            .map_err(PlantError::Ode)?;
        ode.add_box(
            Some(payload),
            cfg.payload.size,
            ppos,
            &r0,
            surf_payload,
            PAYLOAD,
            PLATE | TERRAIN | CHASSIS,
        );
        let imu_every = ((1.0 / cfg.imu.rate) / ph.step).round().max(1.0) as u64;
        let kin = SkidSteer {
            track_width: spec.track,
            wheel_radius: spec.wheel_radius,
            track_factor: spec.track_factor,
        };
        let imu_rng = Rng(cfg.imu.seed);
        let lookahead_every = ((1.0 / cfg.lookahead.rate) / ph.step).round().max(1.0) as u64;
        let lookahead_rng = Rng(cfg.lookahead.seed ^ 0x6c6f_6f6b_6168_6561);
        let mut plant = Self {
            ode,
            ground,
            robots,
            payload,
            kin,
            time: 0.0,
            steps: 0,
            imu_every,
            imu_held: (0.0, 0.0),
            imu_extra: [0.0; 4],
            imu_rng,
            imu_dev: crate::imu::Imu::new(&cfg.imu),
            drives: if cfg.actuator.model == crate::drive::ActuatorModel::DcScrew {
                (0..cfg.robots.len())
                    .map(|_| crate::drive::Drive::new(&cfg.actuator, ph.step))
                    .collect()
            } else {
                Vec::new()
            },
            link: (cfg.robot.command_delay > 0.0 || cfg.robot.command_loss > 0.0).then(|| {
                let n = (cfg.robot.command_delay / ph.step).round() as usize;
                CommandLink {
                    sent: vec![[0.0; 2]; cfg.robots.len()],
                    queue: (0..cfg.robots.len())
                        .map(|_| std::iter::repeat_n([0.0; 2], n).collect())
                        .collect(),
                    rng: Rng(cfg.imu.seed ^ 0x434d_4453),
                }
            }),
            surf_terrain,
            surf_payload,
            terrain_geoms,
            ray,
            lookahead_every,
            lookahead_rng,
            cfg,
        };
        plant.sample_imu();
        if !crate::imu::Imu::is_plain(&plant.cfg.imu) {
            plant.receive_imu();
        }
        plant.sample_lookahead();
        Ok(plant)
    }

    /// The configuration.
    pub fn config(&self) -> &PlantConfig {
        &self.cfg
    }

    /// The ground (for analysis: heights under the robots).
    pub fn ground(&self) -> &Ground {
        &self.ground
    }

    /// Number of ODE bodies (what [`Plant::save`]'s `bodies` holds).
    pub fn body_count(&self) -> usize {
        self.ode.body_count()
    }

    /// Number of robots.
    pub fn robot_count(&self) -> usize {
        self.robots.len()
    }

    /// Simulated time \[s\].
    pub fn time(&self) -> f64 {
        self.time
    }

    /// Set robot `i`'s inputs: piston force [N, + extends], body speed [m/s], yaw rate [rad/s].
    pub fn set_inputs(&mut self, i: usize, piston_force: f64, v: f64, omega: f64) {
        let r = &mut self.robots[i];
        r.force = if piston_force.is_finite() {
            piston_force
        } else {
            0.0
        };
        let v = if v.is_finite() { v } else { 0.0 };
        let omega = if omega.is_finite() { omega } else { 0.0 };
        match &mut self.link {
            None => {
                r.v = v;
                r.omega = omega;
            }
            Some(link) => {
                // sent over the radio: lost with the link's probability (the robot keeps the
                // last it received), else on its way
                let p = self.cfg.robot.command_loss;
                if !(p > 0.0 && link.rng.uniform() < p) {
                    link.sent[i] = [v, omega];
                }
            }
        }
    }

    fn apply_inputs(&mut self) {
        if let Some(link) = &mut self.link {
            // one physics step of the link's delay: what was sent `command_delay` ago arrives
            for (i, r) in self.robots.iter_mut().enumerate() {
                let q = &mut link.queue[i];
                let [v, w] = if q.is_empty() {
                    link.sent[i]
                } else {
                    q.push_back(link.sent[i]);
                    q.pop_front().unwrap_or([0.0; 2])
                };
                r.v = v;
                r.omega = w;
            }
        }
        let stroke = self.cfg.robot.stroke;
        let faults = &self.cfg.faults;
        let torque = self.cfg.robot.wheel_torque;
        let radius = self.cfg.robot.wheel_radius;
        // a robot's even share of the payload's weight [N]
        let share =
            self.cfg.payload.mass * self.cfg.physics.gravity / self.robots.len().max(1) as f64;
        for i in 0..self.robots.len() {
            let (force, v, omega, slider) = {
                let r = &self.robots[i];
                (r.force, r.v, r.omega, r.slider)
            };
            // A speed-limited linear actuator: it pushes with |force| until it moves at
            // piston_max_speed in the force's direction (ODE's slider motor does exactly that).
            // At an end stop, pushing further only holds (an end switch): driving the motor into
            // the stop makes the stop constraint and the motor fight, and the rate chatters.
            let vmax = match &faults.slow_piston {
                Some(s) if s.robot == i + 1 => s.max_speed,
                _ => self.cfg.robot.piston_max_speed,
            };
            let (len, _) = self.ode.slider(slider);
            let stuck = faults
                .stuck_piston
                .as_ref()
                .is_some_and(|s| s.robot == i + 1 && self.time >= s.at);
            if stuck {
                // a jammed actuator: locked where it stuck (both joint stops there, so the
                // joint's error correction holds it; a zero-speed motor alone creeps under load)
                if self.robots[i].locked.is_none() {
                    self.robots[i].locked = Some(len);
                    self.ode.set_slider_stops(slider, len, len);
                }
                self.ode.set_slider_motor(slider, 0.0, 1e5);
            } else if !self.drives.is_empty() {
                let load = self.axial_load(i);
                let h = self.cfg.physics.step;
                let m = self.drives[i].step(&self.cfg.actuator, h, force, load);
                // at an end stop, driving further only holds (the end switch, as below)
                let at_end = (len >= stroke - 1e-4 && m.vel > 0.0) || (len <= 1e-4 && m.vel < 0.0);
                let (vel, cfm) = if at_end { (0.0, 0.0) } else { (m.vel, m.cfm) };
                self.ode.set_slider_cfm(slider, cfm);
                self.ode.set_slider_motor(slider, vel, m.fmax);
            } else {
                let at_end = (len >= stroke - 1e-4 && force > 0.0) || (len <= 1e-4 && force < 0.0);
                let vel = if at_end { 0.0 } else { vmax * force.signum() };
                self.ode.set_slider_motor(slider, vel, force.abs());
            }
            // the stage's centring spring and damper (explicit; `PlantConfig::validate` keeps
            // them stable at the physics step)
            let (k, c) = (self.cfg.robot.stage_stiffness, self.cfg.robot.stage_damping);
            // A stage brake: locked where it is while the robot is commanded to stand (both
            // speeds exactly 0: start-up, a team not yet told to go, the route's end; a team a
            // gate holds still sends its feedback's small commands), released while it
            // drives. Free on a standing team, the payload on three soft stages slides down a
            // tilted start (7 deg on `tilt-5-5`: 6 N along the guides against 150 N/m, an
            // underdamped swing into the end stops, robot 1's light plate slid 8 cm in 1 s).
            // And while its plate is unloaded, driving too: released, the centring spring
            // moves a plate that no load holds on the payload across under it (the suite's
            // r25-01, the hexagon: at drive-off a plate carrying 0-2 N slid from 1.2 to 7.8 cm
            // in 0.4 s). Its load is the ball joint's at the last step, as its load cell reads it
            // (read only where there is a braked stage and the robot drives).
            let guided = self.robots[i].stage.iter().any(Option::is_some);
            let stand = guided
                && self.cfg.robot.stage_brake
                && ((v == 0.0 && omega == 0.0) || self.piston_load(i) < UNLOADED_SHARE * share);
            if guided && stand != self.robots[i].stage_lock.is_some() {
                let stage = self.robots[i].stage;
                let travel = self.cfg.robot.stage_travel;
                let at = |j: Option<JointId>, k: usize| {
                    j.map_or(0.0, |j| self.ode.slider(j).0.clamp(-travel[k], travel[k]))
                };
                let lock = stand.then(|| [at(stage[0], 0), at(stage[1], 1)]);
                self.robots[i].stage_lock = lock;
                set_stage_stops(&mut self.ode, &self.robots[i], travel);
            }
            for j in self.robots[i].stage.into_iter().flatten() {
                let (x, xd) = self.ode.slider(j);
                self.ode.add_slider_force(j, -k * x - c * xd);
            }
            let (wl, wr) = self.kin.wheel_speeds(v, omega);
            // wheels 0, 2 are on the left (+y), 1, 3 on the right
            let rates = [wl, wr, wl, wr];
            match self.robots[i].wheels {
                Wheels::Bodies { joints, .. } => {
                    for (j, w) in joints.into_iter().zip(rates) {
                        self.ode.set_hinge_motor(j, w, torque);
                    }
                }
                Wheels::Ray(ids) => {
                    for (k, w) in ids.into_iter().zip(rates) {
                        let cmd = RayWheel {
                            rolling_speed: w * radius,
                            force_cap: torque / radius,
                        };
                        self.ode.set_ray_wheel(k, cmd);
                    }
                }
            }
        }
    }

    fn sample_imu(&mut self) {
        let t = self.time;
        if self
            .cfg
            .faults
            .imu_dropout
            .iter()
            .any(|w| t >= w[0] && t < w[1])
        {
            return; // dropout: hold the last sample
        }
        let rot = self.ode.rotation(self.payload);
        let imu = &self.cfg.imu;
        if imu.model == crate::config::ImuModel::Mems {
            let dt = self.imu_every as f64 * self.cfg.physics.step;
            let (v, omega) = (
                self.ode.linear_velocity(self.payload),
                self.ode.angular_velocity(self.payload),
            );
            let g = self.cfg.physics.gravity;
            let (r, p, w) = self
                .imu_dev
                .sample_mems(imu, &rot, v, omega, g, dt, &mut self.imu_rng);
            // yaw is not estimated (no magnetometer): the true heading, as odometry gives it
            let reading = [r, p, yaw(&rot), w[0], w[1], w[2]];
            self.imu_dev.send(imu, self.time, reading);
            return;
        }
        let (r, p) = roll_pitch(&rot);
        let (mut nr, mut np) = (0.0, 0.0);
        if imu.noise > 0.0 {
            nr = imu.noise * self.imu_rng.normal();
            np = imu.noise * self.imu_rng.normal();
        }
        let held = (r + imu.bias[0] + nr, p + imu.bias[1] + np);
        // yaw and the angular rates in the payload's own frame (a gyro): R^T w
        let w = rot.inverse() * self.ode.angular_velocity(self.payload);
        let extra = [yaw(&rot), w.x, w.y, w.z];
        if crate::imu::Imu::is_plain(imu) {
            self.imu_held = held;
            self.imu_extra = extra;
        } else {
            let reading = [held.0, held.1, extra[0], extra[1], extra[2], extra[3]];
            self.imu_dev.send(imu, self.time, reading);
        }
    }

    /// Deliver the IMU reading that came due (a device with a delay, a link or the MEMS model).
    fn receive_imu(&mut self) {
        if let Some(r) = self.imu_dev.receive(&self.cfg.imu, self.time) {
            self.imu_held = (r[0], r[1]);
            self.imu_extra = [r[2], r[3], r[4], r[5]];
        }
    }

    /// Robot `i`'s piston's axial load \[N\], compressive positive: the ball joint's force on
    /// the plate along the chassis' z (the payload's share, the plate, the stage) and the
    /// rod's weight, as of the last physics step.
    fn axial_load(&self, i: usize) -> f64 {
        let rb = &self.robots[i];
        let up = self.ode.rotation(rb.chassis) * Vector3::z();
        let f = self.ode.joint_force(rb.ball);
        f.dot(&up) + self.cfg.robot.rod_mass * self.cfg.physics.gravity * up.z
    }

    /// One look-ahead sample for every robot: a ray cast straight down from `RAY_RISE` above
    /// the chassis centre at each distance ahead along the heading (behind while the robot's
    /// speed command is negative); the nearest terrain hit's height, plus noise. A lost sample
    /// (a dropout window, the dropout probability, or a ray that hit nothing) holds the last
    /// heights and clears `ok`.
    fn sample_lookahead(&mut self) {
        let la = &self.cfg.lookahead;
        if !la.enabled {
            return;
        }
        let t = self.time;
        let window = la.dropout.iter().any(|w| t >= w[0] && t < w[1]);
        let (distances, noise, p_drop) = (la.distances, la.noise, la.dropout_probability);
        for i in 0..self.robots.len() {
            // draw in a fixed order whatever happens, so the sequence does not depend on hits
            let lost = p_drop > 0.0 && self.lookahead_rng.uniform() < p_drop;
            let mut n = [0.0; LOOKAHEAD_POINTS];
            if noise > 0.0 {
                for x in &mut n {
                    *x = noise * self.lookahead_rng.normal();
                }
            }
            if window || lost {
                self.robots[i].lookahead.1 = false;
                continue;
            }
            let rb = &self.robots[i];
            let p = self.ode.position(rb.chassis);
            let x_axis = self.ode.rotation(rb.chassis) * Vector3::x();
            let flat = Vector3::new(x_axis.x, x_axis.y, 0.0);
            let ahead = if flat.norm() > 1e-9 {
                flat.normalize() * if rb.v < 0.0 { -1.0 } else { 1.0 }
            } else {
                Vector3::x()
            };
            let mut h = [0.0; LOOKAHEAD_POINTS];
            let mut ok = true;
            for (k, d) in distances.iter().enumerate() {
                let from = p + ahead * *d + Vector3::new(0.0, 0.0, RAY_RISE);
                match self.ode.cast_ray(
                    self.ray,
                    from,
                    -Vector3::z(),
                    RAY_LENGTH,
                    &self.terrain_geoms,
                ) {
                    Some(hit) => h[k] = hit.z + n[k],
                    None => ok = false,
                }
            }
            if ok {
                let rise = self.rise_ahead(p, ahead, distances[LOOKAHEAD_POINTS - 1]);
                let rb = &mut self.robots[i];
                rb.lookahead = (h, true);
                rb.rise = rise;
            } else {
                self.robots[i].lookahead.1 = false;
            }
        }
    }

    /// The look-ahead profile from `p` along `ahead` (horizontal, unit) out to `reach` \[m\]:
    /// the ground's height every [`PROBE_SPACING`]; the largest rise over one wheel radius
    /// (a sample less the lowest within a wheel radius before it) and where it tops out.
    fn rise_ahead(&self, p: Vector3<f64>, ahead: Vector3<f64>, reach: f64) -> [f64; 2] {
        let n = (reach / PROBE_SPACING).round().max(1.0) as usize;
        let w = (self.cfg.robot.wheel_radius / PROBE_SPACING)
            .round()
            .max(1.0) as usize;
        let h: Vec<f64> = (0..=n)
            .map(|k| {
                let s = k as f64 * PROBE_SPACING;
                self.ground.height(p.x + ahead.x * s, p.y + ahead.y * s)
            })
            .collect();
        let (rise, b) = largest_rise(&h, w);
        [rise, b as f64 * PROBE_SPACING]
    }

    /// Advance by `dt` \[s\] (a whole number of internal steps); stops early on a fault.
    pub fn step(&mut self, dt: f64) -> Result<(), Fault> {
        let h = self.cfg.physics.step;
        let n = physics_steps(dt, h).map_err(Fault::BlowUp)?;
        for _ in 0..n {
            self.apply_inputs();
            if let Err(m) = self.ode.step() {
                return Err(Fault::Ode(format!("{m} at t = {:.3} s", self.time)));
            }
            // keep the state restorable bit for bit (see `Ode::canonicalize_quaternions`)
            self.ode.canonicalize_quaternions(32);
            self.steps += 1;
            self.time = self.steps as f64 * h;
            if self.steps.is_multiple_of(self.imu_every) {
                self.sample_imu();
            }
            if !crate::imu::Imu::is_plain(&self.cfg.imu) {
                self.receive_imu();
            }
            if self.steps.is_multiple_of(self.lookahead_every) {
                self.sample_lookahead();
            }
        }
        self.check()
    }

    /// Faults in the current state.
    pub fn check(&self) -> Result<(), Fault> {
        for b in 0..self.ode.body_count() {
            let s = self.ode.body_state(BodyId(b));
            if s.iter().any(|x| !x.is_finite()) {
                return Err(Fault::BlowUp(format!(
                    "body {b} has a non-finite state at t = {:.3} s",
                    self.time
                )));
            }
            let v = (s[7] * s[7] + s[8] * s[8] + s[9] * s[9]).sqrt();
            if v > 20.0 {
                return Err(Fault::BlowUp(format!(
                    "body {b} moves at {v:.1} m/s at t = {:.3} s",
                    self.time
                )));
            }
        }
        let touching = |a: usize, b: usize| self.ode.touching.contains(&(a.min(b), a.max(b)));
        if touching(self.surf_terrain, self.surf_payload) {
            return Err(Fault::PayloadFell(format!(
                "it touches the ground at t = {:.3} s",
                self.time
            )));
        }
        let (r, p) = roll_pitch(&self.ode.rotation(self.payload));
        if r.abs().max(p.abs()) > 45f64.to_radians() {
            return Err(Fault::PayloadFell(format!(
                "tilted {:.1} deg at t = {:.3} s",
                r.abs().max(p.abs()).to_degrees(),
                self.time
            )));
        }
        let pz = self.ode.position(self.payload).z;
        let low = self
            .robots
            .iter()
            .map(|rb| self.ode.position(rb.plate).z)
            .fold(f64::INFINITY, f64::min);
        if pz < low - 0.3 {
            return Err(Fault::PayloadFell(format!(
                "it is {:.2} m below the lowest plate at t = {:.3} s",
                low - pz,
                self.time
            )));
        }
        let limit = 0.5 * self.cfg.robot.plate[0];
        let pose = self.payload_pose();
        for i in 0..self.robots.len() {
            let moved = self.plate_slide_under(&pose, i);
            if moved > limit {
                return Err(Fault::PayloadSliding(
                    i,
                    format!(
                        "its plate is {moved:.3} m from where it started under the payload (limit: half the plate, {limit:.3} m: the support points are no longer where the plane law puts them) at t = {:.3} s",
                        self.time
                    ),
                ));
            }
        }
        for (i, rb) in self.robots.iter().enumerate() {
            let up = self.ode.rotation(rb.chassis)[(2, 2)];
            if up < 60f64.to_radians().cos() {
                return Err(Fault::RobotTipped(
                    i,
                    format!(
                        "chassis tilted {:.0} deg at t = {:.3} s",
                        up.acos().to_degrees(),
                        self.time
                    ),
                ));
            }
        }
        Ok(())
    }

    /// The IMU's held roll and pitch \[rad\].
    pub fn imu(&self) -> (f64, f64) {
        self.imu_held
    }

    /// A MEMS IMU's last accelerometer reading: the specific force in the payload frame
    /// [m/s2] (`None` for the ideal sensor).
    pub fn imu_specific_force(&self) -> Option<[f64; 3]> {
        self.imu_dev.mems.as_ref().map(|m| m.last_f)
    }

    /// The IMU's held yaw \[rad\] and body rates about the payload's x, y, z axes [rad/s]
    /// (noise and bias apply to roll and pitch only).
    pub fn imu_yaw_and_rates(&self) -> [f64; 4] {
        self.imu_extra
    }

    /// The payload's true roll, pitch, yaw \[rad\].
    pub fn payload_orientation(&self) -> (f64, f64, f64) {
        let r = self.ode.rotation(self.payload);
        let (roll, pitch) = roll_pitch(&r);
        (roll, pitch, yaw(&r))
    }

    /// Payload centre \[m\], world frame.
    pub fn payload_position(&self) -> [f64; 3] {
        self.ode.position(self.payload).into()
    }

    /// The payload's pose: payload frame (centre, REP-103 axes) to world frame.
    pub fn payload_pose(&self) -> Isometry3<f64> {
        self.pose(self.payload)
    }

    /// Robot `i`'s chassis pose: chassis frame (centre, REP-103 axes) to world frame.
    pub fn robot_pose(&self, i: usize) -> Isometry3<f64> {
        self.pose(self.robots[i].chassis)
    }

    fn pose(&self, b: BodyId) -> Isometry3<f64> {
        Isometry3::from_parts(
            Translation3::from(self.ode.position(b)),
            UnitQuaternion::from_rotation_matrix(&self.ode.rotation(b)),
        )
    }

    /// Robot `i`'s piston length as it is \[m\] (`robot(i).piston_length` is the encoder's).
    pub fn true_piston_length(&self, i: usize) -> f64 {
        self.ode.slider(self.robots[i].slider).0
    }

    /// Robot `i`'s sensors.
    pub fn robot(&self, i: usize) -> RobotSensors {
        let rb = &self.robots[i];
        let (len, vel) = self.ode.slider(rb.slider);
        let p = self.ode.position(rb.chassis);
        let r = self.ode.rotation(rb.chassis);
        let (roll, pitch) = roll_pitch(&r);
        let v = self.ode.linear_velocity(rb.chassis);
        // hinges are (wheel, chassis) about the chassis' +y: positive rolls forward; a ray
        // wheel spins at its commanded rate (its motor holds it below the torque cap)
        let (wheel_left, wheel_right) = match rb.wheels {
            Wheels::Bodies { joints, .. } => {
                let wr = |k: usize| self.ode.hinge_rate(joints[k]);
                (0.5 * (wr(0) + wr(2)), 0.5 * (wr(1) + wr(3)))
            }
            Wheels::Ray(_) => self.kin.wheel_speeds(rb.v, rb.omega),
        };
        let f = self.ode.joint_force(rb.ball);
        let ball = self.ode.ball_anchor(rb.ball);
        RobotSensors {
            piston_length: if self.drives.is_empty() {
                len
            } else {
                crate::drive::Drive::encoder(&self.cfg.actuator, len)
            },
            piston_velocity: vel,
            x: p.x,
            y: p.y,
            yaw: yaw(&r),
            roll,
            pitch,
            vx: v.x,
            vy: v.y,
            wheel_left,
            wheel_right,
            coupling_fx: f.x,
            coupling_fy: f.y,
            ball_x: ball.x,
            ball_y: ball.y,
            plate_slide: self.plate_slide(i),
            lookahead: rb.lookahead.0,
            lookahead_ok: rb.lookahead.1,
            lookahead_rise: rb.rise[0],
            lookahead_rise_at: rb.rise[1],
            piston_load: self.piston_load(i),
            stage: {
                let d = self.stage_deflection(i);
                if d == [0.0, 0.0] {
                    [0.0, 0.0]
                } else {
                    let w = self.ode.rotation(rb.plate) * Vector3::new(d[0], d[1], 0.0);
                    [w.x, w.y]
                }
            },
        }
    }

    /// The payload's load on robot `i`'s piston along its axis \[N\]: the ball joint's force at
    /// the last step less the plate's weight and its stage carriages' (0 without a stage).
    fn piston_load(&self, i: usize) -> f64 {
        let rb = &self.robots[i];
        let up = self.ode.rotation(rb.chassis) * Vector3::z();
        let plate = (self.cfg.robot.plate_mass + self.cfg.robot.stage_carriages_mass())
            * self.cfg.physics.gravity;
        self.ode.joint_force(rb.ball).dot(&up) - plate * up.z
    }

    /// Push the payload with `f` \[N\] (world frame, at its centre) during the next physics
    /// step (an external disturbance: a hand, wind; call it before every [`Plant::step`] of
    /// one physics step to hold it).
    pub fn push_payload(&mut self, f: [f64; 3]) {
        self.ode.add_force(self.payload, Vector3::from(f));
    }

    /// Robot `i`'s stage deflection \[m\] along the plate's own x and y (the plate less the
    /// ball joint; 0 on an axis without travel).
    pub fn stage_deflection(&self, i: usize) -> [f64; 2] {
        self.robots[i]
            .stage
            .map(|j| j.map_or(0.0, |j| self.ode.slider(j).0))
    }

    /// How far robot `i`'s plate has slid from where it started under the payload \[m\].
    pub fn plate_slide(&self, i: usize) -> f64 {
        self.plate_slide_under(&self.payload_pose(), i)
    }

    /// [`Plant::plate_slide`] with the payload's pose already at hand.
    fn plate_slide_under(&self, payload: &Isometry3<f64>, i: usize) -> f64 {
        let rb = &self.robots[i];
        let q = payload.inverse_transform_point(&self.ode.position(rb.plate).into());
        (q.x - rb.home[0]).hypot(q.y - rb.home[1])
    }

    /// Plate top centre of robot `i` \[m\] (where it meets the payload).
    pub fn plate_position(&self, i: usize) -> [f64; 3] {
        self.ode.position(self.robots[i].plate).into()
    }

    /// Rod position of robot `i` \[m\].
    pub fn rod_position(&self, i: usize) -> [f64; 3] {
        self.ode.position(self.robots[i].rod).into()
    }

    /// Wheel positions of robot `i` \[m\].
    pub fn wheel_positions(&self, i: usize) -> [[f64; 3]; 4] {
        match self.robots[i].wheels {
            Wheels::Bodies { bodies, .. } => bodies.map(|w| self.ode.position(w).into()),
            Wheels::Ray(_) => {
                let pose = self.robot_pose(i);
                wheel_offsets(&self.cfg.robot).map(|o| (pose * nalgebra::Point3::from(o)).into())
            }
        }
    }

    /// The dynamic state (bodies, time, IMU, seeds, inputs), as plain data.
    pub fn save(&self) -> PlantState {
        PlantState {
            steps: self.steps,
            imu_held: [self.imu_held.0, self.imu_held.1],
            imu_extra: self.imu_extra,
            imu_rng: self.imu_rng.0,
            ode_seed: self.ode.seed(),
            bodies: (0..self.ode.body_count())
                .map(|b| self.ode.body_state(BodyId(b)))
                .collect(),
            inputs: self
                .robots
                .iter()
                .map(|r| [r.force, r.v, r.omega])
                .collect(),
            locked: self.robots.iter().map(|r| r.locked).collect(),
            stage_lock: self.robots.iter().map(|r| r.stage_lock).collect(),
            coupling: self
                .robots
                .iter()
                .map(|r| self.ode.joint_force(r.ball).into())
                .collect(),
            lookahead: self.robots.iter().map(|r| r.lookahead).collect(),
            lookahead_rise: self.robots.iter().map(|r| r.rise).collect(),
            lookahead_rng: self.lookahead_rng.0,
            touching: self.ode.touching.clone(),
            devices: {
                let mut d = self.imu_dev.state();
                let imu_len = d.len();
                let mut out = vec![imu_len as f64];
                out.append(&mut d);
                for dr in &self.drives {
                    let s = dr.state();
                    out.push(s.len() as f64);
                    out.extend(s);
                }
                if let Some(l) = &self.link {
                    let s = l.state();
                    out.push(s.len() as f64);
                    out.extend(s);
                }
                out
            },
            link_rng: self.imu_dev.link_rng.0,
            command_rng: self.link.as_ref().map_or(0, |l| l.rng.0),
        }
    }

    /// Restore what [`Plant::save`] returned (into a plant built from the same config).
    pub fn restore(&mut self, st: &PlantState) -> Result<(), PlantError> {
        if st.bodies.len() != self.ode.body_count() {
            return Err(PlantError::State(format!(
                "{} bodies, this plant has {}",
                st.bodies.len(),
                self.ode.body_count()
            )));
        }
        if let Some(b) = st.bodies.iter().position(|s| {
            let q2 = s[3] * s[3] + s[4] * s[4] + s[5] * s[5] + s[6] * s[6];
            s.iter().any(|x| !x.is_finite()) || !(q2 > 0.5 && q2 < 2.0)
        }) {
            return Err(PlantError::State(format!(
                "body {b} has a non-finite state or no rotation"
            )));
        }
        if st.inputs.len() != self.robots.len() {
            return Err(PlantError::State(format!(
                "{} robots, this plant has {}",
                st.inputs.len(),
                self.robots.len()
            )));
        }
        for (b, s) in st.bodies.iter().enumerate() {
            self.ode.set_body_state(BodyId(b), s);
        }
        if st.locked.len() != self.robots.len() {
            return Err(PlantError::State(format!(
                "{} locked lengths, this plant has {} robots",
                st.locked.len(),
                self.robots.len()
            )));
        }
        if st.stage_lock.len() != self.robots.len() {
            return Err(PlantError::State(format!(
                "{} stage brakes, this plant has {} robots",
                st.stage_lock.len(),
                self.robots.len()
            )));
        }
        if st.coupling.len() != self.robots.len() {
            return Err(PlantError::State(format!(
                "{} coupling forces, this plant has {} robots",
                st.coupling.len(),
                self.robots.len()
            )));
        }
        if st.lookahead.len() != self.robots.len() {
            return Err(PlantError::State(format!(
                "{} look-ahead readings, this plant has {} robots",
                st.lookahead.len(),
                self.robots.len()
            )));
        }
        if st.lookahead_rise.len() != self.robots.len() {
            return Err(PlantError::State(format!(
                "{} look-ahead rises, this plant has {} robots",
                st.lookahead_rise.len(),
                self.robots.len()
            )));
        }
        for ((rb, l), r) in self
            .robots
            .iter_mut()
            .zip(&st.lookahead)
            .zip(&st.lookahead_rise)
        {
            rb.lookahead = *l;
            rb.rise = *r;
        }
        self.lookahead_rng = Rng(st.lookahead_rng);
        for (rb, f) in self.robots.iter().zip(&st.coupling) {
            self.ode.set_joint_force(rb.ball, Vector3::from(*f));
        }
        let stroke = self.cfg.robot.stroke;
        for ((rb, [f, v, w]), locked) in self.robots.iter_mut().zip(&st.inputs).zip(&st.locked) {
            rb.force = *f;
            rb.v = *v;
            rb.omega = *w;
            rb.locked = *locked;
            let (lo, hi) = locked.map_or((0.0, stroke), |l| (l, l));
            self.ode.set_slider_stops(rb.slider, lo, hi);
        }
        for (rb, l) in self.robots.iter_mut().zip(&st.stage_lock) {
            rb.stage_lock = *l;
            set_stage_stops(&mut self.ode, rb, self.cfg.robot.stage_travel);
        }
        self.steps = st.steps;
        self.time = st.steps as f64 * self.cfg.physics.step;
        self.imu_held = (st.imu_held[0], st.imu_held[1]);
        self.imu_extra = st.imu_extra;
        self.imu_rng = Rng(st.imu_rng);
        self.restore_devices(&st.devices)?;
        self.imu_dev.link_rng = Rng(st.link_rng);
        if let Some(l) = &mut self.link {
            l.rng = Rng(st.command_rng);
        }
        self.ode.set_seed(st.ode_seed);
        self.ode.touching = st.touching.clone();
        Ok(())
    }
}

/// The radio link of the team's motion commands: per robot the last command that got through
/// and the commands in flight (one per physics step of the delay).
struct CommandLink {
    sent: Vec<[f64; 2]>,
    queue: Vec<std::collections::VecDeque<[f64; 2]>>,
    rng: Rng,
}

impl CommandLink {
    /// Per robot: sent v, omega, then its queue.
    fn state(&self) -> Vec<f64> {
        let mut s = Vec::new();
        for (sent, q) in self.sent.iter().zip(&self.queue) {
            s.extend(sent);
            s.extend(q.iter().flatten());
        }
        s
    }

    fn restore(&mut self, s: &[f64]) -> bool {
        let per = 2 + 2 * self.queue.first().map_or(0, |q| q.len());
        if s.len() != per * self.sent.len() {
            return false;
        }
        for (i, c) in s.chunks(per).enumerate() {
            self.sent[i] = [c[0], c[1]];
            self.queue[i] = c[2..].chunks(2).map(|p| [p[0], p[1]]).collect();
        }
        true
    }
}

impl Plant {
    /// Restore the IMU device's and the drives' numbers ([`PlantState::devices`]).
    fn restore_devices(&mut self, d: &[f64]) -> Result<(), PlantError> {
        let bad = |m: &str| PlantError::State(format!("devices: {m}"));
        let mut at = 0usize;
        let take = |at: &mut usize| -> Result<&[f64], PlantError> {
            let n = *d.get(*at).ok_or_else(|| bad("short"))?;
            if !(n >= 0.0 && n <= (d.len() - *at - 1) as f64) {
                return Err(bad(&format!("a section of {n} numbers")));
            }
            let s = &d[*at + 1..*at + 1 + n as usize];
            *at += 1 + n as usize;
            Ok(s)
        };
        let imu = take(&mut at)?;
        self.imu_dev.restore(imu).map_err(|m| bad(&m))?;
        for i in 0..self.drives.len() {
            let s = take(&mut at)?.to_vec();
            if !self.drives[i].restore(&s) {
                return Err(bad(&format!("robot {}'s drive state does not fit", i + 1)));
            }
        }
        if let Some(l) = &mut self.link {
            let s = take(&mut at)?.to_vec();
            if !l.restore(&s) {
                return Err(bad("the command link's state does not fit"));
            }
        }
        if at != d.len() {
            return Err(bad("numbers left over"));
        }
        Ok(())
    }
}

/// How far a communication step may be off the physics grid, relative to the physics step: a
/// master whose clock adds steps in floating point drifts by far less (1500 additions of 2 ms
/// end 1.1e-13 s short of 3 s: 5e-11 of a step), a wrong step size by far more.
pub const GRID_TOLERANCE: f64 = 1e-6;

/// The number of physics steps of `h` \[s\] in a communication step `dt` \[s\]: `dt` within
/// [`GRID_TOLERANCE`] `* h` of a multiple of `h` is taken as that multiple; 0 for a sliver far
/// below `h` (what a drifting clock leaves at the end of a run: accepted, the physics does not
/// advance). Anything else is refused with the reason.
pub fn physics_steps(dt: f64, h: f64) -> Result<u64, String> {
    let n = (dt / h).round();
    if !(dt >= 0.0 && n < 1e15) || (dt - n * h).abs() > GRID_TOLERANCE * h {
        return Err(format!(
            "step {dt} s is not a multiple of the physics step {h} s (within {GRID_TOLERANCE} of a step)"
        ));
    }
    Ok(n as u64)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A chassis on a plane of gradient g swings its ball `-h g / sqrt(1 + |g|^2)` (h: the
    /// ball's height over the plane at the chassis centre), down the slope; on level ground
    /// not at all.
    #[test]
    fn a_ball_swings_down_the_slope_its_chassis_stands_on() {
        let (g, h) = (Vector2::new(0.3, -0.1), 0.2);
        let plane = |x: f64, y: f64| 0.05 + g.x * x + g.y * y;
        let under = [(0.1, 0.13), (0.1, -0.13), (-0.1, 0.13), (-0.1, -0.13)]
            .map(|(x, y)| Vector3::new(1.0 + x, 2.0 + y, plane(1.0 + x, 2.0 + y)));
        let s = ball_shift(&under, plane(1.0, 2.0) + h);
        let want = -h * g / (1.0 + g.norm_squared()).sqrt();
        assert!((s - want).norm() < 1e-12, "{s} against {want}");
        let level = under.map(|q| Vector3::new(q.x, q.y, 0.3));
        assert_eq!(ball_shift(&level, 0.5), Vector2::zeros());
    }

    #[test]
    fn a_ray_wheeled_chassis_carries_its_wheels_mass_and_inertia() {
        let spec = crate::config::RobotSpec::default();
        let (m, i) = chassis_with_wheels(&spec);
        assert!((m - (spec.mass + 4.0 * spec.wheel_mass)).abs() < 1e-12);
        // by hand about the chassis centre (box + four spheres at (+-0.1, +-0.13, -0.05)),
        // then moved to the common centre of mass, m_w 4 x 0.05 / 5.8 below it
        let [x, y, z] = spec.chassis;
        let (mc, mw, r) = (spec.mass, spec.wheel_mass, spec.wheel_radius);
        let own = 4.0 * 0.4 * mw * r * r;
        let (a, b, c) = (spec.wheelbase / 2.0, spec.track / 2.0, z / 2.0);
        let about_centre = [
            mc * (y * y + z * z) / 12.0 + own + 4.0 * mw * (b * b + c * c),
            mc * (x * x + z * z) / 12.0 + own + 4.0 * mw * (a * a + c * c),
            mc * (x * x + y * y) / 12.0 + own + 4.0 * mw * (a * a + b * b),
        ];
        let zc = 4.0 * mw * c / m;
        let expected = [
            about_centre[0] - m * zc * zc,
            about_centre[1] - m * zc * zc,
            about_centre[2],
        ];
        for k in 0..3 {
            assert!(
                (i[k] - expected[k]).abs() < 1e-12,
                "I{k}{k} = {}, by hand {}",
                i[k],
                expected[k]
            );
        }
        // symmetric in x and y: no products of inertia
        assert!(i[3..].iter().all(|p| p.abs() < 1e-15), "{i:?}");
    }
}
