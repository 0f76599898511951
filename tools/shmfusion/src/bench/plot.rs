//! The latency CDF plot: one curve per series, log time axis, SVG or PNG by the file's extension.

use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::*;

const SIZE: (u32, u32) = (1100, 700);

/// The backends by file extension.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    Svg,
    Png,
}

/// The format `path` asks for; an error naming the path for any other extension.
pub fn format_of(path: &Path) -> anyhow::Result<Format> {
    let extension = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    match extension.as_deref() {
        Some("svg") => Ok(Format::Svg),
        Some("png") => Ok(Format::Png),
        _ => anyhow::bail!("--plot {}: must end in .svg or .png", path.display()),
    }
}

/// Writes the curves (label, [(ns, fraction ≤)]) to `path` (`.svg` or `.png`).
pub fn write(path: &Path, curves: &[(String, Vec<(u64, f64)>)]) -> anyhow::Result<()> {
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(|e| anyhow::anyhow!("{}: {e}", dir.display()))?;
    }
    let fail = |e: String| anyhow::anyhow!("{}: cannot draw the plot: {e}", path.display());
    crate::font::register();
    match format_of(path)? {
        Format::Svg => draw(SVGBackend::new(path, SIZE).into_drawing_area(), curves).map_err(fail),
        Format::Png => {
            draw(BitMapBackend::new(path, SIZE).into_drawing_area(), curves).map_err(fail)
        }
    }
}

fn draw<DB: DrawingBackend>(
    area: DrawingArea<DB, Shift>,
    curves: &[(String, Vec<(u64, f64)>)],
) -> Result<(), String> {
    let err = |e: &dyn std::fmt::Debug| format!("{e:?}");
    area.fill(&WHITE).map_err(|e| err(&e))?;
    let to_us = |ns: u64| (ns.max(1) as f64) / 1e3;
    let all = curves
        .iter()
        .flat_map(|(_, c)| c.iter().map(|&(ns, _)| to_us(ns)));
    let (lo, hi) = all.fold((f64::MAX, f64::MIN), |(lo, hi), v| (lo.min(v), hi.max(v)));
    let (lo, hi) = if lo <= hi {
        (lo * 0.8, hi * 1.25)
    } else {
        (0.1, 1000.0)
    };
    let mut chart = ChartBuilder::on(&area)
        .caption("shmfusion bench: latency CDF", ("sans-serif", 24))
        .margin(15)
        .x_label_area_size(45)
        .y_label_area_size(60)
        .build_cartesian_2d((lo..hi).log_scale(), 0.0..1.0)
        .map_err(|e| err(&e))?;
    chart
        .configure_mesh()
        .x_desc("latency, µs (log scale)")
        .y_desc("fraction of samples ≤ latency")
        .draw()
        .map_err(|e| err(&e))?;
    for (i, (label, points)) in curves.iter().enumerate() {
        let color = Palette99::pick(i).to_rgba();
        let style = if i < 2 {
            color.stroke_width(3)
        } else {
            color.stroke_width(2)
        };
        chart
            .draw_series(LineSeries::new(
                points.iter().map(|&(ns, q)| (to_us(ns), q)),
                style,
            ))
            .map_err(|e| err(&e))?
            .label(label.as_str())
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(3))
            });
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::LowerRight)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .draw()
        .map_err(|e| err(&e))?;
    area.present().map_err(|e| err(&e))?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn draws_svg_and_png_and_refuses_other_extensions() {
        let dir = std::env::temp_dir().join(format!("shmfusion-plot-{}", std::process::id()));
        let curves = vec![
            ("a".to_string(), vec![(1_000, 0.5), (2_000, 1.0)]),
            ("b".to_string(), vec![(5_000, 1.0)]),
        ];
        for name in ["cdf.svg", "cdf.PNG"] {
            let path = dir.join(name);
            write(&path, &curves).unwrap();
            assert!(std::fs::metadata(&path).unwrap().len() > 1000, "{name}");
        }
        assert!(write(&dir.join("cdf.gif"), &curves).is_err());
        write(&dir.join("empty.svg"), &[]).unwrap();
        std::fs::remove_dir_all(dir).unwrap();
    }
}
