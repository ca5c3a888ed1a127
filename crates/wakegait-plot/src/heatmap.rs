//! Heat maps of a scalar sampled on a rectilinear grid of cell centres, e.g. the RMS error of a
//! design search over two gait parameters. Each sample fills its cell (edges half-way between
//! neighbouring centres); NaN marks an infeasible cell, drawn hatched grey and listed under
//! the colour bar.

use crate::axes::widen;
use crate::axes::{
    AxesText, ColorScale, Frame, INK, Scale, Theme, colorbar_bar_width, colorbar_ticks,
    colorbar_width, draw_axes, draw_colorbar, fit_x_ticks, fit_y_ticks, hatch_color, hatch_rect,
    star, x_axis_height, y_label_width, y_ticklabel_width,
};
use crate::canvas::{Canvas, HAlign, Stroke, TextSpec, VAlign, text_width};
use crate::colormap::Colormap;
use crate::error::{PlotError, check_range, check_size};

/// A heat map with a colour bar.
#[derive(Debug, Clone)]
pub struct HeatMap {
    /// Figure title (empty for none).
    pub title: String,
    /// x-axis label with unit.
    pub x_label: String,
    /// y-axis label with unit.
    pub y_label: String,
    /// Colour bar label with unit, e.g. `"RMS lift error \[N\]"`.
    pub colorbar_label: String,
    /// Cell centres along x, strictly increasing, len = nx ≥ 1.
    pub x: Vec<f64>,
    /// Cell centres along y, strictly increasing, len = ny ≥ 1.
    pub y: Vec<f64>,
    /// Cell values, len = nx · ny, x fastest (`values[j * nx + i]` is at `(x[i], y[j])`).
    /// NaN = infeasible (hatched); ±∞ is rejected.
    pub values: Vec<f64>,
    /// Optional marker `(x, y, label)`, e.g. the optimum, drawn as a white star.
    pub marker: Option<(f64, f64, String)>,
    /// Colormap (default viridis).
    pub colormap: Colormap,
    /// Colour by log₁₀ of the value (all finite values must then be > 0).
    pub log_scale: bool,
    /// Colour range `(min, max)`; `None` spans the finite values. Values outside are clamped.
    pub value_range: Option<(f64, f64)>,
    /// Legend text for NaN cells (default `"infeasible"`).
    pub nan_label: String,
    /// Image width \[px\].
    pub width: u32,
    /// Image height \[px\].
    pub height: u32,
    /// Multiplies all font sizes.
    pub font_scale: f64,
}

impl Default for HeatMap {
    fn default() -> Self {
        HeatMap {
            title: String::new(),
            x_label: String::new(),
            y_label: String::new(),
            colorbar_label: String::new(),
            x: Vec::new(),
            y: Vec::new(),
            values: Vec::new(),
            marker: None,
            colormap: Colormap::Viridis,
            log_scale: false,
            value_range: None,
            nan_label: "infeasible".into(),
            width: 1000,
            height: 800,
            font_scale: 1.0,
        }
    }
}

/// Draws a [`HeatMap`] and returns PNG bytes.
///
/// # Errors
/// [`PlotError`] for a bad image size, empty or non-increasing `x`/`y`, `values.len() != nx·ny`,
/// infinite values, no finite value, non-positive values with `log_scale`, a bad
/// `value_range` or a non-finite marker position.
pub fn heat_map(hm: &HeatMap) -> Result<Vec<u8>, PlotError> {
    check_size("heat map", hm.width, hm.height)?;
    check_axis("x", &hm.x)?;
    check_axis("y", &hm.y)?;
    let (nx, ny) = (hm.x.len(), hm.y.len());
    if hm.values.len() != nx * ny {
        return Err(PlotError::mismatch(
            "values (nx·ny)",
            nx * ny,
            hm.values.len(),
        ));
    }
    let cs = color_scale(hm)?;
    if let Some((mx, my, _)) = &hm.marker
        && !(mx.is_finite() && my.is_finite())
    {
        return Err(PlotError::input("marker", "position must be finite"));
    }
    let any_nan = hm.values.iter().any(|v| v.is_nan());

    let th = Theme::new(hm.width, hm.font_scale);
    let (w, h) = (f64::from(hm.width), f64::from(hm.height));
    let ex = edges(&hm.x);
    let ey = edges(&hm.y);
    let xs = Scale::linear(ex[0], ex[nx]);
    let ys = Scale::linear(ey[0], ey[ny]);

    // Layout: vertical first, then the widths that depend on tick labels.
    let y0 = th.pad + th.title_band(&hm.title);
    let y1 = h - th.pad - x_axis_height(&hm.x_label, true, &th);
    let plot_h = y1 - y0;
    let swatch_h = 1.1 * th.legend;
    let bar_y1 = if any_nan {
        y1 - swatch_h - 0.9 * th.legend
    } else {
        y1
    };
    let cb_ticks = colorbar_ticks(&cs, bar_y1 - y0, &th);
    let nan_w = 2.0 * th.legend + 0.5 * th.legend + text_width(&hm.nan_label, th.legend)?;
    let right_w =
        colorbar_width(&cb_ticks, &hm.colorbar_label, &th)?.max(if any_nan { nan_w } else { 0.0 });
    let cb_gap = 1.2 * th.tick;
    let y_ticks = fit_y_ticks(&ys, plot_h, &th);
    let tick_w = y_ticklabel_width(&y_ticks, &th)?;
    let x0 = th.pad + y_label_width(&hm.y_label, &th) + tick_w;
    let x1 = w - th.pad - right_w - cb_gap;
    if x1 - x0 < 40.0 || plot_h < 40.0 {
        return Err(PlotError::input(
            "heat map",
            format!(
                "labels leave no room for the map in {}×{} px",
                hm.width, hm.height
            ),
        ));
    }
    let f = Frame {
        x0: x0.round(),
        y0: y0.round(),
        x1: x1.round(),
        y1: y1.round(),
        xs,
        ys,
    };
    let x_ticks = fit_x_ticks(&xs, f.x1 - f.x0, &th)?;

    let mut c = Canvas::new(hm.width as usize, hm.height as usize);
    // Cells, pixel by pixel (pixel centres decide the cell, so edges are crisp).
    for j in f.y0 as usize..f.y1 as usize {
        let yd = f.data_at(f.x0, j as f64 + 0.5)[1];
        let iy = cell_index(&ey, yd);
        for i in f.x0 as usize..f.x1 as usize {
            let xd = f.data_at(i as f64 + 0.5, f.y0)[0];
            let ix = cell_index(&ex, xd);
            let v = hm.values[iy * nx + ix];
            let col = if v.is_nan() {
                hatch_color(i, j, th.s)
            } else {
                cs.color(v)
            };
            c.put(i, j, col);
        }
    }
    let opt = AxesText {
        x_label: &hm.x_label,
        y_label: &hm.y_label,
        x_tick_labels: true,
        y_tick_labels: true,
        y_label_offset: tick_w,
    };
    draw_axes(&mut c, &f, &x_ticks, &y_ticks, &opt, &th)?;

    if let Some((mx, my, label)) = &hm.marker {
        draw_marker(&mut c, &f, [*mx, *my], label, &th)?;
    }

    let bx0 = f.x1 + cb_gap;
    let bar = [bx0, f.y0, bx0 + colorbar_bar_width(&th), bar_y1.round()];
    draw_colorbar(&mut c, bar, &cs, &cb_ticks, &hm.colorbar_label, &th)?;
    if any_nan {
        let sy0 = f.y1 - swatch_h;
        hatch_rect(&mut c, [bx0, sy0, bx0 + 2.0 * th.legend, f.y1], th.s);
        c.stroke_rect(bx0, sy0, bx0 + 2.0 * th.legend, f.y1, [120, 120, 120], 1.0);
        let spec = TextSpec::new(th.legend, HAlign::Left, VAlign::Middle).color(INK);
        c.text(
            &hm.nan_label,
            bx0 + 2.5 * th.legend,
            0.5 * (sy0 + f.y1),
            &spec,
        )?;
    }
    if !hm.title.is_empty() {
        c.text(&hm.title, 0.5 * (f.x0 + f.x1), th.pad, &th.title_spec())?;
    }
    c.to_png()
}

/// Star marker with its label on a translucent white box, right of the star if it fits.
pub(crate) fn draw_marker(
    c: &mut Canvas,
    f: &Frame,
    p: [f64; 2],
    label: &str,
    th: &Theme,
) -> Result<(), PlotError> {
    let [px, py] = f.px_of(p);
    let r = 0.8 * th.label;
    f.clip(c);
    let pts = star(px, py, r);
    c.fill_polygon(&pts, [255, 255, 255], 1.0);
    let mut closed = pts.clone();
    closed.push(pts[0]);
    c.stroke(&closed, &Stroke::solid([0, 0, 0], 1.3 * th.s));
    c.reset_clip();
    if label.is_empty() {
        return Ok(());
    }
    let tw = text_width(label, th.legend)?;
    let pad = 0.35 * th.legend;
    let right = px + r + 0.3 * th.legend + tw + 2.0 * pad <= f.x1;
    let bx0 = if right {
        px + r + 0.3 * th.legend
    } else {
        px - r - 0.3 * th.legend - tw - 2.0 * pad
    };
    let bh = Theme::ink(th.legend) + 2.0 * pad;
    let by0 = (py - bh / 2.0).clamp(f.y0 + 2.0, f.y1 - bh - 2.0);
    c.fill_rect(
        bx0,
        by0,
        bx0 + tw + 2.0 * pad,
        by0 + bh,
        [255, 255, 255],
        0.85,
    );
    let spec = TextSpec::new(th.legend, HAlign::Left, VAlign::Middle).color([0, 0, 0]);
    c.text(
        label,
        bx0 + pad,
        by0 + bh / 2.0 - 0.5 * (crate::canvas::DESC * th.legend),
        &spec,
    )
}

fn check_axis(name: &str, v: &[f64]) -> Result<(), PlotError> {
    if v.is_empty() {
        return Err(PlotError::empty(name));
    }
    if let Some(k) = v.iter().position(|a| !a.is_finite()) {
        return Err(PlotError::input(format!("{name}[{k}]"), "must be finite"));
    }
    if let Some(k) = v.windows(2).position(|w| w[1] <= w[0]) {
        return Err(PlotError::input(
            format!("{name}[{}]", k + 1),
            "cell centres must be strictly increasing",
        ));
    }
    Ok(())
}

fn color_scale(hm: &HeatMap) -> Result<ColorScale, PlotError> {
    if let Some(k) = hm.values.iter().position(|v| v.is_infinite()) {
        return Err(PlotError::input(
            format!("values[{k}]"),
            "must be finite or NaN (infeasible)",
        ));
    }
    if hm.log_scale
        && let Some(k) = hm.values.iter().position(|&v| v <= 0.0)
    {
        return Err(PlotError::input(
            format!("values[{k}]"),
            "must be > 0 with log_scale",
        ));
    }
    let (lo, hi) = match hm.value_range {
        Some(r) => {
            check_range("value_range", r)?;
            if hm.log_scale && r.0 <= 0.0 {
                return Err(PlotError::input(
                    "value_range",
                    "must be > 0 with log_scale",
                ));
            }
            r
        }
        None => {
            let (lo, hi) = hm
                .values
                .iter()
                .filter(|v| v.is_finite())
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
                    (a.min(v), b.max(v))
                });
            if !lo.is_finite() {
                return Err(PlotError::empty("values"));
            }
            if hm.log_scale {
                let (a, b) = widen(lo.log10(), hi.log10());
                (10f64.powf(a), 10f64.powf(b))
            } else {
                widen(lo, hi)
            }
        }
    };
    Ok(ColorScale {
        cmap: hm.colormap,
        scale: Scale {
            min: lo,
            max: hi,
            log: hm.log_scale,
        },
    })
}

/// Cell edges from centres: midpoints inside, half a spacing beyond the ends (±0.5 for a
/// single centre), len = n + 1.
pub(crate) fn edges(c: &[f64]) -> Vec<f64> {
    let n = c.len();
    if n == 1 {
        return vec![c[0] - 0.5, c[0] + 0.5];
    }
    let mut e = Vec::with_capacity(n + 1);
    e.push(c[0] - 0.5 * (c[1] - c[0]));
    for w in c.windows(2) {
        e.push(0.5 * (w[0] + w[1]));
    }
    e.push(c[n - 1] + 0.5 * (c[n - 1] - c[n - 2]));
    e
}

/// Index of the cell containing `v` given its edges, clamped to the valid range.
pub(crate) fn cell_index(edges: &[f64], v: f64) -> usize {
    edges.partition_point(|&e| e <= v).clamp(1, edges.len() - 1) - 1
}
