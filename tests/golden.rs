//! Golden-file regression: every 100th row of an 8 s `tilt-5-0` run (library controller) must
//! match `tests/golden/tilt-5-0.csv` to 1e-9. After an intended change of the numbers, rewrite
//! it with `LEVELSIM_BLESS=1 cargo test --release --test golden` and say why in the commit.
//! Columns added after the golden file's are not compared.

use levelsim::run::{RunOptions, run};
use levelsim::scenario::{ControllerImpl, Scenario};
use levelsim::sim::Options;

#[test]
fn tilt_5_0_matches_the_golden_csv() {
    let mut s = Scenario::load("tilt-5-0").unwrap();
    s.duration = 8.0;
    let d = tempfile::tempdir().unwrap();
    let opts = RunOptions {
        out: d.path().to_path_buf(),
        progress: false,
        plots: false,
        output_interval: None,
        format: Default::default(),
        mcap: false,
        replay: false,
        sim: Options {
            controller: Some(ControllerImpl::Library),
            ..Default::default()
        },
    };
    run(s, &opts).unwrap();
    let text = std::fs::read_to_string(d.path().join("run.csv")).unwrap();
    let mut lines = text.lines();
    let header = lines.next().unwrap();
    let sampled: Vec<&str> = lines
        .enumerate()
        .filter(|(k, _)| (k + 1) % 100 == 0)
        .map(|(_, l)| l)
        .collect();
    let got = format!("{header}\n{}\n", sampled.join("\n"));
    let golden_path = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/golden/tilt-5-0.csv");
    if std::env::var_os("LEVELSIM_BLESS").is_some() {
        std::fs::write(golden_path, &got).unwrap();
        return;
    }
    let golden = std::fs::read_to_string(golden_path).expect("golden file (bless it first)");
    let parse = |t: &str| -> Vec<Vec<f64>> {
        t.lines()
            .skip(1)
            .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
            .collect()
    };
    // columns may be added at the end (r{i}_load_n, r{i}_share_n, ...); those of the golden
    // file must stay, in order, with their numbers
    let golden_header = golden.lines().next().unwrap_or_default();
    assert!(
        header.starts_with(golden_header),
        "CSV columns changed: the golden file's columns are no longer the first ones"
    );
    let (a, b) = (parse(&golden), parse(&got));
    assert_eq!(a.len(), b.len());
    for (k, (ra, rb)) in a.iter().zip(&b).enumerate() {
        for (j, (x, y)) in ra.iter().zip(rb).enumerate() {
            assert!(
                (x - y).abs() <= 1e-9 * x.abs().max(1.0),
                "row {k} column {j}: golden {x}, now {y}"
            );
        }
    }
}
