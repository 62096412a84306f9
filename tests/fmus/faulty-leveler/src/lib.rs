//! A test FMU that behaves like PayloadLeveler (same variables, same law) until it fails the
//! way a misbehaving third-party FMU does. The failure is read from the environment at
//! instantiation (the test sets it for the `levelsim` process it starts):
//! `LEVELSIM_FAULTY_MODE` = `error` | `fatal` | `discard` | `hang` | `panic` | `nan` | `exit` |
//! `segv` | `abort` (default: none),
//! `LEVELSIM_FAULTY_AT` = the time \[s\] from which `fmi2DoStep` fails (default 0.5).
//! One unsafe block (the `segv` mode's invalid write, allowed there alone): the crash a buggy
//! C FMU makes.
#![deny(unsafe_code)]

use fmu::bytes::{Reader, Writer};
use fmu::{Error, Log, Model, ModelError, ModelMeta, StepOutcome, Store, VarTable};
use payload_leveler::PayloadLeveler;
use std::path::Path;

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
    /// `fmi2DoStep` returns `fmi2OK` with `piston_force` = NaN.
    Nan,
    /// `fmi2DoStep` ends the process with `exit(0)` (as some FMUs do on an error).
    Exit,
    /// `fmi2DoStep` writes through an invalid pointer: the process gets SIGSEGV.
    Segv,
    /// `fmi2DoStep` calls `abort()`: the process gets SIGABRT.
    Abort,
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

/// PayloadLeveler with a failure.
pub struct FaultyLeveler {
    inner: PayloadLeveler,
    mode: Mode,
    at: f64,
    piston_force: fmu::RealVar,
}

impl Model for FaultyLeveler {
    const IDENTIFIER: &'static str = "FaultyLeveler";
    type Config = ();

    fn config(_: Option<&Path>) -> Result<(), ModelError> {
        Ok(())
    }
    fn meta(_: &()) -> ModelMeta {
        ModelMeta {
            model_name: "FaultyLeveler".into(),
            description: "PayloadLeveler that fails on demand (a test FMU)".into(),
            default_step: 0.001,
            default_stop: 10.0,
        }
    }
    fn table(c: &()) -> Result<VarTable, Error> {
        PayloadLeveler::table(c)
    }
    fn new(c: &(), t: &VarTable) -> Result<Self, ModelError> {
        let mode = match std::env::var("LEVELSIM_FAULTY_MODE").as_deref() {
            Ok("error") => Mode::Error,
            Ok("fatal") => Mode::Fatal,
            Ok("discard") => Mode::Discard,
            Ok("hang") => Mode::Hang,
            Ok("panic") => Mode::Panic,
            Ok("nan") => Mode::Nan,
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
        let piston_force = t
            .by_name(payload_leveler::names::PISTON_FORCE)
            .map(|d| fmu::RealVar(d.vr))
            .ok_or_else(|| ModelError::Error("no piston_force".into()))?;
        Ok(Self {
            inner: PayloadLeveler::new(c, t)?,
            mode,
            at,
            piston_force,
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
                Mode::Nan => {
                    let r = self.inner.do_step(s, t, h, log)?;
                    s.set_real(self.piston_force, f64::NAN);
                    return Ok(r);
                }
                Mode::Exit => std::process::exit(0),
                Mode::Segv => segfault(),
                Mode::Abort => std::process::abort(),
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
