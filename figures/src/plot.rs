//! Box plots of "grasps tested until the first valid one", in the style of
//! Fig. 9 of Berenson et al., "Grasp Planning in Complex Scenes" (2007).
//!
//! For every group (typically one object) two boxes are drawn side by side:
//! the *naive* order (grasps tried in random order) and the *scored* order
//! (grasps tried in the order of the grasp-scoring function). The value axis
//! is logarithmic, so every value must be at least 1.
//!
//! Each box spans the first to the third quartile, the line inside it is the
//! median, the whiskers reach the minimum and the maximum, and a white circle
//! marks the mean. Quartiles come from [`planner::benchmark::box_stats`].
//!
//! [`box_plot`] writes a PNG or an SVG file, chosen by the file extension.
//! Text is rendered with a bundled copy of DejaVu Sans (registered with
//! plotters once, under the family name `"sans-serif"`), so no system fonts
//! are needed.

use std::panic::{self, AssertUnwindSafe};
use std::path::Path;
use std::sync::OnceLock;

use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use planner::benchmark::{box_stats, BoxStats};

use crate::{Error, Result};

/// The bundled font (DejaVu Sans, Bitstream Vera license; see
/// `assets/DejaVuSans.LICENSE`).
const FONT_BYTES: &[u8] = include_bytes!("../assets/DejaVuSans.ttf");
/// Family name the font is registered under and the drawing code uses.
pub(crate) const FONT_FAMILY: &str = "sans-serif";

/// Output size in pixels.
const WIDTH: u32 = 800;
const HEIGHT: u32 = 500;
/// Height of the band above the chart that holds the title and the legend.
const HEADER_HEIGHT: u32 = 78;

/// Legend texts of the two series.
const NAIVE_LABEL: &str = "naive (random order, mean of 10)";
const SCORED_LABEL: &str = "scored (rank order)";

/// Outline and fill colours (fills are opaque so they render exactly).
const NAIVE_EDGE: RGBColor = RGBColor(204, 85, 0);
const NAIVE_FILL: RGBColor = RGBColor(253, 190, 133);
const SCORED_EDGE: RGBColor = RGBColor(31, 90, 170);
const SCORED_FILL: RGBColor = RGBColor(158, 202, 225);

/// Horizontal distance of a box centre from its group centre, and the half
/// width of a box, in group units (groups are 1 unit apart).
const BOX_OFFSET: f64 = 0.2;
const BOX_HALF_WIDTH: f64 = 0.16;
/// Space below the lowest decade, as a fraction of the axis' log span.
const BOTTOM_PAD: f64 = 0.04;
/// Radius of the mean marker in pixels.
const MEAN_RADIUS: i32 = 5;

/// One group of the plot: the values for the naive and the scored order.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct BoxGroup {
    /// Label shown under the group, e.g. `"object 1"`.
    pub label: String,
    /// Grasps tested until the first valid one with the random order.
    pub naive: Vec<f64>,
    /// Grasps tested until the first valid one with the scored order.
    pub scored: Vec<f64>,
}

/// Output format, chosen from the file extension.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Format {
    Png,
    Svg,
}

/// Statistics of one group, ready to draw.
struct GroupStats<'a> {
    label: &'a str,
    naive: Option<BoxStats>,
    scored: Option<BoxStats>,
}

/// Draws a box plot of `groups` to `path`, with a logarithmic value axis.
///
/// The file is a PNG if `path` ends in `.png` and an SVG if it ends in
/// `.svg` (case-insensitive); the image is 800×500 pixels. The value axis
/// runs from the largest power of 10 not above the smallest value (1 for
/// values below 10) to the smallest power of 10 strictly above the largest
/// value; a small margin (4 % of the axis height) is left below the lowest
/// power of 10 so that values equal to it stay visible. Either vector of a group may be empty, in which case only the
/// other box is drawn.
///
/// # Errors
///
/// [`Error::InvalidInput`] if the extension is neither `.png` nor `.svg`,
/// `groups` is empty, a group has no values at all, or a value is NaN,
/// infinite or below 1 (which a log axis cannot show).
///
/// [`Error::Plot`] if the parent directory of `path` does not exist, or if
/// rendering or writing the file fails.
pub fn box_plot(path: &Path, title: &str, y_label: &str, groups: &[BoxGroup]) -> Result<()> {
    let format = output_format(path)?;
    let stats = validate(groups)?;
    let (y_min, y_max) = y_range(&stats)?;
    check_parent_dir(path)?;
    ensure_font(path)?;

    let plot_err = |reason: String| Error::Plot {
        path: path.to_path_buf(),
        reason,
    };
    // Last line of defence: plotters and its backends may panic on some
    // internal errors; turn such a panic into an error value.
    let outcome = panic::catch_unwind(AssertUnwindSafe(|| -> Result<()> {
        match format {
            Format::Png => {
                let root = BitMapBackend::new(path, (WIDTH, HEIGHT)).into_drawing_area();
                draw(&root, title, y_label, &stats, (y_min, y_max)).map_err(plot_err)?;
                root.present().map_err(|e| plot_err(e.to_string()))
            }
            Format::Svg => {
                let mut svg = String::new();
                {
                    let root =
                        SVGBackend::with_string(&mut svg, (WIDTH, HEIGHT)).into_drawing_area();
                    draw(&root, title, y_label, &stats, (y_min, y_max)).map_err(plot_err)?;
                    root.present().map_err(|e| plot_err(e.to_string()))?;
                }
                std::fs::write(path, svg).map_err(|e| plot_err(e.to_string()))
            }
        }
    }));
    outcome.unwrap_or_else(|payload| {
        let msg = payload
            .downcast_ref::<&str>()
            .map(|s| s.to_string())
            .or_else(|| payload.downcast_ref::<String>().cloned())
            .unwrap_or_else(|| "unknown panic".to_string());
        Err(plot_err(format!("plotting library panicked: {msg}")))
    })
}

/// Picks the output format from the extension of `path`.
fn output_format(path: &Path) -> Result<Format> {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    match ext.as_deref() {
        Some("png") => Ok(Format::Png),
        Some("svg") => Ok(Format::Svg),
        _ => Err(Error::InvalidInput(format!(
            "plot file {} must end in .png or .svg",
            path.display()
        ))),
    }
}

/// Checks every value and computes the statistics of every box.
fn validate(groups: &[BoxGroup]) -> Result<Vec<GroupStats<'_>>> {
    if groups.is_empty() {
        return Err(Error::InvalidInput(
            "box plot needs at least one group".into(),
        ));
    }
    groups
        .iter()
        .map(|g| {
            if g.naive.is_empty() && g.scored.is_empty() {
                return Err(Error::InvalidInput(format!(
                    "group {:?} has no values",
                    g.label
                )));
            }
            for (series, values) in [("naive", &g.naive), ("scored", &g.scored)] {
                if let Some(v) = values.iter().find(|v| !v.is_finite() || **v < 1.0) {
                    return Err(Error::InvalidInput(format!(
                        "group {:?}, {series}: value {v} is not a finite number >= 1 \
                         (required on a log axis)",
                        g.label
                    )));
                }
            }
            Ok(GroupStats {
                label: &g.label,
                naive: box_stats(&g.naive),
                scored: box_stats(&g.scored),
            })
        })
        .collect()
}

/// Largest integer `e` with `10^e <= x`, for finite `x >= 1`, robust to
/// rounding in `log10`.
fn decade_floor(x: f64) -> i32 {
    let mut e = x.log10().floor() as i32;
    while 10f64.powi(e) > x {
        e -= 1;
    }
    while 10f64.powi(e + 1) <= x {
        e += 1;
    }
    e
}

/// Value axis range: powers of 10 around all values.
fn y_range(stats: &[GroupStats<'_>]) -> Result<(f64, f64)> {
    let all = stats
        .iter()
        .flat_map(|g| g.naive.iter().chain(g.scored.iter()));
    let (lo, hi) = all.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), s| {
        (lo.min(s.min), hi.max(s.max))
    });
    let y_min = 10f64.powi(decade_floor(lo));
    let y_max = 10f64.powi(decade_floor(hi) + 1);
    if !y_max.is_finite() {
        return Err(Error::InvalidInput(format!(
            "value {hi} is too large to plot"
        )));
    }
    Ok((y_min, y_max))
}

/// Fails if the directory that would hold `path` does not exist.
fn check_parent_dir(path: &Path) -> Result<()> {
    let parent = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    match std::fs::metadata(parent) {
        // Whether the directory is writable is left to the write itself,
        // which reports failure as an error (permission bits do not tell,
        // e.g. for root or on read-only mounts).
        Ok(m) if m.is_dir() => Ok(()),
        Ok(_) => Err(Error::Plot {
            path: path.to_path_buf(),
            reason: format!("{} is not a directory", parent.display()),
        }),
        Err(e) => Err(Error::Plot {
            path: path.to_path_buf(),
            reason: format!("directory {}: {e}", parent.display()),
        }),
    }
}

/// Registers the bundled font with plotters, once per process.
pub(crate) fn ensure_font(path: &Path) -> Result<()> {
    static REGISTERED: OnceLock<bool> = OnceLock::new();
    let ok = *REGISTERED.get_or_init(|| {
        plotters::style::register_font(FONT_FAMILY, FontStyle::Normal, FONT_BYTES).is_ok()
    });
    if ok {
        Ok(())
    } else {
        Err(Error::Plot {
            path: path.to_path_buf(),
            reason: "the bundled font could not be loaded".into(),
        })
    }
}

/// Text of a tick label on the log axis (only powers of 10 are labelled).
fn tick_label(v: f64) -> String {
    if !(1.0..1e6).contains(&v) {
        format!("{v:e}")
    } else {
        format!("{}", v.round() as u64)
    }
}

/// Draws the whole figure on `root`; errors are returned as text.
fn draw<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    title: &str,
    y_label: &str,
    stats: &[GroupStats<'_>],
    (y_min, y_max): (f64, f64),
) -> std::result::Result<(), String> {
    let e = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
    root.fill(&WHITE).map_err(e)?;
    let (header, body) = root.split_vertically(HEADER_HEIGHT);

    // Title.
    let title_style = (FONT_FAMILY, 24)
        .into_font()
        .color(&BLACK)
        .pos(Pos::new(HPos::Center, VPos::Top));
    header
        .draw(&Text::new(title, (WIDTH as i32 / 2, 12), title_style))
        .map_err(e)?;

    // Legend, centred in one row under the title.
    let legend_font = (FONT_FAMILY, 16).into_font().color(&BLACK);
    let text_width = |s: &str| -> std::result::Result<i32, String> {
        let (w, _) = header.estimate_text_size(s, &legend_font).map_err(e)?;
        Ok(w as i32)
    };
    let (swatch, gap, spacing) = (22, 6, 28);
    let items = [
        (Some((NAIVE_FILL, NAIVE_EDGE)), NAIVE_LABEL),
        (Some((SCORED_FILL, SCORED_EDGE)), SCORED_LABEL),
        (None, "mean"),
    ];
    let mut total = -spacing;
    for (_, label) in &items {
        total += swatch + gap + text_width(label)? + spacing;
    }
    let mut x = (WIDTH as i32 - total) / 2;
    let y = 56;
    for (colors, label) in &items {
        match colors {
            Some((fill, edge)) => {
                header
                    .draw(&Rectangle::new(
                        [(x, y - 7), (x + swatch, y + 7)],
                        fill.filled(),
                    ))
                    .map_err(e)?;
                let (x1, y0, y1) = (x + swatch, y - 7, y + 7);
                header
                    .draw(&PathElement::new(
                        vec![(x, y0), (x1, y0), (x1, y1), (x, y1), (x, y0)],
                        edge.stroke_width(2),
                    ))
                    .map_err(e)?;
            }
            None => draw_mean_marker(&header, (x + swatch / 2, y)).map_err(e)?,
        }
        let label_style = legend_font.clone().pos(Pos::new(HPos::Left, VPos::Center));
        header
            .draw(&Text::new(*label, (x + swatch + gap, y), label_style))
            .map_err(e)?;
        x += swatch + gap + text_width(label)? + spacing;
    }

    // Chart.
    let n = stats.len() as f64;
    // A little room below the lowest decade, so that whiskers and boxes at
    // exactly `y_min` do not vanish into the x axis.
    let y_bottom = y_min / (y_max / y_min).powf(BOTTOM_PAD);
    let mut chart = ChartBuilder::on(&body)
        .margin_left(12)
        .margin_right(24)
        .margin_top(6)
        .margin_bottom(8)
        .x_label_area_size(36)
        .y_label_area_size(78)
        .build_cartesian_2d(-0.5..n - 0.5, (y_bottom..y_max).log_scale())
        .map_err(e)?;
    let decades = (y_max / y_min).log10().round() as usize;
    // Minor grid lines at 2..9 times each power of 10 (plotters' own light
    // lines are not spaced logarithmically).
    let mut decade = y_min;
    while decade < y_max {
        for m in 2..=9 {
            let v = decade * f64::from(m);
            chart
                .plotting_area()
                .draw(&PathElement::new(
                    vec![(-0.5, v), (n - 0.5, v)],
                    BLACK.mix(0.07),
                ))
                .map_err(e)?;
        }
        decade *= 10.0;
    }
    chart
        .configure_mesh()
        .disable_x_mesh()
        .x_labels(0)
        .y_labels(decades + 1)
        .y_label_formatter(&|v| tick_label(*v))
        .y_desc(y_label)
        .label_style((FONT_FAMILY, 15))
        .axis_desc_style((FONT_FAMILY, 17))
        .bold_line_style(BLACK.mix(0.2))
        .max_light_lines(0)
        .axis_style(BLACK.stroke_width(1))
        .draw()
        .map_err(e)?;

    let group_label_style = (FONT_FAMILY, 16)
        .into_font()
        .color(&BLACK)
        .pos(Pos::new(HPos::Center, VPos::Top));
    for (i, g) in stats.iter().enumerate() {
        let center = i as f64;
        for (box_stats, dx, fill, edge) in [
            (&g.naive, -BOX_OFFSET, NAIVE_FILL, NAIVE_EDGE),
            (&g.scored, BOX_OFFSET, SCORED_FILL, SCORED_EDGE),
        ] {
            if let Some(s) = box_stats {
                draw_box(&chart, center + dx, s, fill, edge).map_err(e)?;
            }
        }
        let (px, py) = chart.backend_coord(&(center, y_bottom));
        root.draw(&Text::new(
            g.label,
            (px, py + 10),
            group_label_style.clone(),
        ))
        .map_err(e)?;
    }
    Ok(())
}

/// Draws one box (whiskers, box, median, mean) centred at `x`.
fn draw_box<DB: DrawingBackend>(
    chart: &ChartContext<'_, DB, Cartesian2d<RangedCoordf64, LogCoord<f64>>>,
    x: f64,
    s: &BoxStats,
    fill: RGBColor,
    edge: RGBColor,
) -> std::result::Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let area = chart.plotting_area();
    let (l, r) = (x - BOX_HALF_WIDTH, x + BOX_HALF_WIDTH);
    let cap = BOX_HALF_WIDTH / 2.0;
    let line = edge.stroke_width(2);
    area.draw(&PathElement::new(vec![(x, s.min), (x, s.q1)], line))?;
    area.draw(&PathElement::new(vec![(x, s.q3), (x, s.max)], line))?;
    area.draw(&PathElement::new(
        vec![(x - cap, s.min), (x + cap, s.min)],
        line,
    ))?;
    area.draw(&PathElement::new(
        vec![(x - cap, s.max), (x + cap, s.max)],
        line,
    ))?;
    area.draw(&Rectangle::new([(l, s.q1), (r, s.q3)], fill.filled()))?;
    // A closed path rather than an unfilled rectangle: the SVG backend
    // ignores the stroke width of rectangles.
    area.draw(&PathElement::new(
        vec![(l, s.q1), (r, s.q1), (r, s.q3), (l, s.q3), (l, s.q1)],
        line,
    ))?;
    area.draw(&PathElement::new(
        vec![(l, s.median), (r, s.median)],
        BLACK.stroke_width(3),
    ))?;
    area.draw(&Circle::new((x, s.mean), MEAN_RADIUS, WHITE.filled()))?;
    area.draw(&Circle::new(
        (x, s.mean),
        MEAN_RADIUS,
        BLACK.stroke_width(2),
    ))
}

/// Draws the mean marker (white circle, black outline) at pixel `pos` of
/// `area`.
fn draw_mean_marker<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    pos: (i32, i32),
) -> std::result::Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    area.draw(&Circle::new(pos, MEAN_RADIUS, WHITE.filled()))?;
    area.draw(&Circle::new(pos, MEAN_RADIUS, BLACK.stroke_width(2)))
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::PathBuf;

    fn approx(a: f64, b: f64) -> bool {
        (a - b).abs() < 1e-12
    }

    /// A fresh scratch directory for one test.
    fn scratch_dir(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("plot_test_{}_{name}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        dir
    }

    fn sample_groups() -> Vec<BoxGroup> {
        vec![
            BoxGroup {
                label: "object 1".into(),
                naive: vec![12.0, 30.5, 45.0, 80.0, 150.0, 22.0],
                scored: vec![1.0, 1.0, 2.0, 3.0, 5.0],
            },
            BoxGroup {
                label: "object 2".into(),
                naive: vec![5.0, 9.0, 14.0, 20.0, 41.0],
                scored: vec![1.0, 2.0, 2.0, 4.0],
            },
            BoxGroup {
                label: "object 3".into(),
                naive: vec![100.0, 220.0, 400.0, 650.0],
                scored: vec![],
            },
        ]
    }

    #[test]
    fn stats_of_four_values() {
        // numpy.percentile([1, 2, 3, 4], [25, 50, 75]) == [1.75, 2.5, 3.25] (linear method)
        let s = box_stats(&[4.0, 2.0, 1.0, 3.0]).unwrap();
        assert!(approx(s.min, 1.0));
        assert!(approx(s.q1, 1.75));
        assert!(approx(s.median, 2.5));
        assert!(approx(s.q3, 3.25));
        assert!(approx(s.max, 4.0));
        assert!(approx(s.mean, 2.5));
        assert_eq!(s.n, 4);
    }

    /// The Python interpreter, by the rule of the whole workspace (the same as
    /// `integration_tests::python` in `tests/src/lib.rs`): `$PYTHON` when set and not empty,
    /// else the workspace's venv `build/venv/bin/python` when it exists, else `python3`.
    fn python() -> PathBuf {
        if let Some(p) = std::env::var_os("PYTHON").filter(|p| !p.is_empty()) {
            return PathBuf::from(p);
        }
        let venv = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../build/venv/bin/python");
        if venv.exists() {
            return venv;
        }
        PathBuf::from("python3")
    }

    /// numpy's min, 25th, 50th and 75th percentiles (its default, linear method), max and
    /// mean of each line of numbers of `input`, as the lines of its stdout.
    const NUMPY_STATS: &str = r#"
import sys
import numpy as np
for line in sys.stdin:
    v = np.array([float(x) for x in line.split()])
    q1, med, q3 = np.percentile(v, [25, 50, 75])
    print(" ".join(repr(float(x)) for x in (v.min(), q1, med, q3, v.max(), v.mean())))
"#;

    #[test]
    fn stats_match_numpy_percentile() {
        use std::io::Write;
        use std::process::{Command, Stdio};
        // Sizes 1 to 12 (odd and even, every rank position), repeated values, a spread over
        // decades, and the benchmark's shape (many small counts, a few large ones).
        let mut sets: Vec<Vec<f64>> = (1..=12)
            .map(|n| {
                (0..n)
                    .map(|i| ((i * 7 + 3) % 11) as f64 * 1.5 + 0.25)
                    .collect()
            })
            .collect();
        sets.push(vec![3.0, 3.0, 3.0, 1.0, 3.0]);
        sets.push(vec![1.0, 10.0, 100.0, 1000.0, 10000.0, 0.1]);
        sets.push(
            (0..97)
                .map(|i| 1.0 + ((i * i * 31) % 23) as f64 * (1 + i / 40) as f64)
                .collect(),
        );
        for g in sample_groups() {
            sets.extend([g.naive, g.scored].into_iter().filter(|v| !v.is_empty()));
        }
        let input: String = sets
            .iter()
            .map(|v| {
                let mut line = v
                    .iter()
                    .map(|x| format!("{x:?}"))
                    .collect::<Vec<_>>()
                    .join(" ");
                line.push('\n');
                line
            })
            .collect();
        let py = python();
        let mut child = Command::new(&py)
            .args(["-c", NUMPY_STATS])
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap_or_else(|e| panic!("{} not found ({e}): install python3 and numpy (scripts/install-deps makes build/venv)", py.display()));
        child
            .stdin
            .take()
            .unwrap()
            .write_all(input.as_bytes())
            .unwrap();
        let out = child.wait_with_output().unwrap();
        assert!(
            out.status.success(),
            "numpy failed with {} (install numpy: scripts/install-deps): {}",
            py.display(),
            String::from_utf8_lossy(&out.stderr)
        );
        let text = String::from_utf8(out.stdout).unwrap();
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(lines.len(), sets.len(), "numpy answered {text}");
        for (v, line) in sets.iter().zip(lines) {
            let want: Vec<f64> = line.split(' ').map(|x| x.parse().unwrap()).collect();
            let s = box_stats(v).unwrap();
            let got = [s.min, s.q1, s.median, s.q3, s.max, s.mean];
            for (what, (g, w)) in ["min", "q1", "median", "q3", "max", "mean"]
                .iter()
                .zip(got.iter().zip(&want))
            {
                assert!(
                    (g - w).abs() <= 1e-12 * w.abs().max(1.0),
                    "{what} of {v:?}: ours {g}, numpy {w}"
                );
            }
            assert_eq!(s.n, v.len());
        }
    }

    #[test]
    fn stats_of_five_values() {
        // numpy.percentile([1, 2, 4, 8, 100], [25, 50, 75]) == [2, 4, 8]
        let s = box_stats(&[100.0, 8.0, 4.0, 2.0, 1.0]).unwrap();
        assert!(approx(s.q1, 2.0));
        assert!(approx(s.median, 4.0));
        assert!(approx(s.q3, 8.0));
        assert!(approx(s.mean, 23.0));
    }

    #[test]
    fn stats_of_single_value() {
        let s = box_stats(&[7.0]).unwrap();
        for v in [s.min, s.q1, s.median, s.q3, s.max, s.mean] {
            assert!(approx(v, 7.0));
        }
        assert_eq!(s.n, 1);
    }

    #[test]
    fn stats_of_empty_or_nan_is_none() {
        assert!(box_stats(&[]).is_none());
        assert!(box_stats(&[1.0, f64::NAN]).is_none());
    }

    #[test]
    fn y_range_is_whole_decades() {
        let groups = sample_groups();
        let stats = validate(&groups).unwrap();
        assert_eq!(y_range(&stats).unwrap(), (1.0, 1000.0));
        let big = [BoxGroup {
            label: "x".into(),
            naive: vec![10.0, 1000.0],
            scored: vec![],
        }];
        let stats = validate(&big).unwrap();
        assert_eq!(y_range(&stats).unwrap(), (10.0, 10000.0));
    }

    #[test]
    fn png_is_valid_and_has_both_box_colours() {
        let path = scratch_dir("png").join("box.png");
        box_plot(&path, "Test", "grasps tested", &sample_groups()).unwrap();
        let bytes = std::fs::read(&path).unwrap();
        assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n");

        let decoder = png::Decoder::new(std::io::Cursor::new(bytes));
        let mut reader = decoder.read_info().unwrap();
        let mut buf = vec![0; reader.output_buffer_size()];
        let info = reader.next_frame(&mut buf).unwrap();
        assert_eq!((info.width, info.height), (WIDTH, HEIGHT));
        let channels = info.color_type.samples();
        assert!(channels >= 3);

        // Count pixels of each box fill colour below the header (so the
        // legend swatches are not counted).
        let count = |c: RGBColor| {
            buf[..info.buffer_size()]
                .chunks_exact(channels)
                .enumerate()
                .filter(|(i, px)| (*i as u32 / WIDTH) > HEADER_HEIGHT && px[..3] == [c.0, c.1, c.2])
                .count()
        };
        assert!(count(NAIVE_FILL) > 500, "naive boxes missing");
        assert!(count(SCORED_FILL) > 100, "scored boxes missing");
        std::fs::remove_file(&path).unwrap();
    }

    #[test]
    fn svg_is_written() {
        let path = scratch_dir("svg").join("box.svg");
        box_plot(&path, "Test", "grasps tested", &sample_groups()).unwrap();
        let text = std::fs::read_to_string(&path).unwrap();
        assert!(text.contains("<svg"));
        assert!(text.contains("object 2"));
        assert!(text.contains(SCORED_LABEL));
        std::fs::remove_file(&path).unwrap();
    }

    #[test]
    fn extension_is_case_insensitive() {
        let path = scratch_dir("upper").join("box.SVG");
        box_plot(&path, "T", "y", &sample_groups()).unwrap();
        std::fs::remove_file(&path).unwrap();
    }

    #[test]
    fn bad_inputs_are_errors() {
        let dir = scratch_dir("bad");
        let png = dir.join("bad.png");
        let with = |naive: Vec<f64>, scored: Vec<f64>| {
            vec![BoxGroup {
                label: "object 1".into(),
                naive,
                scored,
            }]
        };
        let invalid = |r: Result<()>| matches!(r, Err(Error::InvalidInput(_)));

        assert!(invalid(box_plot(&png, "t", "y", &[])));
        assert!(invalid(box_plot(&png, "t", "y", &with(vec![], vec![]))));
        assert!(invalid(box_plot(
            &png,
            "t",
            "y",
            &with(vec![1.0, f64::NAN], vec![1.0])
        )));
        assert!(invalid(box_plot(&png, "t", "y", &with(vec![0.0], vec![]))));
        assert!(invalid(box_plot(&png, "t", "y", &with(vec![], vec![0.5]))));
        assert!(invalid(box_plot(
            &png,
            "t",
            "y",
            &with(vec![f64::INFINITY], vec![])
        )));
        let good = sample_groups();
        assert!(invalid(box_plot(&dir.join("bad.jpg"), "t", "y", &good)));
        assert!(invalid(box_plot(&dir.join("noext"), "t", "y", &good)));
        assert!(!png.exists(), "nothing is written for bad input");

        let missing = dir.join("does/not/exist/plot.png");
        match box_plot(&missing, "t", "y", &good) {
            Err(Error::Plot { path, .. }) => assert_eq!(path, missing),
            other => panic!("expected Error::Plot, got {other:?}"),
        }
        // A directory that exists but cannot be written to, even by root.
        if cfg!(target_os = "linux") {
            for name in ["plot_test.png", "plot_test.svg"] {
                let unwritable = Path::new("/proc").join(name);
                assert!(matches!(
                    box_plot(&unwritable, "t", "y", &good),
                    Err(Error::Plot { .. })
                ));
            }
        }
        let missing_svg = dir.join("does/not/exist/plot.svg");
        assert!(matches!(
            box_plot(&missing_svg, "t", "y", &good),
            Err(Error::Plot { .. })
        ));
    }
}
