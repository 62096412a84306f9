//! List the built-in scenarios, or (`--keys`) every key a scenario file takes.

use levelsim::Error;

/// `levelsim scenarios`' arguments.
#[derive(clap::Args)]
pub struct Args {
    /// List every key a scenario file takes instead, with its default (`-`: none, the file
    /// gives it or it follows from other keys), one per line; docs/scenario-keys.md says what
    /// each means
    #[arg(long)]
    pub keys: bool,
}

/// Run the command.
pub fn exec(args: Args) -> Result<(), Error> {
    let mut text = String::new();
    if args.keys {
        for k in levelsim::scenario::reference::keys() {
            text.push_str(&format!(
                "{:<40} {}\n",
                k.key,
                k.default.as_deref().unwrap_or("-")
            ));
        }
        super::print_out(&text);
        return Ok(());
    }
    for name in levelsim::scenario::Scenario::builtin_names() {
        let s = levelsim::scenario::Scenario::load(&name)?;
        text.push_str(&format!("{name:<26} {}\n", s.description));
    }
    super::print_out(&text);
    Ok(())
}
