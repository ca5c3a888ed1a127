//! Line charts: one or more panels stacked vertically that share the x axis, e.g. lift and
//! thrust over a flapping cycle, or the circulation Γ(s) along the span at several phases.

use crate::axes::{
    AxesText, Frame, LegendEntry, PALETTE, Scale, Swatch, Theme, draw_axes, draw_grid, draw_legend,
    fit_x_ticks, fit_y_ticks, legend_size, widen, x_axis_height, y_label_width, y_ticklabel_width,
};
use crate::canvas::{Canvas, Rgb, Stroke};
use crate::error::{PlotError, check_range, check_size};
use crate::ticks::Ticks;

/// A figure of vertically stacked panels sharing one x axis.
#[derive(Debug, Clone)]
pub struct LineChart {
    /// Figure title (empty for none).
    pub title: String,
    /// Image width \[px\].
    pub width: u32,
    /// Image height \[px\].
    pub height: u32,
    /// Panels from top to bottom; at least one.
    pub panels: Vec<Panel>,
    /// Multiplies all font sizes (1 = default: 16 px ticks, 18 px labels at 1200 px width).
    pub font_scale: f64,
}

impl Default for LineChart {
    fn default() -> Self {
        LineChart {
            title: String::new(),
            width: 1200,
            height: 800,
            panels: Vec::new(),
            font_scale: 1.0,
        }
    }
}

/// One panel of a [`LineChart`].
#[derive(Debug, Clone, Default)]
pub struct Panel {
    /// x-axis label with unit, e.g. `"t/T [-]"`. Only the bottom panel's label is drawn (the
    /// x axis is shared); if it is empty, the first non-empty one is used.
    pub x_label: String,
    /// y-axis label with unit, e.g. `"lift \[N\]"`.
    pub y_label: String,
    /// The curves; at least one.
    pub series: Vec<Series>,
    /// Horizontal reference lines `(y, label)`, drawn dashed grey (e.g. a cycle mean). A
    /// non-empty label adds a legend entry.
    pub hlines: Vec<(f64, String)>,
    /// x range of the shared axis. The first panel that sets it decides for all panels;
    /// otherwise the range spans all series of all panels.
    pub x_range: Option<(f64, f64)>,
    /// y range; `None` fits the data and reference lines with 5 % padding.
    pub y_range: Option<(f64, f64)>,
    /// x intervals `(start, end)` shaded light grey over the full height (e.g. downstrokes).
    pub shade: Vec<(f64, f64)>,
    /// Legend label for the shaded intervals (empty for no entry).
    pub shade_label: String,
}

/// One curve.
#[derive(Debug, Clone, Default)]
pub struct Series {
    /// Legend label (empty: not listed).
    pub label: String,
    /// Abscissae, len = n ≥ 1. Non-finite points break the line.
    pub x: Vec<f64>,
    /// Ordinates, len = n.
    pub y: Vec<f64>,
    /// Line colour; `None` takes the next colour of the Okabe–Ito palette.
    pub color: Option<[u8; 3]>,
    /// Draw dashed instead of solid.
    pub dashed: bool,
    /// Line width \[px\]; `None` for the default (2 px at 1200 px width).
    pub width_px: Option<f64>,
}

impl Series {
    /// A solid series with the default colour.
    pub fn new(label: impl Into<String>, x: Vec<f64>, y: Vec<f64>) -> Self {
        Series {
            label: label.into(),
            x,
            y,
            ..Default::default()
        }
    }
}

/// Grey used for shaded x intervals.
const SHADE: Rgb = [232, 232, 232];
/// Colour of reference lines.
const HLINE: Rgb = [90, 90, 90];

/// Draws a [`LineChart`] and returns PNG bytes.
///
/// # Errors
/// [`PlotError`] for an image size outside 64..=16384 px, no panels, a panel without series,
/// a series with `x.len() != y.len()` or without finite points, or a non-finite or empty
/// `x_range`/`y_range`, reference line or shaded interval.
pub fn line_chart(chart: &LineChart) -> Result<Vec<u8>, PlotError> {
    check_size("line chart", chart.width, chart.height)?;
    validate(chart)?;
    let th = Theme::new(chart.width, chart.font_scale);
    let (w, h) = (f64::from(chart.width), f64::from(chart.height));
    let mut c = Canvas::new(chart.width as usize, chart.height as usize);

    let x_scale = Scale::linear_padded(shared_x_range(chart)?, 0.0);
    check_range("shared x axis", (x_scale.min, x_scale.max))?;
    let x_label = chart
        .panels
        .last()
        .map(|p| p.x_label.as_str())
        .filter(|l| !l.is_empty())
        .or_else(|| {
            chart
                .panels
                .iter()
                .map(|p| p.x_label.as_str())
                .find(|l| !l.is_empty())
        })
        .unwrap_or("");

    // Vertical layout.
    let n = chart.panels.len();
    let top = th.pad + th.title_band(&chart.title);
    let bottom = h - th.pad - x_axis_height(x_label, true, &th);
    let gap = 1.2 * th.tick;
    let panel_h = (bottom - top - gap * (n as f64 - 1.0)) / n as f64;
    if panel_h < 30.0 {
        return Err(PlotError::input(
            "line chart",
            format!("{n} panels do not fit in {} px height", chart.height),
        ));
    }

    // Per-panel y scales and ticks, then the common left margin.
    let mut y_scales = Vec::with_capacity(n);
    let mut y_ticks = Vec::with_capacity(n);
    let mut tick_w = 0.0f64;
    let mut label_w = 0.0f64;
    for (k, p) in chart.panels.iter().enumerate() {
        let ys = match p.y_range {
            Some(r) => Scale::linear(r.0, r.1),
            None => Scale::linear_padded(panel_y_range(p, k)?, 0.05),
        };
        check_range(&format!("panels[{k}] y axis"), (ys.min, ys.max))?;
        let t = fit_y_ticks(&ys, panel_h, &th);
        tick_w = tick_w.max(y_ticklabel_width(&t, &th)?);
        label_w = label_w.max(y_label_width(&p.y_label, &th));
        y_scales.push(ys);
        y_ticks.push(t);
    }
    let x0 = th.pad + label_w + tick_w;
    let x1 = w - th.pad - 1.5 * th.tick;
    if x1 - x0 < 40.0 {
        return Err(PlotError::input(
            "line chart",
            format!(
                "labels leave no room for the plot in {} px width",
                chart.width
            ),
        ));
    }
    let x_ticks = fit_x_ticks(&x_scale, x1 - x0, &th)?;

    if !chart.title.is_empty() {
        c.text(&chart.title, 0.5 * (x0 + x1), th.pad, &th.title_spec())?;
    }

    let mut palette = 0usize;
    for (k, p) in chart.panels.iter().enumerate() {
        let y0 = (top + k as f64 * (panel_h + gap)).round();
        let f = Frame {
            x0: x0.round(),
            y0,
            x1: x1.round(),
            y1: (y0 + panel_h).round(),
            xs: x_scale,
            ys: y_scales[k],
        };
        let last = k + 1 == n;
        draw_panel(&mut c, &f, p, &x_ticks, &y_ticks[k], &th, &mut palette)?;
        let opt = AxesText {
            x_label: if last { x_label } else { "" },
            y_label: &p.y_label,
            x_tick_labels: last,
            y_tick_labels: true,
            y_label_offset: tick_w,
        };
        draw_axes(&mut c, &f, &x_ticks, &y_ticks[k], &opt, &th)?;
    }
    c.to_png()
}

fn draw_panel(
    c: &mut Canvas,
    f: &Frame,
    p: &Panel,
    xt: &Ticks,
    yt: &Ticks,
    th: &Theme,
    palette: &mut usize,
) -> Result<(), PlotError> {
    f.clip(c);
    for &(a, b) in &p.shade {
        c.fill_rect(f.px(a.min(b)), f.y0, f.px(a.max(b)), f.y1, SHADE, 1.0);
    }
    c.reset_clip();
    draw_grid(c, f, xt, yt, th);
    f.clip(c);
    let hline = Stroke::solid(HLINE, 1.5 * th.s).dashed(7.0 * th.s, 4.0 * th.s);
    for &(y, _) in &p.hlines {
        let py = f.py(y);
        c.stroke(&[[f.x0, py], [f.x1, py]], &hline);
    }
    let mut entries = Vec::new();
    let mut paths: Vec<Vec<[f64; 2]>> = Vec::new();
    for s in &p.series {
        let color = s.color.unwrap_or_else(|| {
            let col = PALETTE[*palette % PALETTE.len()];
            *palette += 1;
            col
        });
        let width = s.width_px.unwrap_or(th.line);
        let dash = s.dashed.then_some((3.5 * width + 2.0, 2.5 * width + 1.0));
        let mut st = Stroke::solid(color, width);
        st.dash = dash;
        let pts: Vec<[f64; 2]> =
            s.x.iter()
                .zip(&s.y)
                .map(|(&x, &y)| {
                    if x.is_finite() && y.is_finite() {
                        f.px_of([x, y])
                    } else {
                        [f64::NAN, f64::NAN]
                    }
                })
                .collect();
        if pts.len() == 1 || pts.iter().filter(|q| q[0].is_finite()).count() == 1 {
            // A lone point has no line: mark it.
            for q in pts.iter().filter(|q| q[0].is_finite()) {
                c.fill_circle(q[0], q[1], 1.5 * width, color, 1.0);
            }
        }
        c.stroke(&pts, &st);
        if !s.label.is_empty() {
            entries.push(LegendEntry {
                swatch: Swatch::Line { color, width, dash },
                label: s.label.clone(),
            });
        }
        paths.push(pts);
    }
    c.reset_clip();
    let series_entries = entries.len();
    for (y, label) in &p.hlines {
        if !label.is_empty() {
            entries.push(LegendEntry {
                swatch: Swatch::Line {
                    color: HLINE,
                    width: hline.width,
                    dash: hline.dash,
                },
                label: label.clone(),
            });
            let py = f.py(*y);
            paths.push(vec![[f.x0, py], [f.x1, py]]);
        }
    }
    if !p.shade.is_empty() && !p.shade_label.is_empty() {
        entries.push(LegendEntry {
            swatch: Swatch::Patch(SHADE),
            label: p.shade_label.clone(),
        });
    }
    let extra = entries.len() - series_entries;
    if (p.series.len() > 1 && series_entries > 0) || extra > 0 {
        let (lw, lh) = legend_size(&entries, th)?;
        let (x, y) = best_legend_spot(f, &paths, lw, lh, 0.6 * th.legend);
        draw_legend(c, &entries, x, y, th)?;
    }
    Ok(())
}

/// Top-left corner of the candidate legend position covering the fewest curve samples.
/// Candidates in order of preference: upper right, upper left, lower right, lower left,
/// upper centre, lower centre.
pub(crate) fn best_legend_spot(
    f: &Frame,
    paths: &[Vec<[f64; 2]>],
    w: f64,
    h: f64,
    m: f64,
) -> (f64, f64) {
    let cx = 0.5 * (f.x0 + f.x1 - w);
    let spots = [
        (f.x1 - m - w, f.y0 + m),
        (f.x0 + m, f.y0 + m),
        (f.x1 - m - w, f.y1 - m - h),
        (f.x0 + m, f.y1 - m - h),
        (cx, f.y0 + m),
        (cx, f.y1 - m - h),
    ];
    let mut samples = Vec::new();
    for path in paths {
        for seg in path.windows(2) {
            let (a, b) = (seg[0], seg[1]);
            if !(a[0].is_finite() && b[0].is_finite() && a[1].is_finite() && b[1].is_finite()) {
                continue;
            }
            let len = ((b[0] - a[0]).powi(2) + (b[1] - a[1]).powi(2)).sqrt();
            let k = ((len / 3.0).ceil() as usize).clamp(1, 2000);
            for i in 0..=k {
                let t = i as f64 / k as f64;
                samples.push([a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])]);
            }
        }
    }
    let pad = 4.0;
    let score = |&(x, y): &(f64, f64)| {
        samples
            .iter()
            .filter(|p| {
                p[0] >= x - pad && p[0] <= x + w + pad && p[1] >= y - pad && p[1] <= y + h + pad
            })
            .count()
    };
    let mut best = spots[0];
    let mut best_score = usize::MAX;
    for s in &spots {
        let sc = score(s);
        if sc < best_score {
            best = *s;
            best_score = sc;
        }
    }
    best
}

fn validate(chart: &LineChart) -> Result<(), PlotError> {
    if chart.panels.is_empty() {
        return Err(PlotError::empty("line chart panels"));
    }
    for (k, p) in chart.panels.iter().enumerate() {
        if p.series.is_empty() {
            return Err(PlotError::empty(format!("panels[{k}].series")));
        }
        for (i, s) in p.series.iter().enumerate() {
            let what = format!("panels[{k}].series[{i}]");
            if s.x.len() != s.y.len() {
                return Err(PlotError::mismatch(
                    format!("{what}.y (x and y)"),
                    s.x.len(),
                    s.y.len(),
                ));
            }
            if !s
                .x
                .iter()
                .zip(&s.y)
                .any(|(x, y)| x.is_finite() && y.is_finite())
            {
                return Err(PlotError::empty(format!("{what}.x/y")));
            }
            if let Some(wd) = s.width_px
                && !(wd.is_finite() && wd > 0.0 && wd <= 100.0)
            {
                return Err(PlotError::input(
                    format!("{what}.width_px"),
                    "must be in (0, 100] px",
                ));
            }
        }
        if let Some(r) = p.x_range {
            check_range(&format!("panels[{k}].x_range"), r)?;
        }
        if let Some(r) = p.y_range {
            check_range(&format!("panels[{k}].y_range"), r)?;
        }
        for (i, (y, _)) in p.hlines.iter().enumerate() {
            if !y.is_finite() {
                return Err(PlotError::input(
                    format!("panels[{k}].hlines[{i}]"),
                    "y must be finite",
                ));
            }
        }
        for (i, &(a, b)) in p.shade.iter().enumerate() {
            if !(a.is_finite() && b.is_finite()) {
                return Err(PlotError::range(format!("panels[{k}].shade[{i}]"), a, b));
            }
        }
    }
    Ok(())
}

fn shared_x_range(chart: &LineChart) -> Result<(f64, f64), PlotError> {
    if let Some(r) = chart.panels.iter().find_map(|p| p.x_range) {
        return Ok(r);
    }
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for p in &chart.panels {
        for s in &p.series {
            for (&x, &y) in s.x.iter().zip(&s.y) {
                if x.is_finite() && y.is_finite() {
                    lo = lo.min(x);
                    hi = hi.max(x);
                }
            }
        }
    }
    Ok(widen(lo, hi))
}

fn panel_y_range(p: &Panel, k: usize) -> Result<(f64, f64), PlotError> {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for s in &p.series {
        for (&x, &y) in s.x.iter().zip(&s.y) {
            if x.is_finite() && y.is_finite() {
                lo = lo.min(y);
                hi = hi.max(y);
            }
        }
    }
    for &(y, _) in &p.hlines {
        lo = lo.min(y);
        hi = hi.max(y);
    }
    let r = widen(lo, hi);
    check_range(&format!("panels[{k}] data y range"), r)?;
    Ok(r)
}
