//! `levelsim frontier` end to end on a short run: the reference ladder refines as documented,
//! its reported differences are those of the runs themselves (recomputed here from `levelsim
//! run`'s run.csv and metrics.json at the same settings), its verdict follows its stated rule
//! (and the exit code with it), every grid setting is compared with the finest run, and the
//! files are written.

/// Duration of every run [s]: past tilt-0-0's start-up (6.25 s), so that the comparisons after
/// start-up see the leveling.
const SECONDS: &str = "8";

/// One `levelsim run tilt-0-0` at a physics setting (frontier.csv's columns 1-4 and 9-11):
/// per row the time [s], payload roll and pitch [deg], every piston length [m] and the payload
/// position [m]; the end of start-up [s].
struct Trace {
    t: Vec<f64>,
    rp: Vec<(f64, f64)>,
    len: Vec<Vec<f64>>,
    pos: Vec<[f64; 3]>,
    startup: f64,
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
        ("duration", SECONDS),
    ];
    let mut c = std::process::Command::new(env!("CARGO_BIN_EXE_levelsim"));
    c.args(["run", "tilt-0-0", "--controller", "library", "--no-plots"]);
    for (k, v) in set {
        c.args(["--set", &format!("{k}={v}")]);
    }
    let o = c.arg("--out").arg(d.path()).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let m: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.path().join("metrics.json")).unwrap())
            .unwrap();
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
        pos: Vec::new(),
        startup: m["startup_s"].as_f64().expect("start-up ended"),
    };
    for l in lines {
        let f: Vec<f64> = l.split(',').map(|x| x.parse().unwrap()).collect();
        tr.t.push(f[0]);
        tr.rp.push((f[roll], f[pitch]));
        tr.len.push(lens.iter().map(|&k| f[k]).collect());
        tr.pos.push(pos.map(|k| f[k]));
    }
    tr
}

/// The documented deviations of `c` from `r` from the later of their start-up ends on, on
/// `c`'s times (`r` interpolated linearly): the largest tilt deviation |(roll, pitch) -
/// (roll, pitch)_r| [deg], piston-length deviation [mm] and payload-position deviation [mm].
fn deviations(c: &Trace, r: &Trace) -> [f64; 3] {
    let from = c.startup.max(r.startup);
    let at = |xs: &dyn Fn(usize) -> f64, t: f64| -> Option<f64> {
        let j = r.t.iter().position(|&rt| rt >= t)?;
        if r.t[j] == t {
            return Some(xs(j));
        }
        let i = j.checked_sub(1)?;
        Some(xs(i) + (t - r.t[i]) / (r.t[j] - r.t[i]) * (xs(j) - xs(i)))
    };
    let (mut tilt, mut len, mut pos) = (0.0f64, 0.0f64, 0.0f64);
    for (k, &t) in c.t.iter().enumerate() {
        if t < from {
            continue;
        }
        let (Some(rr), Some(rp)) = (at(&|j| r.rp[j].0, t), at(&|j| r.rp[j].1, t)) else {
            continue;
        };
        tilt = tilt.max((c.rp[k].0 - rr).hypot(c.rp[k].1 - rp));
        for i in 0..3 {
            len = len.max((c.len[k][i] - at(&|j| r.len[j][i], t).unwrap()).abs());
        }
        let d: f64 = (0..3)
            .map(|i| (c.pos[k][i] - at(&|j| r.pos[j][i], t).unwrap()).powi(2))
            .sum();
        pos = pos.max(d.sqrt());
    }
    [tilt, len * 1e3, pos * 1e3]
}

#[test]
fn frontier_writes_the_reference_ladder_and_the_grid() {
    let d = tempfile::tempdir().unwrap();
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_levelsim"))
        .args([
            "frontier",
            "tilt-0-0",
            "--duration",
            SECONDS,
            "--quick",
            "--out",
        ])
        .arg(d.path())
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    let out = String::from_utf8_lossy(&o.stdout);
    let csv = std::fs::read_to_string(d.path().join("frontier.csv")).unwrap();
    let mut lines = csv.lines();
    assert_eq!(
        lines.next().unwrap(),
        "kind,physics_step,iterations,sor,step,real_time_factor,max_tilt_dev_deg,max_length_dev_mm,final_pos_dev_m,erp,cfm,contacts,max_pos_dev_mm,startup_end_s"
    );
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    let num = |r: &Vec<&str>, k: usize| -> f64 { r[k].parse().unwrap() };
    // the ladder as documented: rung k at 2 ms / 2^(k-1) and 25 x 2^(k-1) iterations, SOR 1.3,
    // ERP 0.2, CFM 1e-7, 8 contacts; three pairs down to 0.25 ms / 200; then the reference row,
    // the finest setting
    let ladder: Vec<&Vec<&str>> = rows
        .iter()
        .take_while(|r| r[0].starts_with("reference-"))
        .collect();
    assert_eq!(ladder.len(), 3, "{rows:?}");
    let rung = |k: usize| {
        let f = 2f64.powi(k as i32);
        (2e-3 / f, 25.0 * f)
    };
    for (k, r) in ladder.iter().enumerate() {
        assert_eq!(r[0], format!("reference-{}", k + 1));
        assert!((num(r, 1) - rung(k).0).abs() < 1e-15, "{r:?}");
        assert_eq!(num(r, 2), rung(k).1, "{r:?}");
        assert_eq!(
            (num(r, 3), num(r, 9), num(r, 10), num(r, 11)),
            (1.3, 0.2, 1e-7, 8.0),
            "{r:?}"
        );
    }
    let reference = rows[ladder.len()].clone();
    assert_eq!(reference[0], "reference", "{rows:?}");
    assert!((num(&reference, 1) - 0.00025).abs() < 1e-15 && num(&reference, 2) == 200.0);
    // every pair's differences are those of the two runs it names (rung k against rung k+1;
    // the last rung's finer run is the reference row's setting), recomputed here from their
    // run.csv: the verdict rests on the last pairs, so each is checked
    let at_rung = |k: usize| -> Vec<String> {
        let mut r: Vec<String> = ladder[0].iter().map(|x| x.to_string()).collect();
        r[1] = rung(k).0.to_string();
        r[2] = rung(k).1.to_string();
        r
    };
    let runs: Vec<Trace> = (0..=ladder.len())
        .map(|k| {
            let r = at_rung(k);
            run_at(&r.iter().map(|x| x.as_str()).collect::<Vec<_>>())
        })
        .collect();
    for (k, r) in ladder.iter().enumerate() {
        let dev = deviations(&runs[k], &runs[k + 1]);
        for (j, col) in [(0, 6), (1, 7), (2, 12)] {
            assert!(
                (dev[j] - num(r, col)).abs() <= 1e-6 * dev[j].max(1e-3),
                "reference-{} column {col}: frontier.csv says {}, the runs differ by {}",
                k + 1,
                num(r, col),
                dev[j]
            );
        }
    }
    // the verdict follows the rule: the tilt differences shrink and the last pair is within
    // the limits; the exit code and the printed verdict say the same
    let tilt: Vec<f64> = ladder.iter().map(|r| num(r, 6)).collect();
    let last = ladder[2];
    let converged = tilt.windows(2).all(|w| w[1] < w[0])
        && num(last, 6) <= levelsim::frontier::CONVERGED_DEG
        && num(last, 7) <= levelsim::frontier::CONVERGED_LENGTH_MM
        && num(last, 12) <= levelsim::frontier::CONVERGED_POSITION_MM;
    assert_eq!(o.status.success(), converged, "{tilt:?}\n{out}\n{err}");
    if converged {
        assert!(out.contains("\nconverged"), "{out}");
    } else {
        assert!(
            out.contains("not converged: ") && err.contains("did not converge"),
            "{out}{err}"
        );
    }
    let grid: Vec<&Vec<&str>> = rows.iter().filter(|r| r[0] == "grid").collect();
    let want = levelsim::frontier::grid(true);
    assert_eq!(grid.len(), want.len());
    // the reference row's setting is the last rung's finer run
    assert!(
        (num(&reference, 1) - rung(ladder.len()).0).abs() < 1e-15
            && num(&reference, 2) == rung(ladder.len()).1
    );
    let reference_run = &runs[ladder.len()];
    for (r, w) in grid.iter().zip(&want) {
        assert_eq!(
            (num(r, 1), num(r, 2)),
            (w.physics_step, w.iterations as f64)
        );
        assert!(num(r, 5) > 0.0, "a real-time factor: {r:?}");
        // the deviations are those of the setting's own run from the reference run
        let d = deviations(&run_at(r), reference_run);
        for (k, col) in [(0, 6), (1, 7), (2, 12)] {
            assert!(
                (d[k] - num(r, col)).abs() <= 1e-6 * d[k].max(1e-3),
                "{r:?}: column {col} is {}, the runs give {}",
                num(r, col),
                d[k]
            );
        }
    }
    // the coarsest setting is the farthest from the reference (5 ms against 1 ms)
    assert!(num(grid[2], 6) > num(grid[0], 6), "{grid:?}");
    assert!(d.path().join("frontier.png").is_file());
}

/// The plant and the team law converge under refinement on a driving route: on heightmap's
/// first 14 s (6.25 s of start-up, then the team drives off over the terrain) the ladder
/// 2 -> 1 -> 0.5 ms says converged, and every difference shrinks from one pair to the next,
/// the positions' to well under a millimetre. Before the team law low-passed the force its
/// admittance yields to (`path.compliance_time`), the 1 ms / 0.5 ms pair was 3.9 mm apart as
/// the team drove off (the raw force rang at the update rate) and the verdict was "not converged".
#[test]
fn the_ladder_converges_while_the_team_drives_over_terrain() {
    let d = tempfile::tempdir().unwrap();
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_levelsim"))
        .args([
            "frontier",
            "heightmap",
            "--duration",
            "14",
            "--levels",
            "3",
            "--ladder-only",
            "--out",
        ])
        .arg(d.path())
        .output()
        .unwrap();
    let (out, err) = (
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr),
    );
    assert!(
        o.status.success() && out.contains("\nconverged"),
        "{out}{err}"
    );
    let csv = std::fs::read_to_string(d.path().join("frontier.csv")).unwrap();
    let pairs: Vec<Vec<f64>> = csv
        .lines()
        .skip(1)
        .filter(|l| l.starts_with("reference-"))
        .map(|l| l.split(',').skip(1).map(|x| x.parse().unwrap()).collect())
        .collect();
    assert_eq!(pairs.len(), 2, "{csv}");
    // columns (after kind): 5 tilt [deg], 6 length [mm], 11 position [mm], 12 start-up end [s]
    for col in [5, 6, 11] {
        assert!(pairs[1][col] < pairs[0][col], "column {col} grew: {csv}");
    }
    assert!(
        pairs[1][11] < 0.5,
        "positions {} mm apart: {csv}",
        pairs[1][11]
    );
    // the team drove: start-up ended, with time to drive left
    assert!(pairs[0][12] > 6.0 && pairs[0][12] < 8.0, "{csv}");
}
