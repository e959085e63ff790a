//! PNG plots of an evaluation: the error histogram and the fraction of tips found against
//! the distance threshold. Text uses a system TrueType font (DejaVu, Liberation or FreeSans);
//! without one the plots are drawn without labels and the caller is told.

use std::path::Path;

use plotters::prelude::*;

const FONTS: [&str; 5] = [
    "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/TTF/DejaVuSans.ttf",
    "/usr/share/fonts/truetype/liberation/LiberationSans-Regular.ttf",
    "/usr/share/fonts/truetype/freefont/FreeSans.ttf",
    "/System/Library/Fonts/Supplemental/Arial.ttf",
];

/// Register a font for plotters once; false when none was found.
fn font() -> bool {
    static FOUND: std::sync::OnceLock<bool> = std::sync::OnceLock::new();
    *FOUND.get_or_init(|| {
        for p in FONTS {
            if let Ok(bytes) = std::fs::read(p) {
                let leaked: &'static [u8] = Box::leak(bytes.into_boxed_slice());
                if plotters::style::register_font("sans-serif", FontStyle::Normal, leaked).is_ok() {
                    return true;
                }
            }
        }
        false
    })
}

type PlotResult = Result<bool, String>;

/// Histogram of errors (mm) within 50 mm, 1 mm bins. Returns whether text was drawn.
pub fn error_histogram(path: &Path, errors_mm: &[f64], title: &str) -> PlotResult {
    let text = font();
    let root = BitMapBackend::new(path, (800, 500)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| e.to_string())?;
    let mut counts = [0u32; 50];
    for &e in errors_mm {
        if (0.0..50.0).contains(&e) {
            counts[e as usize] += 1;
        }
    }
    let ymax = counts.iter().copied().max().unwrap_or(1).max(1);
    let mut b = ChartBuilder::on(&root);
    b.margin(15).x_label_area_size(if text { 40 } else { 5 }).y_label_area_size(if text { 60 } else { 5 });
    if text {
        b.caption(title, ("sans-serif", 22));
    }
    let mut chart = b.build_cartesian_2d(0u32..50u32, 0u32..(ymax + ymax / 10 + 1)).map_err(|e| e.to_string())?;
    let mut mesh = chart.configure_mesh();
    mesh.disable_x_mesh();
    if text {
        mesh.x_desc("3D error of paired tips (mm)").y_desc("tips");
    } else {
        mesh.x_labels(0).y_labels(0);
    }
    mesh.draw().map_err(|e| e.to_string())?;
    chart
        .draw_series(counts.iter().enumerate().map(|(i, &c)| Rectangle::new([(i as u32, 0), (i as u32 + 1, c)], BLUE.mix(0.6).filled())))
        .map_err(|e| e.to_string())?;
    root.present().map_err(|e| e.to_string())?;
    Ok(text)
}

/// Fraction of truth tips found against the distance threshold.
pub fn recall_curve(path: &Path, thresholds_mm: &[f64], recall: &[f64], title: &str) -> PlotResult {
    let text = font();
    let root = BitMapBackend::new(path, (800, 500)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| e.to_string())?;
    let xmax = thresholds_mm.last().copied().unwrap_or(50.0);
    let mut b = ChartBuilder::on(&root);
    b.margin(15).x_label_area_size(if text { 40 } else { 5 }).y_label_area_size(if text { 60 } else { 5 });
    if text {
        b.caption(title, ("sans-serif", 22));
    }
    let mut chart = b.build_cartesian_2d(0f64..xmax, 0f64..1.0).map_err(|e| e.to_string())?;
    let mut mesh = chart.configure_mesh();
    if text {
        mesh.x_desc("distance threshold (mm)").y_desc("fraction of tips found");
    } else {
        mesh.x_labels(0).y_labels(0);
    }
    mesh.draw().map_err(|e| e.to_string())?;
    chart
        .draw_series(LineSeries::new(thresholds_mm.iter().copied().zip(recall.iter().copied()), BLUE.stroke_width(3)))
        .map_err(|e| e.to_string())?;
    chart.draw_series(LineSeries::new([(10.0, 0.0), (10.0, 1.0)], RED.mix(0.5))).map_err(|e| e.to_string())?;
    root.present().map_err(|e| e.to_string())?;
    Ok(text)
}
