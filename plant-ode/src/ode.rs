//! A small safe wrapper over ODE: owned handles with `Drop`, process-wide init, and the
//! collision callback without globals (state travels through the `data` pointer).
//!
//! Ownership: [`Ode`] owns every body, geom, joint, heightfield and joint group it created, and
//! destroys them in a safe order (joints, geoms, heightfield data, bodies, groups, space, world).
//! Callers get copyable indices ([`BodyId`], [`GeomId`], [`JointId`]) that cannot dangle.

#![allow(clippy::missing_safety_doc)]

use crate::sys;
use nalgebra::{Matrix3, Rotation3, Vector3};
use std::mem::ManuallyDrop;
use std::os::raw::{c_int, c_void};
use std::sync::Mutex;

/// ODE's process-wide state (`dInitODE2`/`dCloseODE` pairs) is changed under this lock; so is
/// its global random seed, where a world's steps use it (see `STEP_SEED`: where ODE draws from
/// this crate's `dRand`, each world's seed lives on its stepping thread and steps take no lock;
/// elsewhere each world installs its own seed around its steps under this lock).
static ODE_LOCK: Mutex<()> = Mutex::new(());

fn lock() -> std::sync::MutexGuard<'static, ()> {
    ODE_LOCK.lock().unwrap_or_else(|p| p.into_inner())
}

// A seed per thread, so that worlds step in parallel. QuickStep draws its constraint order
// from `dRandInt`, which draws from `dRand`, which steps one process-wide seed: worlds on two
// threads at once would draw from each other's. This crate defines `dRand` itself (the same
// generator, `seed = 1664525 seed + 1013904223` mod 2^32, as ODE 0.16's): while a world steps,
// its seed is this thread's `STEP_SEED` and `dRand` steps that; otherwise (`None`) it steps
// ODE's global seed through `dRandGetSeed`/`dRandSetSeed`, exactly as ODE's own `dRand` (its
// callers then hold the lock). Where the dynamic linker binds ODE's call to this definition
// (every object here that links it exports it: the levelsim executable, TransportPlant.so,
// the Python extension; `nm -D` shows `dRand`), no lock is needed; where it does not (a
// second copy of this crate in the process, e.g. TransportPlant.so loaded by levelsim, whose
// definition ODE did not bind to), `seed_per_thread` finds it out once and that copy's steps
// keep the lock and ODE's global seed. Either way the numbers are the same, bit for bit; but
// two copies that both fall back share ODE's global seed under two locks, and worlds of both
// stepping at the same moment on two threads lose bit-determinism (as before this change).
thread_local! {
    static STEP_SEED: std::cell::Cell<Option<u32>> = const { std::cell::Cell::new(None) };
}

/// ODE's `dRand` on ODE's global seed (when no world of this crate steps on this thread):
/// the same generator on the same state as ODE's own.
fn ode_drand() -> std::os::raw::c_ulong {
    // SAFETY: ODE's seed accessors (plain loads and stores of one global); callers that step
    // a world on the global seed hold the lock.
    unsafe {
        let n = (sys::dRandGetSeed() as u32)
            .wrapping_mul(1_664_525)
            .wrapping_add(1_013_904_223);
        sys::dRandSetSeed(std::os::raw::c_ulong::from(n));
        std::os::raw::c_ulong::from(n)
    }
}

/// Clears this thread's step seed when dropped (a step that returns early, or unwinds, never
/// leaves its seed installed for the next draw).
struct StepSeed;
impl Drop for StepSeed {
    fn drop(&mut self) {
        let _ = STEP_SEED.try_with(|s| s.set(None));
    }
}

/// ODE's `dRand`, per thread while a world of this crate steps (see `STEP_SEED`).
#[unsafe(no_mangle)]
pub extern "C" fn dRand() -> std::os::raw::c_ulong {
    let mine = STEP_SEED
        .try_with(|s| {
            s.get().map(|x| {
                let n = x.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
                s.set(Some(n));
                n
            })
        })
        .ok()
        .flatten();
    match mine {
        Some(n) => std::os::raw::c_ulong::from(n),
        None => ode_drand(),
    }
}

/// True if ODE's `dRandInt` draws from this crate's `dRand` (checked once per process): then
/// each world's seed lives on its stepping thread and the steps need no lock.
fn seed_per_thread() -> bool {
    static YES: std::sync::OnceLock<bool> = std::sync::OnceLock::new();
    *YES.get_or_init(|| {
        STEP_SEED.with(|s| s.set(Some(12_345)));
        // SAFETY: dRandInt(n > 0) draws one number from `dRand`.
        unsafe { sys::dRandInt(1000) };
        STEP_SEED.with(|s| s.replace(None)) != Some(12_345)
    })
}

/// Index of a body in its [`Ode`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct BodyId(pub usize);
/// Index of a geom in its [`Ode`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct GeomId(pub usize);
/// Index of a joint in its [`Ode`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct JointId(pub usize);

/// Contact surface of a geom class (combined pairwise by [`Ode::step`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Surface {
    /// Coulomb friction coefficient.
    pub mu: f64,
    /// Contact stiffness [N/m] (soft contact, Gazebo style).
    pub kp: f64,
    /// Contact damping [N s/m].
    pub kd: f64,
    /// Rolling-wheel friction, for a class of sphere geoms on bodies that spin about their own
    /// y axis (the wheels); `None` for isotropic Coulomb friction.
    pub wheel: Option<WheelSurface>,
}

/// A wheel's contact friction, after Gazebo's wheel surfaces (`fdir1` and the WheelSlip
/// plugin): the first friction direction is the rolling direction (axle x contact normal), and
/// both directions get ODE's force-dependent slip (FDS) scaled by the wheel's rolling speed, so
/// that a spinning wheel behaves as a linear tyre below the Coulomb limit (lateral force =
/// normal load x tan(slip angle) / `lateral`) and a wheel at rest sticks.
///
/// ODE's FDS makes the contact's sliding speed proportional to the friction force,
/// `v = slip F`; with `slip = compliance x |rolling speed| / normal_force` this is
/// `F / normal_force = (v / |rolling speed|) / compliance`: a slip ratio (longitudinal) or the
/// tangent of the slip angle (lateral) per unit of friction coefficient used.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WheelSurface {
    /// Wheel radius \[m\] (rolling speed = |spin rate about the axle| x radius).
    pub radius: f64,
    /// Longitudinal slip compliance \[1\]: slip ratio per unit of (friction force / normal load).
    pub longitudinal: f64,
    /// Lateral slip compliance \[1\]: tan(slip angle) per unit of (friction force / normal load).
    pub lateral: f64,
    /// Nominal normal load of one wheel \[N\] (the static share it carries).
    pub normal_force: f64,
}

/// A wheel without a body (`physics.wheel_contact = "ray"`): a sphere geom on the chassis at
/// the wheel's centre, registered with [`Ode::add_ray_wheel`]. Its contact with the ground joins
/// the chassis to the ground; the wheel's rolling is the contact's surface motion along the
/// rolling direction (chassis y axis x ground normal), so the chassis' point over the contact
/// moves at `rolling_speed` along it where the friction holds (less the force-dependent slip
/// of its class's [`WheelSurface`]), and the rolling-direction friction is capped at
/// `force_cap`, what the wheel's motor can hold.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct RayWheel {
    /// Commanded rolling speed [m/s]: wheel rate x radius, positive forward (chassis +x on
    /// level ground).
    pub rolling_speed: f64,
    /// The most friction the wheel's motor can hold along the rolling direction \[N\]: its
    /// torque cap over the wheel radius.
    pub force_cap: f64,
}

/// What limits a ray wheel's rolling-direction friction: `None` for Coulomb (ODE's pyramid,
/// `mu` times the normal force it solves for), or `Some(force_cap)` \[N\], a constant force
/// limit, where the wheel's motor holds less than `mu` times `normal_force` \[N\] (the contact
/// spring's force, kp x (depth - surface layer): what the soft contact pushes with at rest).
/// A contact that carries nothing (estimate 0 or not finite) is Coulomb's.
pub fn ray_wheel_limit(mu: f64, force_cap: f64, normal_force: f64) -> Option<f64> {
    (normal_force > 0.0 && normal_force.is_finite() && force_cap < mu * normal_force)
        .then_some(force_cap.max(0.0))
}

/// ODE's contact surface layer \[m\]: contacts are corrected only beyond this depth (so a
/// resting contact's spring force is kp x (depth - layer)).
pub const SURFACE_LAYER: f64 = 0.0005;

/// A ground surface given as a function, for smooth wheel contact: `(x, y) -> (height [m],
/// [dh/dx, dh/dy] \[1\])`, world frame. The gradient must be continuous for the contact normal
/// to be.
pub type SmoothGround = std::sync::Arc<SurfaceFn>;

/// `(x, y) -> (height, gradient)` of a [`SmoothGround`].
pub type SurfaceFn = dyn Fn(f64, f64) -> (f64, [f64; 2]) + Send + Sync;

/// An upper bound of a static ground's height over a rectangle, world frame:
/// `(x0, x1, y0, y1) -> Some(highest [m])`, or `None` where it cannot tell (ODE is asked).
pub type GroundBound = std::sync::Arc<BoundFn>;

/// `(x0, x1, y0, y1) -> Option<highest>` of a [`GroundBound`].
pub type BoundFn = dyn Fn(f64, f64, f64, f64) -> Option<f64> + Send + Sync;

/// How far above a [`GroundBound`] a geom's box must lie for its collision with that ground to
/// be skipped \[m\] (ODE makes contacts only for penetration; this is a margin on top).
pub const BOUND_MARGIN: f64 = 1e-3;

struct Joint(sys::dJointID);
impl Drop for Joint {
    fn drop(&mut self) {
        // SAFETY: created by dJointCreate* in a world that is still alive (dropped later).
        unsafe { sys::dJointDestroy(self.0) }
    }
}
struct Geom(sys::dGeomID);
impl Drop for Geom {
    fn drop(&mut self) {
        // SAFETY: created by dCreate*; the space (cleanup off) is still alive and detaches it.
        unsafe { sys::dGeomDestroy(self.0) }
    }
}
struct HeightfieldData(sys::dHeightfieldDataID);
impl Drop for HeightfieldData {
    fn drop(&mut self) {
        // SAFETY: created by dGeomHeightfieldDataCreate; the geoms using it were dropped first.
        unsafe { sys::dGeomHeightfieldDataDestroy(self.0) }
    }
}
struct Body(sys::dBodyID);
impl Drop for Body {
    fn drop(&mut self) {
        // SAFETY: created by dBodyCreate in a world still alive; its joints are gone already.
        unsafe { sys::dBodyDestroy(self.0) }
    }
}
struct JointGroup(sys::dJointGroupID);
impl Drop for JointGroup {
    fn drop(&mut self) {
        // SAFETY: created by dJointGroupCreate; destroys the contact joints it holds.
        unsafe { sys::dJointGroupDestroy(self.0) }
    }
}
struct Space(sys::dSpaceID);
impl Drop for Space {
    fn drop(&mut self) {
        // SAFETY: created by dHashSpaceCreate; its geoms were destroyed before.
        unsafe { sys::dSpaceDestroy(self.0) }
    }
}
struct WorldHandle(sys::dWorldID, sys::dThreadingImplementationID);
impl Drop for WorldHandle {
    fn drop(&mut self) {
        // dCloseODE under the same lock as `Ode::new`'s dInitODE2: unlocked, the last world's
        // close on one thread raced another thread's init (ODE aborted: "m_defaultThreadingImpl
        // == NULL failed in initializeDefaultThreading", seen in plant-ode's stage tests).
        let _g = lock();
        // SAFETY: created by dWorldCreate; bodies and joints were destroyed before. The world's
        // own threading implementation is detached before it is freed.
        unsafe {
            sys::dWorldSetStepThreadingImplementation(
                self.0,
                std::ptr::null(),
                std::ptr::null_mut(),
            );
            sys::dThreadingFreeImplementation(self.1);
            sys::dWorldDestroy(self.0);
            // Matches the dInitODE2 of `Ode::new`; ODE counts them and releases its global data
            // at the last one (so other ODE users in the process are safe).
            sys::dCloseODE();
        }
    }
}

/// One ODE world with its space and everything in it. Field order is drop order.
pub struct Ode {
    joints: Vec<Joint>,
    /// Force feedback buffers of the joints that report it; ODE writes into them on every step,
    /// so they live (boxed, never moved) as long as the joints, and are dropped after them.
    feedback: Vec<(JointId, Box<sys::dJointFeedback>)>,
    geoms: Vec<Geom>,
    geom_surface: Vec<usize>,
    /// Per geom: its index in `ray_wheels`, if it is a wheel without a body.
    geom_ray: Vec<Option<usize>>,
    /// The ray wheels' commands (see [`Ode::add_ray_wheel`]).
    ray_wheels: Vec<RayWheel>,
    heightfields: Vec<HeightfieldData>,
    bodies: Vec<Body>,
    contacts: ManuallyDrop<JointGroup>,
    space: ManuallyDrop<Space>,
    world: ManuallyDrop<WorldHandle>,
    surfaces: Vec<Surface>,
    /// A static geom whose contacts with sphere geoms are computed from a smooth surface
    /// instead of ODE's collider (see [`Ode::set_smooth_ground`]).
    smooth: Option<(usize, SmoothGround)>,
    /// An upper bound of a static ground's height: geoms whose box lies above it skip ODE's
    /// collider for it (see [`Ode::set_ground_bound`]).
    bound: Option<(usize, GroundBound)>,
    seed: std::os::raw::c_ulong,
    /// Internal step \[s\] (soft contact ERP/CFM depend on it).
    pub step_size: f64,
    /// Most contact points per colliding pair.
    max_contacts: usize,
    /// Contact joints created in the last step.
    pub last_contacts: usize,
    /// Pairs (surface class a, surface class b) that touched in the last step.
    pub touching: Vec<(usize, usize)>,
    /// ODE's error message, once a guarded call failed: the world is then in an undefined
    /// state, is never stepped again and must not be freed (see `Ode::is_poisoned`).
    poisoned: Option<String>,
}

unsafe extern "C" {
    /// `src/ode_guard.c`: install ODE's error, debug and message handlers.
    fn levelsim_ode_install_handlers();
    /// The last ODE message of this thread, cleared.
    fn levelsim_ode_take_message(out: *mut std::os::raw::c_char, n: usize);
    /// dWorldQuickStep under the guard.
    fn levelsim_ode_quickstep(
        w: sys::dWorldID,
        h: sys::dReal,
        msg: *mut std::os::raw::c_char,
        n: usize,
    ) -> c_int;
    /// dMassSetParameters (centre at the body origin) + dBodySetMass under the guard.
    fn levelsim_ode_set_mass_parameters(
        b: sys::dBodyID,
        mass: sys::dReal,
        inertia: *const sys::dReal,
        msg: *mut std::os::raw::c_char,
        n: usize,
    ) -> c_int;
    /// dMassSet{Box,Sphere}Total + dBodySetMass under the guard.
    fn levelsim_ode_set_mass(
        b: sys::dBodyID,
        shape: c_int,
        mass: sys::dReal,
        a: sys::dReal,
        bb: sys::dReal,
        c: sys::dReal,
        msg: *mut std::os::raw::c_char,
        n: usize,
    ) -> c_int;
}

/// A guarded call's message buffer as text.
fn message(buf: &[std::os::raw::c_char]) -> String {
    let bytes: Vec<u8> = buf
        .iter()
        .take_while(|&&c| c != 0)
        .map(|&c| c as u8)
        .collect();
    String::from_utf8_lossy(&bytes).into_owned()
}

/// ODE's last warning on this thread (`dMessage`), if any, cleared.
pub fn take_message() -> Option<String> {
    let mut buf = [0 as std::os::raw::c_char; 512];
    // SAFETY: the buffer is 512 bytes; the C side writes a NUL-terminated string into it.
    unsafe { levelsim_ode_take_message(buf.as_mut_ptr(), buf.len()) };
    let m = message(&buf);
    (!m.is_empty()).then_some(m)
}

impl Drop for Ode {
    fn drop(&mut self) {
        if self.poisoned.is_some() {
            // ODE's state is undefined after a caught error: freeing it could crash, so the
            // world is leaked (the run that hit the error ends anyway).
            std::mem::forget(std::mem::take(&mut self.joints));
            std::mem::forget(std::mem::take(&mut self.feedback));
            std::mem::forget(std::mem::take(&mut self.geoms));
            std::mem::forget(std::mem::take(&mut self.heightfields));
            std::mem::forget(std::mem::take(&mut self.bodies));
            return;
        }
        // the order ODE needs: joints, geoms, heightfield data, bodies, then the group, the
        // space and the world
        drop(std::mem::take(&mut self.joints));
        drop(std::mem::take(&mut self.feedback));
        drop(std::mem::take(&mut self.geoms));
        drop(std::mem::take(&mut self.heightfields));
        drop(std::mem::take(&mut self.bodies));
        // SAFETY: each handle is dropped exactly once, here, and not used afterwards.
        unsafe {
            ManuallyDrop::drop(&mut self.contacts);
            ManuallyDrop::drop(&mut self.space);
            ManuallyDrop::drop(&mut self.world);
        }
    }
}

// SAFETY: the ODE objects are owned exclusively by this value and used only through `&mut self`
// (or `&self` reads); ODE per-thread data is allocated on first use by each thread
// (`dAllocateODEDataForThread`), and the seed QuickStep draws is this thread's (`STEP_SEED`) or,
// where ODE does not bind to this crate's `dRand`, the global one under ODE_LOCK.
unsafe impl Send for Ode {}

fn ensure_thread_data() {
    // SAFETY: allocates (once per thread; cheap afterwards) ODE's thread-local collision data.
    unsafe { sys::dAllocateODEDataForThread(sys::dAllocateODEDataFlags_dAllocateMaskAll as _) };
}

impl Ode {
    /// A world with gravity `g` [m/s2] along -z, QuickStep `iterations`, internal `step_size`.
    pub fn new(g: f64, iterations: i32, step_size: f64, seed: u64) -> Self {
        {
            let _g = lock();
            // SAFETY: ODE counts dInitODE2/dCloseODE pairs; one pair per world. The handlers are
            // process-wide plain function pointers into ode_guard.c (idempotent to install).
            unsafe {
                sys::dInitODE2(0);
                levelsim_ode_install_handlers();
            }
        }
        ensure_thread_data();
        // SAFETY: ODE is initialised; plain constructors and setters on the new objects.
        unsafe {
            let world = sys::dWorldCreate();
            // Each world gets its own (self-threaded) step implementation: ODE's default one is a
            // process-wide object that aborts when two worlds step on two threads at once.
            let threading = sys::dThreadingAllocateSelfThreadedImplementation();
            sys::dWorldSetStepThreadingImplementation(
                world,
                sys::dThreadingImplementationGetFunctions(threading),
                threading,
            );
            sys::dWorldSetGravity(world, 0.0, 0.0, -g);
            sys::dWorldSetQuickStepNumIterations(world, iterations);
            sys::dWorldSetQuickStepW(world, 1.3);
            sys::dWorldSetERP(world, 0.2);
            sys::dWorldSetCFM(world, 1e-7);
            sys::dWorldSetContactSurfaceLayer(world, SURFACE_LAYER);
            sys::dWorldSetContactMaxCorrectingVel(world, 0.5);
            sys::dWorldSetAutoDisableFlag(world, 0);
            // Sweep-and-prune (axes x, y, z). Debian ODE 0.16.2's hash space missed the contacts of a
            // wheel with a static box at some positions (see the `planks` scenario), so it is not used.
            let space = sys::dSweepAndPruneSpaceCreate(std::ptr::null_mut(), 36);
            sys::dSpaceSetCleanup(space, 0);
            let contacts = sys::dJointGroupCreate(0);
            Self {
                joints: Vec::new(),
                feedback: Vec::new(),
                geoms: Vec::new(),
                geom_surface: Vec::new(),
                geom_ray: Vec::new(),
                ray_wheels: Vec::new(),
                heightfields: Vec::new(),
                bodies: Vec::new(),
                contacts: ManuallyDrop::new(JointGroup(contacts)),
                space: ManuallyDrop::new(Space(space)),
                world: ManuallyDrop::new(WorldHandle(world, threading)),
                surfaces: Vec::new(),
                smooth: None,
                bound: None,
                seed: (seed % (u32::MAX as u64)) as std::os::raw::c_ulong,
                step_size,
                max_contacts: MAX_CONTACTS,
                last_contacts: 0,
                touching: Vec::new(),
                poisoned: None,
            }
        }
    }

    /// Register a contact surface class; geoms refer to it by the returned index.
    pub fn add_surface(&mut self, s: Surface) -> usize {
        self.surfaces.push(s);
        self.surfaces.len() - 1
    }

    /// A rigid body with a box mass distribution.
    pub fn add_body_box(
        &mut self,
        mass: f64,
        size: [f64; 3],
        pos: Vector3<f64>,
        rot: &Rotation3<f64>,
    ) -> Result<BodyId, String> {
        self.add_body(0, mass, size, pos, rot)
    }

    /// A rigid body with a sphere mass distribution.
    pub fn add_body_sphere(
        &mut self,
        mass: f64,
        radius: f64,
        pos: Vector3<f64>,
        rot: &Rotation3<f64>,
    ) -> Result<BodyId, String> {
        self.add_body(1, mass, [radius, 0.0, 0.0], pos, rot)
    }

    /// A rigid body of `mass` \[kg\] with the inertia tensor `inertia` [kg m2] about its centre
    /// (body frame: I11, I22, I33, I12, I13, I23); ODE's refusal (not positive definite) is an
    /// error with its message.
    pub fn add_body_inertia(
        &mut self,
        mass: f64,
        inertia: [f64; 6],
        pos: Vector3<f64>,
        rot: &Rotation3<f64>,
    ) -> Result<BodyId, String> {
        self.body_with(pos, rot, |b, msg, len| {
            // SAFETY: `b` is the new body; the guarded C call reads 6 dReals and only sets its
            // mass; `msg` is a buffer of `len` bytes.
            unsafe { levelsim_ode_set_mass_parameters(b, mass, inertia.as_ptr(), msg, len) }
        })
    }

    /// A body with a box (`shape` 0, sides `d`) or sphere (1, radius `d[0]`) mass; ODE's refusal
    /// of the mass (a bad inertia) is an error with its message, not an abort.
    fn add_body(
        &mut self,
        shape: c_int,
        mass: f64,
        d: [f64; 3],
        pos: Vector3<f64>,
        rot: &Rotation3<f64>,
    ) -> Result<BodyId, String> {
        self.body_with(pos, rot, |b, msg, len| {
            // SAFETY: `b` is the new body; the guarded C call only sets its mass; `msg` is a
            // buffer of `len` bytes.
            unsafe { levelsim_ode_set_mass(b, shape, mass, d[0], d[1], d[2], msg, len) }
        })
    }

    /// A new body at `pos`, `rot` whose mass `set_mass` sets through a guarded C call (non-zero:
    /// ODE refused it; the message is an error and the world is poisoned).
    fn body_with(
        &mut self,
        pos: Vector3<f64>,
        rot: &Rotation3<f64>,
        set_mass: impl FnOnce(sys::dBodyID, *mut std::os::raw::c_char, usize) -> c_int,
    ) -> Result<BodyId, String> {
        let mut msg = [0 as std::os::raw::c_char; 512];
        // SAFETY: world alive; the body is created in it and owned by `self.bodies`.
        let b = unsafe { sys::dBodyCreate(self.world.0) };
        self.bodies.push(Body(b));
        if set_mass(b, msg.as_mut_ptr(), msg.len()) != 0 {
            self.poisoned = Some(message(&msg));
            return Err(message(&msg));
        }
        // SAFETY: `b` is alive; ODE copies the position and the 12 dReals of the rotation.
        unsafe {
            sys::dBodySetPosition(b, pos.x, pos.y, pos.z);
            sys::dBodySetRotation(b, to_ode(rot).as_ptr());
        }
        Ok(BodyId(self.bodies.len() - 1))
    }

    /// True once an ODE error was caught: the world must not be stepped or freed.
    pub fn is_poisoned(&self) -> bool {
        self.poisoned.is_some()
    }

    fn push_geom(
        &mut self,
        g: sys::dGeomID,
        surface: usize,
        category: u64,
        collide: u64,
    ) -> GeomId {
        // SAFETY: `g` is a fresh geom in our space; its data pointer is its index (no pointer).
        unsafe {
            sys::dGeomSetCategoryBits(g, category as _);
            sys::dGeomSetCollideBits(g, collide as _);
            sys::dGeomSetData(g, self.geoms.len() as *mut c_void);
        }
        self.geoms.push(Geom(g));
        self.geom_surface.push(surface);
        self.geom_ray.push(None);
        GeomId(self.geoms.len() - 1)
    }

    /// A box geom, attached to `body` (at its centre) or static at `pos`, `rot`.
    #[allow(clippy::too_many_arguments)]
    pub fn add_box(
        &mut self,
        body: Option<BodyId>,
        size: [f64; 3],
        pos: Vector3<f64>,
        rot: &Rotation3<f64>,
        surface: usize,
        category: u64,
        collide: u64,
    ) -> GeomId {
        // SAFETY: space alive; body index valid (we created it).
        let g = unsafe {
            let g = sys::dCreateBox(self.space.0, size[0], size[1], size[2]);
            match body {
                Some(b) => sys::dGeomSetBody(g, self.bodies[b.0].0),
                None => {
                    sys::dGeomSetPosition(g, pos.x, pos.y, pos.z);
                    sys::dGeomSetRotation(g, to_ode(rot).as_ptr());
                }
            }
            g
        };
        self.push_geom(g, surface, category, collide)
    }

    /// A sphere geom attached to `body`.
    pub fn add_sphere(
        &mut self,
        body: BodyId,
        radius: f64,
        surface: usize,
        category: u64,
        collide: u64,
    ) -> GeomId {
        // SAFETY: space and body alive.
        let g = unsafe {
            let g = sys::dCreateSphere(self.space.0, radius);
            sys::dGeomSetBody(g, self.bodies[body.0].0);
            g
        };
        self.push_geom(g, surface, category, collide)
    }

    /// A sphere geom on `body` with its centre at `offset` \[m\] in the body's frame.
    pub fn add_sphere_at(
        &mut self,
        body: BodyId,
        radius: f64,
        offset: Vector3<f64>,
        surface: usize,
        category: u64,
        collide: u64,
    ) -> GeomId {
        // SAFETY: space and body alive; the offset is set after the body (ODE's order).
        let g = unsafe {
            let g = sys::dCreateSphere(self.space.0, radius);
            sys::dGeomSetBody(g, self.bodies[body.0].0);
            sys::dGeomSetOffsetPosition(g, offset.x, offset.y, offset.z);
            g
        };
        self.push_geom(g, surface, category, collide)
    }

    /// Make the sphere geom `geom` (on a body, e.g. from [`Ode::add_sphere_at`]) a wheel
    /// without a body ([`RayWheel`]); the body's y axis is its axle. Returns its index for
    /// [`Ode::set_ray_wheel`]; it starts at rest with no torque.
    pub fn add_ray_wheel(&mut self, geom: GeomId) -> usize {
        self.ray_wheels.push(RayWheel::default());
        let k = self.ray_wheels.len() - 1;
        self.geom_ray[geom.0] = Some(k);
        k
    }

    /// Command ray wheel `k` (from [`Ode::add_ray_wheel`]) for the next steps.
    pub fn set_ray_wheel(&mut self, k: usize, w: RayWheel) {
        self.ray_wheels[k] = w;
    }

    /// Contacts of sphere geoms with the static geom `ground` are taken from `surface` (one
    /// contact per sphere, continuous normal) instead of ODE's collider, whose heightfield is
    /// triangulated: its normals jump at triangle edges and a sphere touches up to eight
    /// triangles at once. Other geoms still collide with `ground` through ODE.
    pub fn set_smooth_ground(&mut self, ground: GeomId, surface: SmoothGround) {
        self.smooth = Some((ground.0, surface));
    }

    /// Collisions of geoms with the static geom `ground` are skipped where the geom's bounding
    /// box lies more than [`BOUND_MARGIN`] above `bound` over its footprint: ODE's collider
    /// would find no contact there (exact, only faster: a heightfield collision walks every
    /// cell under the box, and the payload's box covers a thousand and more).
    pub fn set_ground_bound(&mut self, ground: GeomId, bound: GroundBound) {
        self.bound = Some((ground.0, bound));
    }

    /// A static plane `n . p = d` (n normalised by ODE).
    pub fn add_plane(
        &mut self,
        n: Vector3<f64>,
        d: f64,
        surface: usize,
        category: u64,
        collide: u64,
    ) -> GeomId {
        // SAFETY: space alive.
        let g = unsafe { sys::dCreatePlane(self.space.0, n.x, n.y, n.z, d) };
        self.push_geom(g, surface, category, collide)
    }

    /// A ray geom of `length` \[m\] outside the space: it takes no part in a step's collisions
    /// (no contact joints, no effect on the dynamics); [`Ode::cast_ray`] casts it.
    pub fn add_ray(&mut self, length: f64) -> GeomId {
        // SAFETY: a geom in no space (NULL is allowed); owned by us, destroyed with the others.
        let g = unsafe { sys::dCreateRay(std::ptr::null_mut(), length) };
        let id = self.push_geom(g, 0, 0, 0);
        // SAFETY: `g` is the ray just created: report every hit, not only the first found
        unsafe {
            sys::dGeomRaySetFirstContact(g, 0);
            sys::dGeomRaySetBackfaceCull(g, 1);
        }
        id
    }

    /// Cast `ray` (from [`Ode::add_ray`]) from `origin` along the unit vector `dir` over
    /// `length` \[m\] against the geoms `targets`: the nearest hit point (world frame), or `None`.
    pub fn cast_ray(
        &self,
        ray: GeomId,
        origin: Vector3<f64>,
        dir: Vector3<f64>,
        length: f64,
        targets: &[GeomId],
    ) -> Option<Vector3<f64>> {
        ensure_thread_data();
        let r = self.geoms[ray.0].0;
        let mut best: Option<(f64, Vector3<f64>)> = None;
        // SAFETY: `r` and the targets are live geoms of this world; dCollide writes at most
        // MAX_CONTACTS contact geoms into the zeroed buffer whose stride it is told.
        unsafe {
            sys::dGeomRaySetLength(r, length);
            sys::dGeomRaySet(r, origin.x, origin.y, origin.z, dir.x, dir.y, dir.z);
            for t in targets {
                let mut contacts: [sys::dContactGeom; MAX_CONTACTS] = std::mem::zeroed();
                let n = sys::dCollide(
                    r,
                    self.geoms[t.0].0,
                    MAX_CONTACTS as c_int,
                    &mut contacts[0],
                    std::mem::size_of::<sys::dContactGeom>() as c_int,
                );
                for c in contacts.iter().take(n.max(0) as usize) {
                    let p = Vector3::new(c.pos[0], c.pos[1], c.pos[2]);
                    let d = (p - origin).dot(&dir);
                    if d.is_finite() && best.is_none_or(|(b, _)| d < b) {
                        best = Some((d, p));
                    }
                }
            }
        }
        best.map(|(_, p)| p)
    }

    /// A static heightfield over `[-size_x/2, size_x/2] x [-size_y/2, size_y/2]` centred at
    /// `(cx, cy)`, heights \[m\] row-major by world `(ix, iy)`: `h[iy * nx + ix]`, y increasing.
    #[allow(clippy::too_many_arguments)]
    pub fn add_heightfield(
        &mut self,
        heights: &[f64],
        nx: usize,
        ny: usize,
        size_x: f64,
        size_y: f64,
        center: [f64; 2],
        surface: usize,
        category: u64,
        collide: u64,
    ) -> GeomId {
        assert_eq!(heights.len(), nx * ny, "heightfield samples");
        // ODE's heightfield lies in its local XZ plane, Y up, samples i along X and j along Z.
        // We rotate +90 deg about x (local y -> world z, local z -> world -y), so sample j sits at
        // world y = size_y/2 - j dy: row j of ODE's grid is our row ny-1-j.
        let mut ode_h = vec![0.0f64; nx * ny];
        for j in 0..ny {
            for i in 0..nx {
                ode_h[j * nx + i] = heights[(ny - 1 - j) * nx + i];
            }
        }
        let (lo, hi) = heights
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &h| {
                (a.min(h), b.max(h))
            });
        // SAFETY: ODE copies the samples (copy = 1); data and geom are owned by us and dropped
        // geoms first.
        let g = unsafe {
            let data = sys::dGeomHeightfieldDataCreate();
            sys::dGeomHeightfieldDataBuildDouble(
                data,
                ode_h.as_ptr(),
                1,
                size_x,
                size_y,
                nx as c_int,
                ny as c_int,
                1.0,
                0.0,
                1.0,
                0,
            );
            sys::dGeomHeightfieldDataSetBounds(data, lo - 1.0, hi + 1.0);
            self.heightfields.push(HeightfieldData(data));
            let g = sys::dCreateHeightfield(self.space.0, data, 1);
            // ODE heightfields are y-up: turn +90 deg about x so that ODE's y is our z
            let rot = Rotation3::from_matrix_unchecked(Matrix3::new(
                1.0, 0.0, 0.0, 0.0, 0.0, -1.0, 0.0, 1.0, 0.0,
            ));
            sys::dGeomSetRotation(g, to_ode(&rot).as_ptr());
            sys::dGeomSetPosition(g, center[0], center[1], 0.0);
            g
        };
        self.push_geom(g, surface, category, collide)
    }

    /// A hinge between `a` and `b` at `anchor`, `axis` (world), with a velocity motor.
    pub fn add_hinge(
        &mut self,
        a: BodyId,
        b: BodyId,
        anchor: Vector3<f64>,
        axis: Vector3<f64>,
    ) -> JointId {
        // SAFETY: world and bodies alive.
        unsafe {
            let j = sys::dJointCreateHinge(self.world.0, std::ptr::null_mut());
            sys::dJointAttach(j, self.bodies[a.0].0, self.bodies[b.0].0);
            sys::dJointSetHingeAnchor(j, anchor.x, anchor.y, anchor.z);
            sys::dJointSetHingeAxis(j, axis.x, axis.y, axis.z);
            self.joints.push(Joint(j));
        }
        JointId(self.joints.len() - 1)
    }

    /// A slider of `a` relative to `b` along `axis` (world): positive position = `a` moved along
    /// `+axis` from where it is now. Limits `[lo, hi]` \[m\].
    pub fn add_slider(
        &mut self,
        a: BodyId,
        b: BodyId,
        axis: Vector3<f64>,
        lo: f64,
        hi: f64,
    ) -> JointId {
        // SAFETY: world and bodies alive.
        unsafe {
            let j = sys::dJointCreateSlider(self.world.0, std::ptr::null_mut());
            sys::dJointAttach(j, self.bodies[a.0].0, self.bodies[b.0].0);
            sys::dJointSetSliderAxis(j, axis.x, axis.y, axis.z);
            sys::dJointSetSliderParam(j, sys::dParamLoStop as c_int, lo);
            sys::dJointSetSliderParam(j, sys::dParamHiStop as c_int, hi);
            sys::dJointSetSliderParam(j, sys::dParamStopERP as c_int, 0.8);
            sys::dJointSetSliderParam(j, sys::dParamStopCFM as c_int, 1e-8);
            self.joints.push(Joint(j));
        }
        JointId(self.joints.len() - 1)
    }

    /// A ball joint between `a` and `b` at `anchor`.
    pub fn add_ball(&mut self, a: BodyId, b: BodyId, anchor: Vector3<f64>) -> JointId {
        // SAFETY: world and bodies alive.
        unsafe {
            let j = sys::dJointCreateBall(self.world.0, std::ptr::null_mut());
            sys::dJointAttach(j, self.bodies[a.0].0, self.bodies[b.0].0);
            sys::dJointSetBallAnchor(j, anchor.x, anchor.y, anchor.z);
            self.joints.push(Joint(j));
        }
        JointId(self.joints.len() - 1)
    }

    /// Ask ODE to report the forces joint `j` applies (see [`Ode::joint_force`]).
    pub fn enable_feedback(&mut self, j: JointId) {
        // SAFETY: plain-old-data C struct; all-zero is a valid value.
        let mut fb: Box<sys::dJointFeedback> = Box::new(unsafe { std::mem::zeroed() });
        // SAFETY: joint alive; the box's address is stable and it outlives the joint (the
        // `feedback` field is dropped after `joints`, see `Drop for Ode`).
        unsafe { sys::dJointSetFeedback(self.joints[j.0].0, &mut *fb) };
        self.feedback.push((j, fb));
    }

    /// Force \[N\] (world frame) joint `j` applied to its first body in the last step; zero if
    /// its feedback is not enabled or no step was taken.
    pub fn joint_force(&self, j: JointId) -> Vector3<f64> {
        self.feedback
            .iter()
            .find(|(k, _)| *k == j)
            .map_or(Vector3::zeros(), |(_, fb)| {
                Vector3::new(fb.f1[0], fb.f1[1], fb.f1[2])
            })
    }

    /// Overwrite the force feedback of joint `j` (a restored state's last force).
    pub fn set_joint_force(&mut self, j: JointId, f: Vector3<f64>) {
        if let Some((_, fb)) = self.feedback.iter_mut().find(|(k, _)| *k == j) {
            fb.f1 = [f.x, f.y, f.z, 0.0];
        }
    }

    /// A ball joint's anchor \[m\], world frame (on its first body).
    pub fn ball_anchor(&self, j: JointId) -> Vector3<f64> {
        let mut a = [0.0; 4];
        // SAFETY: joint alive and a ball joint (our own construction); ODE writes a dVector3.
        unsafe { sys::dJointGetBallAnchor(self.joints[j.0].0, a.as_mut_ptr()) };
        Vector3::new(a[0], a[1], a[2])
    }

    /// Hinge rate [rad/s] (of the first body relative to the second, about the axis).
    pub fn hinge_rate(&self, j: JointId) -> f64 {
        // SAFETY: joint alive and a hinge (our own construction).
        unsafe { sys::dJointGetHingeAngleRate(self.joints[j.0].0) }
    }

    /// Hinge velocity motor: target rate [rad/s], max torque [N m].
    pub fn set_hinge_motor(&mut self, j: JointId, vel: f64, fmax: f64) {
        // SAFETY: joint alive and a hinge (our own construction).
        unsafe {
            sys::dJointSetHingeParam(self.joints[j.0].0, sys::dParamVel as c_int, vel);
            sys::dJointSetHingeParam(self.joints[j.0].0, sys::dParamFMax as c_int, fmax);
        }
    }

    /// Slider joint stops `[lo, hi]` \[m\] (`lo = hi` locks the joint there).
    pub fn set_slider_stops(&mut self, j: JointId, lo: f64, hi: f64) {
        // SAFETY: joint alive and a slider (our own construction).
        unsafe {
            let id = self.joints[j.0].0;
            // ODE ignores stops with lo > hi: set them in an order that never passes through it
            sys::dJointSetSliderParam(id, sys::dParamHiStop as c_int, hi.max(lo));
            sys::dJointSetSliderParam(id, sys::dParamLoStop as c_int, lo);
            sys::dJointSetSliderParam(id, sys::dParamHiStop as c_int, hi);
        }
    }

    /// Slider velocity motor: target speed [m/s], max force \[N\].
    pub fn set_slider_motor(&mut self, j: JointId, vel: f64, fmax: f64) {
        // SAFETY: joint alive and a slider.
        unsafe {
            sys::dJointSetSliderParam(self.joints[j.0].0, sys::dParamVel as c_int, vel);
            sys::dJointSetSliderParam(self.joints[j.0].0, sys::dParamFMax as c_int, fmax);
        }
    }

    /// Slider motor's constraint force mixing [m/s per N] (the motor row's compliance: with
    /// a target speed `v_t` the motor's force is `(v_t - v) / cfm`, up to its max force).
    pub fn set_slider_cfm(&mut self, j: JointId, cfm: f64) {
        // SAFETY: joint alive and a slider.
        unsafe { sys::dJointSetSliderParam(self.joints[j.0].0, sys::dParamCFM as c_int, cfm) };
    }

    /// Add a force \[N\] (world frame) at body `b`'s centre for the next step.
    pub fn add_force(&mut self, b: BodyId, f: Vector3<f64>) {
        // SAFETY: body alive (our own construction); the force is accumulated on it and
        // cleared by the next step.
        unsafe { sys::dBodyAddForce(self.bodies[b.0].0, f.x, f.y, f.z) };
    }

    /// Add a force \[N\] along slider `j`'s axis for the next step: `+force` on its first body,
    /// `-force` on its second (a spring or damper between them).
    pub fn add_slider_force(&mut self, j: JointId, force: f64) {
        // SAFETY: joint alive and a slider (our own construction); the force is accumulated
        // on its bodies and cleared by the next step.
        unsafe { sys::dJointAddSliderForce(self.joints[j.0].0, force) };
    }

    /// Slider position \[m\] and rate [m/s].
    pub fn slider(&self, j: JointId) -> (f64, f64) {
        // SAFETY: joint alive and a slider.
        unsafe {
            (
                sys::dJointGetSliderPosition(self.joints[j.0].0),
                sys::dJointGetSliderPositionRate(self.joints[j.0].0),
            )
        }
    }

    /// Position of the body's centre \[m\], world frame.
    pub fn position(&self, b: BodyId) -> Vector3<f64> {
        // SAFETY: body alive; ODE returns a pointer to 3 (4) dReals owned by the body.
        Vector3::from(unsafe { read3(sys::dBodyGetPosition(self.bodies[b.0].0)) })
    }

    /// Rotation, body frame to world frame.
    pub fn rotation(&self, b: BodyId) -> Rotation3<f64> {
        // SAFETY: body alive; ODE returns a pointer to a dMatrix3 (12 dReals, row-major 3 x 4).
        let r =
            unsafe { std::slice::from_raw_parts(sys::dBodyGetRotation(self.bodies[b.0].0), 12) };
        Rotation3::from_matrix_unchecked(Matrix3::new(
            r[0], r[1], r[2], r[4], r[5], r[6], r[8], r[9], r[10],
        ))
    }

    /// Linear velocity of the centre [m/s], world frame.
    pub fn linear_velocity(&self, b: BodyId) -> Vector3<f64> {
        // SAFETY: body alive.
        Vector3::from(unsafe { read3(sys::dBodyGetLinearVel(self.bodies[b.0].0)) })
    }

    /// Angular velocity [rad/s], world frame.
    pub fn angular_velocity(&self, b: BodyId) -> Vector3<f64> {
        // SAFETY: body alive.
        Vector3::from(unsafe { read3(sys::dBodyGetAngularVel(self.bodies[b.0].0)) })
    }

    /// QuickStep's over-relaxation factor.
    pub fn set_sor(&mut self, w: f64) {
        // SAFETY: world alive; a plain setter.
        unsafe { sys::dWorldSetQuickStepW(self.world.0, w) };
    }

    /// Number of bodies.
    pub fn body_count(&self) -> usize {
        self.bodies.len()
    }

    /// Full state of body `b`: position, quaternion, linear and angular velocity (13 numbers).
    pub fn body_state(&self, b: BodyId) -> [f64; 13] {
        // SAFETY: body alive; pointers to 3 or 4 dReals.
        unsafe {
            let id = self.bodies[b.0].0;
            let p = read3(sys::dBodyGetPosition(id));
            let q = std::slice::from_raw_parts(sys::dBodyGetQuaternion(id), 4);
            let v = read3(sys::dBodyGetLinearVel(id));
            let w = read3(sys::dBodyGetAngularVel(id));
            [
                p[0], p[1], p[2], q[0], q[1], q[2], q[3], v[0], v[1], v[2], w[0], w[1], w[2],
            ]
        }
    }

    /// Restore what [`Ode::body_state`] gave.
    pub fn set_body_state(&mut self, b: BodyId, s: &[f64; 13]) {
        // SAFETY: body alive; dQuaternion is 4 dReals.
        unsafe {
            let id = self.bodies[b.0].0;
            sys::dBodySetPosition(id, s[0], s[1], s[2]);
            let q: sys::dQuaternion = [s[3], s[4], s[5], s[6]];
            sys::dBodySetQuaternion(id, q.as_ptr());
            sys::dBodySetLinearVel(id, s[7], s[8], s[9]);
            sys::dBodySetAngularVel(id, s[10], s[11], s[12]);
        }
    }

    /// Make every body's quaternion a fixed point of ODE's own normalisation, so that
    /// `dBodySetQuaternion` (which normalises again) gives back exactly the numbers it is
    /// given: a saved state then restores bit for bit. ODE normalises after every step, but
    /// that is not idempotent in the last bit (`q / |q|` of a unit `q` can move it by an ulp,
    /// and again). Each body's quaternion is nudged by single ulps (components in turn, towards
    /// `|q| = 1`) until setting it reads back the same bits; ODE itself is the judge. Returns
    /// how many bodies did not settle within `max_rounds` (they keep ODE's own value).
    pub fn canonicalize_quaternions(&mut self, max_rounds: usize) -> usize {
        let mut unsettled = 0;
        for body in &self.bodies {
            // SAFETY: body alive; ODE returns a pointer to its 4 dReals, read before each set.
            unsafe {
                let id = body.0;
                let get = || {
                    let p = sys::dBodyGetQuaternion(id);
                    [*p, *p.add(1), *p.add(2), *p.add(3)]
                };
                let mut q: sys::dQuaternion = get();
                let norm2 = q.iter().map(|x| x * x).sum::<f64>();
                if !(norm2 > 0.5 && norm2 < 2.0) {
                    // a blown-up body (NaN, zero): ODE would assert in its normalisation; the
                    // plant's fault check reports it after the step
                    unsettled += 1;
                    continue;
                }
                let mut settled = false;
                for round in 0..max_rounds {
                    sys::dBodySetQuaternion(id, q.as_ptr());
                    let back = get();
                    if (0..4).all(|k| back[k].to_bits() == q[k].to_bits()) {
                        settled = true;
                        break;
                    }
                    let norm2 = q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3];
                    let k = round % 4;
                    if q[k] != 0.0 {
                        // one ulp of |q_k| towards |q| = 1
                        q[k] = if (norm2 > 1.0) == (q[k] > 0.0) {
                            q[k].next_down()
                        } else {
                            q[k].next_up()
                        };
                    }
                }
                unsettled += usize::from(!settled);
            }
        }
        unsettled
    }

    /// QuickStep's random seed (part of the state for bit-identical restores).
    #[allow(clippy::unnecessary_cast)] // c_ulong is not u64 on every platform
    pub fn seed(&self) -> u64 {
        self.seed as u64
    }

    /// ODE's global ERP and CFM (joint error correction and softness).
    pub fn set_erp_cfm(&mut self, erp: f64, cfm: f64) {
        // SAFETY: world alive; plain setters.
        unsafe {
            sys::dWorldSetERP(self.world.0, erp);
            sys::dWorldSetCFM(self.world.0, cfm);
        }
    }

    /// Most contact points per colliding pair (1 to [`MAX_CONTACTS`]).
    pub fn set_max_contacts(&mut self, n: usize) {
        self.max_contacts = n.clamp(1, MAX_CONTACTS);
    }

    /// Set the seed.
    pub fn set_seed(&mut self, s: u64) {
        self.seed = s as std::os::raw::c_ulong;
    }

    /// One internal step: collide (soft contacts from the surfaces), QuickStep, clear contacts.
    pub fn step(&mut self) -> Result<(), String> {
        if let Some(m) = &self.poisoned {
            return Err(m.clone());
        }
        ensure_thread_data();
        let mut ctx = CollideCtx {
            world: self.world.0,
            group: self.contacts.0,
            surfaces: &self.surfaces,
            geom_surface: &self.geom_surface,
            geom_ray: &self.geom_ray,
            ray_wheels: &self.ray_wheels,
            smooth: self.smooth.as_ref().map(|(g, f)| (*g, &**f)),
            bound: self.bound.as_ref().map(|(g, f)| (*g, &**f)),
            h: self.step_size,
            max_contacts: self.max_contacts,
            count: 0,
            touching: std::mem::take(&mut self.touching),
            panicked: false,
        };
        ctx.touching.clear();
        // the world's seed: this thread's while it steps, or (under the lock) ODE's global one
        let per_thread = seed_per_thread();
        let guard = (!per_thread).then(lock);
        let _clear = StepSeed;
        if per_thread {
            STEP_SEED.with(|s| s.set(Some(self.seed as u32)));
        }
        // SAFETY: `ctx` outlives the call; the callback only reads it through the data pointer
        // and creates contact joints in our group. The seed is installed (per thread, or the
        // global one under the lock) and read back after the step, so it is this world's alone.
        unsafe {
            sys::dSpaceCollide(
                self.space.0,
                &mut ctx as *mut CollideCtx as *mut c_void,
                Some(near_callback),
            );
            if !per_thread {
                sys::dRandSetSeed(self.seed);
            }
            let mut msg = [0 as std::os::raw::c_char; 512];
            if levelsim_ode_quickstep(self.world.0, self.step_size, msg.as_mut_ptr(), msg.len())
                != 0
            {
                drop(guard);
                if per_thread {
                    STEP_SEED.with(|s| s.set(None));
                }
                let mut m = message(&msg);
                if let Some(w) = take_message() {
                    m = format!("{m} (after {w})");
                }
                self.poisoned = Some(m.clone());
                return Err(m);
            }
            self.seed = if per_thread {
                std::os::raw::c_ulong::from(STEP_SEED.with(|s| s.replace(None)).unwrap_or(0))
            } else {
                sys::dRandGetSeed()
            };
            sys::dJointGroupEmpty(self.contacts.0);
        }
        drop(guard);
        assert!(!ctx.panicked, "panic in the ODE collision callback");
        self.last_contacts = ctx.count;
        self.touching = ctx.touching;
        Ok(())
    }
}

struct CollideCtx<'a> {
    world: sys::dWorldID,
    group: sys::dJointGroupID,
    surfaces: &'a [Surface],
    geom_surface: &'a [usize],
    geom_ray: &'a [Option<usize>],
    ray_wheels: &'a [RayWheel],
    smooth: Option<(usize, &'a SurfaceFn)>,
    bound: Option<(usize, &'a BoundFn)>,
    h: f64,
    max_contacts: usize,
    count: usize,
    touching: Vec<(usize, usize)>,
    panicked: bool,
}

/// Most contact points one collision of two geoms may give (and the largest
/// `physics.contacts`).
pub const MAX_CONTACTS: usize = 8;

unsafe extern "C" fn near_callback(data: *mut c_void, o1: sys::dGeomID, o2: sys::dGeomID) {
    // SAFETY: `data` is the CollideCtx passed to dSpaceCollide by `Ode::step`, alive for the call.
    let ctx = unsafe { &mut *(data as *mut CollideCtx) };
    let r = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        // SAFETY: o1, o2 are geoms of our space handed to us by ODE during dSpaceCollide.
        unsafe { collide_pair(ctx, o1, o2) }
    }));
    if r.is_err() {
        ctx.panicked = true;
    }
}

unsafe fn collide_pair(ctx: &mut CollideCtx, o1: sys::dGeomID, o2: sys::dGeomID) {
    // SAFETY: valid geoms (see caller); bodies may be NULL for static geoms.
    unsafe {
        let b1 = sys::dGeomGetBody(o1);
        let b2 = sys::dGeomGetBody(o2);
        if !b1.is_null()
            && !b2.is_null()
            && sys::dAreConnectedExcluding(b1, b2, sys::dJointType_dJointTypeContact as c_int) != 0
        {
            return;
        }
        let i1 = sys::dGeomGetData(o1) as usize;
        let i2 = sys::dGeomGetData(o2) as usize;
        if let Some((g, bound)) = ctx.bound.filter(|(g, _)| *g == i1 || *g == i2) {
            let other = if g == i1 { o2 } else { o1 };
            let mut aabb = [0.0f64; 6];
            sys::dGeomGetAABB(other, aabb.as_mut_ptr());
            if bound(aabb[0], aabb[1], aabb[2], aabb[3])
                .is_some_and(|top| aabb[4] > top + BOUND_MARGIN)
            {
                return;
            }
        }
        let s1 = ctx.geom_surface[i1];
        let s2 = ctx.geom_surface[i2];
        let (a, b) = (ctx.surfaces[s1], ctx.surfaces[s2]);
        let mut contacts: [sys::dContact; MAX_CONTACTS] = std::mem::zeroed();
        let smooth = ctx.smooth.filter(|(g, _)| *g == i1 || *g == i2);
        let n = match smooth {
            Some((g, surface)) => {
                // the other geom: a sphere gets the smooth contact, anything else ODE's
                let other = if g == i1 { o2 } else { o1 };
                if sys::dGeomGetClass(other) == sys::dSphereClass as c_int {
                    let c = Vector3::from(read3(sys::dGeomGetPosition(other)));
                    let r = sys::dGeomSphereGetRadius(other);
                    match smooth_contact(surface, c, r) {
                        Some((pos, normal, depth)) => {
                            // ODE's convention: the normal points into the first geom's body
                            let (sign, g1, g2) = if g == i1 {
                                (-1.0, o1, o2)
                            } else {
                                (1.0, o1, o2)
                            };
                            let cg = &mut contacts[0].geom;
                            cg.pos = [pos.x, pos.y, pos.z, 0.0];
                            cg.normal = [sign * normal.x, sign * normal.y, sign * normal.z, 0.0];
                            cg.depth = depth;
                            cg.g1 = g1;
                            cg.g2 = g2;
                            1
                        }
                        None => 0,
                    }
                } else {
                    sys::dCollide(
                        o1,
                        o2,
                        ctx.max_contacts.clamp(1, MAX_CONTACTS) as c_int,
                        &mut contacts[0].geom,
                        std::mem::size_of::<sys::dContact>() as c_int,
                    )
                }
            }
            None => sys::dCollide(
                o1,
                o2,
                ctx.max_contacts.clamp(1, MAX_CONTACTS) as c_int,
                &mut contacts[0].geom,
                std::mem::size_of::<sys::dContact>() as c_int,
            ),
        };
        if n <= 0 {
            return;
        }
        ctx.touching.push((s1.min(s2), s1.max(s2)));
        // Soft contact (Gazebo's kp/kd -> ERP/CFM): springs in series, dampers in parallel.
        let kp = 1.0 / (1.0 / a.kp + 1.0 / b.kp);
        let kd = a.kd + b.kd;
        let h = ctx.h;
        let erp = h * kp / (h * kp + kd);
        let cfm = 1.0 / (h * kp + kd);
        let mu = (a.mu * b.mu).sqrt();
        // a wheel without a body: its command, its chassis, and +1 where the chassis is the
        // contact's first body (ODE's normal points into it), -1 where it is the second
        let ray = match (ctx.geom_ray[i1], ctx.geom_ray[i2]) {
            (Some(k), _) if !b1.is_null() => Some((ctx.ray_wheels[k], b1, 1.0)),
            (_, Some(k)) if !b2.is_null() => Some((ctx.ray_wheels[k], b2, -1.0)),
            _ => None,
        };
        // a wheel's rolling direction and rolling speed, from its body
        let wheel = match (a.wheel, b.wheel) {
            _ if ray.is_some() => None,
            (Some(w), _) if !b1.is_null() => Some((w, b1)),
            (_, Some(w)) if !b2.is_null() => Some((w, b2)),
            _ => None,
        };
        for c in contacts.iter_mut().take(n as usize) {
            let mut mode = sys::dContactSoftERP | sys::dContactSoftCFM;
            let mut mu1 = mu;
            let mut approx = sys::dContactApprox1;
            if let Some((rw, body, side)) = ray {
                let axle = body_y_axis(body);
                let n = Vector3::new(c.geom.normal[0], c.geom.normal[1], c.geom.normal[2]);
                if let Some(forward) = axle.cross(&(side * n)).try_normalize(1e-9) {
                    // ODE's first friction row holds (v1 - v2) . fdir1 = motion1, body 1 first
                    mode |= sys::dContactFDir1 | sys::dContactMotion1 | sys::dContactMu2;
                    c.fdir1 = [forward.x, forward.y, forward.z, 0.0];
                    // ODE attaches a contact with a static first body the other way round (the
                    // chassis first), and then negates the normal but neither fdir1 nor motion1
                    let first = side > 0.0 || b1.is_null();
                    c.surface.motion1 = if first { 1.0 } else { -1.0 } * rw.rolling_speed;
                    c.surface.mu2 = mu;
                    let spring = kp * (c.geom.depth - SURFACE_LAYER).max(0.0);
                    let limit = ray_wheel_limit(mu, rw.force_cap, spring);
                    // the slip scales with the wheel's rim speed: a motor that can hold more
                    // than the Coulomb limit turns the wheel at the commanded speed (it may
                    // slide); one that cannot never spins the wheel out, which then rolls with
                    // the ground (and slows to it at the cap: a stalled wheel sticks sideways)
                    let rim = if let Some(cap) = limit {
                        // the motor's cap is a force, whatever the load: ODE's constant force
                        // limit for the first direction (mu is then in newtons)
                        approx = sys::dContactApprox1_2 | sys::dContactApprox1_N;
                        mu1 = cap;
                        let p = Vector3::new(c.geom.pos[0], c.geom.pos[1], c.geom.pos[2]);
                        let x = Vector3::from(read3(sys::dBodyGetPosition(body)));
                        let v = Vector3::from(read3(sys::dBodyGetLinearVel(body)));
                        let omega = Vector3::from(read3(sys::dBodyGetAngularVel(body)));
                        (v + omega.cross(&(p - x))).dot(&forward)
                    } else {
                        rw.rolling_speed
                    };
                    if let Some(w) = a.wheel.or(b.wheel) {
                        let per_newton = rim.abs() / w.normal_force;
                        mode |= sys::dContactSlip1 | sys::dContactSlip2;
                        c.surface.slip1 = w.longitudinal * per_newton;
                        c.surface.slip2 = w.lateral * per_newton;
                    }
                }
            } else if let Some((w, body)) = wheel {
                let axle = body_y_axis(body);
                let spin = Vector3::from(read3(sys::dBodyGetAngularVel(body))).dot(&axle);
                let n = Vector3::new(c.geom.normal[0], c.geom.normal[1], c.geom.normal[2]);
                let roll = axle.cross(&n);
                if let Some(roll) = roll.try_normalize(1e-9) {
                    let per_newton = (spin * w.radius).abs() / w.normal_force;
                    mode |= sys::dContactFDir1 | sys::dContactSlip1 | sys::dContactSlip2;
                    c.fdir1 = [roll.x, roll.y, roll.z, 0.0];
                    c.surface.slip1 = w.longitudinal * per_newton;
                    c.surface.slip2 = w.lateral * per_newton;
                }
            }
            c.surface.mode = (mode | approx) as c_int;
            c.surface.mu = mu1;
            c.surface.soft_erp = erp;
            c.surface.soft_cfm = cfm;
            let j = sys::dJointCreateContact(ctx.world, ctx.group, c);
            sys::dJointAttach(j, b1, b2);
            ctx.count += 1;
        }
    }
}

/// The contact of a sphere (centre `c`, radius `r`) with the surface `z = height(x, y)`: the
/// point is found by two fixed-point passes (the foot of the sphere along the local normal),
/// the surface is taken as its tangent plane there. Returns (point on the sphere, outward
/// ground normal, depth) when they overlap.
fn smooth_contact(
    surface: &dyn Fn(f64, f64) -> (f64, [f64; 2]),
    c: Vector3<f64>,
    r: f64,
) -> Option<(Vector3<f64>, Vector3<f64>, f64)> {
    let normal = |g: [f64; 2]| Vector3::new(-g[0], -g[1], 1.0).normalize();
    let (mut x, mut y) = (c.x, c.y);
    let (mut h, mut g) = surface(x, y);
    for _ in 0..2 {
        let foot = c - r * normal(g);
        (x, y) = (foot.x, foot.y);
        (h, g) = surface(x, y);
    }
    let n = normal(g);
    let depth = r - n.dot(&(c - Vector3::new(x, y, h)));
    (depth > 0.0 && depth.is_finite()).then(|| (c - r * n, n, depth))
}

/// A live body's y axis in the world frame (a wheel's axle).
unsafe fn body_y_axis(body: sys::dBodyID) -> Vector3<f64> {
    // SAFETY: the caller passes a live body; ODE's rotation is a row-major 3 x 4 dMatrix3, and
    // the y axis is its column 1
    unsafe {
        let rot = sys::dBodyGetRotation(body);
        Vector3::new(*rot.add(1), *rot.add(5), *rot.add(9))
    }
}

unsafe fn read3(p: *const f64) -> [f64; 3] {
    // SAFETY: ODE vectors are at least 3 dReals.
    unsafe { [*p, *p.add(1), *p.add(2)] }
}

/// A rotation as ODE's dMatrix3 (row-major 3 x 4, the fourth column unused).
fn to_ode(r: &Rotation3<f64>) -> [f64; 12] {
    let m = r.matrix();
    [
        m[(0, 0)],
        m[(0, 1)],
        m[(0, 2)],
        0.0,
        m[(1, 0)],
        m[(1, 1)],
        m[(1, 2)],
        0.0,
        m[(2, 0)],
        m[(2, 1)],
        m[(2, 2)],
        0.0,
    ]
}

/// ODE's configuration string (features and precision).
pub fn configuration() -> String {
    // SAFETY: returns a static NUL-terminated string.
    unsafe { std::ffi::CStr::from_ptr(sys::dGetConfiguration()) }
        .to_string_lossy()
        .into_owned()
}

/// True if ODE was built with `token` (e.g. `ODE_double_precision`).
pub fn has_configuration(token: &str) -> bool {
    let c = std::ffi::CString::new(token).expect("no NUL");
    // SAFETY: valid C string; ODE only reads it.
    unsafe { sys::dCheckConfiguration(c.as_ptr()) != 0 }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// This crate's `dRand` is ODE's generator (the same numbers from the same seed), and in a
    /// binary that exports it (this test's) ODE's `dRandInt` draws from it: the steps need no
    /// lock.
    #[test]
    fn the_per_thread_generator_is_odes_and_ode_draws_from_it() {
        unsafe extern "C" {
            fn dlsym(handle: *mut c_void, symbol: *const std::os::raw::c_char) -> *mut c_void;
        }
        // ODE's own dRand: the definition after this crate's (glibc's RTLD_NEXT)
        // SAFETY: dlsym with a NUL-terminated name; ODE is linked, so the symbol is there.
        let real = unsafe { dlsym(-1isize as *mut c_void, c"dRand".as_ptr()) };
        assert!(!real.is_null(), "ODE's dRand not found");
        // SAFETY: it is `unsigned long dRand(void)`.
        let real: extern "C" fn() -> std::os::raw::c_ulong = unsafe { std::mem::transmute(real) };
        for seed in [0u32, 1, 12_345, 0x8000_0000, u32::MAX - 1] {
            // SAFETY: ODE's global seed, set and read on this thread only.
            unsafe { sys::dRandSetSeed(std::os::raw::c_ulong::from(seed)) };
            let mut x = seed;
            for _ in 0..1000 {
                x = x.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
                assert_eq!(real(), std::os::raw::c_ulong::from(x), "ODE's, seed {seed}");
            }
            // SAFETY: as above.
            unsafe { sys::dRandSetSeed(std::os::raw::c_ulong::from(seed)) };
            let mut x = seed;
            for _ in 0..1000 {
                x = x.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
                assert_eq!(
                    ode_drand(),
                    std::os::raw::c_ulong::from(x),
                    "ours, seed {seed}"
                );
            }
            // SAFETY: as above.
            assert_eq!(
                unsafe { sys::dRandGetSeed() },
                std::os::raw::c_ulong::from(x)
            );
        }
        assert!(seed_per_thread());
        // while a world steps, dRandInt draws from this thread's seed and leaves ODE's alone
        // SAFETY: as above.
        unsafe { sys::dRandSetSeed(7) };
        STEP_SEED.with(|s| s.set(Some(99)));
        // SAFETY: dRandInt(n > 0) draws one number.
        unsafe { sys::dRandInt(10) };
        assert_eq!(
            STEP_SEED.with(|s| s.replace(None)),
            Some(99u32.wrapping_mul(1_664_525).wrapping_add(1_013_904_223))
        );
        // SAFETY: as above.
        assert_eq!(unsafe { sys::dRandGetSeed() }, 7);
    }

    #[test]
    fn a_ray_wheels_rolling_friction_is_capped_at_its_motors_force() {
        // a motor that holds 100 N: Coulomb's mu N = 20 N is the limit
        assert_eq!(ray_wheel_limit(1.0, 100.0, 20.0), None);
        // one that holds 5 N on a 20 N load: its 5 N
        assert_eq!(ray_wheel_limit(1.0, 5.0, 20.0), Some(5.0));
        // an unloaded or unknown contact is Coulomb's; no torque holds nothing
        assert_eq!(ray_wheel_limit(0.8, 5.0, 0.0), None);
        assert_eq!(ray_wheel_limit(0.8, 5.0, f64::NAN), None);
        assert_eq!(ray_wheel_limit(0.8, 0.0, 10.0), Some(0.0));
    }

    /// A 4 kg box on four ray wheels (r = 5 cm) on a level plane, or a plane tilted `slope`
    /// about y (rising along +x), rolling at `speed` [m/s] with its motors capped at `cap` [N]
    /// per wheel: its velocity [m/s] after `seconds`.
    fn ray_cart(speed: f64, cap: f64, slope_deg: f64, yaw_deg: f64, seconds: f64) -> Vector3<f64> {
        let h = 0.002;
        let mut ode = Ode::new(9.81, 50, h, 1);
        let soft = |mu| Surface {
            mu,
            kp: 2e5,
            kd: 2e3,
            wheel: None,
        };
        let ground = ode.add_surface(soft(1.0));
        let wheel = ode.add_surface(Surface {
            wheel: Some(WheelSurface {
                radius: 0.05,
                longitudinal: 0.1,
                lateral: 0.1,
                normal_force: 9.81,
            }),
            ..soft(1.0)
        });
        let s = slope_deg.to_radians();
        ode.add_plane(Vector3::new(-s.sin(), 0.0, s.cos()), 0.0, ground, 1, 2);
        let rot = Rotation3::from_euler_angles(0.0, -s, yaw_deg.to_radians());
        let c = Vector3::new(0.0, 0.0, 0.1 / s.cos());
        let body = ode
            .add_body_inertia(4.0, [0.02, 0.03, 0.04, 0.0, 0.0, 0.0], c, &rot)
            .unwrap();
        for (x, y) in [(0.1, 0.1), (0.1, -0.1), (-0.1, 0.1), (-0.1, -0.1)] {
            let g = ode.add_sphere_at(body, 0.05, Vector3::new(x, y, -0.05), wheel, 2, 1);
            let k = ode.add_ray_wheel(g);
            ode.set_ray_wheel(
                k,
                RayWheel {
                    rolling_speed: speed,
                    force_cap: cap,
                },
            );
        }
        for _ in 0..(seconds / h).round() as usize {
            ode.step().unwrap();
        }
        ode.linear_velocity(body)
    }

    #[test]
    fn a_ray_wheeled_body_drives_at_its_rolling_speed_along_its_heading() {
        for yaw in [0.0, 30.0, 180.0] {
            let v = ray_cart(0.3, 100.0, 0.0, yaw, 1.0);
            let heading = Vector3::new(yaw.to_radians().cos(), yaw.to_radians().sin(), 0.0);
            let along = v.dot(&heading);
            let across = (v - along * heading).norm();
            assert!(
                (along - 0.3).abs() < 1e-3 && across < 1e-3,
                "yaw {yaw}: {along} m/s along, {across} across"
            );
        }
        let back = ray_cart(-0.2, 100.0, 0.0, 0.0, 1.0);
        assert!((back.x + 0.2).abs() < 1e-3, "reversing: {back}");
    }

    #[test]
    fn a_ray_wheeled_body_rolls_back_down_a_slope_its_motors_cannot_hold() {
        // 4 kg on 15 deg: 10.2 N downhill, 2.5 N per wheel. Capped at 5 N a wheel the motors
        // hold it (it stands); at 1 N they cannot and it accelerates downhill (-x) at about
        // (10.2 - 4) / 4 = 1.5 m/s2
        let held = ray_cart(0.0, 5.0, 15.0, 0.0, 1.0);
        assert!(held.norm() < 1e-3, "held: {held}");
        let slid = ray_cart(0.0, 1.0, 15.0, 0.0, 1.0);
        assert!(slid.x < -1.0, "slid: {slid}");
    }
}
