//! The plots a user looks at first: `path.png` over the shaded terrain with saturation marked,
//! and `levelsim compare` of a run against its baseline (release profile: `tests/run`).

use std::path::Path;
use std::process::Command;

fn levelsim(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_levelsim"))
        .args(args)
        .output()
        .unwrap()
}

/// RGB pixels of a PNG.
fn pixels(path: &Path) -> (u32, u32, Vec<[u8; 3]>) {
    let dec = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(path).unwrap()));
    let mut r = dec.read_info().unwrap();
    let mut buf = vec![0; r.output_buffer_size().unwrap()];
    let info = r.next_frame(&mut buf).unwrap();
    let ch = info.color_type.samples();
    let px = buf[..info.buffer_size()]
        .chunks_exact(ch)
        .map(|c| [c[0], c[1], c[2]])
        .collect();
    (info.width, info.height, px)
}

fn red(p: &[u8; 3]) -> bool {
    p[0] > 190 && p[1] < 60 && p[2] < 60
}

/// The terrain (not white) fills the plot behind the tracks; a run whose pistons saturate has
/// red marks on its tracks, a run that never saturates has none.
#[test]
fn path_plot_shows_the_terrain_and_marks_saturation() {
    let d = tempfile::tempdir().unwrap();
    let rough = d.path().join("rough");
    let o = levelsim(&[
        "run",
        "rough",
        "--set",
        "path.governor=false",
        "--set",
        "duration=60",
        "--out",
        rough.to_str().unwrap(),
    ]);
    let m: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(rough.join("metrics.json")).unwrap())
            .unwrap();
    assert!(
        m["saturated_s"].as_f64().unwrap() > 1.0,
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let (w, h, px) = pixels(&rough.join("path.png"));
    // the chart: left of the legend strip (LEGEND_W = 300 px), where the terrain is drawn
    let chart_w = w - 300;
    let in_chart = |k: usize| (k as u32 % w) < chart_w;
    let terrain = px
        .iter()
        .enumerate()
        .filter(|(k, p)| in_chart(*k) && (p[0] != 255 || p[1] != 255 || p[2] != 255))
        .count();
    assert!(
        terrain as f64 > 0.6 * (chart_w * h) as f64,
        "terrain covers {terrain} of {} pixels",
        chart_w * h
    );
    // the legend beside the chart, not on it: each robot's colour in the strip, and the
    // colour bar's terrain colours there too
    let strip: std::collections::HashSet<[u8; 3]> = px
        .iter()
        .enumerate()
        .filter(|(k, _)| !in_chart(*k))
        .map(|(_, p)| *p)
        .collect();
    for c in [[31u8, 119, 180], [255, 127, 14], [44, 160, 44]] {
        assert!(
            strip.contains(&c),
            "robot colour {c:?} not in the legend strip"
        );
    }
    assert!(
        strip.len() > 100,
        "no colour bar in the strip: {} colours",
        strip.len()
    );
    // shading: many different colours, not a flat fill
    let distinct: std::collections::HashSet<[u8; 3]> = px.iter().copied().collect();
    assert!(distinct.len() > 500, "{} colours", distinct.len());
    let marks = px.iter().filter(|p| red(p)).count();
    assert!(marks > 100, "{marks} red pixels");
    // a run without saturation: no marks
    let flat = d.path().join("flat");
    levelsim(&[
        "run",
        "tilt-0-0",
        "--set",
        "duration=5",
        "--out",
        flat.to_str().unwrap(),
    ]);
    let (_, _, px) = pixels(&flat.join("path.png"));
    assert_eq!(px.iter().filter(|p| red(p)).count(), 0);
}

/// `levelsim compare` of a run and its baseline: both tilt traces and all pistons in one plot
/// each, and every metric of both side by side.
#[test]
fn compare_overlays_two_runs_and_tables_their_metrics() {
    let d = tempfile::tempdir().unwrap();
    let (a, b, out) = (d.path().join("a"), d.path().join("b"), d.path().join("cmp"));
    for (s, dir) in [("tilt-5-0", &a), ("tilt-5-0-uncontrolled", &b)] {
        levelsim(&[
            "run",
            s,
            "--no-plots",
            "--set",
            "duration=8",
            "--out",
            dir.to_str().unwrap(),
        ]);
    }
    let o = levelsim(&[
        "compare",
        a.to_str().unwrap(),
        b.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(text.contains("A: tilt-5-0 ") && text.contains("B: tilt-5-0-uncontrolled"));
    let row = text
        .lines()
        .find(|l| l.starts_with("| tilt_max_deg |"))
        .unwrap();
    let cells: Vec<f64> = row
        .split('|')
        .filter_map(|c| c.trim().parse().ok())
        .collect();
    assert_eq!(cells.len(), 2, "{row}");
    assert!(cells[0] < cells[1], "leveled against baseline: {row}");
    assert_eq!(
        std::fs::read_to_string(out.join("compare.md")).unwrap(),
        text.lines()
            .take_while(|l| l.starts_with('|'))
            .map(|l| format!("{l}\n"))
            .collect::<String>()
    );
    for f in ["compare_tilt.png", "compare_pistons.png"] {
        let (_, _, px) = pixels(&out.join(f));
        let coloured = px
            .iter()
            .filter(|p| p.iter().max().unwrap() - p.iter().min().unwrap() > 80)
            .count();
        assert!(coloured > 1000, "{f}: {coloured} coloured pixels");
    }
    // the legend in its strip right of the chart (not over the curves), and the end of
    // start-up (6.25 s, of the 8 s) marked in the chart by a grey dashed line
    let (w, h, px) = pixels(&out.join("compare_tilt.png"));
    let chart_w = w - 300;
    let at = |x: u32, y: u32| px[(y * w + x) as usize];
    let grey = [90u8, 90, 90];
    let strip_has = |c: [u8; 3]| (chart_w..w).any(|x| (0..h).any(|y| at(x, y) == c));
    for c in [[31u8, 119, 180], [255, 127, 14], grey] {
        assert!(
            strip_has(c),
            "compare_tilt.png: {c:?} not in the legend strip"
        );
    }
    let marker_cols: Vec<u32> = (0..chart_w)
        .filter(|&x| (0..h).filter(|&y| at(x, y) == grey).count() > 100)
        .collect();
    assert!(
        !marker_cols.is_empty() && marker_cols.iter().all(|&x| x > chart_w * 6 / 10),
        "the start-up marker's columns: {marker_cols:?} of {chart_w}"
    );
    // a folder that is not a run: a clear error
    let o = levelsim(&["compare", a.to_str().unwrap(), d.path().to_str().unwrap()]);
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("metrics.json"));
}
