//! The error-versus-time figure of `shmfusion eval --plot`: one panel each for the tilt error
//! (√(roll² + pitch²)), the yaw error and the position error, one line per estimator.

use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::*;

use super::metrics::ErrorSample;

const COLORS: [RGBColor; 6] = [
    RGBColor(0, 114, 178),
    RGBColor(213, 94, 0),
    RGBColor(0, 158, 115),
    RGBColor(204, 121, 167),
    RGBColor(230, 159, 0),
    RGBColor(86, 180, 233),
];

/// Draws `series` (name, outputs) to `path`, SVG or PNG by its extension.
pub fn draw(path: &Path, series: &[(String, Vec<ErrorSample>)]) -> Result<(), String> {
    let size = (1000, 900);
    crate::font::register();
    match path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase)
        .as_deref()
    {
        Some("svg") => chart(SVGBackend::new(path, size).into_drawing_area(), series),
        Some("png") => chart(BitMapBackend::new(path, size).into_drawing_area(), series),
        _ => Err("expected .svg or .png".into()),
    }
}

type Pick = fn(&ErrorSample) -> Option<f64>;

fn chart<DB: DrawingBackend>(
    area: DrawingArea<DB, Shift>,
    series: &[(String, Vec<ErrorSample>)],
) -> Result<(), String>
where
    DB::ErrorType: 'static,
{
    let e = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
    area.fill(&WHITE).map_err(e)?;
    let panels = area.split_evenly((3, 1));
    let picks: [(&str, Pick); 3] = [
        ("tilt error (°)", |s| {
            Some(s.roll.hypot(s.pitch).to_degrees())
        }),
        ("yaw error (°)", |s| Some(s.yaw.to_degrees())),
        ("position error (m)", |s| s.position),
    ];
    let t_max = series
        .iter()
        .filter_map(|(_, s)| s.last().map(|x| x.t_s))
        .fold(1.0f64, f64::max);
    for (panel, (label, pick)) in panels.iter().zip(picks) {
        let values = || series.iter().flat_map(|(_, s)| s.iter().filter_map(pick));
        let lo = values().fold(0.0f64, f64::min);
        let hi = values().fold(0.0f64, f64::max);
        let pad = ((hi - lo) * 0.05).max(1e-6);
        let mut chart = ChartBuilder::on(panel)
            .margin(10)
            .x_label_area_size(35)
            .y_label_area_size(70)
            .build_cartesian_2d(0.0..t_max, (lo - pad)..(hi + pad))
            .map_err(e)?;
        chart
            .configure_mesh()
            .x_desc("t (s)")
            .y_desc(label)
            .draw()
            .map_err(e)?;
        for (index, (name, samples)) in series.iter().enumerate() {
            let points: Vec<(f64, f64)> = samples
                .iter()
                .filter_map(|s| pick(s).map(|v| (s.t_s, v)))
                .collect();
            if points.is_empty() {
                continue;
            }
            let color = COLORS[index % COLORS.len()];
            chart
                .draw_series(LineSeries::new(points, color.stroke_width(1)))
                .map_err(e)?
                .label(name.as_str())
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], color));
        }
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .draw()
            .map_err(e)?;
    }
    area.present().map_err(e)?;
    Ok(())
}
