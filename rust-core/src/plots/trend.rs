//! [`TREND_FILE`]: parameters over time, one small panel per parameter (its values against the
//! days since the first scan, points joined by lines, undefined values left out), so
//! parameters of any unit and scale read side by side.

use plotters::prelude::*;

use super::{colour, extents, font, number, span, Palette, Plot};
use crate::error::Result;

/// The trend plot.
pub const TREND_FILE: &str = "trend.png";
/// Pixels of one panel.
pub const TREND_PANEL_SIZE: (u32, u32) = (320, 220);
/// Panels per row.
pub const TREND_COLUMNS: usize = 5;
/// Height of the title strip above the panels, pixels.
const TITLE_PX: u32 = 50;

/// One parameter's values: its name and `(day, value)` points (`None`: undefined that day).
pub type Series = (String, Vec<(f64, Option<f64>)>);

/// [`TREND_FILE`]: `series` in panels of [`TREND_PANEL_SIZE`], [`TREND_COLUMNS`] a row, under
/// `title`; the x axis is described by `days`.
pub fn trend(title: &str, days: &str, series: &[Series]) -> Result<Plot> {
    let rows = series.len().div_ceil(TREND_COLUMNS).max(1);
    let size = (
        TREND_PANEL_SIZE.0 * TREND_COLUMNS as u32,
        TITLE_PX + TREND_PANEL_SIZE.1 * rows as u32,
    );
    Ok(Plot::draw(TREND_FILE, size, |root| {
        let (header, body) = root.split_vertically(TITLE_PX);
        header.draw(&Text::new(title, (15, 12), font(20.0)))?;
        let panels = body.split_evenly((rows, TREND_COLUMNS));
        for (area, (name, values)) in panels.iter().zip(series) {
            let points: Vec<(f64, f64)> = values
                .iter()
                .filter_map(|&(day, v)| v.filter(|v| v.is_finite()).map(|v| (day, v)))
                .collect();
            let ((d0, d1), (v0, v1)) = extents(&points).unwrap_or(((0.0, 1.0), (0.0, 1.0)));
            let pad = 0.08 * (v1 - v0).abs().max(1e-12 * v0.abs().max(1.0));
            let (x0, x1) = span(d0 - 0.05 * (d1 - d0), d1 + 0.05 * (d1 - d0));
            let (y0, y1) = span(v0 - pad, v1 + pad);
            let mut chart = ChartBuilder::on(area)
                .caption(name, font(14.0))
                .margin(8)
                .x_label_area_size(30)
                .y_label_area_size(55)
                .build_cartesian_2d(x0..x1, y0..y1)?;
            chart
                .configure_mesh()
                .x_labels(4)
                .y_labels(4)
                .x_desc(days)
                .x_label_formatter(&|v| number(*v))
                .y_label_formatter(&|v| number(*v))
                .label_style(font(11.0))
                .axis_desc_style(font(11.0))
                .light_line_style(RGBColor(235, 235, 235))
                .draw()?;
            let line = colour(Palette::CURVE);
            chart.draw_series(LineSeries::new(
                points.iter().copied(),
                line.stroke_width(2),
            ))?;
            chart.draw_series(points.iter().map(|&p| Circle::new(p, 3, line.filled())))?;
        }
        Ok(())
    })?
    .0)
}
