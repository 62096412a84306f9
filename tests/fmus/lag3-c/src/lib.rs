//! Lag3, an FMI 3.0 Co-Simulation test FMU written in C (`lag3.c`, against hand-written minimal
//! FMI 3 declarations): `dx/dt = (u - x) / tau`, stepped exactly for `u` held over the step,
//! `x(t + h) = u + (x - u) exp(-h / tau)`, `x(0) = x0`; `n` counts the steps (UInt32) and
//! `x32` is `x` as a Float32. Tests package [`LIBRARY`] and [`MODEL_DESCRIPTION`] into
//! Lag3.fmu (`binaries/x86_64-linux/Lag3.so`).
#![forbid(unsafe_code)]

/// The compiled binary (`$OUT_DIR/Lag3.so`).
pub const LIBRARY: &str = env!("LAG3_SO");

/// Its `modelDescription.xml`.
pub const MODEL_DESCRIPTION: &str = include_str!("../modelDescription.xml");

/// Ramp3 (`ramp3.c`): `y[k] = (k + 1) t` for `k < n` (an array output sized by the structural
/// parameter `n`, start 3), `flags = [steps odd, t >= 0.25]` (a Boolean array of fixed size 2),
/// `steps` (Int32); the step that reaches `stop_at` (start 0.35 s) sets `terminateSimulation`.
/// It defines only the functions levelsim's importer resolves (not all that fmpy resolves).
pub const RAMP3_LIBRARY: &str = env!("RAMP3_SO");

/// Ramp3's `modelDescription.xml`.
pub const RAMP3_MODEL_DESCRIPTION: &str = include_str!("../ramp3.xml");
/// Relay64 (`relay64.c`): `y = u + k` after step `k` (Int64) and `yy = uu` (UInt64), for
/// integers a double cannot hold.
pub const RELAY64_LIBRARY: &str = env!("RELAY64_SO");
/// Relay64's `modelDescription.xml`.
pub const RELAY64_MODEL_DESCRIPTION: &str = include_str!("../relay64.xml");

/// TeamPlane (`teamplane.c`): a centralised team leveler for up to 8 robots (the paper's plane
/// law with the team's centroid computed inside, one start-up for all, a load term and a PID
/// per piston), with its own names and units: inputs `roll`, `pitch` \[rad\], `z{i}` \[mm\],
/// `zdot{i}` \[mm/s\], `load{i}` \[N\]; outputs `F{i}` \[N\], `zref{i}` \[mm\], `sat{i}`,
/// `ready` (one flag for the team); parameters `n` (Int32), `px{i}`, `py{i}` \[m\], `share{i}`,
/// `bias{i}` \[N\], `kp`, `ki`, `kd`, `fmax`, `gain`, `mean`, `stroke`, `period`, `ramp`,
/// `kload`, `max_err`.
pub const TEAMPLANE_LIBRARY: &str = env!("TEAMPLANE_SO");

/// Robots TeamPlane can serve.
pub const TEAMPLANE_MAX_ROBOTS: usize = 8;

/// TeamPlane's `modelDescription.xml` (FMI 3.0), its per-robot variables written for robots
/// 1 to [`TEAMPLANE_MAX_ROBOTS`] (value references `100 + 10 (i - 1) + slot`, as `teamplane.c`).
pub fn teamplane_model_description() -> String {
    let mut v = String::new();
    let mut outputs = Vec::new();
    let f64var = |v: &mut String,
                  name: &str,
                  vr: u32,
                  causality: &str,
                  start: Option<f64>,
                  what: &str| {
        let (variability, start) = match (causality, start) {
            ("parameter", Some(s)) => ("fixed", format!(" start=\"{s}\"")),
            ("input", _) => ("continuous", " start=\"0\"".to_string()),
            _ => ("continuous", " initial=\"calculated\"".to_string()),
        };
        v.push_str(&format!(
            "    <Float64 name=\"{name}\" valueReference=\"{vr}\" causality=\"{causality}\" variability=\"{variability}\"{start} description=\"{what}\"/>\n"
        ));
    };
    v.push_str("    <Float64 name=\"time\" valueReference=\"0\" causality=\"independent\" variability=\"continuous\"/>\n");
    v.push_str("    <Int32 name=\"n\" valueReference=\"1\" causality=\"parameter\" variability=\"fixed\" start=\"3\" min=\"1\" max=\"8\" description=\"robots in the team\"/>\n");
    f64var(&mut v, "roll", 2, "input", None, "payload roll [rad]");
    f64var(&mut v, "pitch", 3, "input", None, "payload pitch [rad]");
    v.push_str("    <Boolean name=\"ready\" valueReference=\"4\" causality=\"output\" variability=\"discrete\" initial=\"calculated\" description=\"start-up done (the team's)\"/>\n");
    outputs.push(4);
    for (vr, name, start, what) in [
        (5, "kp", 4000.0, "PID proportional gain [N/m]"),
        (6, "ki", 20000.0, "PID integral gain [N/(m s)]"),
        (7, "kd", 200.0, "PID derivative gain [N s/m]"),
        (8, "fmax", 200.0, "force limit [N]"),
        (9, "gain", 1.0, "plane law gain [1]"),
        (10, "mean", 0.125, "working length [m]"),
        (11, "stroke", 0.25, "stroke [m]"),
        (12, "period", 0.02, "update period [s]"),
        (13, "ramp", 0.05, "start-up rate [m/s]"),
        (14, "kload", 0.0, "load term gain [m/(N s)]"),
        (
            15,
            "max_err",
            0.0,
            "largest tilt error per update [rad] (0: no limit)",
        ),
    ] {
        f64var(&mut v, name, vr, "parameter", Some(start), what);
    }
    for i in 1..=TEAMPLANE_MAX_ROBOTS {
        let b = 100 + 10 * (i as u32 - 1);
        f64var(
            &mut v,
            &format!("z{i}"),
            b,
            "input",
            None,
            "piston length [mm]",
        );
        f64var(
            &mut v,
            &format!("zdot{i}"),
            b + 1,
            "input",
            None,
            "piston velocity [mm/s]",
        );
        f64var(
            &mut v,
            &format!("load{i}"),
            b + 2,
            "input",
            None,
            "piston load [N]",
        );
        f64var(
            &mut v,
            &format!("F{i}"),
            b + 3,
            "output",
            None,
            "piston force [N]",
        );
        f64var(
            &mut v,
            &format!("zref{i}"),
            b + 4,
            "output",
            None,
            "length target [mm]",
        );
        v.push_str(&format!(
            "    <Boolean name=\"sat{i}\" valueReference=\"{}\" causality=\"output\" variability=\"discrete\" initial=\"calculated\" description=\"target clamped\"/>\n",
            b + 5
        ));
        f64var(
            &mut v,
            &format!("px{i}"),
            b + 6,
            "parameter",
            Some(0.0),
            "support forward [m]",
        );
        f64var(
            &mut v,
            &format!("py{i}"),
            b + 7,
            "parameter",
            Some(0.0),
            "support left [m]",
        );
        f64var(
            &mut v,
            &format!("share{i}"),
            b + 8,
            "parameter",
            Some(0.0),
            "load share [N]",
        );
        f64var(
            &mut v,
            &format!("bias{i}"),
            b + 9,
            "parameter",
            Some(0.0),
            "force bias [N]",
        );
        outputs.extend([b + 3, b + 4, b + 5]);
    }
    let structure: String = outputs
        .iter()
        .map(|vr| format!("    <Output valueReference=\"{vr}\"/>\n"))
        .chain(
            outputs
                .iter()
                .map(|vr| format!("    <InitialUnknown valueReference=\"{vr}\"/>\n")),
        )
        .collect();
    format!(
        "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<fmiModelDescription fmiVersion=\"3.0\" modelName=\"TeamPlane\" instantiationToken=\"{{teamplane-levelsim-test}}\" description=\"a centralised team leveler (a test FMU)\" generationTool=\"levelsim tests/fmus/lag3-c\" variableNamingConvention=\"flat\">\n  <CoSimulation modelIdentifier=\"TeamPlane\" canHandleVariableCommunicationStepSize=\"true\" hasEventMode=\"false\"/>\n  <ModelVariables>\n{v}  </ModelVariables>\n  <ModelStructure>\n{structure}  </ModelStructure>\n</fmiModelDescription>\n"
    )
}
