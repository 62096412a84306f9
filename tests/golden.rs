//! Golden-file regression: every 100th row of an 8 s `tilt-5-0` run (library controller) must
//! match `tests/golden/tilt-5-0.csv` to 1e-9. After an intended change of the numbers, rewrite
//! it with `LEVELSIM_BLESS=1 cargo test --release --test golden` and say why in the commit.
//! Blessing is refused under CI and in strict mode (`bash tests/run`: a run of every test must
//! compare, never write), and a blessed file is
//! still checked: the rows an 8 s run at the scenario's step makes, each complete and finite.
//! Columns added after the golden file's are not compared.

mod common;
use levelsim::run::run;
use levelsim::scenario::Scenario;

#[test]
fn tilt_5_0_matches_the_golden_csv() {
    let mut s = Scenario::load("tilt-5-0").unwrap();
    s.duration = 8.0;
    let d = tempfile::tempdir().unwrap();
    let bless = std::env::var_os("LEVELSIM_BLESS").is_some();
    // refused under CI and in strict mode (`bash tests/run`): a stray LEVELSIM_BLESS in the
    // caller's shell would rewrite the file and pass
    assert!(
        !(bless && common::strict()),
        "LEVELSIM_BLESS is set in strict mode (CI, or LEVELSIM_STRICT as `bash tests/run` sets it): such a run compares with the golden file, it never rewrites it; bless with `LEVELSIM_BLESS=1 cargo test --release --test golden` alone"
    );
    let step = s.step;
    let opts = common::run_options(d.path());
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
    let parse = |t: &str| -> Vec<Vec<f64>> {
        t.lines()
            .skip(1)
            .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
            .collect()
    };
    // what is compared (or blessed) is what an 8 s run makes: every 100th of its 8 / step rows,
    // complete, finite, the time column at multiples of 100 steps
    let (rows, _) = common::complete_csv(&got);
    let want = (8.0 / step).round() as usize / 100;
    assert_eq!(rows, want, "sampled rows of an 8 s run at step {step} s");
    for (k, r) in parse(&got).iter().enumerate() {
        assert!(r.iter().all(|x| x.is_finite()), "row {k}: {r:?}");
        let t = (k + 1) as f64 * 100.0 * step;
        assert!((r[0] - t).abs() < 1e-9, "row {k}: t = {}, not {t}", r[0]);
    }
    if bless {
        std::fs::write(golden_path, &got).unwrap();
        assert_eq!(std::fs::read_to_string(golden_path).unwrap(), got);
        eprintln!("LEVELSIM_BLESS: wrote {golden_path} ({rows} rows)");
        return;
    }
    let golden = std::fs::read_to_string(golden_path).expect("golden file (bless it first)");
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
