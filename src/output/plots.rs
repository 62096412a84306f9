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
    lines_plot(
        path,
        (1000, 560),
        title,
        x_label,
        y_label,
        curves,
        |k, _| (COLORS[k % COLORS.len()], false),
    )
}

/// Curves on one chart of `size` pixels; `style(k, name)` gives curve k its colour and
/// whether it is dashed.
fn lines_plot(
    path: &Path,
    size: (u32, u32),
    title: &str,
    x_label: &str,
    y_label: &str,
    curves: &[Curve<'_>],
    style: impl Fn(usize, &str) -> (RGBColor, bool),
) -> Result<(), Error> {
    let err = |e: String| Error::Invalid(format!("{}: {e}", path.display()));
    let root = BitMapBackend::new(path, size).into_drawing_area();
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
        let (c, dashed) = style(k, name);
        let st = c.stroke_width(2);
        let series = if dashed {
            chart.draw_series(DashedLineSeries::new(pts.iter().copied(), 8, 5, st))
        } else {
            chart.draw_series(LineSeries::new(pts.iter().copied(), st))
        };
        let seg = if dashed { 8 } else { 20 };
        series
            .map_err(|e| err(e.to_string()))?
            .label(name.clone())
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + seg, y)], st));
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

/// Write `payload_tilt.png`, `pistons.png`, `robot_tilt.png`, `path.png` into `out`; `ground`
/// (the terrain) is drawn under the paths when given.
pub fn write_all(
    out: &Path,
    s: &Series,
    n: usize,
    ground: Option<&plant_ode::Ground>,
) -> Result<(), Error> {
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
    path_plot(&out.join("path.png"), s, n, ground)
}

/// Colour of a terrain height `u` in [0, 1] (low: deep green, high: light sand), shaded by
/// `light` in [0, 1].
fn terrain_colour(u: f64, light: f64) -> RGBColor {
    let stops = [
        (0.0, [38.0, 94.0, 64.0]),
        (0.5, [140.0, 150.0, 90.0]),
        (1.0, [226.0, 212.0, 170.0]),
    ];
    let u = u.clamp(0.0, 1.0);
    let (a, b) = if u < 0.5 {
        (stops[0], stops[1])
    } else {
        (stops[1], stops[2])
    };
    let f = (u - a.0) / (b.0 - a.0);
    let k = 0.45 + 0.55 * light.clamp(0.0, 1.0);
    let c = |j: usize| {
        ((a.1[j] + f * (b.1[j] - a.1[j])) * k)
            .round()
            .clamp(0.0, 255.0) as u8
    };
    RGBColor(c(0), c(1), c(2))
}

/// `path.png`: the robots' tracks from above, to scale, over the terrain's height (colour) and
/// relief (hill shading, light from the north-west), with every stretch where a robot's
/// piston target was clamped marked in red.
pub fn path_plot(
    path: &Path,
    s: &Series,
    n: usize,
    ground: Option<&plant_ode::Ground>,
) -> Result<(), Error> {
    ensure_font()?;
    let err = |e: String| Error::Invalid(format!("{}: {e}", path.display()));
    let pts = || s.xy.iter().flatten();
    let (mut x0, mut x1) = range(pts().map(|p| p.0));
    let (mut y0, mut y1) = range(pts().map(|p| p.1));
    // a margin around the tracks, and one scale for x and y
    let pad = 0.6;
    (x0, x1, y0, y1) = (x0 - pad, x1 + pad, y0 - pad, y1 + pad);
    let (pw, ph_max) = (1000.0, 900.0);
    let mut ph = pw * (y1 - y0) / (x1 - x0);
    if ph > ph_max {
        let grow = (x1 - x0) * (ph / ph_max - 1.0) / 2.0;
        (x0, x1) = (x0 - grow, x1 + grow);
        ph = ph_max;
    } else if ph < 250.0 {
        let grow = (y1 - y0) * (250.0 / ph - 1.0) / 2.0;
        (y0, y1) = (y0 - grow, y1 + grow);
        ph = 250.0;
    }
    let (w, h) = (pw as u32 + 110, ph as u32 + 100);
    let root = BitMapBackend::new(path, (w, h)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| err(e.to_string()))?;
    // the terrain on a grid of 4-pixel cells
    let cells_x = (pw / 4.0) as usize;
    let cells_y = (ph / 4.0).max(1.0) as usize;
    let (dx, dy) = ((x1 - x0) / cells_x as f64, (y1 - y0) / cells_y as f64);
    let mut relief = Vec::new();
    let mut span = (f64::INFINITY, f64::NEG_INFINITY);
    if let Some(g) = ground {
        for j in 0..cells_y {
            for i in 0..cells_x {
                let (x, y) = (x0 + (i as f64 + 0.5) * dx, y0 + (j as f64 + 0.5) * dy);
                let z = g.height(x, y);
                let zx = (g.height(x + dx, y) - g.height(x - dx, y)) / (2.0 * dx);
                let zy = (g.height(x, y + dy) - g.height(x, y - dy)) / (2.0 * dy);
                // Lambert: normal (-zx, -zy, 1) against light from the north-west, 45 deg up
                let nrm = (zx * zx + zy * zy + 1.0).sqrt();
                let l = nalgebra::Vector3::new(-1.0, 1.0, 2f64.sqrt()).normalize();
                let light = (-zx * l.x - zy * l.y + l.z) / nrm;
                span = (span.0.min(z), span.1.max(z));
                relief.push((i, j, z, light));
            }
        }
    }
    let caption = if ground.is_some() {
        format!(
            "Paths over the terrain (height {:.3} to {:.3} m; red: piston target clamped)",
            span.0, span.1
        )
    } else {
        "Paths from above (red: piston target clamped)".to_string()
    };
    let mut chart = ChartBuilder::on(&root)
        .caption(caption, ("sans-serif", 20))
        .margin(12)
        .x_label_area_size(44)
        .y_label_area_size(60)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(|e| err(e.to_string()))?;
    chart
        .configure_mesh()
        .disable_mesh()
        .x_desc("x [m]")
        .y_desc("y [m]")
        .label_style(("sans-serif", 16))
        .draw()
        .map_err(|e| err(e.to_string()))?;
    let flat = (span.1 - span.0) < 1e-9;
    chart
        .draw_series(relief.iter().map(|&(i, j, z, light)| {
            let u = if flat {
                0.5
            } else {
                (z - span.0) / (span.1 - span.0)
            };
            let (cx, cy) = (x0 + i as f64 * dx, y0 + j as f64 * dy);
            Rectangle::new(
                [(cx, cy), (cx + dx, cy + dy)],
                terrain_colour(u, light).filled(),
            )
        }))
        .map_err(|e| err(e.to_string()))?;
    let red = RGBColor(220, 20, 20);
    for i in 0..n {
        let c = COLORS[i % COLORS.len()];
        chart
            .draw_series(LineSeries::new(s.xy[i].iter().copied(), c.stroke_width(3)))
            .map_err(|e| err(e.to_string()))?
            .label(format!("robot {}", i + 1))
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(3)));
    }
    let marks: Vec<(f64, f64)> = (0..n)
        .flat_map(|i| {
            s.xy[i]
                .iter()
                .zip(&s.saturated[i])
                .filter(|(_, sat)| **sat)
                .map(|(p, _)| *p)
        })
        .collect();
    if !marks.is_empty() {
        chart
            .draw_series(marks.iter().map(|&p| Circle::new(p, 4, red.filled())))
            .map_err(|e| err(e.to_string()))?
            .label("piston target clamped")
            .legend(move |(x, y)| Circle::new((x + 10, y), 4, red.filled()));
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

/// `frontier.png`: each setting's real-time factor against its largest payload-tilt deviation
/// from the converged reference (log-log), labelled `step/iterations[ wSOR][ @comm step]`; the
/// communication step is shown where it is neither the physics step nor the scenario's own
/// (`base_step` \[s\]).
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

/// Two runs' curves on one time axis: run A's (names starting `A `) solid, run B's dashed in
/// the same colours.
pub fn overlay_plot(
    path: &Path,
    title: &str,
    y_label: &str,
    curves: &[(String, Vec<(f64, f64)>)],
) -> Result<(), Error> {
    ensure_font()?;
    let half = curves
        .iter()
        .filter(|c| c.0.starts_with("A "))
        .count()
        .max(1);
    lines_plot(
        path,
        (1100, 600),
        title,
        "time [s]",
        y_label,
        curves,
        |k, name| (COLORS[(k % half) % COLORS.len()], !name.starts_with("A ")),
    )
}
