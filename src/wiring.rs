//! The wiring of the closed loop as data: one table of connections (which block's output port
//! feeds which input port), as an SSP's `<Connections>` or drake's diagram builder hold it. The
//! master ([`crate::sim`]) steps exactly these; the SSP writer ([`crate::ssp`]) writes exactly
//! these (those between FMU components).
//!
//! Blocks: `plant` (TransportPlant), `robot1..N` (PayloadLeveler, one per robot) or, with
//! `controller.topology = "team"`, one `controller` for the team, `motion` (route following +
//! formation; present when the scenario drives).

use payload_leveler::names as lev;
use transport_plant::robot_var;

/// One end of a connection: a block and one of its ports.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub struct Endpoint {
    /// Block name.
    pub block: String,
    /// Port (variable) name.
    pub port: String,
}

/// Output `from` feeds input `to`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Connection {
    /// Source (an output port).
    pub from: Endpoint,
    /// Destination (an input port).
    pub to: Endpoint,
}

fn c(fb: &str, fp: &str, tb: &str, tp: &str) -> Connection {
    Connection {
        from: Endpoint {
            block: fb.into(),
            port: fp.into(),
        },
        to: Endpoint {
            block: tb.into(),
            port: tp.into(),
        },
    }
}

pub use crate::blocks::contract::{TEAM_CONTROLLER, leveler_block};

/// Robot `i`'s (1-based) controller port `port`: its own leveler's, or the team controller's
/// (`robot[i].port` for the contract's per-robot signals, `port` for the shared ones).
fn controller_port(i: usize, port: &str, team: bool) -> (String, String) {
    if !team {
        (leveler_block(i), port.to_string())
    } else if crate::blocks::contract::is_per_robot(port) {
        (TEAM_CONTROLLER.to_string(), robot_var(i, port))
    } else {
        (TEAM_CONTROLLER.to_string(), port.to_string())
    }
}

/// The closed loop of `n` robots: per robot i, the IMU's held roll and pitch and the piston's
/// length, velocity and load into its leveler, its force into the plant; with `motion`, the chassis
/// poses, look-ahead and start-up flags and the payload's tilt into the motion block, its speed
/// commands into the plant and its preview (tilt rates the ground ahead will cause) into every leveler.
pub fn closed_loop(n: usize, motion: bool) -> Vec<Connection> {
    closed_loop_of(n, motion, false)
}

/// The same loop with one controller for the team ([`TEAM_CONTROLLER`]): each shared input
/// (the IMU's tilt, the preview) fed once, each robot's signals through its `robot[i].` ports.
pub fn closed_loop_team(n: usize, motion: bool) -> Vec<Connection> {
    closed_loop_of(n, motion, true)
}

fn closed_loop_of(n: usize, motion: bool, team: bool) -> Vec<Connection> {
    let mut v = Vec::new();
    // a shared input of the team controller has one source, however many robots
    let once = |i: usize, k: &str| !team || i == 1 || crate::blocks::contract::is_per_robot(k);
    let to_ctrl = |from: &str, fp: &str, i: usize, k: &str| {
        let (b, p) = controller_port(i, k, team);
        c(from, fp, &b, &p)
    };
    for i in 1..=n {
        for k in [lev::PAYLOAD_ROLL, lev::PAYLOAD_PITCH] {
            if once(i, k) {
                v.push(to_ctrl("plant", k, i, k));
            }
        }
        for k in [lev::PISTON_LENGTH, lev::PISTON_VELOCITY, lev::PISTON_LOAD] {
            v.push(to_ctrl("plant", &robot_var(i, k), i, k));
        }
        let (b, p) = controller_port(i, lev::PISTON_FORCE, team);
        v.push(c(&b, &p, "plant", &robot_var(i, lev::PISTON_FORCE)));
    }
    if motion {
        for i in 1..=n {
            // every motion input but the start-up flag comes from the plant
            for k in team_motion::INPUTS
                .iter()
                .filter(|k| **k != lev::LEVELING_ACTIVE)
            {
                let p = robot_var(i, k);
                v.push(c("plant", &p, "motion", &p));
            }
            let (b, p) = controller_port(i, lev::LEVELING_ACTIVE, team);
            v.push(c(&b, &p, "motion", &robot_var(i, lev::LEVELING_ACTIVE)));
            for k in team_motion::OUTPUTS {
                let p = robot_var(i, k);
                v.push(c("motion", &p, "plant", &p));
            }
            // the team's preview (from every robot's look-ahead) into each leveler
            for k in [lev::PREVIEW_ROLL_RATE, lev::PREVIEW_PITCH_RATE] {
                if once(i, k) {
                    v.push(to_ctrl("motion", k, i, k));
                }
            }
        }
        // the payload's tilt: the team drives off only once it is level
        for k in team_motion::TEAM_INPUTS {
            v.push(c("plant", k, "motion", k));
        }
    }
    v
}

#[cfg(test)]
mod tests {
    use super::*;

    use std::collections::HashSet;

    fn ep(block: &str, port: &str) -> Endpoint {
        Endpoint {
            block: block.into(),
            port: port.into(),
        }
    }

    /// The inputs the blocks declare (the model crates' port lists), but the leveler's
    /// set-points (`target_roll`, `target_pitch`: constants from the scenario, not wired);
    /// without `motion` the plant's drive commands and the levelers' preview stay unwired.
    fn declared_inputs(n: usize, motion: bool) -> HashSet<Endpoint> {
        let mut v = HashSet::new();
        for i in 1..=n {
            for k in transport_plant::ROBOT_INPUT_NAMES {
                if motion || k == lev::PISTON_FORCE {
                    v.insert(ep("plant", &robot_var(i, k)));
                }
            }
            for k in payload_leveler::INPUTS {
                let set_point = [lev::TARGET_ROLL, lev::TARGET_PITCH].contains(&k);
                let preview = [lev::PREVIEW_ROLL_RATE, lev::PREVIEW_PITCH_RATE].contains(&k);
                if !set_point && (motion || !preview) {
                    v.insert(ep(&leveler_block(i), k));
                }
            }
            if motion {
                for k in team_motion::INPUTS {
                    v.insert(ep("motion", &robot_var(i, k)));
                }
            }
        }
        if motion {
            for k in team_motion::TEAM_INPUTS {
                v.insert(ep("motion", k));
            }
        }
        v
    }

    /// The outputs the blocks declare.
    fn declared_outputs(n: usize) -> HashSet<Endpoint> {
        let mut v: HashSet<Endpoint> = transport_plant::output_names(n)
            .iter()
            .map(|k| ep("plant", k))
            .collect();
        for i in 1..=n {
            for k in payload_leveler::REAL_OUTPUTS
                .iter()
                .chain(&payload_leveler::BOOLEAN_OUTPUTS)
            {
                v.insert(ep(&leveler_block(i), k));
            }
            for k in team_motion::OUTPUTS {
                v.insert(ep("motion", &robot_var(i, k)));
            }
        }
        for (k, _, _) in team_motion::TEAM_OUTPUTS {
            v.insert(ep("motion", k));
        }
        v
    }

    #[test]
    fn every_input_of_the_loop_has_exactly_one_source() {
        for n in [3, 5] {
            for motion in [true, false] {
                let t = closed_loop(n, motion);
                let mut seen = HashSet::new();
                for conn in &t {
                    assert!(
                        seen.insert(conn.to.clone()),
                        "two sources for {:?}",
                        conn.to
                    );
                }
                // the inputs fed are exactly the declared ones: none left out, none invented
                let want = declared_inputs(n, motion);
                let missing: Vec<_> = want.difference(&seen).collect();
                let extra: Vec<_> = seen.difference(&want).collect();
                assert!(
                    missing.is_empty() && extra.is_empty(),
                    "n = {n}, motion = {motion}: unfed {missing:?}, not inputs {extra:?}"
                );
                // and every source is an output its block declares
                let outputs = declared_outputs(n);
                for conn in &t {
                    assert!(outputs.contains(&conn.from), "{conn:?}: no such output");
                }
            }
        }
    }

    /// The team controller's loop: its inputs (but the set-points) each fed exactly once, from
    /// outputs the blocks declare; every robot's force and start-up flag from its own port.
    #[test]
    fn a_team_controllers_inputs_have_exactly_one_source() {
        use crate::blocks::contract::{Layout, Serves};
        for n in [3, 5] {
            let t = closed_loop_team(n, true);
            let mut seen = HashSet::new();
            for conn in &t {
                assert!(
                    seen.insert(conn.to.clone()),
                    "two sources for {:?}",
                    conn.to
                );
            }
            let layout = Layout::new(Serves::Team(n));
            for p in &layout.inputs {
                let set_point = [lev::TARGET_ROLL, lev::TARGET_PITCH].contains(&p.signal.name);
                assert_eq!(
                    seen.contains(&ep(TEAM_CONTROLLER, &p.name)),
                    !set_point,
                    "{}",
                    p.name
                );
            }
            let outputs: HashSet<String> = Layout::names(&layout.outputs).into_iter().collect();
            for conn in t.iter().filter(|c| c.from.block == TEAM_CONTROLLER) {
                assert!(outputs.contains(&conn.from.port), "{conn:?}");
            }
            // the plant's inputs are the robot loop's, robot by robot
            let plant = |t: &[Connection]| -> HashSet<Endpoint> {
                t.iter()
                    .filter(|c| c.to.block != TEAM_CONTROLLER && !c.to.block.starts_with("robot"))
                    .map(|c| c.to.clone())
                    .collect()
            };
            assert_eq!(plant(&t), plant(&closed_loop(n, true)));
            assert!(seen.contains(&ep("plant", &robot_var(n, lev::PISTON_FORCE))));
            assert!(
                t.iter()
                    .any(|c| c.from == ep(TEAM_CONTROLLER, &robot_var(n, lev::PISTON_FORCE)))
            );
        }
    }
}
