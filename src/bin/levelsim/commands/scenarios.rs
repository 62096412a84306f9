//! List the built-in scenarios.

use levelsim::Error;

/// Run the command.
pub fn exec() -> Result<(), Error> {
    let mut text = String::new();
    for name in levelsim::scenario::Scenario::builtin_names() {
        let s = levelsim::scenario::Scenario::load(&name)?;
        text.push_str(&format!("{name:<26} {}\n", s.description));
    }
    super::print_out(&text);
    Ok(())
}
