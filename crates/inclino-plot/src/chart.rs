//! Charts a person can read: line charts (linear or log axes) and bar charts, with title, axis
//! labels with units, and a legend. Written as SVG, or as PNG when the file name ends in `.png`
//! (the SVG rendered with resvg, text in the embedded DejaVu Sans, so no fonts are needed on the
//! machine that draws it).
use std::path::Path;

use plotters::prelude::*;

/// One named line of a chart.
#[derive(Debug, Clone)]
pub struct Series {
    /// Legend text.
    pub name: String,
    /// `(x, y)` points, in order.
    pub points: Vec<(f64, f64)>,
}

/// A line chart.
#[derive(Debug, Clone)]
pub struct LineChart {
    /// Title above the plot.
    pub title: String,
    /// X axis label, with its unit.
    pub x_label: String,
    /// Y axis label, with its unit.
    pub y_label: String,
    /// Logarithmic x axis (non-positive x are left out).
    pub log_x: bool,
    /// Logarithmic y axis (|y| is drawn; zeros are left out).
    pub log_y: bool,
    /// Draw markers at the points as well as lines.
    pub markers: bool,
    /// The lines.
    pub series: Vec<Series>,
}

/// Why a chart could not be drawn.
#[derive(Debug, thiserror::Error)]
#[error("cannot draw {path}: {message}")]
pub struct PlotError {
    /// The output file.
    pub path: String,
    /// What went wrong.
    pub message: String,
}

fn err(path: &Path, e: impl std::fmt::Display) -> PlotError {
    PlotError {
        path: path.display().to_string(),
        message: e.to_string(),
    }
}

fn range(values: impl Iterator<Item = f64>, log: bool) -> Option<(f64, f64)> {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in values.filter(|v| v.is_finite() && (!log || *v > 0.0)) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if !lo.is_finite() {
        return None;
    }
    if log {
        Some((lo / 1.5, hi * 1.5))
    } else if hi - lo < 1e-300 {
        Some((lo - 1.0, hi + 1.0))
    } else {
        let pad = 0.05 * (hi - lo);
        Some((lo - pad, hi + pad))
    }
}

/// A short tick label: plain decimals for ordinary magnitudes, scientific notation otherwise.
pub fn tick(v: f64) -> String {
    if v == 0.0 {
        return "0".into();
    }
    let a = v.abs();
    if !(1e-3..1e5).contains(&a) {
        let s = format!("{v:.1e}");
        return s.replace(".0e", "e");
    }
    let s = format!("{v:.4}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    s.to_string()
}

const PALETTE: [RGBColor; 10] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
    RGBColor(188, 189, 34),
    RGBColor(23, 190, 207),
];

impl LineChart {
    fn transformed(&self) -> Vec<(String, Vec<(f64, f64)>)> {
        self.series
            .iter()
            .map(|s| {
                let pts = s
                    .points
                    .iter()
                    .map(|&(x, y)| (x, if self.log_y { y.abs() } else { y }))
                    .filter(|&(x, y)| {
                        x.is_finite()
                            && y.is_finite()
                            && (!self.log_x || x > 0.0)
                            && (!self.log_y || y > 0.0)
                    })
                    .collect();
                (s.name.clone(), pts)
            })
            .collect()
    }

    /// Draw the chart to an SVG or PNG file (`width` × `height` pixels; PNG for a `.png` name).
    pub fn write(&self, path: &Path, width: u32, height: u32) -> Result<(), PlotError> {
        let data = self.transformed();
        let xs = data.iter().flat_map(|(_, p)| p.iter().map(|q| q.0));
        let ys = data.iter().flat_map(|(_, p)| p.iter().map(|q| q.1));
        let (Some(xr), Some(yr)) = (range(xs, self.log_x), range(ys, self.log_y)) else {
            return Err(err(path, "no finite data to plot"));
        };
        let mut svg = String::new();
        let root = SVGBackend::with_string(&mut svg, (width, height)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| err(path, e))?;
        let mut builder = ChartBuilder::on(&root);
        builder
            .caption(&self.title, ("sans-serif", 20))
            .margin(12)
            .x_label_area_size(45)
            .y_label_area_size(80);
        macro_rules! draw {
            ($chart:expr) => {{
                let mut chart = $chart.map_err(|e| err(path, e))?;
                chart
                    .configure_mesh()
                    .x_desc(self.x_label.as_str())
                    .y_desc(self.y_label.as_str())
                    .x_label_formatter(&|v| tick(*v))
                    .y_label_formatter(&|v| tick(*v))
                    .draw()
                    .map_err(|e| err(path, e))?;
                for (i, (name, pts)) in data.iter().enumerate() {
                    let color = PALETTE[i % PALETTE.len()];
                    chart
                        .draw_series(LineSeries::new(pts.iter().copied(), color.stroke_width(2)))
                        .map_err(|e| err(path, e))?
                        .label(name.as_str())
                        .legend(move |(x, y)| {
                            PathElement::new(vec![(x, y), (x + 18, y)], color.stroke_width(2))
                        });
                    if self.markers {
                        chart
                            .draw_series(pts.iter().map(|&p| Circle::new(p, 3, color.filled())))
                            .map_err(|e| err(path, e))?;
                    }
                }
                chart
                    .configure_series_labels()
                    .background_style(WHITE.mix(0.85))
                    .border_style(BLACK)
                    .position(SeriesLabelPosition::UpperLeft)
                    .draw()
                    .map_err(|e| err(path, e))?;
            }};
        }
        match (self.log_x, self.log_y) {
            (false, false) => draw!(builder.build_cartesian_2d(xr.0..xr.1, yr.0..yr.1)),
            (true, false) => {
                draw!(builder.build_cartesian_2d((xr.0..xr.1).log_scale(), yr.0..yr.1))
            }
            (false, true) => {
                draw!(builder.build_cartesian_2d(xr.0..xr.1, (yr.0..yr.1).log_scale()))
            }
            (true, true) => {
                draw!(builder.build_cartesian_2d((xr.0..xr.1).log_scale(), (yr.0..yr.1).log_scale()))
            }
        }
        root.present().map_err(|e| err(path, e))?;
        drop(root);
        save(path, &svg, width, height)
    }
}

/// A grouped bar chart: one group per category, one bar per series.
#[derive(Debug, Clone)]
pub struct BarChart {
    /// Title.
    pub title: String,
    /// Y axis label with unit.
    pub y_label: String,
    /// Category names (x axis).
    pub categories: Vec<String>,
    /// `(series name, one value per category)`.
    pub series: Vec<(String, Vec<f64>)>,
}

impl BarChart {
    /// Draw the chart to an SVG or PNG file (`width` × `height` pixels; PNG for a `.png` name).
    pub fn write(&self, path: &Path, width: u32, height: u32) -> Result<(), PlotError> {
        let n_cat = self.categories.len();
        let n_ser = self.series.len().max(1);
        let ymax = self
            .series
            .iter()
            .flat_map(|(_, v)| v.iter().copied())
            .filter(|v| v.is_finite())
            .fold(0.0f64, f64::max);
        if n_cat == 0 || ymax <= 0.0 {
            return Err(err(path, "no positive data to plot"));
        }
        let longest = self
            .categories
            .iter()
            .map(|c| c.chars().count())
            .max()
            .unwrap_or(0);
        let label_area = (16 + 6 * longest as u32).min(height / 2);
        let mut svg = String::new();
        let root = SVGBackend::with_string(&mut svg, (width, height)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| err(path, e))?;
        let mut chart = ChartBuilder::on(&root)
            .caption(&self.title, ("sans-serif", 20))
            .margin(12)
            .x_label_area_size(label_area)
            .y_label_area_size(70)
            .build_cartesian_2d(0.0..n_cat as f64, 0.0..ymax * 1.1)
            .map_err(|e| err(path, e))?;
        chart
            .configure_mesh()
            .disable_x_mesh()
            .x_labels(0)
            .y_desc(self.y_label.as_str())
            .draw()
            .map_err(|e| err(path, e))?;
        // Category names under their groups, written downwards so that long file names fit.
        let font = ("sans-serif", 12)
            .into_font()
            .transform(FontTransform::Rotate90);
        for (i, name) in self.categories.iter().enumerate() {
            let (x, y) = chart.backend_coord(&(i as f64 + 0.5, 0.0));
            root.draw(&Text::new(name.as_str(), (x - 6, y + 6), font.clone()))
                .map_err(|e| err(path, e))?;
        }
        let width_each = 0.8 / n_ser as f64;
        for (si, (name, values)) in self.series.iter().enumerate() {
            let color = PALETTE[si % PALETTE.len()];
            chart
                .draw_series(
                    values
                        .iter()
                        .enumerate()
                        .filter(|(_, v)| v.is_finite())
                        .map(|(ci, &v)| {
                            let x0 = ci as f64 + 0.1 + si as f64 * width_each;
                            Rectangle::new(
                                [(x0, 0.0), (x0 + width_each, v.min(ymax * 1.1))],
                                color.filled(),
                            )
                        }),
                )
                .map_err(|e| err(path, e))?
                .label(name.as_str())
                .legend(move |(x, y)| {
                    Rectangle::new([(x, y - 5), (x + 12, y + 5)], color.filled())
                });
        }
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .position(SeriesLabelPosition::UpperRight)
            .draw()
            .map_err(|e| err(path, e))?;
        drop(chart);
        root.present().map_err(|e| err(path, e))?;
        drop(root);
        save(path, &svg, width, height)
    }
}

/// DejaVu Sans (Bitstream Vera licence, see `assets/DejaVuSans-LICENSE`), for PNG text.
const FONT: &[u8] = include_bytes!("../assets/DejaVuSans.ttf");

/// Write the chart's SVG text to `path`, or render it to PNG when the name ends in `.png`.
fn save(path: &Path, svg: &str, width: u32, height: u32) -> Result<(), PlotError> {
    let ext = path
        .extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase());
    let png = match ext.as_deref() {
        Some("png") => true,
        Some("svg") => false,
        _ => {
            return Err(err(
                path,
                "a chart is written as .svg or .png: name the file so (nothing else is drawn)",
            ))
        }
    };
    if !png {
        return inclino_io::output_file::write_file(path, svg).map_err(|e| err(path, e));
    }
    let mut opt = resvg::usvg::Options::default();
    {
        let db = opt.fontdb_mut();
        db.load_font_data(FONT.to_vec());
        db.set_sans_serif_family("DejaVu Sans");
    }
    opt.font_family = "DejaVu Sans".into();
    let tree = resvg::usvg::Tree::from_str(svg, &opt).map_err(|e| err(path, e))?;
    let mut pixmap = resvg::tiny_skia::Pixmap::new(width, height)
        .ok_or_else(|| err(path, "empty image size"))?;
    pixmap.fill(resvg::tiny_skia::Color::WHITE);
    resvg::render(
        &tree,
        resvg::tiny_skia::Transform::default(),
        &mut pixmap.as_mut(),
    );
    let bytes = pixmap.encode_png().map_err(|e| err(path, e))?;
    inclino_io::output_file::write_file(path, bytes).map_err(|e| err(path, e))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ticks_are_short() {
        assert_eq!(tick(0.30000000000000004), "0.3");
        assert_eq!(tick(9.999999999999e-5), "1e-4");
        assert_eq!(tick(2.5e-7), "2.5e-7");
        assert_eq!(tick(120.0), "120");
        assert_eq!(tick(0.0), "0");
    }

    #[test]
    fn a_png_name_gives_a_png_with_its_text_drawn() {
        let dir = tempfile::tempdir().unwrap();
        let chart = BarChart {
            title: "RMSE".into(),
            y_label: "inclination RMSE (°)".into(),
            categories: vec!["01_undisturbed_slow_rotation_A".into(), "mean".into()],
            series: vec![
                ("default".into(), vec![0.6, 0.63]),
                ("kalman".into(), vec![0.8, 0.79]),
            ],
        };
        let (png, svg) = (dir.path().join("c.png"), dir.path().join("c.svg"));
        chart.write(&png, 800, 400).unwrap();
        chart.write(&svg, 800, 400).unwrap();
        let bytes = std::fs::read(&png).unwrap();
        assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n");
        assert!(std::fs::read_to_string(&svg).unwrap().contains("<svg"));
        // Text was rendered: the title's glyphs make dark pixels in the top band.
        let img = resvg::tiny_skia::Pixmap::load_png(&png).unwrap();
        let dark = (0..800 * 30)
            .filter(|&i| img.pixels()[i].red() < 128)
            .count();
        assert!(dark > 20, "{dark} dark pixels in the title band");
    }

    #[test]
    fn draws_a_log_log_chart_with_labels() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("c.svg");
        let chart = LineChart {
            title: "drift".into(),
            x_label: "ΩT (rad)".into(),
            y_label: "|ε_x| / (Ω sin²a)".into(),
            log_x: true,
            log_y: true,
            markers: true,
            series: vec![Series {
                name: "rv2".into(),
                points: vec![(0.1, -1e-8), (0.2, -1.6e-7), (0.4, -2.6e-6)],
            }],
        };
        chart.write(&p, 640, 480).unwrap();
        let svg = std::fs::read_to_string(&p).unwrap();
        assert!(svg.contains("<svg") && svg.contains("rv2") && svg.contains("drift"));
        let empty = LineChart {
            series: vec![],
            ..chart
        };
        assert!(empty.write(&p, 640, 480).is_err());
    }
}
