//! One file per subcommand (as cargo lays out `src/bin/cargo/commands/`): each has its
//! `Args` (clap) and `exec`.

pub mod bench;
pub mod compare;
pub mod export;
pub mod fmu_host;
pub mod frontier;
pub mod info;
pub mod plant;
pub mod replay;
pub mod run;
pub mod scenarios;
pub mod simulate;
pub mod ssp;
pub mod sweep;
pub mod sweep_worker;

/// Print to stdout; a closed pipe (`| head`) is not an error.
pub fn print_out(text: &str) {
    use std::io::Write;
    let _ = std::io::stdout().lock().write_all(text.as_bytes());
}
