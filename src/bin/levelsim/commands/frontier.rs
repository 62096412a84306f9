//! Accuracy against speed: a converged reference (physics step halved and iterations
//! doubled until the differences shrink and the last pair is within 0.01 deg of payload tilt,
//! 0.5 mm of piston length and 5 mm of position), then a grid of
//! physics settings (step, iterations, over-relaxation, communication step), each compared
//! with it; writes DIR/frontier.csv and DIR/frontier.png.

use levelsim::Error;
use std::path::PathBuf;

/// `levelsim frontier`'s arguments.
#[derive(clap::Args)]
pub struct Args {
    /// Built-in scenario name or file.
    pub scenario: String,
    /// Output folder (default: out/frontier/<scenario>).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Simulated time of every run [s] (default: the scenario's duration).
    #[arg(long)]
    pub duration: Option<f64>,
    /// A three-setting grid (for tests).
    #[arg(long, hide = true)]
    pub quick: bool,
    /// Only the reference ladder (2 ms -> 0.25 ms) and its verdict, no grid.
    #[arg(long)]
    pub ladder_only: bool,
    /// Ladder levels to run, coarsest first (2 to 4; fewer for quick checks).
    #[arg(long, default_value_t = 4, value_parser = clap::value_parser!(u8).range(2..=4))]
    pub levels: u8,
}

/// Run the command.
pub fn exec(args: Args) -> Result<(), Error> {
    let Args {
        scenario,
        out,
        duration,
        quick,
        ladder_only,
        levels,
    } = args;
    let mut sc = levelsim::scenario::Scenario::load(&scenario)?;
    if let Some(d) = duration {
        sc.duration = d;
    }
    let out = out.unwrap_or_else(|| PathBuf::from("out/frontier").join(&sc.name));
    let grid = if ladder_only {
        Vec::new()
    } else {
        levelsim::frontier::grid(quick)
    };
    let pts = levelsim::frontier::frontier(
        &sc,
        &grid,
        usize::from(levels),
        &out,
        |p| {
            let st = &p.setting;
            eprintln!(
                "{:12} {:>7} s {:>4} it  sor {:<4} erp {:<4} cfm {:<6e} contacts {} comm {:>6} s: {:>7.1}x real time, tilt dev {:.4} deg, length dev {:.3} mm, position dev {:.2} mm, end dev {:.4} m, start-up ended {:.3} s",
                p.kind,
                st.physics_step,
                st.iterations,
                st.sor,
                st.erp,
                st.cfm,
                st.contacts,
                levelsim::frontier::comm_step(st.step, st.physics_step),
                p.real_time_factor,
                p.max_tilt_dev_deg,
                p.max_length_dev_mm,
                p.max_pos_dev_mm,
                p.final_pos_dev_m,
                p.startup_end_s
            );
        },
        |ladder| {
            let mut t = String::from(
                "reference ladder (each pair after start-up: level N against N + 1)\n\
                 pair          physics step  iterations  tilt [deg]  length [mm]  position [mm]\n",
            );
            for p in &ladder.pairs {
                t.push_str(&format!(
                    "{:12} {:>9.5} s {:>11} {:>11.4} {:>12.3} {:>14.2}\n",
                    p.kind,
                    p.setting.physics_step,
                    p.setting.iterations,
                    p.max_tilt_dev_deg,
                    p.max_length_dev_mm,
                    p.max_pos_dev_mm
                ));
            }
            if ladder.converged {
                t.push_str("converged\n");
            } else {
                t.push_str(&format!("not converged: {}\n", ladder.reason));
            }
            super::print_out(&t);
        },
    )?;
    super::print_out(&format!(
        "{} settings against the reference; wrote {}/frontier.csv and frontier.png\n",
        pts.iter().filter(|p| p.kind == "grid").count(),
        out.display()
    ));
    Ok(())
}
