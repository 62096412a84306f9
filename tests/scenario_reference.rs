//! The scenario key reference (docs/scenario-keys.md) is the code's: every key
//! `levelsim::scenario::reference::keys()` finds (the file type's fields, each table's
//! `Default`, every terrain kind) has its row with that default and a meaning, and the page has
//! no row for a key the code does not take. A key added to the code without its row fails here
//! (regenerate: `python3 scripts/scenario-keys > docs/scenario-keys.md`, then check its text).
//! And an array of the wrong length says what its elements are.

use std::collections::BTreeMap;

fn rows() -> BTreeMap<String, (String, String)> {
    let page = std::fs::read_to_string(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("docs/scenario-keys.md"),
    )
    .unwrap();
    page.lines()
        .filter(|l| l.starts_with("| `"))
        .map(|l| {
            let cells: Vec<&str> = l.trim_matches('|').split(" | ").map(str::trim).collect();
            (
                cells[0].trim_matches('`').to_string(),
                (cells[1].trim_matches('`').to_string(), cells[2].to_string()),
            )
        })
        .collect()
}

#[test]
fn every_key_of_the_code_has_its_row_with_its_default() {
    let rows = rows();
    let keys = levelsim::scenario::reference::keys();
    let mut problems = Vec::new();
    for k in &keys {
        let want = k.default.clone().unwrap_or_else(|| "-".into());
        match rows.get(&k.key) {
            None => problems.push(format!("no row for `{}` (default {want})", k.key)),
            Some((d, _)) if *d != want => problems.push(format!(
                "`{}`: the page says default {d}, the code {want}",
                k.key
            )),
            Some((_, m)) if m.is_empty() => problems.push(format!("`{}`: no meaning", k.key)),
            _ => {}
        }
    }
    for r in rows.keys() {
        if !keys.iter().any(|k| &k.key == r) {
            problems.push(format!("a row for `{r}`, which the code does not take"));
        }
    }
    assert!(
        problems.is_empty(),
        "docs/scenario-keys.md is not the code's (python3 scripts/scenario-keys > docs/scenario-keys.md):\n{}",
        problems.join("\n")
    );
    assert!(keys.len() > 140, "{} keys", keys.len());
}

#[test]
fn an_array_of_the_wrong_length_says_what_its_elements_are() {
    for (text, key) in [
        (
            "name = \"x\"\nduration = 3.0\nrobots = [[0.0, 0.0]]\n[terrain]\nkind = \"flat\"\n[payload]\nsize = [1.4, 1.4]\n",
            "(`payload.size`: Size x, y, thickness [m].)",
        ),
        (
            "name = \"x\"\nextends = \"heightmap\"\n[robot]\nchassis = [0.3]\n",
            "(`robot.chassis`: Chassis length x width x height [m].)",
        ),
    ] {
        let e = levelsim::scenario::Scenario::from_toml(text, "t.toml").unwrap_err();
        assert!(e.to_string().contains(key), "{e}");
    }
}
