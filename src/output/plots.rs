//! PNG plots of the paper's figures (plotters, bitmap backend).

use crate::Error;
use crate::output::series::Series;
use plotters::prelude::*;
use std::path::Path;

const FONT_PATHS: &[&str] = &[
    "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/TTF/DejaVuSans.ttf",
];

pub(crate) fn ensure_font() -> Result<(), Error> {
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

/// The robots' colours (robot i: `COLORS[i % 8]`): none of them red, the colour that marks a
/// clamped piston target, and none a grey of the start-up marker.
pub(crate) const COLORS: [RGBColor; 8] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(23, 190, 207),
    RGBColor(188, 189, 34),
    RGBColor(227, 119, 194),
];

/// A clamped piston target's mark.
pub(crate) const CLAMPED: RGBColor = RGBColor(220, 20, 20);

/// The start-up marker's colour.
const MARKER: RGBColor = RGBColor(90, 90, 90);

/// Width of the legend strip right of a chart \[px\]: legends never cover the data.
pub(crate) const LEGEND_W: u32 = 300;

/// What a plot marks beside its curves: the time start-up ended \[s\] (a vertical line).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Marks {
    /// When every leveler's start-up was done \[s\].
    pub startup_s: Option<f64>,
}

/// A legend entry: its text, colour, and how its sample is drawn.
enum Sample {
    Line { dashed: bool },
    Dot,
    Box,
}

/// Draw `entries` as a legend in `area` (the strip right of a chart).
fn legend<DB: DrawingBackend>(
    area: &DrawingArea<DB, plotters::coord::Shift>,
    entries: &[(String, RGBColor, Sample)],
) -> Result<(), String> {
    let font = ("sans-serif", 15).into_font();
    for (k, (text, c, sample)) in entries.iter().enumerate() {
        let y = 50 + 21 * k as i32;
        match sample {
            Sample::Line { dashed: false } => area
                .draw(&PathElement::new(vec![(8, y), (36, y)], c.stroke_width(3)))
                .map_err(|e| e.to_string())?,
            Sample::Line { dashed: true } => {
                for x in [8, 20, 32] {
                    area.draw(&PathElement::new(
                        vec![(x, y), (x + 6, y)],
                        c.stroke_width(3),
                    ))
                    .map_err(|e| e.to_string())?;
                }
            }
            Sample::Dot => area
                .draw(&Circle::new((22, y), 4, c.filled()))
                .map_err(|e| e.to_string())?,
            Sample::Box => area
                .draw(&Rectangle::new(
                    [(14, y - 6), (30, y + 6)],
                    c.stroke_width(2),
                ))
                .map_err(|e| e.to_string())?,
        }
        area.draw(&Text::new(text.clone(), (44, y - 8), font.clone()))
            .map_err(|e| e.to_string())?;
    }
    Ok(())
}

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
    marks: Marks,
) -> Result<(), Error> {
    lines_plot(
        path,
        (1000, 560),
        title,
        x_label,
        y_label,
        curves,
        |k, _| (COLORS[k % COLORS.len()], false),
        marks,
    )
}

/// Draw a picture of `size` pixels with `draw` and write it to `path` as an 8-bit RGB PNG,
/// through the `png` crate at its fast setting (plotters' own encoder would build the whole
/// `image` crate and an older `png` for this one call).
pub(crate) fn write_png(
    path: &Path,
    size: (u32, u32),
    draw: impl FnOnce(DrawingArea<BitMapBackend<'_>, plotters::coord::Shift>) -> Result<(), Error>,
) -> Result<(), Error> {
    let err = |e: String| Error::Invalid(format!("{}: {e}", path.display()));
    let mut rgb = vec![0u8; size.0 as usize * size.1 as usize * 3];
    draw(BitMapBackend::with_buffer(&mut rgb, size).into_drawing_area())?;
    let file = std::fs::File::create(path).map_err(|e| err(e.to_string()))?;
    let mut enc = png::Encoder::new(std::io::BufWriter::new(file), size.0, size.1);
    enc.set_color(png::ColorType::Rgb);
    enc.set_depth(png::BitDepth::Eight);
    enc.set_compression(png::Compression::Fast);
    let mut w = enc.write_header().map_err(|e| err(e.to_string()))?;
    w.write_image_data(&rgb).map_err(|e| err(e.to_string()))?;
    w.finish().map_err(|e| err(e.to_string()))
}

/// Curves on one chart of `size` pixels (and the legend strip right of it); `style(k, name)`
/// gives curve k its colour and whether it is dashed; `marks` are drawn as vertical lines.
#[allow(clippy::too_many_arguments)]
fn lines_plot(
    path: &Path,
    size: (u32, u32),
    title: &str,
    x_label: &str,
    y_label: &str,
    curves: &[Curve<'_>],
    style: impl Fn(usize, &str) -> (RGBColor, bool),
    marks: Marks,
) -> Result<(), Error> {
    let err = |e: String| Error::Invalid(format!("{}: {e}", path.display()));
    write_png(path, (size.0 + LEGEND_W, size.1), |root| {
        root.fill(&WHITE).map_err(|e| err(e.to_string()))?;
        let (left, right) = root.split_horizontally(size.0);
        let (x0, x1) = range(curves.iter().flat_map(|c| c.1.iter().map(|p| p.0)));
        let (y0, y1) = range(curves.iter().flat_map(|c| c.1.iter().map(|p| p.1)));
        let mut chart = ChartBuilder::on(&left)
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
        let mut entries = Vec::new();
        for (k, (name, pts)) in curves.iter().enumerate() {
            let (c, dashed) = style(k, name);
            let st = c.stroke_width(2);
            if dashed {
                chart.draw_series(DashedLineSeries::new(pts.iter().copied(), 8, 5, st))
            } else {
                chart.draw_series(LineSeries::new(pts.iter().copied(), st))
            }
            .map_err(|e| err(e.to_string()))?;
            entries.push((name.clone(), c, Sample::Line { dashed }));
        }
        if let Some(t) = marks.startup_s.filter(|t| *t > x0 && *t < x1) {
            chart
                .draw_series(DashedLineSeries::new(
                    [(t, y0), (t, y1)],
                    6,
                    4,
                    MARKER.stroke_width(2),
                ))
                .map_err(|e| err(e.to_string()))?;
            entries.push((
                format!("start-up done ({t:.2} s)"),
                MARKER,
                Sample::Line { dashed: true },
            ));
        }
        legend(&right, &entries).map_err(err)?;
        root.present().map_err(|e| err(e.to_string()))
    })
}

/// What `path.png` draws besides the robots' tracks: the route of the payload centre and the
/// payload's footprint (x and y size \[m\]) at the start and the end.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct PathExtras {
    /// The route, x, y \[m\] (empty: a standing team).
    pub route: Vec<(f64, f64)>,
    /// The payload's size along its x and y \[m\].
    pub payload_size: (f64, f64),
}

/// Write `payload_tilt.png`, `pistons.png`, `robot_tilt.png`, `path.png` into `out`; `ground`
/// (the terrain) is drawn under the paths when given; `marks` (the end of start-up) on the
/// time plots.
pub fn write_all(
    out: &Path,
    s: &Series,
    n: usize,
    ground: Option<&plant_ode::Ground>,
    marks: Marks,
    extras: &PathExtras,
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
        marks,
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
        marks,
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
    // a robot's colour, its roll solid and its pitch dashed
    lines_plot(
        &out.join("robot_tilt.png"),
        (1000, 560),
        "Robot roll and pitch (the terrain)",
        "time [s]",
        "angle [deg]",
        &tilt,
        |k, _| (COLORS[(k / 2) % COLORS.len()], k % 2 == 1),
        marks,
    )?;
    path_plot(&out.join("path.png"), s, n, ground, extras)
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
    extras: &PathExtras,
) -> Result<(), Error> {
    ensure_font()?;
    let err = |e: String| Error::Invalid(format!("{}: {e}", path.display()));
    let pts = || s.xy.iter().flatten().chain(extras.route.iter());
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
    write_png(path, (w + LEGEND_W, h.max(420)), |root| {
        root.fill(&WHITE).map_err(|e| err(e.to_string()))?;
        let (root, strip) = root.split_horizontally(w);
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
            "Paths over the terrain".to_string()
        } else {
            "Paths from above".to_string()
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
        let mut entries = Vec::new();
        // the route of the payload centre, and the payload's footprint at the start and the end
        if !extras.route.is_empty() {
            chart
                .draw_series(DashedLineSeries::new(
                    extras.route.iter().copied(),
                    10,
                    6,
                    BLACK.stroke_width(2),
                ))
                .map_err(|e| err(e.to_string()))?;
            entries.push((
                "route (payload centre)".to_string(),
                BLACK,
                Sample::Line { dashed: true },
            ));
        }
        let (sx, sy) = extras.payload_size;
        let outline = |&(x, y, yaw): &(f64, f64, f64)| {
            let (c, sn) = (yaw.cos(), yaw.sin());
            [
                (1.0, 1.0),
                (-1.0, 1.0),
                (-1.0, -1.0),
                (1.0, -1.0),
                (1.0, 1.0),
            ]
            .iter()
            .map(|(a, b)| {
                let (px, py) = (a * sx / 2.0, b * sy / 2.0);
                (x + c * px - sn * py, y + sn * px + c * py)
            })
            .collect::<Vec<(f64, f64)>>()
        };
        if sx > 0.0 && sy > 0.0 {
            let grey = RGBColor(60, 60, 60);
            for pose in [s.payload_pose.first(), s.payload_pose.last()]
                .into_iter()
                .flatten()
            {
                chart
                    .draw_series(std::iter::once(PathElement::new(
                        outline(pose),
                        grey.stroke_width(2),
                    )))
                    .map_err(|e| err(e.to_string()))?;
            }
            if !s.payload_pose.is_empty() {
                entries.push(("payload at start and end".to_string(), grey, Sample::Box));
            }
        }
        for i in 0..n {
            let c = COLORS[i % COLORS.len()];
            chart
                .draw_series(LineSeries::new(s.xy[i].iter().copied(), c.stroke_width(3)))
                .map_err(|e| err(e.to_string()))?;
            entries.push((
                format!("robot {}", i + 1),
                c,
                Sample::Line { dashed: false },
            ));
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
                .draw_series(marks.iter().map(|&p| Circle::new(p, 4, CLAMPED.filled())))
                .map_err(|e| err(e.to_string()))?;
            entries.push(("piston target clamped".to_string(), CLAMPED, Sample::Dot));
        }
        legend(&strip, &entries).map_err(err)?;
        // the terrain's colour bar under the legend: low (bottom) to high (top)
        if ground.is_some() {
            let (top, bottom) = (80 + 21 * entries.len() as i32, h as i32 - 60);
            if bottom - top > 60 {
                let steps = (bottom - top) as usize;
                for k in 0..steps {
                    let u = 1.0 - k as f64 / (steps - 1) as f64;
                    let c = terrain_colour(if flat { 0.5 } else { u }, 0.85);
                    strip
                        .draw(&Rectangle::new(
                            [(14, top + k as i32), (40, top + k as i32 + 1)],
                            c.filled(),
                        ))
                        .map_err(|e| err(e.to_string()))?;
                }
                strip
                    .draw(&Rectangle::new(
                        [(14, top), (40, bottom)],
                        BLACK.stroke_width(1),
                    ))
                    .map_err(|e| err(e.to_string()))?;
                let font = ("sans-serif", 15).into_font();
                for (y, text) in [
                    (top - 2, format!("{:.3} m", span.1)),
                    (bottom - 14, format!("{:.3} m", span.0)),
                    ((top + bottom) / 2 - 8, "ground height".to_string()),
                ] {
                    strip
                        .draw(&Text::new(text, (48, y), font.clone()))
                        .map_err(|e| err(e.to_string()))?;
                }
            }
        }
        root.present().map_err(|e| err(e.to_string()))
    })
}

/// Two runs' curves on one time axis: run A's (names starting `A `) solid, run B's dashed in
/// the same colours.
pub fn overlay_plot(
    path: &Path,
    title: &str,
    y_label: &str,
    curves: &[(String, Vec<(f64, f64)>)],
    marks: Marks,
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
        marks,
    )
}
