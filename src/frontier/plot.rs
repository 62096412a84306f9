//! `frontier.png` (the frontier's own plot; the shared font and colours come from
//! [`crate::output::plots`]).

use crate::Error;
use crate::output::plots::{COLORS, ensure_font};
use plotters::prelude::*;
use std::path::Path;

/// `frontier.png`: each setting's real-time factor against its largest payload-tilt deviation
/// from the converged reference (log-log), labelled `step/iterations[ wSOR][ @comm step]`; the
/// communication step is shown where it is neither the physics step nor the scenario's own
/// (`base_step` \[s\]).
pub fn frontier_plot(
    path: &Path,
    scenario: &str,
    base_step: f64,
    points: &[super::Point],
) -> Result<(), Error> {
    ensure_font()?;
    let err = |e: String| Error::Invalid(format!("{}: {e}", path.display()));
    let grid: Vec<&super::Point> = points.iter().filter(|p| p.kind == "grid").collect();
    if grid.is_empty() {
        return Ok(());
    }
    let floor = 1e-4;
    let xs = grid.iter().map(|p| p.real_time_factor.max(1e-3));
    let ys = grid.iter().map(|p| p.max_tilt_dev_deg.max(floor));
    let (x0, x1) = xs.fold((f64::INFINITY, 0.0f64), |(a, b), x| (a.min(x), b.max(x)));
    let (y0, y1) = ys.fold((f64::INFINITY, 0.0f64), |(a, b), y| (a.min(y), b.max(y)));
    crate::output::plots::write_png(path, (1000, 640), |root| {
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
                let comm = super::comm_step(s.step, s.physics_step);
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
        root.present().map_err(|e| err(e.to_string()))
    })
}
