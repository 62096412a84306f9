//! `levelsim frontier` end to end on a short run: the reference ladder converges, every grid
//! setting is compared with it, and the files are written.

#[test]
fn frontier_writes_the_reference_ladder_and_the_grid() {
    let d = tempfile::tempdir().unwrap();
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_levelsim"))
        .args([
            "frontier",
            "tilt-0-0",
            "--duration",
            "1.5",
            "--quick",
            "--out",
        ])
        .arg(d.path())
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    let csv = std::fs::read_to_string(d.path().join("frontier.csv")).unwrap();
    let mut lines = csv.lines();
    assert_eq!(
        lines.next().unwrap(),
        "kind,physics_step,iterations,sor,step,real_time_factor,max_tilt_dev_deg,max_length_dev_mm,final_pos_dev_m,erp,cfm,contacts,max_pos_dev_mm"
    );
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    let kinds: Vec<&str> = rows.iter().map(|r| r[0]).collect();
    assert!(kinds[0] == "reference-1", "{kinds:?}");
    let last_ladder = rows
        .iter()
        .rposition(|r| r[0].starts_with("reference-"))
        .unwrap();
    // the whole ladder ran (2 -> 0.25 ms: three pairs) and converged (the command succeeded):
    // the tilt differences shrink and the last pair is within the limits
    assert_eq!(last_ladder, 2, "{kinds:?}");
    let tilt_devs: Vec<f64> = rows[..=last_ladder]
        .iter()
        .map(|r| r[6].parse().unwrap())
        .collect();
    assert!(tilt_devs.windows(2).all(|w| w[1] < w[0]), "{tilt_devs:?}");
    assert!(
        tilt_devs[2] <= levelsim::frontier::CONVERGED_DEG,
        "{tilt_devs:?}"
    );
    assert!(out_text(&o).contains("converged"), "{}", out_text(&o));
    let reference = rows
        .iter()
        .find(|r| r[0] == "reference")
        .expect("a reference row");
    let (ref_step, ref_it): (f64, i32) =
        (reference[1].parse().unwrap(), reference[2].parse().unwrap());
    assert_eq!(
        (ref_step, ref_it),
        (0.00025, 200),
        "the finest level is the reference"
    );
    let grid: Vec<&Vec<&str>> = rows.iter().filter(|r| r[0] == "grid").collect();
    assert_eq!(grid.len(), levelsim::frontier::grid(true).len());
    for r in &grid {
        let x: Vec<f64> = r[1..].iter().map(|v| v.parse().unwrap()).collect();
        assert!(x.iter().all(|v| v.is_finite() && *v >= 0.0), "{r:?}");
        assert!(x[4] > 0.0, "a real-time factor: {r:?}");
    }
    // the coarsest setting is the farthest from the reference (5 ms against 1 ms)
    let tilt = |r: &Vec<&str>| r[6].parse::<f64>().unwrap();
    assert!(tilt(grid[2]) > tilt(grid[0]), "{grid:?}");
    assert!(d.path().join("frontier.png").is_file());
}

fn out_text(o: &std::process::Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}
