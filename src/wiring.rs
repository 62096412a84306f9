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
/// poses, look-ahead and start-up flags into the motion block, its speed commands into the
/// plant and its preview (tilt rates the ground ahead will cause) into every leveler.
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
    }
    v
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_input_of_the_loop_has_exactly_one_source() {
        let n = 3;
        let t = closed_loop(n, true);
        let mut seen = std::collections::HashSet::new();
        for conn in &t {
            assert!(
                seen.insert(conn.to.clone()),
                "two sources for {:?}",
                conn.to
            );
        }
        // 6 per robot into/out of the levelers; for motion 15 from the plant, the start-up
        // flag, 2 commands and the 2 preview rates into the leveler
        assert_eq!(t.len(), (6 + 20) * n);
        assert!(seen.contains(&Endpoint {
            block: "plant".into(),
            port: "robot[3].omega".into()
        }));
        assert_eq!(closed_loop(n, false).len(), 6 * n);
        assert!(seen.contains(&Endpoint {
            block: "robot2".into(),
            port: "piston_load".into()
        }));
    }
}
