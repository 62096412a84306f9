//! The controller contract: what levelsim exchanges with a controller FMU (one instance per
//! robot), by levelsim's names (PayloadLeveler's variables), which of them a foreign FMU must
//! have and what levelsim does without the others. [`bind`] checks an FMU's description against
//! the whole contract at once, through the scenario's `controller.map` (names and linear
//! conversions), and refuses it with every missing or mistyped signal listed beside the FMU's
//! own variables; what it accepts is a [`Binding`]: value references, conversions and the
//! fallbacks of what is missing (with a warning where the scenario asks for a feature the FMU
//! cannot take).

use super::calls::Description;
use crate::Error;
use crate::scenario::SignalMap;
use modeldescription::{Causality, VarType};
use payload_leveler::names;
use std::collections::BTreeMap;
use std::path::Path;

/// What a signal is to the controller.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Role {
    /// An input of the FMU (levelsim sets it every step).
    Input,
    /// An output of the FMU (levelsim reads it every step).
    Output,
    /// A parameter (set once, before initialisation).
    Parameter,
}

/// One signal of the contract.
#[derive(Debug, Clone, Copy)]
pub struct Signal {
    /// levelsim's name (PayloadLeveler's variable).
    pub name: &'static str,
    /// Input, output or parameter.
    pub role: Role,
    /// Real, or Boolean (`saturated`, `leveling_active`) or Integer (`mode`).
    pub ty: VarType,
    /// The unit of levelsim's value (SI; "" for none).
    pub unit: &'static str,
    /// A foreign FMU must have it.
    pub required: bool,
    /// What levelsim does when the FMU lacks it.
    pub without: &'static str,
}

const fn sig(
    name: &'static str,
    role: Role,
    ty: VarType,
    unit: &'static str,
    required: bool,
    without: &'static str,
) -> Signal {
    Signal {
        name,
        role,
        ty,
        unit,
        required,
        without,
    }
}

const NOT_SET: &str = "not set (the FMU's own value stands)";

/// An optional Real parameter levelsim sets from the scenario, unit `unit`.
const fn param(name: &'static str, unit: &'static str) -> Signal {
    sig(name, Role::Parameter, VarType::Real, unit, false, NOT_SET)
}

/// The whole contract, in the order of the leveler block's ports (inputs, Real outputs,
/// Boolean outputs), then the parameters levelsim sets from the scenario.
pub static CONTRACT: [Signal; 35] = [
    sig(
        names::PAYLOAD_ROLL,
        Role::Input,
        VarType::Real,
        "rad",
        true,
        "-",
    ),
    sig(
        names::PAYLOAD_PITCH,
        Role::Input,
        VarType::Real,
        "rad",
        true,
        "-",
    ),
    sig(
        names::PISTON_LENGTH,
        Role::Input,
        VarType::Real,
        "m",
        false,
        "not sent",
    ),
    sig(
        names::PISTON_VELOCITY,
        Role::Input,
        VarType::Real,
        "m/s",
        false,
        "not sent",
    ),
    sig(
        names::TARGET_ROLL,
        Role::Input,
        VarType::Real,
        "rad",
        false,
        "not sent: a set-point other than level is refused",
    ),
    sig(
        names::TARGET_PITCH,
        Role::Input,
        VarType::Real,
        "rad",
        false,
        "not sent: a set-point other than level is refused",
    ),
    sig(
        names::PREVIEW_ROLL_RATE,
        Role::Input,
        VarType::Real,
        "rad/s",
        false,
        "not sent: the controller runs on feedback alone (a warning when controller.preview is on)",
    ),
    sig(
        names::PREVIEW_PITCH_RATE,
        Role::Input,
        VarType::Real,
        "rad/s",
        false,
        "not sent (as preview_roll_rate)",
    ),
    sig(
        names::PISTON_LOAD,
        Role::Input,
        VarType::Real,
        "N",
        false,
        "not sent: no load sharing (a warning for teams of more than three, whose load term is on)",
    ),
    sig(
        names::PISTON_FORCE,
        Role::Output,
        VarType::Real,
        "N",
        true,
        "-",
    ),
    sig(
        names::PISTON_TARGET,
        Role::Output,
        VarType::Real,
        "m",
        false,
        "the measured piston_length (run.csv and the plots then show no tracking error)",
    ),
    sig(
        names::SATURATED,
        Role::Output,
        VarType::Boolean,
        "",
        false,
        "false (saturated_s counts nothing)",
    ),
    sig(
        names::LEVELING_ACTIVE,
        Role::Output,
        VarType::Boolean,
        "",
        false,
        "true from the start: the team still waits `settle` seconds and for a level payload (settle_tolerance_deg) before it drives",
    ),
    param("robot_x", "m"),
    param("robot_y", "m"),
    param("centroid_x", "m"),
    param("centroid_y", "m"),
    param("stroke", "m"),
    param("mean_length", "m"),
    param("kp", "N/m"),
    param("ki", "N/(m s)"),
    param("kd", "N s/m"),
    param("force_max", "N"),
    param("force_bias", "N"),
    param("leveling_gain", ""),
    param("update_period", "s"),
    param("startup_rate", "m/s"),
    param("max_tilt_error", "rad"),
    param("preview_gain", ""),
    param("load_share", "N"),
    param("load_gain", "m/(N s)"),
    param("load_offset_max", "m"),
    sig(
        "mode",
        Role::Parameter,
        VarType::Integer,
        "",
        false,
        NOT_SET,
    ),
    // the pistons' speed limit (the plant's `robot.piston_max_speed`): for a controller that
    // plans with it (TeamLeveler); PayloadLeveler has no such parameter
    param("piston_max_speed", "m/s"),
    // how far ahead in time the preview rate is (`controller.preview_lead`): for a controller
    // that keeps the announcements until they are due (TeamLeveler)
    param("preview_lead", "s"),
];

/// The signals each robot has its own of when one controller instance serves the whole team
/// (`topology = "team"`): its piston's, its outputs, its place and its share. The others
/// (the IMU's roll and pitch, the set-points, the preview, the gains) are the team's, one
/// variable for all.
pub const PER_ROBOT: [&str; 11] = [
    names::PISTON_LENGTH,
    names::PISTON_VELOCITY,
    names::PISTON_LOAD,
    names::PISTON_FORCE,
    names::PISTON_TARGET,
    names::SATURATED,
    names::LEVELING_ACTIVE,
    "robot_x",
    "robot_y",
    "force_bias",
    "load_share",
];

/// The parameters a controller may plan with beyond PayloadLeveler's
/// ([`super::params::planning_parameters`]): set when the FMU has a Real parameter by the name
/// (or the map's); a variable of the name that is not one is left alone.
pub const PLANNING: [&str; 2] = ["piston_max_speed", "preview_lead"];

/// The block name of robot `i`'s (1-based) controller, one instance per robot.
pub fn leveler_block(i: usize) -> String {
    format!("robot{i}")
}

/// The block name of a team controller (`controller.topology = "team"`): its per-robot ports
/// are `robot[i].NAME` ([`PER_ROBOT`]), the shared ones the contract's names.
pub const TEAM_CONTROLLER: &str = "controller";

/// `topology = "team"` only: an optional Integer parameter levelsim sets to the team's size.
pub const ROBOTS: &str = "robots";

/// In a team controller's variable name, the robot's number (1-based): `F{i}` is `F1`, `F2`, ...
pub const ROBOT_NUMBER: &str = "{i}";

/// True if `name` is one of the contract's signals (a key `controller.map` may have).
pub fn is_signal(name: &str) -> bool {
    CONTRACT.iter().any(|s| s.name == name)
}

/// True if each robot has its own `name` under `topology = "team"` ([`PER_ROBOT`]).
pub fn is_per_robot(name: &str) -> bool {
    PER_ROBOT.contains(&name)
}

/// The contract's names, for messages.
pub fn signal_names() -> Vec<&'static str> {
    CONTRACT.iter().map(|s| s.name).collect()
}

/// How many robots one controller instance serves.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Serves {
    /// One robot (`topology = "robot"`): ports by the contract's names.
    Robot,
    /// The whole team of this many (`topology = "team"`): the shared signals once, the
    /// [`PER_ROBOT`] ones as `robot[i].NAME` (1-based).
    Team(usize),
}

/// One port of a controller block: the contract's signal, whose robot (`None`: the
/// instance's own robot, or the team's shared signal) and the port's name.
#[derive(Debug, Clone)]
pub struct Port {
    /// The contract's signal.
    pub signal: &'static Signal,
    /// 0-based robot within the team (`Serves::Team`); `None` otherwise.
    pub robot: Option<usize>,
    /// The block's port name (`piston_force`, or `robot[2].piston_force` for a team).
    pub name: String,
}

/// A controller block's ports: inputs, then outputs (per robot: Real outputs, then Boolean ones).
#[derive(Debug, Clone)]
pub struct Layout {
    /// Input ports.
    pub inputs: Vec<Port>,
    /// Output ports; robot `k`'s four are `outputs[4 k .. 4 k + 4]`.
    pub outputs: Vec<Port>,
}

impl Layout {
    /// The ports of an instance that serves `serves`. For one robot they are
    /// [`super::leveler_ports`]'s; for a team the shared inputs come first, then each
    /// robot's, and each robot's four outputs in the same order as one robot's.
    pub fn new(serves: Serves) -> Self {
        let of = |role: Role| CONTRACT.iter().filter(move |s| s.role == role);
        match serves {
            Serves::Robot => Self {
                inputs: of(Role::Input)
                    .map(|s| Port {
                        signal: s,
                        robot: None,
                        name: s.name.into(),
                    })
                    .collect(),
                outputs: of(Role::Output)
                    .map(|s| Port {
                        signal: s,
                        robot: None,
                        name: s.name.into(),
                    })
                    .collect(),
            },
            Serves::Team(n) => {
                let port = |s: &'static Signal, k: usize| Port {
                    signal: s,
                    robot: Some(k),
                    name: transport_plant::robot_var(k + 1, s.name),
                };
                let mut inputs: Vec<Port> = of(Role::Input)
                    .filter(|s| !is_per_robot(s.name))
                    .map(|s| Port {
                        signal: s,
                        robot: None,
                        name: s.name.into(),
                    })
                    .collect();
                let mut outputs = Vec::new();
                for k in 0..n {
                    inputs.extend(
                        of(Role::Input)
                            .filter(|s| is_per_robot(s.name))
                            .map(|s| port(s, k)),
                    );
                    outputs.extend(of(Role::Output).map(|s| port(s, k)));
                }
                Self { inputs, outputs }
            }
        }
    }

    /// Port names.
    pub fn names(ports: &[Port]) -> Vec<String> {
        ports.iter().map(|p| p.name.clone()).collect()
    }
}

/// A signal bound to one of the FMU's variables: FMU value = levelsim's x `scale` + `offset`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bound {
    /// The variable's value reference.
    pub vr: u32,
    /// FMU units per levelsim unit.
    pub scale: f64,
    /// In the FMU's units.
    pub offset: f64,
}

impl Bound {
    /// levelsim's value in the FMU's units.
    pub fn to_fmu(&self, x: f64) -> f64 {
        if self.scale == 1.0 && self.offset == 0.0 {
            // no conversion: the value itself (-0.0 stays -0.0, NaN its payload)
            return x;
        }
        x * self.scale + self.offset
    }
    /// The FMU's value in levelsim's units.
    pub fn from_fmu(&self, y: f64) -> f64 {
        if self.scale == 1.0 && self.offset == 0.0 {
            return y;
        }
        (y - self.offset) / self.scale
    }
}

/// A parameter levelsim sets: its name, whose value (`None`: the instance's robot's, or for a
/// team robot 1's, the same for every robot) and the variable.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BoundParameter {
    /// levelsim's name (as [`super::params::leveler_parameters`] gives it; `mode`; [`ROBOTS`]).
    pub name: &'static str,
    /// 0-based robot within the team.
    pub robot: Option<usize>,
    /// The FMU's variable.
    pub bound: Bound,
}

/// An FMU's description bound to the contract, port by port of a [`Layout`].
#[derive(Debug, Clone)]
pub struct Binding {
    /// The ports.
    pub layout: Layout,
    /// Per input port: its variable, if the FMU has it.
    pub inputs: Vec<Option<Bound>>,
    /// Per output port: its variable, if the FMU has it (a Boolean's scale is 1, offset 0).
    pub outputs: Vec<Option<Bound>>,
    /// Per input and output port: the FMU's variable name (`None`: the FMU lacks it).
    pub input_names: Vec<Option<String>>,
    /// See `input_names`.
    pub output_names: Vec<Option<String>>,
    /// levelsim's parameters the FMU has.
    pub parameters: Vec<BoundParameter>,
    /// `controller.parameters`: the FMU's own, resolved (value reference, type).
    pub own: Vec<(u32, VarType, f64)>,
    /// Optional signals the FMU lacks (levelsim's names, each once).
    pub missing: Vec<&'static str>,
}

impl Binding {
    /// The input port of `name` for `robot` (as [`Port::robot`]), if the block has it.
    pub fn input_port(&self, name: &str, robot: Option<usize>) -> Option<usize> {
        self.layout
            .inputs
            .iter()
            .position(|p| p.signal.name == name && p.robot == robot)
    }
}

/// An FMU variable, for the check and the message.
#[derive(Debug, Clone)]
pub struct Var {
    /// Name.
    pub name: String,
    /// Causality (FMI 2 words; an FMI 3 structural parameter is a parameter).
    pub causality: Causality,
    /// Type (FMI 3 Float64 is Real, Int32 Integer; `None`: another type, or an array).
    pub ty: Option<VarType>,
    /// Value reference.
    pub vr: u32,
}

fn causality_word(c: Causality) -> &'static str {
    match c {
        Causality::Parameter => "parameter",
        Causality::CalculatedParameter => "calculatedParameter",
        Causality::Input => "input",
        Causality::Output => "output",
        Causality::Local => "local",
        Causality::Independent => "independent",
    }
}

fn type_word(t: Option<VarType>) -> &'static str {
    match t {
        Some(VarType::Real) => "Real",
        Some(VarType::Integer) => "Integer",
        Some(VarType::Boolean) => "Boolean",
        Some(VarType::String) => "String",
        Some(VarType::Enumeration) => "Enumeration",
        None => "another type",
    }
}

fn role_causality(r: Role) -> Causality {
    match r {
        Role::Input => Causality::Input,
        Role::Output => Causality::Output,
        Role::Parameter => Causality::Parameter,
    }
}

/// The `robots` parameter of a team controller, as a signal (for [`bind`]'s checks).
static ROBOTS_SIGNAL: Signal = sig(
    ROBOTS,
    Role::Parameter,
    VarType::Integer,
    "",
    false,
    NOT_SET,
);

/// A signal the instance has: the contract's, whose robot, and its port (input or output,
/// index; `None`: a parameter).
type Wanted = (&'static Signal, Option<usize>, Option<(bool, usize)>);

/// Bind `md` (the FMU at `file`) to the contract through `map`, with the FMU's own
/// `parameters`, for an instance that serves `serves`: every FMU alike, levelsim's own
/// PayloadLeveler too (which has every signal). `Err` lists every missing required signal
/// (for a team: of every robot), every mistyped one, every conversion that does not fit its
/// signal, every map entry or parameter that names nothing and every name template that does
/// not fit the topology, beside the FMU's variables.
pub fn bind(
    md: &Description,
    file: &Path,
    map: &BTreeMap<String, SignalMap>,
    parameters: &BTreeMap<String, f64>,
    serves: Serves,
) -> Result<Binding, Error> {
    let team = matches!(serves, Serves::Team(_));
    for ours in map.keys() {
        if !(is_signal(ours) || (team && ours == ROBOTS)) {
            return Err(Error::Invalid(format!(
                "controller.map.{ours}: not one of levelsim's controller signals ({}{})",
                signal_names().join(", "),
                if team { ", robots" } else { "" }
            )));
        }
    }
    let vars = md.variables_list();
    let find = |n: &str| vars.iter().find(|v| v.name == n);
    let mut problems = Vec::new();
    let layout = Layout::new(serves);
    let mut binding = Binding {
        inputs: vec![None; layout.inputs.len()],
        outputs: vec![None; layout.outputs.len()],
        input_names: vec![None; layout.inputs.len()],
        output_names: vec![None; layout.outputs.len()],
        parameters: Vec::new(),
        own: Vec::new(),
        missing: Vec::new(),
        layout: layout.clone(),
    };
    // every signal the instance has, with its robot (the ports, then the parameters)
    let mut wanted: Vec<Wanted> = Vec::new();
    for (k, p) in layout.inputs.iter().enumerate() {
        wanted.push((p.signal, p.robot, Some((true, k))));
    }
    for (k, p) in layout.outputs.iter().enumerate() {
        wanted.push((p.signal, p.robot, Some((false, k))));
    }
    for s in CONTRACT.iter().filter(|s| s.role == Role::Parameter) {
        match serves {
            Serves::Team(n) if is_per_robot(s.name) => {
                wanted.extend((0..n).map(|k| (s, Some(k), None)));
            }
            _ => wanted.push((s, None, None)),
        }
    }
    if team {
        wanted.push((&ROBOTS_SIGNAL, None, None));
    }
    let mut template_checked: Vec<&str> = Vec::new();
    // signals whose template does not fit: reported once, their ports not looked up
    let mut misfit: Vec<&str> = Vec::new();
    for (s, robot, port) in wanted {
        let (template, scale, offset) = match map.get(s.name) {
            Some(m) => m
                .resolve()
                .map_err(|e| Error::Invalid(format!("controller.map.{}: {e}", s.name)))?,
            None if team && is_per_robot(s.name) => {
                (format!("robot[{ROBOT_NUMBER}].{}", s.name), 1.0, 0.0)
            }
            None => (s.name.to_string(), 1.0, 0.0),
        };
        // the name template fits the topology (checked once per signal)
        if !template_checked.contains(&s.name) {
            template_checked.push(s.name);
            let numbered = template.contains(ROBOT_NUMBER);
            let problem = match serves {
                Serves::Robot if numbered => Some(format!(
                    "controller.map.{}: `{template}` has the robot's number {ROBOT_NUMBER}, which only topology = \"team\" fills in",
                    s.name
                )),
                Serves::Team(_) if !is_per_robot(s.name) && numbered => Some(format!(
                    "controller.map.{}: `{template}` has the robot's number {ROBOT_NUMBER}, but `{}` is the team's one signal, not each robot's",
                    s.name, s.name
                )),
                // several robots may read one Boolean output (a team-wide flag), never write one input or
                // take one force or target
                Serves::Team(n)
                    if n > 1
                        && is_per_robot(s.name)
                        && !(s.role == Role::Output && s.ty == VarType::Boolean)
                        && !numbered =>
                {
                    Some(format!(
                        "controller.map.{}: `{template}` has no robot's number {ROBOT_NUMBER}: every robot would set the FMU's one variable (e.g. `{}{ROBOT_NUMBER}`)",
                        s.name, template
                    ))
                }
                _ => None,
            };
            if let Some(p) = problem {
                problems.push(p);
                misfit.push(s.name);
            }
        }
        if misfit.contains(&s.name) {
            continue;
        }
        let fmu_name = match robot {
            Some(k) => template.replace(ROBOT_NUMBER, &(k + 1).to_string()),
            None => template.clone(),
        };
        let mapped = if fmu_name == s.name {
            String::new()
        } else {
            format!(" (mapped to `{fmu_name}`)")
        };
        let want = format!(
            "{} {} `{}`{}{mapped}{}",
            if s.required { "required" } else { "optional" },
            match s.role {
                Role::Input => "input",
                Role::Output => "output",
                Role::Parameter => "parameter",
            },
            s.name,
            robot.map_or(String::new(), |k| format!(" of robot {}", k + 1)),
            if s.unit.is_empty() {
                format!(", {}", type_word(Some(s.ty)))
            } else {
                format!(", {} [{}]", type_word(Some(s.ty)), s.unit)
            }
        );
        let Some(v) = find(&fmu_name) else {
            if s.required || map.contains_key(s.name) {
                problems.push(format!("{want}: no such variable"));
            } else if !binding.missing.contains(&s.name) {
                binding.missing.push(s.name);
            }
            continue;
        };
        let causality_ok = v.causality == role_causality(s.role)
            || (s.role == Role::Parameter && v.causality == Causality::Input);
        // a variable of a planning parameter's name that is something else (an FMU's own
        // Integer or output of that name, from before these were levelsim's): not set, no
        // refusal, unless the map names it
        if (!causality_ok || v.ty != Some(s.ty))
            && PLANNING.contains(&s.name)
            && !map.contains_key(s.name)
        {
            if !binding.missing.contains(&s.name) {
                binding.missing.push(s.name);
            }
            continue;
        }
        if !causality_ok || v.ty != Some(s.ty) {
            problems.push(format!(
                "{want}: `{}` is a {} {}",
                v.name,
                causality_word(v.causality),
                type_word(v.ty)
            ));
            continue;
        }
        if s.ty != VarType::Real && (scale != 1.0 || offset != 0.0) {
            problems.push(format!(
                "{want}: a {} takes no scale or offset",
                type_word(Some(s.ty))
            ));
            continue;
        }
        // a named unit only where it converts levelsim's: degrees from radians, millimetres
        // from metres (in the numerator)
        match map.get(s.name).and_then(SignalMap::unit) {
            Some("deg") if !s.unit.starts_with("rad") => {
                problems.push(format!(
                    "{want}: unit = \"deg\" converts radians; this signal is in [{}] (give scale = NUMBER)",
                    s.unit
                ));
                continue;
            }
            Some("mm") if !(s.unit == "m" || s.unit.starts_with("m/")) => {
                problems.push(format!(
                    "{want}: unit = \"mm\" converts metres; this signal is in [{}] (give scale = NUMBER)",
                    s.unit
                ));
                continue;
            }
            _ => {}
        }
        let b = Bound {
            vr: v.vr,
            scale,
            offset,
        };
        match port {
            Some((true, k)) => {
                binding.inputs[k] = Some(b);
                binding.input_names[k] = Some(fmu_name);
            }
            Some((false, k)) => {
                binding.outputs[k] = Some(b);
                binding.output_names[k] = Some(fmu_name);
            }
            None => binding.parameters.push(BoundParameter {
                name: s.name,
                robot,
                bound: b,
            }),
        }
    }
    for (name, value) in parameters {
        match find(name) {
            Some(v)
                if matches!(v.causality, Causality::Parameter | Causality::Input)
                    && matches!(
                        v.ty,
                        Some(VarType::Real | VarType::Integer | VarType::Boolean)
                    ) =>
            {
                binding.own.push((v.vr, v.ty.expect("matched"), *value));
            }
            Some(v) => problems.push(format!(
                "controller.parameters.{name}: `{name}` is a {} {} (a Real, Integer or Boolean parameter is needed)",
                causality_word(v.causality),
                type_word(v.ty)
            )),
            None => problems.push(format!("controller.parameters.{name}: no such variable")),
        }
    }
    if problems.is_empty() {
        return Ok(binding);
    }
    let list = |c: &[Causality]| {
        let v: Vec<String> = vars
            .iter()
            .filter(|v| c.contains(&v.causality))
            .map(|v| format!("{} ({})", v.name, type_word(v.ty)))
            .collect();
        if v.is_empty() {
            "none".to_string()
        } else {
            v.join(", ")
        }
    };
    Err(Error::Invalid(format!(
        "{} ({}): {} does not meet levelsim's controller contract (docs/controller.md{}):\n  - {}\n  its inputs: {}\n  its outputs: {}\n  its parameters: {}\n  map levelsim's names to the FMU's with controller.map (`[controller.map]`, e.g. payload_roll = \"roll\" or payload_roll = {{ name = \"roll_deg\", unit = \"deg\" }}{})",
        crate::blocks::calls::file_label(file),
        md.standard(),
        md.identifier(),
        match serves {
            Serves::Robot => String::new(),
            Serves::Team(n) => format!("; topology = \"team\", {n} robots"),
        },
        problems.join("\n  - "),
        list(&[Causality::Input]),
        list(&[Causality::Output]),
        list(&[Causality::Parameter, Causality::CalculatedParameter]),
        if team {
            "; for a team, each robot's signals by a name with its number, piston_force = \"F{i}\""
        } else {
            ""
        }
    )))
}

#[cfg(test)]
mod tests {
    use super::*;

    const N_IN: usize = payload_leveler::INPUTS.len();

    #[test]
    fn the_contract_is_the_leveler_blocks_ports_then_its_parameters() {
        let names: Vec<&str> = CONTRACT.iter().map(|s| s.name).collect();
        assert_eq!(&names[..N_IN], &payload_leveler::INPUTS[..]);
        assert_eq!(&names[N_IN..N_IN + 2], &payload_leveler::REAL_OUTPUTS[..]);
        assert_eq!(
            &names[N_IN + 2..N_IN + 4],
            &payload_leveler::BOOLEAN_OUTPUTS[..]
        );
        // the parameters levelsim sets are the contract's
        let s = crate::scenario::Scenario::load("heightmap").unwrap();
        let (params, _) = crate::blocks::params::leveler_parameters(&s, 0);
        let extra = crate::blocks::params::planning_parameters(&s);
        let want: Vec<&str> = params
            .iter()
            .map(|p| p.0)
            .chain(["mode"])
            .chain(extra.iter().map(|p| p.0))
            .collect();
        assert_eq!(&names[N_IN + 4..], &want[..]);
        for s in &CONTRACT {
            assert_eq!(s.required, s.without == "-", "{}", s.name);
        }
    }

    /// docs/controller.md's table is this contract, row for row, and names every parameter.
    #[test]
    fn the_books_table_is_the_contract() {
        let doc = include_str!("../../docs/controller.md");
        for s in &CONTRACT {
            if s.role == Role::Parameter {
                assert!(doc.contains(&format!("`{}`", s.name)), "{}", s.name);
                continue;
            }
            let row = format!(
                "| `{}` | {}, {} | {} | {} | {} |",
                s.name,
                if s.role == Role::Input {
                    "input"
                } else {
                    "output"
                },
                type_word(Some(s.ty)),
                s.unit,
                if s.required { "yes" } else { "no" },
                s.without
            );
            assert!(
                doc.contains(&row),
                "docs/controller.md lacks the row\n{row}"
            );
        }
    }
}
