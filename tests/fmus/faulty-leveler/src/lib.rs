//! Test FMUs that behave like levelsim's own (same variables, same code) until they fail the
//! way a misbehaving third-party FMU does: [`FaultyLeveler`] (PayloadLeveler's variables and
//! law), [`FaultyPlant`] (TransportPlant's, identifier `TransportPlant`) and [`FaultyMotion`]
//! (TeamMotion's, identifier `TeamMotion`), so that `levelsim run --fmu-dir` takes them for
//! FMUs built elsewhere. The failure is read from the environment at instantiation (the test
//! sets it for the `levelsim` process it starts):
//! `LEVELSIM_FAULTY_MODE` = `error` | `fatal` | `discard` | `hang` | `panic` | `nan` | `huge` |
//! `exit` | `segv` | `abort` | `overflow` | `chdir` | `fork-segv` | `fork-hang` (default: none),
//! `LEVELSIM_FAULTY_AT` = the time \[s\] from which `fmi2DoStep` fails (default 0.5).
//! Unsafe code (allowed in those functions alone): the crash a buggy C FMU makes, and `fork`.
#![deny(unsafe_code)]

use fmu::bytes::{Reader, Writer};
use fmu::{Error, Log, Model, ModelError, ModelMeta, StepOutcome, Store, VarTable};
use payload_leveler::PayloadLeveler;
use std::path::Path;
use team_motion::TeamMotionFmu;
use transport_plant::TransportPlant;

/// A model a faulty FMU is made of: its identifier as the faulty FMU and the output the `nan`
/// and `huge` modes spoil.
pub trait Target: Model {
    /// The faulty FMU's `modelIdentifier`.
    const FAULTY_IDENTIFIER: &'static str;
    /// The Real output that `nan` sets to NaN and `huge` to 1e300.
    const SPOILED_OUTPUT: &'static str;
}

impl Target for PayloadLeveler {
    const FAULTY_IDENTIFIER: &'static str = "FaultyLeveler";
    const SPOILED_OUTPUT: &'static str = payload_leveler::names::PISTON_FORCE;
}

impl Target for TransportPlant {
    const FAULTY_IDENTIFIER: &'static str = "TransportPlant";
    const SPOILED_OUTPUT: &'static str = transport_plant::PAYLOAD_OUTPUTS[0].0;
}

impl Target for TeamMotionFmu {
    const FAULTY_IDENTIFIER: &'static str = "TeamMotion";
    const SPOILED_OUTPUT: &'static str = "robot[1].v";
}

/// PayloadLeveler with a failure.
pub type FaultyLeveler = Faulty<PayloadLeveler>;
/// TransportPlant with a failure (binary `FaultyPlant.so`, identifier `TransportPlant`).
pub type FaultyPlant = Faulty<TransportPlant>;
/// TeamMotion with a failure (binary `FaultyMotion.so`, identifier `TeamMotion`).
pub type FaultyMotion = Faulty<TeamMotionFmu>;

/// How the FMU fails.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Mode {
    /// It does not.
    None,
    /// `fmi2DoStep` returns `fmi2Error`.
    Error,
    /// `fmi2DoStep` returns `fmi2Fatal`.
    Fatal,
    /// `fmi2DoStep` returns `fmi2Discard`.
    Discard,
    /// `fmi2DoStep` never returns.
    Hang,
    /// The model code panics (the layer turns that into `fmi2Error`).
    Panic,
    /// `fmi2DoStep` returns `fmi2OK` with its spoiled output ([`Target::SPOILED_OUTPUT`]) NaN.
    Nan,
    /// As `Nan` with 1e300.
    Huge,
    /// `fmi2DoStep` ends the process with `exit(0)` (as some FMUs do on an error).
    Exit,
    /// `fmi2DoStep` writes through an invalid pointer: the process gets SIGSEGV.
    Segv,
    /// `fmi2DoStep` calls `abort()`: the process gets SIGABRT.
    Abort,
    /// `fmi2DoStep` recurses without end: the stack overflows (SIGSEGV on the guard page,
    /// which Rust's handler turns into SIGABRT).
    Overflow,
    /// `fmi2DoStep` forks a child that sleeps (holding the process' pipes, as a helper
    /// process an FMU starts would), writes the child's pid to `LEVELSIM_FAULTY_DIR/child.pid`
    /// and then crashes (SIGSEGV).
    ForkSegv,
    /// As `ForkSegv`, then hangs.
    ForkHang,
    /// `fmi2DoStep` changes the process' working directory (to `LEVELSIM_FAULTY_DIR`) and
    /// goes on as usual: relative paths of the master's must not follow it.
    Chdir,
}

/// Crash the process the way a buggy C FMU does: a write into the never-mapped first page.
#[allow(unsafe_code)]
fn segfault() -> ! {
    // a non-null address in page 0 (null itself would trip the debug precondition check of
    // `write_volatile` and abort instead)
    let p = std::ptr::null_mut::<u8>().wrapping_add(16);
    // SAFETY: it is not: this is the test FMU's deliberate crash. The address lies in the
    // first page, which Linux never maps (vm.mmap_min_addr), so the write faults at once
    // (SIGSEGV) and nothing after it runs; volatile, so it is not optimised away.
    unsafe { p.write_volatile(1) };
    // not reached; should the write ever land, still end the process
    std::process::abort()
}

/// Recurse with a frame the optimiser cannot drop until the stack overflows.
#[allow(unconditional_recursion)] // the point: it never returns
fn overflow(depth: u64) -> u64 {
    let frame = std::hint::black_box([depth; 64]);
    overflow(frame[7] + 1) + std::hint::black_box(frame[3])
}

/// Fork a child that sleeps for an hour holding every descriptor of this process (its pid in
/// `LEVELSIM_FAULTY_DIR/child.pid`); this process goes on.
#[allow(unsafe_code)]
fn fork_sleeper() {
    unsafe extern "C" {
        fn fork() -> i32;
    }
    // SAFETY: fork() takes no arguments and returns a pid; the child runs only nanosleep
    // (async-signal-safe) until it is killed, so the copy of this multi-threaded process never
    // touches a lock another thread held.
    let pid = unsafe { fork() };
    if pid == 0 {
        loop {
            std::thread::sleep(std::time::Duration::from_secs(3600));
        }
    }
    if let Ok(d) = std::env::var("LEVELSIM_FAULTY_DIR") {
        // (a test FMU's misbehaviour: failure is not reported)
        let _ = std::fs::write(Path::new(&d).join("child.pid"), pid.to_string());
    }
}

/// A model `M` with a failure.
pub struct Faulty<M: Target> {
    inner: M,
    mode: Mode,
    at: f64,
    spoiled: fmu::RealVar,
}

impl<M: Target> Model for Faulty<M> {
    const IDENTIFIER: &'static str = M::FAULTY_IDENTIFIER;
    type Config = M::Config;

    fn config(resources: Option<&Path>) -> Result<M::Config, ModelError> {
        M::config(resources)
    }
    fn meta(c: &M::Config) -> ModelMeta {
        let m = M::meta(c);
        ModelMeta {
            model_name: M::FAULTY_IDENTIFIER.into(),
            description: format!("{} that fails on demand (a test FMU)", M::IDENTIFIER),
            ..m
        }
    }
    fn table(c: &M::Config) -> Result<VarTable, Error> {
        M::table(c)
    }
    fn new(c: &M::Config, t: &VarTable) -> Result<Self, ModelError> {
        let mode = match std::env::var("LEVELSIM_FAULTY_MODE").as_deref() {
            Ok("error") => Mode::Error,
            Ok("fatal") => Mode::Fatal,
            Ok("discard") => Mode::Discard,
            Ok("hang") => Mode::Hang,
            Ok("panic") => Mode::Panic,
            Ok("nan") => Mode::Nan,
            Ok("huge") => Mode::Huge,
            Ok("overflow") => Mode::Overflow,
            Ok("fork-segv") => Mode::ForkSegv,
            Ok("fork-hang") => Mode::ForkHang,
            Ok("exit") => Mode::Exit,
            Ok("segv") => Mode::Segv,
            Ok("abort") => Mode::Abort,
            Ok("chdir") => Mode::Chdir,
            _ => Mode::None,
        };
        let at = std::env::var("LEVELSIM_FAULTY_AT")
            .ok()
            .and_then(|s| s.parse().ok())
            .unwrap_or(0.5);
        let spoiled = t
            .by_name(M::SPOILED_OUTPUT)
            .map(|d| fmu::RealVar(d.vr))
            .ok_or_else(|| ModelError::Error(format!("no {}", M::SPOILED_OUTPUT)))?;
        Ok(Self {
            inner: M::new(c, t)?,
            mode,
            at,
            spoiled,
        })
    }
    fn initialize(&mut self, s: &mut Store, t: f64, log: &mut dyn Log) -> Result<(), ModelError> {
        self.inner.initialize(s, t, log)
    }
    fn do_step(
        &mut self,
        s: &mut Store,
        t: f64,
        h: f64,
        log: &mut dyn Log,
    ) -> Result<StepOutcome, ModelError> {
        if t >= self.at {
            let why = format!("injected failure at t = {t}");
            match self.mode {
                Mode::None => {}
                Mode::Error => return Err(ModelError::Error(why)),
                Mode::Fatal => return Err(ModelError::Fatal(why)),
                Mode::Discard => return Err(ModelError::Discard(why)),
                Mode::Hang => loop {
                    std::thread::sleep(std::time::Duration::from_secs(3600));
                },
                Mode::Panic => panic!("{why}"),
                Mode::Nan | Mode::Huge => {
                    let r = self.inner.do_step(s, t, h, log)?;
                    let v = if self.mode == Mode::Nan {
                        f64::NAN
                    } else {
                        1e300
                    };
                    s.set_real(self.spoiled, v);
                    return Ok(r);
                }
                Mode::Exit => std::process::exit(0),
                Mode::Segv => segfault(),
                Mode::Abort => std::process::abort(),
                Mode::Overflow => {
                    std::hint::black_box(overflow(0));
                }
                Mode::ForkSegv => {
                    fork_sleeper();
                    segfault()
                }
                Mode::ForkHang => {
                    fork_sleeper();
                    loop {
                        std::thread::sleep(std::time::Duration::from_secs(3600));
                    }
                }
                Mode::Chdir => {
                    if let Ok(d) = std::env::var("LEVELSIM_FAULTY_DIR") {
                        // (a test FMU's misbehaviour: failure is not reported)
                        let _ = std::env::set_current_dir(d);
                    }
                }
            }
        }
        self.inner.do_step(s, t, h, log)
    }
    fn save(&self, w: &mut Writer) {
        self.inner.save(w)
    }
    fn restore(&mut self, r: &mut Reader<'_>) -> Result<(), Error> {
        self.inner.restore(r)
    }
}
