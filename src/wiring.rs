//! The wiring of the closed loop as data: one table of connections (which block's output port
//! feeds which input port), as an SSP's `<Connections>` or drake's diagram builder hold it. The
//! master ([`crate::sim`]) steps exactly these; the SSP writer ([`crate::ssp`]) writes exactly
//! these (those between FMU components).
//!
//! Blocks: `plant` (TransportPlant), `robot1..N` (PayloadLeveler, one per robot), `motion`
//! (route following + formation; present when the scenario drives).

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

/// The block name of robot `i`'s leveler (1-based).
pub fn leveler_block(i: usize) -> String {
    format!("robot{i}")
}

/// The closed loop of `n` robots: per robot i, the IMU's held roll and pitch and the piston's
/// length, velocity and load into its leveler, its force into the plant; with `motion`, the chassis
/// poses, look-ahead and start-up flags and the payload's tilt into the motion block, its speed
/// commands into the plant and its preview (tilt rates the ground ahead will cause) into every leveler.
pub fn closed_loop(n: usize, motion: bool) -> Vec<Connection> {
    let mut v = Vec::new();
    for i in 1..=n {
        let r = leveler_block(i);
        for k in [lev::PAYLOAD_ROLL, lev::PAYLOAD_PITCH] {
            v.push(c("plant", k, &r, k));
        }
        for k in [lev::PISTON_LENGTH, lev::PISTON_VELOCITY, lev::PISTON_LOAD] {
            v.push(c("plant", &robot_var(i, k), &r, k));
        }
        v.push(c(
            &r,
            lev::PISTON_FORCE,
            "plant",
            &robot_var(i, lev::PISTON_FORCE),
        ));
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
            v.push(c(
                &leveler_block(i),
                lev::LEVELING_ACTIVE,
                "motion",
                &robot_var(i, lev::LEVELING_ACTIVE),
            ));
            for k in team_motion::OUTPUTS {
                let p = robot_var(i, k);
                v.push(c("motion", &p, "plant", &p));
            }
            // the team's preview (from every robot's look-ahead) into each leveler
            for k in [lev::PREVIEW_ROLL_RATE, lev::PREVIEW_PITCH_RATE] {
                v.push(c("motion", k, &leveler_block(i), k));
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
}
