//! PNG plots of an evaluation: the error histogram and the fraction of tips found against
//! the distance threshold. Text uses a system TrueType font (DejaVu, Liberation or FreeSans);
//! without one the plots are drawn without labels and the caller is told.

use std::path::Path;

use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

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

/// A confusion matrix as a heat map: `rows[t][p]` counts truth `t` given as `p`, each row
/// shaded by its share (so rare classes read as clearly as common ones), with the share in
/// percent written in each cell when a font was found.
pub fn confusion(path: &Path, rows: &[Vec<u64>], row_names: &[String], col_names: &[String], title: &str) -> PlotResult {
    let text = font();
    let cols = col_names.len().max(1) as u32;
    let n = rows.len().max(1) as u32;
    let cell = (720 / cols.max(n)).clamp(16, 48);
    let root = BitMapBackend::new(path, (cols * cell + 120, n * cell + 140)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| e.to_string())?;
    let mut b = ChartBuilder::on(&root);
    b.margin(15).x_label_area_size(if text { 40 } else { 5 }).y_label_area_size(if text { 70 } else { 5 });
    if text {
        b.caption(title, ("sans-serif", 18));
    }
    let mut chart = b.build_cartesian_2d((0u32..cols).into_segmented(), (0u32..n).into_segmented()).map_err(|e| e.to_string())?;
    let name = |names: &[String], v: &SegmentValue<u32>| match v {
        SegmentValue::CenterOf(i) => names.get(*i as usize).cloned().unwrap_or_default(),
        _ => String::new(),
    };
    let x_name = |v: &SegmentValue<u32>| name(col_names, v);
    let y_name = |v: &SegmentValue<u32>| match v {
        SegmentValue::CenterOf(i) if *i < n => name(row_names, &SegmentValue::CenterOf(n - 1 - i)),
        _ => String::new(),
    };
    let mut mesh = chart.configure_mesh();
    mesh.disable_mesh();
    if text {
        mesh.x_desc("labelled as")
            .y_desc("truth")
            .x_labels(cols as usize)
            .y_labels(n as usize)
            .x_label_formatter(&x_name)
            .y_label_formatter(&y_name);
        mesh.draw().map_err(|e| e.to_string())?;
    } else {
        mesh.x_labels(0).y_labels(0).draw().map_err(|e| e.to_string())?;
    }
    let mut cells = Vec::new();
    for (t, row) in rows.iter().enumerate() {
        let total: u64 = row.iter().sum();
        for (p, &c) in row.iter().enumerate() {
            let share = if total > 0 { c as f64 / total as f64 } else { 0.0 };
            cells.push((p as u32, n - 1 - t as u32, share));
        }
    }
    chart
        .draw_series(cells.iter().map(|&(x, y, s)| {
            let (a, b) = ((SegmentValue::Exact(x), SegmentValue::Exact(y)), (SegmentValue::Exact(x + 1), SegmentValue::Exact(y + 1)));
            Rectangle::new([a, b], BLUE.mix(s.clamp(0.0, 1.0)).filled())
        }))
        .map_err(|e| e.to_string())?;
    if text && cell >= 24 {
        chart
            .draw_series(cells.iter().filter(|c| c.2 >= 0.005).map(|&(x, y, s)| {
                let colour = if s > 0.5 { WHITE } else { BLACK };
                let at = (SegmentValue::CenterOf(x), SegmentValue::CenterOf(y));
                Text::new(
                    format!("{:.0}", 100.0 * s),
                    at,
                    ("sans-serif", 11).into_font().color(&colour).pos(Pos::new(HPos::Center, VPos::Center)),
                )
            }))
            .map_err(|e| e.to_string())?;
    }
    root.present().map_err(|e| e.to_string())?;
    Ok(text)
}
