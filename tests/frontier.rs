//! `levelsim frontier` end to end on a short run: the reference ladder refines as documented
//! and its reported differences are those of the runs themselves, every grid setting is
//! compared with it (deviations recomputed here from `levelsim run`'s run.csv at the same
//! settings), and the files are written.

/// One `levelsim run tilt-0-0` of 1.5 s at a physics setting (the CSV's columns 1-4 and 9-11):
/// per row the time [s], payload roll and pitch [deg] and every piston length [m]; the final
/// payload position [m].
struct Trace {
    t: Vec<f64>,
    rp: Vec<(f64, f64)>,
    len: Vec<Vec<f64>>,
    end: [f64; 3],
}

fn run_at(row: &[&str]) -> Trace {
    let d = tempfile::tempdir().unwrap();
    let set = [
        ("physics.step", row[1]),
        ("physics.iterations", row[2]),
        ("physics.sor", row[3]),
        ("step", row[4]),
        ("physics.erp", row[9]),
        ("physics.cfm", row[10]),
        ("physics.contacts", row[11]),
        ("duration", "1.5"),
    ];
    let mut c = std::process::Command::new(env!("CARGO_BIN_EXE_levelsim"));
    c.args(["run", "tilt-0-0", "--controller", "library", "--no-plots"]);
    for (k, v) in set {
        c.args(["--set", &format!("{k}={v}")]);
    }
    let o = c.arg("--out").arg(d.path()).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = std::fs::read_to_string(d.path().join("run.csv")).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |n: &str| header.iter().position(|h| *h == n).unwrap();
    let (roll, pitch) = (col("payload_roll_deg"), col("payload_pitch_deg"));
    let lens: Vec<usize> = (1..=3).map(|i| col(&format!("r{i}_length"))).collect();
    let pos = [col("payload_x"), col("payload_y"), col("payload_z")];
    let mut tr = Trace {
        t: Vec::new(),
        rp: Vec::new(),
        len: Vec::new(),
        end: [0.0; 3],
    };
    for l in lines {
        let f: Vec<f64> = l.split(',').map(|x| x.parse().unwrap()).collect();
        tr.t.push(f[0]);
        tr.rp.push((f[roll], f[pitch]));
        tr.len.push(lens.iter().map(|&k| f[k]).collect());
        tr.end = pos.map(|k| f[k]);
    }
    tr
}

/// The documented deviations of `c` from the reference `r`: the largest tilt deviation
/// |(roll, pitch) - (roll, pitch)_ref| [deg] and piston-length deviation [mm] on `c`'s times
/// (the reference interpolated linearly), and the distance of the final positions [m].
fn deviations(c: &Trace, r: &Trace) -> [f64; 3] {
    let at = |xs: &dyn Fn(usize) -> f64, t: f64| -> Option<f64> {
        let j = r.t.iter().position(|&rt| rt >= t)?;
        if r.t[j] == t {
            return Some(xs(j));
        }
        let i = j.checked_sub(1)?;
        Some(xs(i) + (t - r.t[i]) / (r.t[j] - r.t[i]) * (xs(j) - xs(i)))
    };
    let (mut tilt, mut len) = (0.0f64, 0.0f64);
    for (k, &t) in c.t.iter().enumerate() {
        let (Some(rr), Some(rp)) = (at(&|j| r.rp[j].0, t), at(&|j| r.rp[j].1, t)) else {
            continue;
        };
        tilt = tilt.max((c.rp[k].0 - rr).hypot(c.rp[k].1 - rp));
        for i in 0..3 {
            len = len.max((c.len[k][i] - at(&|j| r.len[j][i], t).unwrap()).abs());
        }
    }
    let end = (0..3)
        .map(|i| (c.end[i] - r.end[i]).powi(2))
        .sum::<f64>()
        .sqrt();
    [tilt, len * 1e3, end]
}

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
        "kind,physics_step,iterations,sor,step,real_time_factor,max_tilt_dev_deg,max_length_dev_mm,final_pos_dev_m,erp,cfm,contacts"
    );
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    let num = |r: &Vec<&str>, k: usize| -> f64 { r[k].parse().unwrap() };
    // the ladder as documented: rung k at 1 ms / 2^(k-1) and 50 x 2^(k-1) iterations, SOR 1.3,
    // ERP 0.2, CFM 1e-7, 8 contacts; then the reference row, the last rung's setting
    let ladder: Vec<&Vec<&str>> = rows
        .iter()
        .take_while(|r| r[0].starts_with("reference-"))
        .collect();
    assert!(!ladder.is_empty(), "{rows:?}");
    for (k, r) in ladder.iter().enumerate() {
        assert_eq!(r[0], format!("reference-{}", k + 1));
        let f = 2f64.powi(k as i32);
        assert!((num(r, 1) - 1e-3 / f).abs() < 1e-15, "{r:?}");
        assert_eq!(num(r, 2), 50.0 * f, "{r:?}");
        assert_eq!(
            (num(r, 3), num(r, 9), num(r, 10), num(r, 11)),
            (1.3, 0.2, 1e-7, 8.0),
            "{r:?}"
        );
    }
    let reference = rows[ladder.len()].clone();
    assert_eq!(reference[0], "reference", "{rows:?}");
    assert_eq!(reference[1..5], ladder.last().unwrap()[1..5]);
    // the first rung's difference is that of the two runs it names (1 ms / 50 against
    // 0.5 ms / 100), recomputed here from their run.csv
    let finer: Vec<String> = {
        let mut r: Vec<String> = ladder[0].iter().map(|x| x.to_string()).collect();
        r[1] = "0.0005".into();
        r[2] = "100".into();
        r
    };
    let finer: Vec<&str> = finer.iter().map(|x| x.as_str()).collect();
    let dev1 = deviations(&run_at(ladder[0]), &run_at(&finer));
    assert!(
        (dev1[0] - num(ladder[0], 6)).abs() < 1e-6 * dev1[0].max(1e-3),
        "reference-1: frontier.csv says {} deg, the runs differ by {} deg",
        num(ladder[0], 6),
        dev1[0]
    );
    // and the ladder stopped where its rule says: at the first rung under the convergence
    // limit or not under the rung before it
    let dev: Vec<f64> = ladder.iter().map(|r| num(r, 6)).collect();
    for k in 0..dev.len() {
        let stops = dev[k] < levelsim::frontier::CONVERGED_DEG || (k > 0 && dev[k] >= dev[k - 1]);
        assert_eq!(stops, k + 1 == dev.len(), "rung {}: {dev:?}", k + 1);
    }
    let grid: Vec<&Vec<&str>> = rows.iter().filter(|r| r[0] == "grid").collect();
    let want = levelsim::frontier::grid(true);
    assert_eq!(grid.len(), want.len());
    let reference_run = run_at(&reference);
    for (r, w) in grid.iter().zip(&want) {
        assert_eq!(
            (num(r, 1), num(r, 2)),
            (w.physics_step, w.iterations as f64)
        );
        assert!(num(r, 5) > 0.0, "a real-time factor: {r:?}");
        // the deviations are those of the setting's own run from the reference run
        let d = deviations(&run_at(r), &reference_run);
        for (k, col) in [(0, 6), (1, 7), (2, 8)] {
            assert!(
                (d[k] - num(r, col)).abs() <= 1e-6 * d[k].max(1e-3),
                "{r:?}: column {col} is {}, the runs give {}",
                num(r, col),
                d[k]
            );
        }
    }
    // the coarsest setting is the farthest from the reference (5 ms against 1 ms)
    let tilt = |r: &Vec<&str>| r[6].parse::<f64>().unwrap();
    assert!(tilt(grid[2]) > tilt(grid[0]), "{grid:?}");
    assert!(d.path().join("frontier.png").is_file());
}
