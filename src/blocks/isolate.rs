//! Foreign FMUs out of process (`--isolate`): each instance of an FMU taken from `--fmu-dir`
//! runs in a host process of its own (`levelsim fmu-host`, this executable), which loads the FMU
//! with [`fmi2_import`] or [`fmi3_import`] (by its `fmiVersion`) and serves its calls
//! ([`FmuCalls`]) over its stdin and stdout. An `exit()`, a
//! crash (SIGSEGV, SIGABRT, ...) or a hang inside the FMU then ends the host only: the master
//! sees the pipe close (or its watchdog kills the host after `--step-timeout`) and stops the
//! run with a fault naming the instance, the call and the exit status or signal, writing its
//! files as for any fault.
//!
//! # Protocol
//! Frames both ways: a `u32` length (little-endian) and that many bytes. A request is an
//! operation byte ([`op`]) and its arguments; an answer is `0` and the results, or `1` and a
//! message (the call failed; the instance lives on). Numbers are little-endian, lists a `u32`
//! count and the items, strings a list of UTF-8 bytes, Booleans one byte. The host's first
//! frame, unasked, says whether the FMU loaded. One communication step is one request
//! ([`op::EXCHANGE`]: the inputs, `fmi2DoStep`, the outputs) with the value references sent
//! once before ([`op::PREPARE`]).

use super::calls::{Description, FmuCalls, OpenFmu, Standard, StepIo, file_label};
use crate::Error;
use std::io::{BufReader, Read, Write};
use std::path::{Path, PathBuf};
use std::process::{Child, ChildStdin, ChildStdout, Command, Stdio};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

/// The status a host ends with when the FMU calls `exit()` (its exit guard's): no FMU call
/// returns it otherwise.
pub const EXIT_CALLED_STATUS: i32 = 117;

/// Longest frame either side accepts \[bytes\] (a broken or hostile host cannot make the master
/// allocate more): room for the variables of an FMU of 10^5 and more (`levelsim simulate`'s
/// slave description); a host whose answer would be longer answers with an error instead.
pub const MAX_FRAME: usize = 64 << 20;

/// The operations of a request.
pub mod op {
    /// `fmi2Instantiate(name)` (Co-Simulation, not visible, logging off).
    pub const INSTANTIATE: u8 = 1;
    /// `fmi2SetupExperiment(start, stop?)`.
    pub const SETUP: u8 = 2;
    /// `fmi2EnterInitializationMode`.
    pub const ENTER_INIT: u8 = 3;
    /// `fmi2ExitInitializationMode`.
    pub const EXIT_INIT: u8 = 4;
    /// `fmi2SetReal(vrs, values)`.
    pub const SET_REAL: u8 = 5;
    /// `fmi2SetInteger(vrs, values)`.
    pub const SET_INTEGER: u8 = 6;
    /// `fmi2GetReal(vrs)`.
    pub const GET_REAL: u8 = 7;
    /// `fmi2GetBoolean(vrs)`.
    pub const GET_BOOLEAN: u8 = 8;
    /// `fmi2DoStep(t, h)`: answers 1, or 0 if discarded.
    pub const DO_STEP: u8 = 9;
    /// The value references of [`EXCHANGE`]: Real inputs, Boolean inputs, Real outputs,
    /// Boolean outputs.
    pub const PREPARE: u8 = 10;
    /// One step: `t`, `h`, the Real and the Boolean input values; answers 1 (or 0 if
    /// discarded), the Real and the Boolean outputs.
    pub const EXCHANGE: u8 = 11;
    /// `fmi2SetBoolean(vrs, values)`.
    pub const SET_BOOLEAN: u8 = 12;
    /// Why the FMU stopped (after a step that did not complete): answers 0, or 1 and the text.
    pub const TERMINATED: u8 = 13;
    /// The first operation a host hands to its [`super::Extra`] (`levelsim simulate`'s).
    pub const EXTRA: u8 = 64;
}

/// Requests a host serves beyond [`FmuCalls`]' (operations from [`op::EXTRA`] on): given the
/// loaded FMU, the operation and its arguments, write the answer into `enc` (`enc.start(0)`
/// first) or return the failed call's message.
pub trait Extra {
    /// Serve one request.
    fn serve(
        &mut self,
        fmu: &OpenFmu,
        op: u8,
        req: &mut Dec<'_>,
        enc: &mut Enc,
    ) -> Result<(), String>;
}

/// A host with no requests beyond [`FmuCalls`]'.
pub struct NoExtra;

impl Extra for NoExtra {
    fn serve(&mut self, _: &OpenFmu, op: u8, _: &mut Dec<'_>, _: &mut Enc) -> Result<(), String> {
        Err(format!("unknown request {op}"))
    }
}

/// The call a request stands for, in messages, in the words of standard `s`.
fn call_name(op: u8, s: Standard) -> String {
    let f3 = s == Standard::Fmi3;
    let pick = |two: &'static str, three: &'static str| if f3 { three } else { two };
    let name = match op {
        op::INSTANTIATE => pick("Instantiate", "InstantiateCoSimulation"),
        op::SETUP if f3 => return "the experiment's set-up".into(),
        op::SETUP => "SetupExperiment",
        op::ENTER_INIT => "EnterInitializationMode",
        op::EXIT_INIT => "ExitInitializationMode",
        op::SET_REAL => pick("SetReal", "SetFloat64"),
        op::SET_INTEGER => pick("SetInteger", "SetInt32"),
        op::SET_BOOLEAN => "SetBoolean",
        op::GET_REAL => pick("GetReal", "GetFloat64"),
        op::GET_BOOLEAN => "GetBoolean",
        op::DO_STEP | op::EXCHANGE => "DoStep",
        op::PREPARE => return "the host's set-up".into(),
        op::TERMINATED => return "the stop reason".into(),
        _ => return "an unknown call".into(),
    };
    format!("{}{name}", s.prefix())
}

/// Append-only encoder of a frame's payload.
#[derive(Default)]
pub struct Enc(Vec<u8>);

impl Enc {
    /// A new frame: the request's or the answer's first byte `op`.
    pub fn start(&mut self, op: u8) -> &mut Self {
        self.0.clear();
        self.0.extend_from_slice(&[0; 4]);
        self.0.push(op);
        self
    }
    /// A byte.
    pub fn u8(&mut self, v: u8) -> &mut Self {
        self.0.push(v);
        self
    }
    /// A float.
    pub fn f64(&mut self, v: f64) -> &mut Self {
        self.0.extend_from_slice(&v.to_le_bytes());
        self
    }
    /// An integer.
    pub fn u32(&mut self, v: u32) -> &mut Self {
        self.0.extend_from_slice(&v.to_le_bytes());
        self
    }
    /// A signed 64-bit integer.
    pub fn i64(&mut self, v: i64) -> &mut Self {
        self.0.extend_from_slice(&v.to_le_bytes());
        self
    }
    /// An unsigned 64-bit integer.
    pub fn u64(&mut self, v: u64) -> &mut Self {
        self.0.extend_from_slice(&v.to_le_bytes());
        self
    }
    /// A list of integers.
    pub fn u32s(&mut self, v: &[u32]) -> &mut Self {
        self.0.extend_from_slice(&(v.len() as u32).to_le_bytes());
        for x in v {
            self.0.extend_from_slice(&x.to_le_bytes());
        }
        self
    }
    /// A list of signed integers.
    pub fn i32s(&mut self, v: &[i32]) -> &mut Self {
        self.0.extend_from_slice(&(v.len() as u32).to_le_bytes());
        for x in v {
            self.0.extend_from_slice(&x.to_le_bytes());
        }
        self
    }
    /// A list of floats.
    pub fn f64s(&mut self, v: &[f64]) -> &mut Self {
        self.0.extend_from_slice(&(v.len() as u32).to_le_bytes());
        for x in v {
            self.0.extend_from_slice(&x.to_le_bytes());
        }
        self
    }
    /// A list of Booleans.
    pub fn bools(&mut self, v: &[bool]) -> &mut Self {
        self.0.extend_from_slice(&(v.len() as u32).to_le_bytes());
        self.0.extend(v.iter().map(|&b| b as u8));
        self
    }
    /// A string.
    pub fn str(&mut self, s: &str) -> &mut Self {
        self.0.extend_from_slice(&(s.len() as u32).to_le_bytes());
        self.0.extend_from_slice(s.as_bytes());
        self
    }
    /// What follows the operation byte (a test's view of the arguments).
    pub fn payload(&self) -> &[u8] {
        &self.0[5.min(self.0.len())..]
    }
    /// The frame: its length filled in.
    fn frame(&mut self) -> &[u8] {
        let n = (self.0.len() - 4) as u32;
        self.0[..4].copy_from_slice(&n.to_le_bytes());
        &self.0
    }
}

/// Bounds-checked decoder of a frame's payload.
pub struct Dec<'a>(&'a [u8]);

impl<'a> Dec<'a> {
    /// Decode `bytes`.
    pub fn new(bytes: &'a [u8]) -> Self {
        Dec(bytes)
    }
    fn take(&mut self, n: usize) -> Result<&'a [u8], String> {
        if self.0.len() < n {
            return Err(format!(
                "a frame ends early ({} bytes left, {n} needed)",
                self.0.len()
            ));
        }
        let (a, b) = self.0.split_at(n);
        self.0 = b;
        Ok(a)
    }
    /// A byte.
    pub fn u8(&mut self) -> Result<u8, String> {
        Ok(self.take(1)?[0])
    }
    /// An integer.
    pub fn u32(&mut self) -> Result<u32, String> {
        Ok(u32::from_le_bytes(
            self.take(4)?.try_into().expect("4 bytes"),
        ))
    }
    /// A float.
    pub fn f64(&mut self) -> Result<f64, String> {
        Ok(f64::from_le_bytes(
            self.take(8)?.try_into().expect("8 bytes"),
        ))
    }
    /// A signed 64-bit integer.
    pub fn i64(&mut self) -> Result<i64, String> {
        Ok(i64::from_le_bytes(
            self.take(8)?.try_into().expect("8 bytes"),
        ))
    }
    /// An unsigned 64-bit integer.
    pub fn u64(&mut self) -> Result<u64, String> {
        Ok(u64::from_le_bytes(
            self.take(8)?.try_into().expect("8 bytes"),
        ))
    }
    /// A list's length, checked against what is left for items of `item` bytes.
    pub fn count(&mut self, item: usize) -> Result<usize, String> {
        let n = self.u32()? as usize;
        if n.saturating_mul(item) > self.0.len() {
            return Err(format!("a list of {n} items is longer than its frame"));
        }
        Ok(n)
    }
    /// A list of integers.
    pub fn u32s(&mut self) -> Result<Vec<u32>, String> {
        let n = self.count(4)?;
        (0..n).map(|_| self.u32()).collect()
    }
    /// A list of signed integers.
    pub fn i32s(&mut self) -> Result<Vec<i32>, String> {
        let n = self.count(4)?;
        (0..n).map(|_| self.u32().map(|v| v as i32)).collect()
    }
    /// A list of floats into `out` (as long).
    pub fn f64s_into(&mut self, out: &mut [f64]) -> Result<(), String> {
        let n = self.count(8)?;
        if n != out.len() {
            return Err(format!("{n} values where {} were asked for", out.len()));
        }
        for o in out {
            *o = self.f64()?;
        }
        Ok(())
    }
    /// A list of floats.
    pub fn f64s(&mut self) -> Result<Vec<f64>, String> {
        let n = self.count(8)?;
        (0..n).map(|_| self.f64()).collect()
    }
    /// A list of Booleans into `out` (as long).
    pub fn bools_into(&mut self, out: &mut [bool]) -> Result<(), String> {
        let n = self.count(1)?;
        if n != out.len() {
            return Err(format!("{n} flags where {} were asked for", out.len()));
        }
        for (o, b) in out.iter_mut().zip(self.take(n)?) {
            *o = *b != 0;
        }
        Ok(())
    }
    /// A list of Booleans.
    pub fn bools(&mut self) -> Result<Vec<bool>, String> {
        let n = self.count(1)?;
        Ok(self.take(n)?.iter().map(|b| *b != 0).collect())
    }
    /// A string (invalid UTF-8 replaced).
    pub fn str(&mut self) -> Result<String, String> {
        let n = self.count(1)?;
        Ok(String::from_utf8_lossy(self.take(n)?).into_owned())
    }
}

/// Read one frame into `buf`; `Ok(false)` at a clean end of the stream (before a frame).
fn read_frame(r: &mut impl Read, buf: &mut Vec<u8>) -> std::io::Result<bool> {
    let mut len = [0u8; 4];
    match r.read_exact(&mut len) {
        Ok(()) => {}
        Err(e) if e.kind() == std::io::ErrorKind::UnexpectedEof => return Ok(false),
        Err(e) => return Err(e),
    }
    let n = u32::from_le_bytes(len) as usize;
    if n > MAX_FRAME {
        return Err(std::io::Error::new(
            std::io::ErrorKind::InvalidData,
            format!("a frame of {n} bytes (at most {MAX_FRAME})"),
        ));
    }
    buf.resize(n, 0);
    r.read_exact(buf)?;
    Ok(true)
}

// ---------------------------------------------------------------------------------------------
// The host (`levelsim fmu-host FMU DIR`)

/// Serve one FMU (the `.fmu` at `fmu`, unpacked by the parent in `unpacked`) on stdin and
/// stdout until stdin closes. What the FMU prints goes to stderr; an `exit()` from it ends the
/// host with [`EXIT_CALLED_STATUS`]; the host dies with its parent.
pub fn host(fmu: &Path, unpacked: &Path, extra: &mut dyn Extra) -> Result<(), Error> {
    let _guard = fmi2_import::ExitGuard::arm_with(EXIT_CALLED_STATUS);
    // best effort: only Linux has a parent-death signal
    let _ = fmi2_import::host::die_with_parent();
    let io_err = |e| Error::io(Path::new("<fmu-host stdout>"), e);
    let mut out = std::io::BufWriter::new(fmi2_import::host::protect_stdout().map_err(io_err)?);
    let mut input = BufReader::new(std::io::stdin().lock());
    let mut enc = Enc::default();
    fn send(enc: &mut Enc, out: &mut std::io::BufWriter<std::fs::File>) -> std::io::Result<()> {
        if enc.0.len() - 4 > MAX_FRAME {
            let n = enc.0.len() - 4;
            enc.start(1).str(&format!(
                "the answer is {n} bytes, above the {MAX_FRAME} a frame may have (load the FMU in process: --no-isolate)"
            ));
        }
        out.write_all(enc.frame())?;
        out.flush()
    }
    let fmu = match OpenFmu::open_unpacked(fmu, unpacked) {
        Ok(f) => {
            enc.start(0);
            send(&mut enc, &mut out).map_err(io_err)?;
            f
        }
        Err(e) => {
            enc.start(1).str(&e.to_string());
            return send(&mut enc, &mut out).map_err(io_err);
        }
    };
    let mut state = HostState {
        fmu,
        inst: None,
        io: StepIo::default(),
        reals: Vec::new(),
        flags: Vec::new(),
    };
    let mut req = Vec::new();
    while read_frame(&mut input, &mut req).map_err(|e| Error::io(Path::new("<stdin>"), e))? {
        let served = match req.first() {
            Some(&o) if o >= op::EXTRA => extra.serve(&state.fmu, o, &mut Dec(&req[1..]), &mut enc),
            _ => state.serve(&req, &mut enc),
        };
        if let Err(msg) = served {
            enc.start(1).str(&msg);
        }
        send(&mut enc, &mut out).map_err(io_err)?;
    }
    // fmi2FreeInstance before the library goes
    drop(state);
    Ok(())
}

/// The host's FMU, its instance and the prepared step.
struct HostState {
    fmu: OpenFmu,
    inst: Option<Box<dyn FmuCalls>>,
    io: StepIo,
    reals: Vec<f64>,
    flags: Vec<bool>,
}

impl HostState {
    /// Answer `req` in `enc` (an `Err` is the failed call's message).
    fn serve(&mut self, req: &[u8], enc: &mut Enc) -> Result<(), String> {
        let mut d = Dec(req);
        let opc = d.u8()?;
        let std = self.fmu.standard();
        if opc == op::INSTANTIATE {
            let name = d.str()?;
            self.inst = Some(self.fmu.instantiate_raw(&name).map_err(|e| e.to_string())?);
            enc.start(0);
            return Ok(());
        }
        let inst = self.inst.as_mut().ok_or_else(|| {
            format!(
                "{} before {}",
                call_name(opc, std),
                call_name(op::INSTANTIATE, std)
            )
        })?;
        let e = |e: Error| e.to_string();
        match opc {
            op::SETUP => {
                let start = d.f64()?;
                let has_stop = d.u8()? != 0;
                let stop = d.f64()?;
                inst.setup_experiment(start, has_stop.then_some(stop))
                    .map_err(e)?;
                enc.start(0);
            }
            op::ENTER_INIT => {
                inst.enter_initialization_mode().map_err(e)?;
                enc.start(0);
            }
            op::EXIT_INIT => {
                inst.exit_initialization_mode().map_err(e)?;
                enc.start(0);
            }
            op::SET_REAL => {
                let vrs = d.u32s()?;
                let v = d.f64s()?;
                check_len(vrs.len(), v.len())?;
                inst.set_real(&vrs, &v).map_err(e)?;
                enc.start(0);
            }
            op::SET_INTEGER => {
                let vrs = d.u32s()?;
                let v = d.i32s()?;
                check_len(vrs.len(), v.len())?;
                inst.set_integer(&vrs, &v).map_err(e)?;
                enc.start(0);
            }
            op::SET_BOOLEAN => {
                let vrs = d.u32s()?;
                let v = d.bools()?;
                check_len(vrs.len(), v.len())?;
                inst.set_boolean(&vrs, &v).map_err(e)?;
                enc.start(0);
            }
            op::TERMINATED => match inst.terminated_reason() {
                Some(why) => {
                    enc.start(0).u8(1).str(&why);
                }
                None => {
                    enc.start(0).u8(0);
                }
            },
            op::GET_REAL => {
                let vrs = d.u32s()?;
                let mut v = vec![0.0; vrs.len()];
                inst.get_real(&vrs, &mut v).map_err(e)?;
                enc.start(0).f64s(&v);
            }
            op::GET_BOOLEAN => {
                let vrs = d.u32s()?;
                let mut v = vec![false; vrs.len()];
                inst.get_boolean(&vrs, &mut v).map_err(e)?;
                enc.start(0).bools(&v);
            }
            op::DO_STEP => {
                let (t, h) = (d.f64()?, d.f64()?);
                let ok = inst.do_step(t, h).map_err(e)?;
                enc.start(0).u8(ok as u8);
            }
            op::PREPARE => {
                self.io = StepIo {
                    inputs: d.u32s()?,
                    switches: d.u32s()?,
                    reals: d.u32s()?,
                    flags: d.u32s()?,
                };
                self.reals = vec![0.0; self.io.reals.len()];
                self.flags = vec![false; self.io.flags.len()];
                enc.start(0);
            }
            op::EXCHANGE => {
                let (t, h) = (d.f64()?, d.f64()?);
                let v = d.f64s()?;
                check_len(self.io.inputs.len(), v.len())?;
                let b = d.bools()?;
                check_len(self.io.switches.len(), b.len())?;
                let ok = inst
                    .exchange(&self.io, t, h, &v, &b, &mut self.reals, &mut self.flags)
                    .map_err(e)?;
                enc.start(0)
                    .u8(ok as u8)
                    .f64s(&self.reals)
                    .bools(&self.flags);
            }
            other => return Err(format!("unknown request {other}")),
        }
        Ok(())
    }
}

fn check_len(vrs: usize, values: usize) -> Result<(), String> {
    if vrs == values {
        Ok(())
    } else {
        Err(format!(
            "{vrs} value references but {values} values in a request"
        ))
    }
}

// ---------------------------------------------------------------------------------------------
// The master's side

/// One foreign FMU to run isolated: the `.fmu`, its description (read without loading its
/// binary) and the folder it is unpacked to once for all its hosts (removed with this, also
/// when a host was killed).
pub struct HostedFmu {
    /// The `.fmu`.
    pub path: PathBuf,
    /// Its description (FMI 2.0 or 3.0).
    pub description: Description,
    /// The host program (`<exe> fmu-host`).
    pub exe: PathBuf,
    /// Longest one call may take before the host is killed.
    pub timeout: Duration,
    unpacked: tempfile::TempDir,
}

impl HostedFmu {
    /// Read `path`'s description and unpack it (nothing of it is loaded here); its hosts run
    /// `exe fmu-host` (default: this executable) and each call gets `timeout`.
    pub fn new(path: &Path, exe: Option<&Path>, timeout: Duration) -> Result<Self, Error> {
        let description = Description::read(path)?;
        let unpacked = tempfile::Builder::new()
            .prefix("levelsim-fmu-")
            .tempdir()
            .map_err(|e| Error::io(&std::env::temp_dir(), e))?;
        fmi2_import::unpack(path, unpacked.path())?;
        let exe = match exe {
            Some(e) => e.to_path_buf(),
            None => std::env::current_exe().map_err(|e| Error::io(Path::new("levelsim"), e))?,
        };
        Ok(Self {
            path: path.to_path_buf(),
            description,
            exe,
            timeout,
            unpacked,
        })
    }

    /// The model identifier.
    pub fn identifier(&self) -> &str {
        self.description.identifier()
    }
}

/// `PYTHONPATH` for a host: the active virtual environment's site-packages (`VIRTUAL_ENV`)
/// before the caller's own `PYTHONPATH`; `None` outside a virtual environment.
fn python_path() -> Option<std::ffi::OsString> {
    let venv = PathBuf::from(std::env::var_os("VIRTUAL_ENV")?);
    let mut site: Vec<PathBuf> = std::fs::read_dir(venv.join("lib"))
        .ok()?
        .flatten()
        .map(|e| e.path().join("site-packages"))
        .filter(|p| p.is_dir())
        .collect();
    site.sort();
    if let Some(old) = std::env::var_os("PYTHONPATH") {
        site.extend(std::env::split_paths(&old));
    }
    std::env::join_paths(site).ok()
}

/// What the master and a host's watchdog share.
struct Watch {
    child: Mutex<Child>,
    /// The host's pid, also its process group's id (it leads a group of its own, with the
    /// processes its FMU forks).
    group: u32,
    /// How the host ended, once seen (by the watchdog or a reader).
    status: Mutex<Option<std::process::ExitStatus>>,
    /// Nanoseconds since `base` (+ 1) at which the pending request was sent; 0 = none pending.
    busy_since: AtomicU64,
    base: Instant,
    /// The watchdog killed the host (a call took longer than the timeout).
    killed: AtomicBool,
    /// Ends the watchdog.
    stop: AtomicBool,
}

/// One FMU instance in a host process: [`FmuCalls`] over the pipe, every call under the
/// watchdog. After the host died or hung every call fails with the same fault.
pub struct Remote {
    name: String,
    standard: Standard,
    what: String,
    timeout: Duration,
    to: Option<ChildStdin>,
    from: BufReader<ChildStdout>,
    watch: Arc<Watch>,
    dog: Option<std::thread::JoinHandle<()>>,
    enc: Enc,
    buf: Vec<u8>,
    dead: Option<String>,
    /// The Real and Boolean inputs, the Real and Boolean outputs [`op::PREPARE`] announced.
    prepared: (usize, usize, usize, usize),
}

impl Remote {
    /// Start a host for `fmu` (the instance to be named `name`) and wait for it to load the
    /// FMU; nothing is instantiated yet.
    pub fn connect(fmu: &HostedFmu, name: &str) -> Result<Self, Error> {
        use std::os::unix::process::CommandExt;
        let mut cmd = Command::new(&fmu.exe);
        if let Some(p) = python_path() {
            // an FMU written in Python (pythonfmu) imports its packages from the active
            // virtual environment, as it would in a Python master started there
            cmd.env("PYTHONPATH", p);
        }
        let mut child = cmd
            .arg("fmu-host")
            .arg(&fmu.path)
            .arg(fmu.unpacked.path())
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .stderr(Stdio::inherit())
            // its own process group: a Ctrl-C at the terminal reaches the master only, which
            // ends the run and then its hosts
            .process_group(0)
            .spawn()
            .map_err(|e| {
                Error::Invalid(format!(
                    "{name}: cannot start the FMU host {} fmu-host: {e}",
                    fmu.exe.display()
                ))
            })?;
        let to = child.stdin.take();
        let from = BufReader::new(child.stdout.take().expect("piped stdout"));
        let watch = Arc::new(Watch {
            group: child.id(),
            status: Mutex::new(None),
            child: Mutex::new(child),
            busy_since: AtomicU64::new(0),
            base: Instant::now(),
            killed: AtomicBool::new(false),
            stop: AtomicBool::new(false),
        });
        let dog = {
            let w = Arc::clone(&watch);
            let limit = fmu.timeout;
            // checks 20 times per timeout, at most every 50 ms, at least every 1 ms
            let period = (limit / 20).clamp(Duration::from_millis(1), Duration::from_millis(50));
            std::thread::Builder::new()
                .name(format!("watch-{name}"))
                .spawn(move || watchdog(&w, limit, period))
                .map_err(|e| Error::Invalid(format!("{name}: cannot start its watchdog: {e}")))?
        };
        let standard = fmu.description.standard();
        let mut r = Self {
            name: name.to_string(),
            standard,
            what: format!(
                "{} from {}, {standard}, isolated",
                fmu.identifier(),
                file_label(&fmu.path)
            ),
            timeout: fmu.timeout,
            to,
            from,
            watch,
            dog: Some(dog),
            enc: Enc::default(),
            buf: Vec::new(),
            dead: None,
            prepared: (0, 0, 0, 0),
        };
        // the host's unasked first frame: the FMU loaded (or why not)
        r.round_trip("loading the FMU", false)?;
        Ok(r)
    }

    /// Start a host for `fmu` and instantiate it there as `name`.
    pub fn start(fmu: &HostedFmu, name: &str) -> Result<Self, Error> {
        let mut r = Self::connect(fmu, name)?;
        r.enc.start(op::INSTANTIATE).str(name);
        r.call_op(op::INSTANTIATE)?;
        Ok(r)
    }

    /// One request of an [`Extra`] (`op` >= [`op::EXTRA`]), its arguments written by `args`,
    /// named `call` in a fault: the answer's payload.
    pub fn request(
        &mut self,
        op: u8,
        call: &str,
        args: impl FnOnce(&mut Enc),
    ) -> Result<Dec<'_>, Error> {
        args(self.enc.start(op));
        self.call(call)?;
        Ok(self.ok_payload())
    }

    /// A malformed answer to `call` (an [`Extra`]'s): the host is ended, the fault returned.
    pub fn malformed(&mut self, call: &str, e: String) -> Error {
        self.bad(call, e)
    }

    /// Send the request in `enc` and read the answer into `buf`; `Ok(())` if the call
    /// succeeded, its message if it failed, the fault if the host died or hung.
    fn call(&mut self, call: &str) -> Result<(), Error> {
        self.round_trip(call, true)
    }

    /// [`Remote::call`] of the request `op` (named by it).
    fn call_op(&mut self, op: u8) -> Result<(), Error> {
        let c = call_name(op, self.standard);
        self.call(&c)
    }

    /// [`Remote::call`]; without `send` only the answer is read (the host's first frame).
    fn round_trip(&mut self, call: &str, send: bool) -> Result<(), Error> {
        if let Some(f) = &self.dead {
            return Err(Error::Invalid(f.clone()));
        }
        let now = self.watch.base.elapsed().as_nanos() as u64 + 1;
        self.watch.busy_since.store(now, Ordering::SeqCst);
        let r = (|| {
            if send {
                let to = self
                    .to
                    .as_mut()
                    .ok_or_else(|| std::io::Error::new(std::io::ErrorKind::BrokenPipe, "closed"))?;
                to.write_all(self.enc.frame())?;
            }
            if read_frame(&mut self.from, &mut self.buf)? {
                Ok(())
            } else {
                Err(std::io::Error::new(
                    std::io::ErrorKind::UnexpectedEof,
                    "the host closed its output",
                ))
            }
        })();
        self.watch.busy_since.store(0, Ordering::SeqCst);
        match r {
            Ok(()) => match self.buf.first().copied() {
                Some(0) => Ok(()),
                Some(1) => {
                    let msg = Dec(&self.buf[1..])
                        .str()
                        .unwrap_or_else(|e| format!("(unreadable message: {e})"));
                    Err(Error::Invalid(msg))
                }
                _ => Err(self.die(call, "it answered with a malformed frame".into())),
            },
            Err(e) => {
                let why = self.ended(&e);
                Err(self.die(call, why))
            }
        }
    }

    /// Mark the host dead with a fault about `call` and `why`; the error to return.
    fn die(&mut self, call: &str, why: String) -> Error {
        let f = format!("{} ({}): {call}: {why}", self.name, self.what);
        self.dead = Some(f.clone());
        // a host that is still there (a malformed answer) is not talked to again
        self.watch.end_group();
        Error::Invalid(f)
    }

    /// Why the pipe failed: the watchdog's kill, or how the host ended.
    fn ended(&self, e: &std::io::Error) -> String {
        if self.watch.killed.load(Ordering::SeqCst) {
            return format!(
                "did not return within {} s (the FMU hangs; its host process was killed)",
                self.timeout.as_secs_f64()
            );
        }
        // the host closed the pipe as it ended (or the watchdog saw it end): wait (briefly)
        // for its status
        let deadline = Instant::now() + Duration::from_secs(2);
        loop {
            let st = match self.watch.exited() {
                Some(st) => st,
                None => return format!("the pipe to its host failed: {e}"),
            };
            match st {
                Ok(Some(s)) => return describe_exit(s),
                Ok(None) if Instant::now() < deadline => {
                    std::thread::sleep(Duration::from_millis(2))
                }
                _ => return format!("the pipe to its host failed ({e}); the host was killed"),
            }
        }
    }

    fn ok_payload(&self) -> Dec<'_> {
        Dec(&self.buf[1..])
    }

    /// A malformed answer to `call`.
    fn bad(&mut self, call: &str, e: String) -> Error {
        self.die(call, format!("its answer is malformed: {e}"))
    }
}

/// How a host ended, in words.
fn describe_exit(s: std::process::ExitStatus) -> String {
    use std::os::unix::process::ExitStatusExt;
    if let Some(sig) = s.signal() {
        let name = match sig {
            4 => "SIGILL",
            6 => "SIGABRT: the FMU aborted",
            7 => "SIGBUS",
            8 => "SIGFPE",
            9 => "SIGKILL",
            11 => "SIGSEGV: the FMU crashed",
            15 => "SIGTERM",
            _ => "a signal",
        };
        format!("its host process was killed by signal {sig} ({name})")
    } else {
        match s.code() {
            Some(EXIT_CALLED_STATUS) => {
                "the FMU called exit() (its host process ended)".to_string()
            }
            Some(c) => format!("its host process exited with status {c} before answering"),
            None => format!("its host process ended ({s})"),
        }
    }
}

impl Watch {
    /// The host's exit status if it has ended (`Ok(None)`: it runs); `None` if the lock is
    /// poisoned. A host seen ended is collected only after the rest of its group (what its
    /// FMU forked) was killed: until then its pid, the group's id, cannot be reused.
    fn exited(&self) -> Option<std::io::Result<Option<std::process::ExitStatus>>> {
        let mut status = self.status.lock().ok()?;
        if let Some(s) = *status {
            return Some(Ok(Some(s)));
        }
        let mut child = self.child.lock().ok()?;
        if fmi2_import::host::has_ended(self.group) {
            // (none left in the group is no error)
            let _ = fmi2_import::host::kill_group(self.group);
        }
        let r = child.try_wait();
        if let Ok(Some(s)) = r {
            *status = Some(s);
        }
        Some(r)
    }

    /// Kill the host and every process in its group (what its FMU forked), unless the host
    /// was collected already (its group was ended then).
    fn end_group(&self) {
        let Ok(status) = self.status.lock() else {
            return;
        };
        if status.is_some() {
            return;
        }
        if let Ok(mut c) = self.child.lock() {
            // the group first, while the host (alive or a zombie) keeps its id reserved
            let _ = fmi2_import::host::kill_group(self.group);
            let _ = c.kill();
        }
    }
}

/// While a request is pending (checked every `period`): if it has been for longer than
/// `limit`, kill the host's process group (the host and what its FMU forked); if the host has
/// ended (a crash), kill the rest of its group, whose processes hold its pipe open, so that the
/// master's read ends at once.
fn watchdog(w: &Watch, limit: Duration, period: Duration) {
    let limit_ns = limit.as_nanos() as u64;
    while !w.stop.load(Ordering::SeqCst) {
        let since = w.busy_since.load(Ordering::SeqCst);
        if since != 0 {
            let now = w.base.elapsed().as_nanos() as u64 + 1;
            if now.saturating_sub(since) > limit_ns {
                w.killed.store(true, Ordering::SeqCst);
                w.end_group();
                return;
            }
            if let Some(Ok(Some(_))) = w.exited() {
                w.end_group();
                return;
            }
        }
        std::thread::park_timeout(period);
    }
}

impl Drop for Remote {
    fn drop(&mut self) {
        // closing stdin ends the host's loop: it frees the instance and exits
        drop(self.to.take());
        let deadline = Instant::now() + self.timeout.min(Duration::from_secs(5));
        loop {
            match self.watch.exited() {
                Some(Ok(None)) if Instant::now() < deadline => {
                    std::thread::sleep(Duration::from_millis(1))
                }
                Some(Ok(None)) => {
                    self.watch.end_group();
                    if let Ok(mut c) = self.watch.child.lock() {
                        let _ = c.wait();
                    }
                    break;
                }
                _ => break,
            }
        }
        // no process the FMU forked outlives its host (`exited` ended the group before it
        // collected the host)
        self.watch.stop.store(true, Ordering::SeqCst);
        if let Some(d) = self.dog.take() {
            d.thread().unpark();
            let _ = d.join();
        }
    }
}

impl FmuCalls for Remote {
    fn standard(&self) -> Standard {
        self.standard
    }
    fn setup_experiment(&mut self, start: f64, stop: Option<f64>) -> Result<(), Error> {
        self.enc
            .start(op::SETUP)
            .f64(start)
            .u8(stop.is_some() as u8)
            .f64(stop.unwrap_or(0.0));
        self.call_op(op::SETUP)
    }
    fn enter_initialization_mode(&mut self) -> Result<(), Error> {
        self.enc.start(op::ENTER_INIT);
        self.call_op(op::ENTER_INIT)
    }
    fn exit_initialization_mode(&mut self) -> Result<(), Error> {
        self.enc.start(op::EXIT_INIT);
        self.call_op(op::EXIT_INIT)
    }
    fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> Result<(), Error> {
        self.enc.start(op::SET_REAL).u32s(vrs).f64s(values);
        self.call_op(op::SET_REAL)
    }
    fn set_integer(&mut self, vrs: &[u32], values: &[i32]) -> Result<(), Error> {
        self.enc.start(op::SET_INTEGER).u32s(vrs).i32s(values);
        self.call_op(op::SET_INTEGER)
    }
    fn get_real(&mut self, vrs: &[u32], out: &mut [f64]) -> Result<(), Error> {
        self.enc.start(op::GET_REAL).u32s(vrs);
        self.call_op(op::GET_REAL)?;
        let r = self.ok_payload().f64s_into(out);
        r.map_err(|e| self.bad(&call_name(op::GET_REAL, self.standard), e))
    }
    fn get_boolean(&mut self, vrs: &[u32], out: &mut [bool]) -> Result<(), Error> {
        self.enc.start(op::GET_BOOLEAN).u32s(vrs);
        self.call_op(op::GET_BOOLEAN)?;
        let r = self.ok_payload().bools_into(out);
        r.map_err(|e| self.bad(&call_name(op::GET_BOOLEAN, self.standard), e))
    }
    fn do_step(&mut self, t: f64, h: f64) -> Result<bool, Error> {
        self.enc.start(op::DO_STEP).f64(t).f64(h);
        let call = format!("{} at t = {t}", call_name(op::DO_STEP, self.standard));
        self.call(&call)?;
        let r = self.ok_payload().u8();
        r.map(|b| b != 0).map_err(|e| self.bad(&call, e))
    }
    fn set_boolean(&mut self, vrs: &[u32], values: &[bool]) -> Result<(), Error> {
        self.enc.start(op::SET_BOOLEAN).u32s(vrs).bools(values);
        self.call_op(op::SET_BOOLEAN)
    }
    fn terminated_reason(&mut self) -> Option<String> {
        self.enc.start(op::TERMINATED);
        self.call_op(op::TERMINATED).ok()?;
        let mut d = self.ok_payload();
        match d.u8() {
            Ok(1) => d.str().ok(),
            _ => None,
        }
    }
    fn prepare(&mut self, io: &StepIo) -> Result<(), Error> {
        self.enc
            .start(op::PREPARE)
            .u32s(&io.inputs)
            .u32s(&io.switches)
            .u32s(&io.reals)
            .u32s(&io.flags);
        self.call_op(op::PREPARE)?;
        self.prepared = (
            io.inputs.len(),
            io.switches.len(),
            io.reals.len(),
            io.flags.len(),
        );
        Ok(())
    }
    fn exchange(
        &mut self,
        io: &StepIo,
        t: f64,
        h: f64,
        inputs: &[f64],
        switches: &[bool],
        reals: &mut [f64],
        flags: &mut [bool],
    ) -> Result<bool, Error> {
        assert_eq!(
            self.prepared,
            (
                io.inputs.len(),
                io.switches.len(),
                io.reals.len(),
                io.flags.len()
            ),
            "exchange: prepare the step's value references first"
        );
        self.enc
            .start(op::EXCHANGE)
            .f64(t)
            .f64(h)
            .f64s(inputs)
            .bools(switches);
        // the step's calls: fmi2SetReal, fmi2SetBoolean, fmi2DoStep, fmi2GetReal,
        // fmi2GetBoolean
        let p = self.standard.prefix();
        let call = format!(
            "{} at t = {t} (one request with its {p}Set* and {p}Get*)",
            call_name(op::DO_STEP, self.standard),
        );
        self.call(&call)?;
        let mut d = self.ok_payload();
        let r = d.u8().and_then(|ok| {
            if ok == 0 {
                return Ok(false);
            }
            d.f64s_into(reals)?;
            d.bools_into(flags)?;
            Ok(true)
        });
        r.map_err(|e| self.bad(&call, e))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn frames_round_trip_and_malformed_ones_are_refused() {
        let mut e = Enc::default();
        e.start(op::SET_REAL)
            .u32s(&[3, 7])
            .f64s(&[1.5, f64::NAN])
            .bools(&[true, false])
            .str("robot1");
        let mut r = std::io::Cursor::new(e.frame().to_vec());
        let mut buf = Vec::new();
        assert!(read_frame(&mut r, &mut buf).unwrap());
        let mut d = Dec(&buf);
        assert_eq!(d.u8().unwrap(), op::SET_REAL);
        assert_eq!(d.u32s().unwrap(), [3, 7]);
        let v = d.f64s().unwrap();
        assert!(v[0] == 1.5 && v[1].is_nan());
        let mut f = [false; 2];
        d.bools_into(&mut f).unwrap();
        assert_eq!(f, [true, false]);
        assert_eq!(d.str().unwrap(), "robot1");
        // the stream's clean end
        assert!(!read_frame(&mut r, &mut buf).unwrap());
        // a frame longer than MAX_FRAME is refused before anything is allocated
        let mut big = std::io::Cursor::new(((MAX_FRAME + 1) as u32).to_le_bytes().to_vec());
        let err = read_frame(&mut big, &mut buf).unwrap_err();
        assert_eq!(err.kind(), std::io::ErrorKind::InvalidData);
        // a list longer than its frame, a frame cut short, the wrong number of outputs
        let huge = u32::MAX.to_le_bytes();
        assert!(
            Dec(&huge)
                .u32s()
                .unwrap_err()
                .contains("longer than its frame")
        );
        assert!(Dec(&[1, 0]).u32().unwrap_err().contains("ends early"));
        let mut e = Enc::default();
        e.start(0).f64s(&[1.0, 2.0, 3.0]);
        let mut out = [0.0; 2];
        let msg = Dec(&e.frame()[5..]).f64s_into(&mut out).unwrap_err();
        assert!(msg.contains("3 values where 2 were asked for"), "{msg}");
    }

    #[test]
    fn a_host_that_ends_is_described_by_its_signal_or_status() {
        use std::os::unix::process::ExitStatusExt;
        let s = |raw| describe_exit(std::process::ExitStatus::from_raw(raw));
        assert!(s(11).contains("signal 11 (SIGSEGV"), "{}", s(11));
        assert!(s(6).contains("signal 6 (SIGABRT"));
        assert!(s(EXIT_CALLED_STATUS << 8).contains("called exit()"));
        assert!(s(3 << 8).contains("exited with status 3"));
    }
}
