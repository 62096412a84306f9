//! PNG plots of the paper's figures (plotters, bitmap backend).

use crate::Error;
use crate::output::series::Series;
use plotters::prelude::*;
use std::path::Path;

const FONT_PATHS: &[&str] = &[
    "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/TTF/DejaVuSans.ttf",
];

fn ensure_font() -> Result<(), Error> {
    static ONCE: std::sync::OnceLock<Result<(), String>> = std::sync::OnceLock::new();
    ONCE.get_or_init(|| {
        let path = FONT_PATHS
            .iter()
            .find(|p| Path::new(p).exists())
            .ok_or_else(|| {
                "no DejaVuSans.ttf found (apt-get install fonts-dejavu-core)".to_string()
            })?;
        let bytes = std::fs::read(path).map_err(|e| format!("{path}: {e}"))?;
        let leaked: &'static [u8] = Box::leak(bytes.into_boxed_slice());
        plotters::style::register_font("sans-serif", FontStyle::Normal, leaked)
            .map_err(|_| format!("{path}: not a usable font"))
    })
    .clone()
    .map_err(Error::Invalid)
}

const COLORS: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
];

fn range(v: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = v.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
        (a.min(x), b.max(x))
    });
    if !lo.is_finite() || !hi.is_finite() {
        return (-1.0, 1.0);
    }
    let pad = ((hi - lo) * 0.08).max(1e-3);
    (lo - pad, hi + pad)
}

type Curve<'a> = (String, Vec<(f64, f64)>);

fn line_plot(
    path: &Path,
    title: &str,
    x_label: &str,
    y_label: &str,
    curves: &[Curve<'_>],
) -> Result<(), Error> {
    let err = |e: String| Error::Invalid(format!("{}: {e}", path.display()));
    let root = BitMapBackend::new(path, (1000, 560)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| err(e.to_string()))?;
    let (x0, x1) = range(curves.iter().flat_map(|c| c.1.iter().map(|p| p.0)));
    let (y0, y1) = range(curves.iter().flat_map(|c| c.1.iter().map(|p| p.1)));
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 24))
        .margin(12)
        .x_label_area_size(44)
        .y_label_area_size(70)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(|e| err(e.to_string()))?;
    chart
        .configure_mesh()
        .x_desc(x_label)
        .y_desc(y_label)
        .label_style(("sans-serif", 16))
        .draw()
        .map_err(|e| err(e.to_string()))?;
    for (k, (name, pts)) in curves.iter().enumerate() {
        let c = COLORS[k % COLORS.len()];
        chart
            .draw_series(LineSeries::new(pts.iter().copied(), c.stroke_width(2)))
            .map_err(|e| err(e.to_string()))?
            .label(name.clone())
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(2)));
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font(("sans-serif", 16))
        .draw()
        .map_err(|e| err(e.to_string()))?;
    root.present().map_err(|e| err(e.to_string()))?;
    Ok(())
}

/// Write `payload_tilt.png`, `pistons.png`, `robot_tilt.png`, `path.png` into `out`.
pub fn write_all(out: &Path, s: &Series, n: usize) -> Result<(), Error> {
    ensure_font()?;
    let t = &s.t;
    line_plot(
        &out.join("payload_tilt.png"),
        "Payload roll and pitch",
        "time [s]",
        "angle [deg]",
        &[
            (
                "roll".into(),
                t.iter().zip(&s.payload).map(|(&t, p)| (t, p.0)).collect(),
            ),
            (
                "pitch".into(),
                t.iter().zip(&s.payload).map(|(&t, p)| (t, p.1)).collect(),
            ),
        ],
    )?;
    let lengths: Vec<Curve> = (0..n)
        .map(|i| {
            (
                format!("robot {}", i + 1),
                t.iter().zip(&s.lengths[i]).map(|(&t, &l)| (t, l)).collect(),
            )
        })
        .collect();
    line_plot(
        &out.join("pistons.png"),
        "Piston lengths",
        "time [s]",
        "length [m]",
        &lengths,
    )?;
    let mut tilt: Vec<Curve> = Vec::new();
    for i in 0..n {
        tilt.push((
            format!("robot {} roll", i + 1),
            t.iter()
                .zip(&s.robot_tilt[i])
                .map(|(&t, p)| (t, p.0))
                .collect(),
        ));
        tilt.push((
            format!("robot {} pitch", i + 1),
            t.iter()
                .zip(&s.robot_tilt[i])
                .map(|(&t, p)| (t, p.1))
                .collect(),
        ));
    }
    line_plot(
        &out.join("robot_tilt.png"),
        "Robot roll and pitch (the terrain)",
        "time [s]",
        "angle [deg]",
        &tilt,
    )?;
    let paths: Vec<Curve> = (0..n)
        .map(|i| (format!("robot {}", i + 1), s.xy[i].clone()))
        .collect();
    line_plot(
        &out.join("path.png"),
        "Paths from above",
        "x [m]",
        "y [m]",
        &paths,
    )?;
    Ok(())
}

/// `frontier.png`: each setting's real-time factor against its largest payload-tilt deviation
/// from the converged reference (log-log), labelled `step/iterations[ wSOR][ @comm step]`; the
/// communication step is shown where it is neither the physics step nor the scenario's own
/// (`base_step` [s]).
pub fn frontier_plot(
    path: &Path,
    scenario: &str,
    base_step: f64,
    points: &[crate::frontier::Point],
) -> Result<(), Error> {
    ensure_font()?;
    let err = |e: String| Error::Invalid(format!("{}: {e}", path.display()));
    let grid: Vec<&crate::frontier::Point> = points.iter().filter(|p| p.kind == "grid").collect();
    if grid.is_empty() {
        return Ok(());
    }
    let floor = 1e-4;
    let xs = grid.iter().map(|p| p.real_time_factor.max(1e-3));
    let ys = grid.iter().map(|p| p.max_tilt_dev_deg.max(floor));
    let (x0, x1) = xs.fold((f64::INFINITY, 0.0f64), |(a, b), x| (a.min(x), b.max(x)));
    let (y0, y1) = ys.fold((f64::INFINITY, 0.0f64), |(a, b), y| (a.min(y), b.max(y)));
    let root = BitMapBackend::new(path, (1000, 640)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| err(e.to_string()))?;
    let mut chart = ChartBuilder::on(&root)
        .caption(
            format!("{scenario}: accuracy against speed (reference: converged physics)"),
            ("sans-serif", 22),
        )
        .margin(14)
        .x_label_area_size(48)
        .y_label_area_size(80)
        .build_cartesian_2d(
            ((x0 / 1.5)..(x1 * 1.5)).log_scale(),
            ((y0 / 2.0)..(y1 * 2.0)).log_scale(),
        )
        .map_err(|e| err(e.to_string()))?;
    chart
        .configure_mesh()
        .x_desc("real-time factor (simulated s per wall s)")
        .y_desc("max payload-tilt deviation [deg]")
        .label_style(("sans-serif", 15))
        .draw()
        .map_err(|e| err(e.to_string()))?;
    let c = COLORS[0];
    chart
        .draw_series(grid.iter().map(|p| {
            Circle::new(
                (p.real_time_factor, p.max_tilt_dev_deg.max(floor)),
                5,
                c.filled(),
            )
        }))
        .map_err(|e| err(e.to_string()))?;
    chart
        .draw_series(grid.iter().map(|p| {
            let s = &p.setting;
            let mut label = format!("{}ms/{}", s.physics_step * 1e3, s.iterations);
            if s.sor != 1.3 {
                label.push_str(&format!(" w{}", s.sor));
            }
            let comm = crate::frontier::comm_step(s.step, s.physics_step);
            if (comm - s.physics_step).abs() > 1e-12 && (comm - base_step).abs() > 1e-12 {
                label.push_str(&format!(" @{}ms", comm * 1e3));
            }
            Text::new(
                label,
                (
                    p.real_time_factor * 1.04,
                    p.max_tilt_dev_deg.max(floor) * 1.08,
                ),
                ("sans-serif", 14),
            )
        }))
        .map_err(|e| err(e.to_string()))?;
    root.present().map_err(|e| err(e.to_string()))?;
    Ok(())
}
