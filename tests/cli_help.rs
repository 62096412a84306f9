//! Every subcommand's help says what an option defaults to: an option that takes a value
//! either says `default` (clap's `[default: ...]` or the text's own "(default: ...)") or says
//! it is required. A new option without its default fails here.

mod common;

fn help(args: &[&str]) -> String {
    let o = std::process::Command::new(common::exe())
        .args(args)
        .output()
        .unwrap();
    assert!(o.status.success(), "{args:?}");
    String::from_utf8(o.stdout).unwrap()
}

/// The subcommands `levelsim --help` lists (its `Commands:` block), `help` left out.
fn subcommands() -> Vec<String> {
    help(&["--help"])
        .lines()
        .skip_while(|l| !l.starts_with("Commands:"))
        .skip(1)
        .take_while(|l| !l.trim().is_empty())
        .filter_map(|l| l.split_whitespace().next().map(str::to_string))
        .filter(|c| c != "help")
        .collect()
}

/// `(option line, its whole text)` for each option of a long `--help` page.
fn options(page: &str) -> Vec<(String, String)> {
    let mut out: Vec<(String, String)> = Vec::new();
    let mut in_options = false;
    for line in page.lines() {
        if line.starts_with("Options:") {
            in_options = true;
            continue;
        }
        if !in_options {
            continue;
        }
        let t = line.trim_start();
        let indent = line.len() - t.len();
        if (t.starts_with("--") || (t.starts_with('-') && t.len() > 1)) && indent <= 6 {
            out.push((t.to_string(), t.to_string()));
        } else if let Some((_, text)) = out.last_mut() {
            text.push(' ');
            text.push_str(t);
        }
    }
    out
}

#[test]
fn every_option_that_takes_a_value_states_its_default() {
    let commands = subcommands();
    assert!(commands.len() >= 10, "{commands:?}");
    let mut missing = Vec::new();
    for c in &commands {
        let page = help(&[c, "--help"]);
        for (head, text) in options(&page) {
            // a flag (no <VALUE>) defaults to off; -h/--help is clap's
            let takes_value = head
                .split_whitespace()
                .next()
                .is_some_and(|_| head.contains('<'));
            if !takes_value {
                continue;
            }
            let lower = text.to_lowercase();
            if !(lower.contains("default") || lower.contains("required")) {
                missing.push(format!("levelsim {c} {head}"));
            }
        }
    }
    assert!(
        missing.is_empty(),
        "options whose help does not state a default:\n{}",
        missing.join("\n")
    );
}

#[test]
fn the_parser_reads_every_option_block() {
    // the parser above sees run's options and their continuation lines
    let opts = options(&help(&["run", "--help"]));
    let set = opts.iter().find(|(h, _)| h.starts_with("--set")).unwrap();
    assert!(set.1.contains("repeatable"), "{set:?}");
    assert!(opts.len() >= 15, "{}", opts.len());
}
