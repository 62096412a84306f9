//! The master: steps the blocks it is given along a connection table, with a fixed
//! communication step.
//!
//! # Order of exchange in one step `[t, t + h]`
//! 1. Feed-through blocks (the motion law) are evaluated at `t` on the outputs at `t`; their
//!    outputs are values at `t`.
//! 2. The stepped blocks (the levelers, then the plant) step over `[t, t + h]`:
//!    - Gauss-Seidel (default): each block reads the newest outputs, so the levelers see the
//!      plant at `t` and the plant gets the forces they just produced;
//!    - Jacobi: every block reads the outputs at `t` (the plant gets the forces of the
//!      previous step).
//!
//! ```no_run
//! use levelsim::scenario::Scenario;
//! use levelsim::sim::{Options, Simulation};
//! let scenario = Scenario::load("tilt-5-0").unwrap();
//! let mut sim = Simulation::new(scenario, &Options::default()).unwrap();
//! sim.run_until(2.0).unwrap();
//! println!("payload roll {:.3} rad", sim.plant_outputs().payload_rpy.0);
//! ```

use crate::Error;
use crate::blocks::contract::Serves;
use crate::blocks::factory::Factory;
use crate::blocks::{Block, Status};
use crate::scenario::{ControllerImpl, Exchange, MotionImpl, PlantImpl, Scenario};
use crate::wiring::{self, Connection};
use std::path::PathBuf;

pub use crate::blocks::{LevelerOutputs, MotionOutputs, PlantOutputs};

/// Where blocks come from.
#[derive(Debug, Clone, Default)]
pub struct Options {
    /// Folder the FMUs are taken from and exported to (see [`Factory`]); default: a temporary
    /// folder.
    pub fmu_dir: Option<PathBuf>,
    /// Override the scenario's plant implementation.
    pub plant: Option<PlantImpl>,
    /// Override the scenario's controller implementation.
    pub controller: Option<ControllerImpl>,
    /// Override the exchange order.
    pub exchange: Option<Exchange>,
    /// The motion block (default: the library).
    pub motion: Option<MotionImpl>,
    /// Longest an `fmi2DoStep` of an FMU taken from `fmu_dir` may take \[s\] (default 60).
    pub step_timeout: Option<f64>,
    /// Run PayloadLeveler.fmu instances in host processes ([`crate::blocks::isolate`]): `None` (the
    /// default) those taken from `fmu_dir` (not exported by levelsim), `Some(true)` all,
    /// `Some(false)` none (in this process).
    pub isolate: Option<bool>,
    /// The levelers' outputs are set from outside each step
    /// ([`Simulation::set_leveler_outputs`]; a controller written in Python) instead of any
    /// controller's.
    pub external_controller: bool,
}

/// A connection resolved to indices: `blocks[from.0].outputs()[from.1]` feeds
/// `blocks[to.0].inputs_mut()[to.1]`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct Link {
    from: (usize, usize),
    to: (usize, usize),
}

/// Blocks and the links between them, in stepping order.
pub struct Diagram {
    blocks: Vec<Box<dyn Block>>,
    /// Per block, the links into it.
    links_in: Vec<Vec<Link>>,
    /// Outputs at `t` (Jacobi).
    snapshot: Vec<Vec<f64>>,
    /// A stop a feed-through block asked for in [`Diagram::step_feedthrough`], for
    /// [`Diagram::step_rest`] to report.
    pending_stop: Option<String>,
    /// The largest magnitude an output may have, if bounded ([`Diagram::bound_outputs`]).
    output_bound: Option<f64>,
}

impl Diagram {
    /// Resolve `connections` between `blocks` (stepping order: as given, feed-through blocks
    /// first). Every named block and port must exist; an input may have one source only.
    pub fn new(blocks: Vec<Box<dyn Block>>, connections: &[Connection]) -> Result<Self, Error> {
        let find = |name: &str| {
            blocks
                .iter()
                .position(|b| b.ports().name == name)
                .ok_or_else(|| Error::Invalid(format!("wiring: no block `{name}`")))
        };
        let port = |b: usize, port: &str, names: &[String], kind: &str| {
            names.iter().position(|n| n == port).ok_or_else(|| {
                Error::Invalid(format!(
                    "wiring: block `{}` has no {kind} `{port}`",
                    blocks[b].ports().name
                ))
            })
        };
        let mut links_in = vec![Vec::new(); blocks.len()];
        for c in connections {
            let fb = find(&c.from.block)?;
            let tb = find(&c.to.block)?;
            let link = Link {
                from: (
                    fb,
                    port(fb, &c.from.port, &blocks[fb].ports().output_names, "output")?,
                ),
                to: (
                    tb,
                    port(tb, &c.to.port, &blocks[tb].ports().input_names, "input")?,
                ),
            };
            if links_in[tb].iter().any(|l: &Link| l.to == link.to) {
                return Err(Error::Invalid(format!(
                    "wiring: input `{}.{}` has two sources",
                    c.to.block, c.to.port
                )));
            }
            links_in[tb].push(link);
        }
        let snapshot = blocks.iter().map(|b| b.ports().outputs.clone()).collect();
        let mut d = Self {
            blocks,
            links_in,
            snapshot,
            pending_stop: None,
            output_bound: None,
        };
        d.initialize()?;
        Ok(d)
    }

    /// Initialization Mode, for blocks that are in it (FMUs; the others' outputs are already
    /// their initial ones): values go from outputs to the connected inputs in the order of the
    /// blocks' declared initial dependencies ([`Block::initial_dependencies`]), so that each
    /// output is computed once its dependencies are final; an algebraic loop (outputs that
    /// depend on each other through the connections) is iterated to a fixed point, at most
    /// [`MAX_LOOP_ITERATIONS`] times, and named if it does not settle. Then every block gets
    /// its final inputs and leaves Initialization Mode: the outputs are the consistent
    /// initial state.
    fn initialize(&mut self) -> Result<(), Error> {
        let nb = self.blocks.len();
        // output port (b, o) is node offset[b] + o
        let mut offset = Vec::with_capacity(nb + 1);
        offset.push(0);
        for b in &self.blocks {
            offset.push(offset.last().copied().unwrap_or(0) + b.ports().outputs.len());
        }
        let nodes = offset[nb];
        let mut owner = vec![0usize; nodes];
        for b in 0..nb {
            owner[offset[b]..offset[b + 1]].fill(b);
        }
        // edges: the source of an input -> every output of its block that depends on it
        let mut edges: Vec<Vec<usize>> = vec![Vec::new(); nodes];
        for b in 0..nb {
            let deps = self.blocks[b].initial_dependencies();
            let mut source = vec![None; self.blocks[b].ports().inputs.len()];
            for l in &self.links_in[b] {
                source[l.to.1] = Some(offset[l.from.0] + l.from.1);
            }
            for (o, d) in deps.iter().enumerate().take(offset[b + 1] - offset[b]) {
                let on = |i: usize| source.get(i).copied().flatten();
                let from: Vec<usize> = match d {
                    None => source.iter().flatten().copied().collect(),
                    Some(list) => list.iter().filter_map(|&i| on(i)).collect(),
                };
                for f in from {
                    edges[f].push(offset[b] + o);
                }
            }
        }
        let components = strongly_connected(&edges);
        let mut last: Vec<Option<Vec<f64>>> = vec![None; nb];
        // hand block b its current inputs and read its outputs, unless they did not change
        let refresh = |d: &mut Self, last: &mut Vec<Option<Vec<f64>>>, b: usize| {
            d.gather(b, true);
            let inputs = &d.blocks[b].ports().inputs;
            if last[b].as_ref() == Some(inputs) {
                return Ok(());
            }
            last[b] = Some(inputs.clone());
            d.blocks[b].update_initial().map_err(|e| {
                Error::Invalid(format!(
                    "{}: in Initialization Mode: {e}",
                    d.blocks[b].ports().name
                ))
            })
        };
        // Tarjan's components come dependents first: take them the other way round
        for comp in components.iter().rev() {
            let looped = comp.len() > 1 || edges[comp[0]].contains(&comp[0]);
            let mut blocks: Vec<usize> = comp.iter().map(|&n| owner[n]).collect();
            blocks.sort_unstable();
            blocks.dedup();
            if !looped {
                refresh(self, &mut last, blocks[0])?;
                continue;
            }
            let value =
                |d: &Self, n: usize| d.blocks[owner[n]].ports().outputs[n - offset[owner[n]]];
            let mut settled = false;
            let mut change = (0.0f64, comp[0]);
            for _ in 0..MAX_LOOP_ITERATIONS {
                let before: Vec<f64> = comp.iter().map(|&n| value(self, n)).collect();
                for &b in &blocks {
                    refresh(self, &mut last, b)?;
                }
                change = (0.0, comp[0]);
                for (&n, &x) in comp.iter().zip(&before) {
                    let y = value(self, n);
                    // the same bits are settled (a NaN or an infinity that stays one too)
                    let dx = if x.to_bits() == y.to_bits() {
                        0.0
                    } else {
                        (y - x).abs()
                    };
                    if dx > change.0 || dx.is_nan() {
                        change = (dx, n);
                    }
                }
                if change.0 <= 1e-12 * value(self, change.1).abs().max(1.0) {
                    settled = true;
                    break;
                }
            }
            if !settled {
                let name = |n: usize| {
                    let p = self.blocks[owner[n]].ports();
                    format!("{}.{}", p.name, p.output_names[n - offset[owner[n]]])
                };
                let mut names: Vec<String> = comp.iter().take(8).map(|&n| name(n)).collect();
                if comp.len() > 8 {
                    names.push(format!("... ({} outputs in all)", comp.len()));
                }
                return Err(Error::Invalid(format!(
                    "initialisation: the algebraic loop through {} did not settle in {MAX_LOOP_ITERATIONS} iterations (the last changed `{}` by {:e}); the FMUs' declared initial dependencies make these outputs depend on each other through the connections",
                    names.join(", "),
                    name(change.1),
                    change.0
                )));
            }
        }
        for b in 0..nb {
            refresh(self, &mut last, b)?;
        }
        for b in self.blocks.iter_mut() {
            b.exit_initialization().map_err(|e| {
                Error::Invalid(format!(
                    "{}: leaving Initialization Mode: {e}",
                    b.ports().name
                ))
            })?;
        }
        for (s, b) in self.snapshot.iter_mut().zip(&self.blocks) {
            s.copy_from_slice(&b.ports().outputs);
        }
        Ok(())
    }

    /// The block called `name`.
    pub fn block(&self, name: &str) -> Option<&dyn Block> {
        self.blocks
            .iter()
            .find(|b| b.ports().name == name)
            .map(|b| b.as_ref())
    }

    fn index(&self, name: &str) -> Option<usize> {
        self.blocks.iter().position(|b| b.ports().name == name)
    }

    /// Copy block `b`'s inputs from the current outputs (`fresh`) or the snapshot at `t`.
    /// Block `b`'s inputs from the current outputs (what a Gauss-Seidel step would gather
    /// now), unconnected ones as they are set.
    pub fn fresh_inputs(&self, b: usize) -> Vec<f64> {
        let mut v = self.blocks[b].ports().inputs.clone();
        for l in &self.links_in[b] {
            v[l.to.1] = self.blocks[l.from.0].ports().outputs[l.from.1];
        }
        v
    }

    fn gather(&mut self, b: usize, fresh: bool) {
        for k in 0..self.links_in[b].len() {
            let l = self.links_in[b][k];
            let v = if fresh {
                self.blocks[l.from.0].ports().outputs[l.from.1]
            } else {
                self.snapshot[l.from.0][l.from.1]
            };
            self.blocks[b].ports_mut().inputs[l.to.1] = v;
        }
    }

    /// Stop the run, as for a non-finite value, on an output of magnitude above `bound` (a
    /// closed loop whose quantities are all physical: `levelsim run` bounds them at
    /// [`PLAUSIBLE_OUTPUT`]; `levelsim simulate` runs any FMU's and bounds nothing).
    pub fn bound_outputs(&mut self, bound: f64) {
        self.output_bound = Some(bound);
    }

    /// `Some(fault)` for block `b`'s first non-finite or out-of-bound output at `t`.
    fn bad_output(&self, b: usize, t: f64) -> Option<String> {
        let p = self.blocks[b].ports();
        non_finite(p, t).or_else(|| {
            let bound = self.output_bound?;
            let k = p.outputs.iter().position(|v| v.abs() > bound)?;
            Some(format!(
                "implausible_output: {}: output `{}` = {:e} at t = {t:.3} s (above {bound:e} in magnitude: no quantity of this closed loop is that large; the run stops before any other block reads it)",
                p.name,
                p.output_names.get(k).map_or("?", String::as_str),
                p.outputs[k]
            ))
        })
    }

    /// One step `[t, t + h]`; `Some(reason)` if a block stopped the run. A block whose
    /// outputs are not all finite after its step (an FMU answering NaN or infinity) stops it
    /// at once, naming the block and the variable, before any other block reads the value.
    pub fn step(&mut self, t: f64, h: f64, exchange: Exchange) -> Result<Option<String>, Error> {
        if let Some(stop) = self.step_feedthrough(t, h)? {
            return Ok(Some(stop));
        }
        self.step_rest(t, h, exchange)
    }

    /// The first part of [`Diagram::step`]: the feed-through blocks at `t` (their outputs
    /// are then the values at `t`). `Some` only for a non-finite output (a stop a block asks
    /// for is kept for [`Diagram::step_rest`]).
    pub fn step_feedthrough(&mut self, t: f64, h: f64) -> Result<Option<String>, Error> {
        self.pending_stop = None;
        for b in 0..self.blocks.len() {
            if self.blocks[b].feedthrough() {
                self.gather(b, true);
                match self.blocks[b].step(t, h)? {
                    Status::Stop(r) => {
                        self.pending_stop.get_or_insert(r);
                    }
                    Status::Continue => {
                        if let Some(r) = self.bad_output(b, t) {
                            return Ok(Some(r));
                        }
                    }
                }
            }
        }
        Ok(None)
    }

    /// The rest of [`Diagram::step`] after [`Diagram::step_feedthrough`]: the stepped
    /// blocks over `[t, t + h]` in the `exchange` order.
    pub fn step_rest(
        &mut self,
        t: f64,
        h: f64,
        exchange: Exchange,
    ) -> Result<Option<String>, Error> {
        let mut stop = self.pending_stop.take();
        let fresh = exchange == Exchange::GaussSeidel;
        if !fresh {
            for (s, b) in self.snapshot.iter_mut().zip(&self.blocks) {
                s.copy_from_slice(&b.ports().outputs);
            }
        }
        for b in 0..self.blocks.len() {
            if !self.blocks[b].feedthrough() {
                self.gather(b, fresh);
                match self.blocks[b].step(t, h)? {
                    Status::Stop(r) => {
                        stop.get_or_insert(r);
                    }
                    Status::Continue => {
                        if let Some(r) = self.bad_output(b, t + h) {
                            return Ok(Some(r));
                        }
                    }
                }
            }
        }
        Ok(stop)
    }
}

/// The largest magnitude of any signal in `levelsim run`'s closed loop (forces in N, lengths
/// and positions in m, angles in rad, speeds): far above anything physical here (a force is
/// bounded at 1e7 N, the ground at 1e6 m), far below what a broken FMU gives (a plant that
/// answered 1e300 ran to the end with `"status": "ok"` and a tilt of 8.1e301 deg).
pub const PLAUSIBLE_OUTPUT: f64 = 1e12;

/// How often [`Diagram`]'s initialisation iterates an algebraic loop before it gives up.
pub const MAX_LOOP_ITERATIONS: usize = 100;

/// The strongly connected components of the graph `edges` (node -> successors), by Tarjan's
/// algorithm without recursion (a deep graph does not overflow the stack); each component is
/// given after every component it reaches.
fn strongly_connected(edges: &[Vec<usize>]) -> Vec<Vec<usize>> {
    const NONE: usize = usize::MAX;
    let n = edges.len();
    let (mut index, mut low, mut on) = (vec![NONE; n], vec![0; n], vec![false; n]);
    let (mut stack, mut out, mut next) = (Vec::new(), Vec::new(), 0);
    for root in 0..n {
        if index[root] != NONE {
            continue;
        }
        // (node, position in its successor list)
        let mut work = vec![(root, 0usize)];
        index[root] = next;
        low[root] = next;
        next += 1;
        stack.push(root);
        on[root] = true;
        while let Some(&mut (v, ref mut k)) = work.last_mut() {
            if let Some(&w) = edges[v].get(*k) {
                *k += 1;
                if index[w] == NONE {
                    index[w] = next;
                    low[w] = next;
                    next += 1;
                    stack.push(w);
                    on[w] = true;
                    work.push((w, 0));
                } else if on[w] {
                    low[v] = low[v].min(index[w]);
                }
                continue;
            }
            work.pop();
            if let Some(&(u, _)) = work.last() {
                low[u] = low[u].min(low[v]);
            }
            if low[v] == index[v] {
                let mut comp = Vec::new();
                while let Some(w) = stack.pop() {
                    on[w] = false;
                    comp.push(w);
                    if w == v {
                        break;
                    }
                }
                comp.sort_unstable();
                out.push(comp);
            }
        }
    }
    out
}

/// `Some(fault)` naming the first output of `p` that is NaN or infinite at `t`.
fn non_finite(p: &crate::blocks::Ports, t: f64) -> Option<String> {
    let k = p.outputs.iter().position(|v| !v.is_finite())?;
    Some(format!(
        "non_finite_output: {}: output `{}` = {} at t = {t:.3} s (a block must give finite values; the run stops before any other block reads it)",
        p.name,
        p.output_names.get(k).map_or("?", String::as_str),
        p.outputs[k]
    ))
}

/// A controller's outputs per robot (`piston_force`, `piston_target`, `saturated`,
/// `leveling_active`).
const LEVELER_OUTPUTS: usize = 4;

/// The desired orientation \[rad\] of a leveler: constant inputs, not connected to any block.
fn set_leveler_target(b: &mut dyn Block, roll_rad: f64, pitch_rad: f64) {
    let p = b.ports_mut();
    for (name, v) in [
        (payload_leveler::names::TARGET_ROLL, roll_rad),
        (payload_leveler::names::TARGET_PITCH, pitch_rad),
    ] {
        if let Some(k) = p.input_names.iter().position(|n| n == name) {
            p.inputs[k] = v;
        }
    }
}

/// The signals at the current time (borrowed from the simulation).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Row<'a> {
    /// Time \[s\].
    pub time: f64,
    /// Plant outputs.
    pub plant: &'a PlantOutputs,
    /// Controller outputs.
    pub ctrl: &'a [LevelerOutputs],
    /// Motion outputs (commands and the team's progress).
    pub motion: &'a MotionOutputs,
    /// Each robot's static share of the payload's weight \[N\] (the levelers' `load_share`).
    pub shares: &'a [f64],
}

/// A running co-simulation.
pub struct Simulation {
    /// The scenario.
    pub scenario: Scenario,
    diagram: Diagram,
    plant: usize,
    motion: usize,
    /// Per robot: the block of its controller and the first of its four outputs there.
    levelers: Vec<(usize, usize)>,
    exchange: Exchange,
    time: f64,
    steps: u64,
    last_out: PlantOutputs,
    last_ctrl: Vec<LevelerOutputs>,
    last_motion: MotionOutputs,
    /// Time at which all controllers finished start-up \[s\].
    pub startup_done: Option<f64>,
    shares: Vec<f64>,
    /// What the levelers run (robot 1's, the same for every robot).
    controller: String,
    /// The feed-through blocks were stepped for the coming step already (an external
    /// controller read its inputs): `Some(the stop they asked for, if any)`.
    prepared: Option<Option<String>>,
    /// Warnings made while building the blocks.
    warnings: Vec<String>,
    _factory: Factory,
}

/// A block that runs levelsim's own code directly, as metrics.json names it.
const LIBRARY_IN_PROCESS: &str = "levelsim's library, in process";

impl Simulation {
    /// Build all blocks for `scenario` and wire them ([`wiring::closed_loop`]).
    pub fn new(scenario: Scenario, opts: &Options) -> Result<Self, Error> {
        scenario
            .check_route_on_ground()
            .map_err(|message| Error::Scenario {
                source_name: format!("{}: terrain", scenario.name),
                message,
            })?;
        let plant_impl = opts.plant.unwrap_or(scenario.plant_impl);
        let ctrl_impl = opts.controller.unwrap_or(scenario.controller_impl);
        let exchange = opts.exchange.unwrap_or(scenario.exchange);
        let mut factory = Factory::new(opts.fmu_dir.as_deref(), opts.step_timeout.unwrap_or(60.0))?
            .with_isolation(opts.isolate);
        let n = scenario.robots().len();
        let (tr, tp) = (
            scenario.controller.target_roll_deg.to_radians(),
            scenario.controller.target_pitch_deg.to_radians(),
        );
        // one controller for the team (`controller.topology = "team"`), or one per robot
        let team = scenario.controller.serves_team() && !opts.external_controller;
        let mut blocks = vec![factory.motion(&scenario, opts.motion.unwrap_or_default())?];
        if team {
            let mut b = factory.leveler(&scenario, 0, Serves::Team(n), ctrl_impl)?;
            set_leveler_target(b.as_mut(), tr, tp);
            blocks.push(b);
        } else {
            for i in 0..n {
                let mut b: Box<dyn crate::blocks::Block> = if opts.external_controller {
                    Box::new(crate::blocks::leveler_external::ExternalLeveler::new(i))
                } else {
                    factory.leveler(&scenario, i, Serves::Robot, ctrl_impl)?
                };
                set_leveler_target(b.as_mut(), tr, tp);
                blocks.push(b);
            }
        }
        blocks.push(factory.plant(&scenario, plant_impl)?);
        let controller = blocks[1].describe().unwrap_or_default();
        let mut warnings: Vec<String> = blocks.iter().flat_map(|b| b.warnings()).collect();
        warnings.extend(factory.unused_warning());
        let table = if team {
            wiring::closed_loop_team(n, true)
        } else {
            wiring::closed_loop(n, true)
        };
        let mut diagram = Diagram::new(blocks, &table)?;
        diagram.bound_outputs(PLAUSIBLE_OUTPUT);
        let plant = diagram.index("plant").expect("plant block");
        let motion = diagram.index("motion").expect("motion block");
        // where robot i's four controller outputs are: its block, and the first port there
        let levelers = (1..=n)
            .map(|i| {
                if team {
                    let b = diagram
                        .index(wiring::TEAM_CONTROLLER)
                        .expect("team controller");
                    (b, LEVELER_OUTPUTS * (i - 1))
                } else {
                    let b = diagram.index(&wiring::leveler_block(i)).expect("leveler");
                    (b, 0)
                }
            })
            .collect();
        let mut sim = Self {
            last_ctrl: vec![LevelerOutputs::default(); n],
            shares: scenario.load_shares().unwrap_or_else(|_| vec![0.0; n]),
            scenario,
            diagram,
            plant,
            motion,
            levelers,
            exchange,
            time: 0.0,
            steps: 0,
            last_out: PlantOutputs::default(),
            last_motion: MotionOutputs::default(),
            startup_done: None,
            controller,
            prepared: None,
            warnings,
            _factory: factory,
        };
        sim.read_outputs();
        Ok(sim)
    }

    fn read_outputs(&mut self) {
        self.last_out
            .decode(&self.diagram.blocks[self.plant].ports().outputs);
        self.last_motion
            .decode(&self.diagram.blocks[self.motion].ports().outputs);
        for (c, &(b, k)) in self.last_ctrl.iter_mut().zip(&self.levelers) {
            *c = LevelerOutputs::decode(&self.diagram.blocks[b].ports().outputs[k..]);
        }
    }

    /// What the levelers run: the controller's file, standard, topology and isolation (as
    /// metrics.json's `controller` says).
    pub fn controller(&self) -> &str {
        &self.controller
    }

    /// What the plant block runs (metrics.json's `plant`): TransportPlant.fmu's file,
    /// isolation and standard, or the library.
    pub fn plant_description(&self) -> String {
        self.diagram.blocks[self.plant]
            .describe()
            .unwrap_or_else(|| LIBRARY_IN_PROCESS.into())
    }

    /// What the motion block runs (metrics.json's `motion`), as [`Simulation::plant_description`].
    pub fn motion_description(&self) -> String {
        self.diagram.blocks[self.motion]
            .describe()
            .unwrap_or_else(|| LIBRARY_IN_PROCESS.into())
    }

    /// Warnings made while the blocks were built: a scenario's feature the controller FMU
    /// cannot take, an `.fmu` in `--fmu-dir` that no block used.
    pub fn warnings(&self) -> &[String] {
        &self.warnings
    }

    /// Set robot `i`'s (0-based) leveler outputs for the next step, with an external
    /// controller ([`Options::external_controller`]): the piston force \[N\], the length
    /// target \[m\] (for run.csv and the plots; `None`: the measured length), saturated, and
    /// start-up done (the team drives only once every robot's is).
    pub fn set_leveler_outputs(
        &mut self,
        i: usize,
        force: f64,
        target: Option<f64>,
        saturated: bool,
        active: bool,
    ) -> Result<(), Error> {
        let n = self.levelers.len();
        let measured = self.last_out.robots.get(i).map_or(0.0, |r| r.piston_length);
        let (b, _) = self.levelers.get(i).copied().ok_or_else(|| {
            Error::Invalid(format!(
                "robot index {i}: the team has {n} robots (0 to {})",
                n - 1
            ))
        })?;
        let Some(ext) = self.diagram.blocks[b].as_external() else {
            return Err(Error::Invalid(
                "the levelers are a controller's, not set from outside (build the simulation with an external controller)".into(),
            ));
        };
        ext.set(force, target.unwrap_or(measured), saturated, active)?;
        self.read_outputs();
        Ok(())
    }

    /// Robot `i`'s leveler inputs as the next step gives them (by port name: the IMU's
    /// `payload_roll` and `payload_pitch` \[rad\], `piston_length` \[m\], `piston_velocity`
    /// [m/s], the set-points, the preview rates [rad/s] (the motion block stepped once, for
    /// the coming step) and `piston_load` \[N\]). Errors are the motion block's.
    pub fn leveler_inputs(&mut self, i: usize) -> Result<Option<Vec<(String, f64)>>, Error> {
        let Some(&(b, _)) = self.levelers.get(i) else {
            return Ok(None);
        };
        if self.prepared.is_none() {
            // the feed-through blocks (the motion law) at the coming step's time, once: the
            // inputs are then exactly what that step gives the levelers
            let h = self.scenario.step;
            self.prepared = Some(self.diagram.step_feedthrough(self.time, h)?);
        }
        let values = self.diagram.fresh_inputs(b);
        let p = self.diagram.blocks[b].ports();
        // a team controller's ports: the team's, and robot i's own without their prefix
        let own = format!("robot[{}].", i + 1);
        Ok(Some(
            p.input_names
                .iter()
                .zip(values)
                .filter_map(|(n, v)| match n.strip_prefix(&own) {
                    Some(name) => Some((name.to_string(), v)),
                    None if n.starts_with("robot[") => None,
                    None => Some((n.clone(), v)),
                })
                .collect(),
        ))
    }

    /// The diagram (blocks and wiring).
    pub fn diagram(&self) -> &Diagram {
        &self.diagram
    }

    /// Communication steps taken.
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// Current time \[s\].
    pub fn time(&self) -> f64 {
        self.time
    }

    /// Plant outputs at the current time.
    pub fn plant_outputs(&self) -> &PlantOutputs {
        &self.last_out
    }

    /// Motion outputs of the last step.
    pub fn motion_outputs(&self) -> &MotionOutputs {
        &self.last_motion
    }

    /// Controller outputs of the last step.
    pub fn controller_outputs(&self) -> &[LevelerOutputs] {
        &self.last_ctrl
    }

    /// One communication step. `Ok(Some(reason))` if the plant reported a fault.
    pub fn step(&mut self) -> Result<Option<String>, Error> {
        let h = self.scenario.step;
        let fault = match self.prepared.take() {
            Some(Some(stop)) => Some(stop),
            Some(None) => self.diagram.step_rest(self.time, h, self.exchange)?,
            None => self.diagram.step(self.time, h, self.exchange)?,
        };
        self.steps += 1;
        self.time = self.steps as f64 * h;
        self.read_outputs();
        if self.startup_done.is_none() && self.last_ctrl.iter().all(|o| o.active) {
            self.startup_done = Some(self.time);
        }
        Ok(fault)
    }

    /// Step until `t_end` (or a fault).
    pub fn run_until(&mut self, t_end: f64) -> Result<Option<String>, Error> {
        while self.time < t_end - 1e-9 {
            if let Some(f) = self.step()? {
                return Ok(Some(f));
            }
        }
        Ok(None)
    }

    /// Set every leveler's desired payload orientation \[rad\] (the constant inputs
    /// `target_roll`, `target_pitch`, from the scenario's `controller.target_*_deg` until then);
    /// it takes effect from the next step.
    pub fn set_target(&mut self, roll_rad: f64, pitch_rad: f64) -> Result<(), Error> {
        if !(roll_rad.abs() <= std::f64::consts::FRAC_PI_2
            && pitch_rad.abs() <= std::f64::consts::FRAC_PI_2)
        {
            return Err(Error::Invalid(format!(
                "set_target: roll {roll_rad} rad and pitch {pitch_rad} rad must be within [-pi/2, pi/2]"
            )));
        }
        let mut done = Vec::new();
        for &(b, _) in &self.levelers {
            if !done.contains(&b) {
                set_leveler_target(self.diagram.blocks[b].as_mut(), roll_rad, pitch_rad);
                done.push(b);
            }
        }
        Ok(())
    }

    /// Robot `i`'s (0-based) controller outputs by the contract's names (`piston_force`,
    /// `piston_target`, `saturated`, `leveling_active`; Booleans as 0 / 1), whatever the
    /// topology; `None` past the team.
    pub fn leveler_outputs_named(&self, i: usize) -> Option<Vec<(&'static str, f64)>> {
        let &(b, k) = self.levelers.get(i)?;
        let o = &self.diagram.blocks[b].ports().outputs[k..k + LEVELER_OUTPUTS];
        Some(
            payload_leveler::REAL_OUTPUTS
                .iter()
                .chain(&payload_leveler::BOOLEAN_OUTPUTS)
                .copied()
                .zip(o.iter().copied())
                .collect(),
        )
    }

    /// The plant's block (its port names and values).
    pub fn plant_block(&self) -> &dyn crate::blocks::Block {
        self.diagram.blocks[self.plant].as_ref()
    }

    /// The current row.
    pub fn row(&self) -> Row<'_> {
        Row {
            time: self.time,
            plant: &self.last_out,
            ctrl: &self.last_ctrl,
            motion: &self.last_motion,
            shares: &self.shares,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::blocks::Ports;
    use crate::wiring::Endpoint;
    use std::sync::{Arc, Mutex};

    /// A block in Initialization Mode whose one output is `gain * u + offset` of its one
    /// input (declared as depending on it, or not); it counts its updates in `log`.
    struct Affine {
        ports: Ports,
        gain: f64,
        offset: f64,
        declares: bool,
        log: Arc<Mutex<Vec<String>>>,
        exited: bool,
    }

    impl Affine {
        fn boxed(
            name: &str,
            gain: f64,
            offset: f64,
            log: &Arc<Mutex<Vec<String>>>,
        ) -> Box<dyn Block> {
            Box::new(Affine {
                ports: Ports::new(name, vec!["u".into()], vec!["y".into()]),
                gain,
                offset,
                declares: true,
                log: log.clone(),
                exited: false,
            })
        }
    }

    impl Block for Affine {
        fn ports(&self) -> &Ports {
            &self.ports
        }
        fn ports_mut(&mut self) -> &mut Ports {
            &mut self.ports
        }
        fn step(&mut self, _: f64, _: f64) -> Result<Status, Error> {
            assert!(
                self.exited,
                "{}: stepped in Initialization Mode",
                self.ports.name
            );
            Ok(Status::Continue)
        }
        fn initial_dependencies(&self) -> Vec<Option<Vec<usize>>> {
            vec![if self.declares { Some(vec![0]) } else { None }]
        }
        fn update_initial(&mut self) -> Result<(), Error> {
            assert!(!self.exited);
            self.ports.outputs[0] = self.gain * self.ports.inputs[0] + self.offset;
            self.log.lock().unwrap().push(self.ports.name.clone());
            Ok(())
        }
        fn exit_initialization(&mut self) -> Result<(), Error> {
            self.exited = true;
            Ok(())
        }
    }

    fn link(from: &str, to: &str) -> Connection {
        Connection {
            from: Endpoint {
                block: from.into(),
                port: "y".into(),
            },
            to: Endpoint {
                block: to.into(),
                port: "u".into(),
            },
        }
    }

    /// A closed loop's bound on output magnitudes: a block answering 1e300 stops `levelsim
    /// run`'s loop as a fault naming it (before, a plant FMU that did ran on to `"status":
    /// "ok"` with a tilt of 8.1e301 deg); a diagram without the bound (`levelsim simulate`)
    /// takes it.
    #[test]
    fn an_implausible_output_stops_a_bounded_diagram() {
        let log = Arc::new(Mutex::new(Vec::new()));
        let make = || {
            vec![
                Affine::boxed("a", 0.0, 1.0, &log),
                Affine::boxed("b", 0.0, 1e300, &log),
            ]
        };
        let mut d = Diagram::new(make(), &[link("a", "b")]).unwrap();
        assert_eq!(d.step(0.0, 0.1, Exchange::Jacobi).unwrap(), None);
        let mut d = Diagram::new(make(), &[link("a", "b")]).unwrap();
        d.bound_outputs(PLAUSIBLE_OUTPUT);
        let r = d
            .step(0.0, 0.1, Exchange::Jacobi)
            .unwrap()
            .expect("a fault");
        assert!(
            r.starts_with("implausible_output: b: output `y` = 1e300 at t = 0.100 s"),
            "{r}"
        );
        // and 1e12 itself passes
        let mut d = Diagram::new(
            vec![
                Affine::boxed("a", 0.0, 1.0, &log),
                Affine::boxed("b", 0.0, -PLAUSIBLE_OUTPUT, &log),
            ],
            &[link("a", "b")],
        )
        .unwrap();
        d.bound_outputs(PLAUSIBLE_OUTPUT);
        assert_eq!(d.step(0.0, 0.1, Exchange::Jacobi).unwrap(), None);
    }

    #[test]
    fn components_come_after_what_they_reach_without_recursion() {
        // 0 -> 1 -> 2 -> 1, 3 alone; a chain of 200,000 does not overflow the stack
        let comps = strongly_connected(&[vec![1], vec![2], vec![1], vec![]]);
        assert_eq!(comps, vec![vec![1, 2], vec![0], vec![3]]);
        let n = 200_000;
        let chain: Vec<Vec<usize>> = (0..n)
            .map(|i| if i + 1 < n { vec![i + 1] } else { vec![] })
            .collect();
        let comps = strongly_connected(&chain);
        assert_eq!(comps.len(), n);
        assert_eq!(comps[0], vec![n - 1]);
    }

    #[test]
    fn initial_values_go_along_the_declared_dependencies_once() {
        // listed against the flow: c feeds b feeds a; each is computed once its source is

        let log = Arc::new(Mutex::new(Vec::new()));
        let blocks = vec![
            Affine::boxed("a", 1.0, 1.0, &log),
            Affine::boxed("b", 2.0, 1.0, &log),
            Affine::boxed("c", 0.0, 1.0, &log),
        ];
        let d = Diagram::new(blocks, &[link("c", "b"), link("b", "a")]).unwrap();
        assert_eq!(*log.lock().unwrap(), ["c", "b", "a"]);
        assert_eq!(d.block("a").unwrap().ports().outputs[0], 4.0);
        assert_eq!(d.block("a").unwrap().ports().inputs[0], 3.0);
    }

    #[test]
    fn an_algebraic_loop_is_iterated_to_its_fixed_point_or_named() {
        // y_a = y_b + 1, y_b = 0.5 y_a: the fixed point y_a = 2, y_b = 1
        let log = Arc::new(Mutex::new(Vec::new()));
        let blocks = vec![
            Affine::boxed("a", 1.0, 1.0, &log),
            Affine::boxed("b", 0.5, 0.0, &log),
        ];
        let d = Diagram::new(blocks, &[link("a", "b"), link("b", "a")]).unwrap();
        let y = |n: &str| d.block(n).unwrap().ports().outputs[0];
        assert!(
            (y("a") - 2.0).abs() < 1e-11 && (y("b") - 1.0).abs() < 1e-11,
            "{} {}",
            y("a"),
            y("b")
        );
        // y_a = y_b + 1, y_b = y_a + 1: no fixed point; the loop is named
        let blocks = vec![
            Affine::boxed("a", 1.0, 1.0, &log),
            Affine::boxed("b", 1.0, 1.0, &log),
        ];
        let e = Diagram::new(blocks, &[link("a", "b"), link("b", "a")])
            .err()
            .expect("a loop without a fixed point")
            .to_string();
        assert!(e.contains("algebraic loop through a.y, b.y"), "{e}");
        assert!(
            e.contains(&format!(
                "did not settle in {MAX_LOOP_ITERATIONS} iterations"
            )),
            "{e}"
        );
        // the same two blocks declaring nothing close the loop as well (a missing
        // `dependencies` is "on every input")
        let undeclared = |name: &str, gain: f64, offset: f64| -> Box<dyn Block> {
            Box::new(Affine {
                ports: Ports::new(name, vec!["u".into()], vec!["y".into()]),
                gain,
                offset,
                declares: false,
                log: log.clone(),
                exited: false,
            })
        };
        // y_a = 0.5 y_b + 1, y_b = 0.5 y_a: the fixed point y_a = 4/3 (one pass in order and
        // the final refresh, as if they depended on nothing, would give 1.25)
        let (a, b) = (undeclared("a", 0.5, 1.0), undeclared("b", 0.5, 0.0));
        let d = Diagram::new(vec![a, b], &[link("a", "b"), link("b", "a")]).unwrap();
        let y = d.block("a").unwrap().ports().outputs[0];
        assert!((y - 4.0 / 3.0).abs() < 1e-11, "{y}");
        // a loop whose outputs stay NaN settles (the same bits), it is not 'not settling'
        let (a, b) = (undeclared("a", f64::NAN, 0.0), undeclared("b", 1.0, 0.0));
        let d = Diagram::new(vec![a, b], &[link("a", "b"), link("b", "a")]).unwrap();
        assert!(d.block("b").unwrap().ports().outputs[0].is_nan());
    }
}
