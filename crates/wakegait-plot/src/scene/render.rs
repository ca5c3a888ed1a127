//! [`render_scene`]: the scene assembly. Opaque triangles front to back, polylines, then
//! translucent triangles back to front are recorded as screen-space operations, replayed on
//! horizontal bands in parallel, box-filtered down to the output size; title, legend, colour bar
//! and axes triad are drawn at output resolution.

use rayon::prelude::*;

use super::raster::*;
use super::*;
use crate::axes::{
    ColorScale, LegendEntry, Scale, Swatch, colorbar_bar_width, colorbar_ticks, colorbar_width,
    draw_colorbar, draw_legend,
};
use crate::canvas::{Canvas, HAlign, Rgb, Stroke, TextSpec, VAlign};
use crate::error::check_size;

/// Renders a [`Scene`] and returns PNG bytes.
///
/// # Errors
/// [`PlotError`] for a bad image size or `supersample`, a bad camera (non-finite values,
/// `distance ≤ 0`, `fov_deg` outside (0, 170), `|elevation_deg| > 90`), non-finite vertices,
/// out-of-range triangle indices, a scalar array whose length differs from the vertex count,
/// a bad scalar range or opacity, polylines with fewer than 2 or non-finite points, or a bad
/// colour bar range.
pub fn render_scene(scene: &Scene) -> Result<Vec<u8>, PlotError> {
    check_size("scene", scene.width, scene.height)?;
    validate(scene)?;
    let th = Theme::new(scene.width, scene.font_scale);
    let (w, h) = (f64::from(scene.width), f64::from(scene.height));

    let SceneLayout { top, viewport, cb } = layout(scene, &th)?;
    let right = viewport[2];
    if u64::from(scene.width) * u64::from(scene.height) * u64::from(scene.supersample).pow(2)
        > crate::error::MAX_PIXELS
    {
        return Err(PlotError::input(
            "supersample",
            "width × height × supersample² exceeds 64 M samples",
        ));
    }

    // 3-D pass on the supersampled raster.
    let ss = scene.supersample as usize;
    let ssf = ss as f64;
    let (iw, ih) = (scene.width as usize * ss, scene.height as usize * ss);
    let view = View::new(&scene.camera, viewport.map(|v| v * ssf));
    let light = Light::new(&view);
    let mut cmds: Vec<Cmd> = Vec::new();
    let mut translucent: Vec<(f64, usize, usize)> = Vec::new();
    let mut opaque: Vec<(f64, usize, usize)> = Vec::new();
    for (mi, m) in scene.meshes.iter().enumerate() {
        for (ti, t) in m.triangles.iter().enumerate() {
            let c = t.map(|i| view.to_cam(m.vertices[i as usize])[2]);
            let depth = (c[0] + c[1] + c[2]) / 3.0;
            if m.opacity < 1.0 {
                translucent.push((depth, mi, ti));
            } else {
                opaque.push((depth, mi, ti));
            }
        }
    }
    // Opaque triangles front to back, so hidden fragments fail the depth test before shading
    // (ties keep mesh and triangle order: the sort is stable).
    opaque.sort_by(|a, b| a.0.total_cmp(&b.0));
    let normals: Vec<Vec<V3>> = scene.meshes.iter().map(vertex_normals).collect();
    for &(_, mi, ti) in &opaque {
        draw_triangle(&mut cmds, &view, &scene.meshes[mi], &normals[mi], ti);
    }
    let bias = 2e-3 * scene.camera.distance;
    for pl in &scene.polylines {
        let rad = 0.5 * pl.width_px * ssf;
        for seg in pl.points.windows(2) {
            if let Some((a, b)) = clip_segment(&view, view.to_cam(seg[0]), view.to_cam(seg[1])) {
                let (pa, pb) = (view.project(a), view.project(b));
                cmds.push(Cmd::Capsule {
                    a: (pa[0], pa[1], a[2]),
                    b: (pb[0], pb[1], b[2]),
                    r: rad,
                    color: pl.color,
                    bias,
                });
            }
        }
    }
    translucent.sort_by(|a, b| b.0.total_cmp(&a.0));
    for &(_, mi, ti) in &translucent {
        draw_triangle(&mut cmds, &view, &scene.meshes[mi], &normals[mi], ti);
    }
    // Replay the operations on horizontal bands in parallel.
    let mut rgb = vec![255u8; 3 * iw * ih];
    let mut depth = vec![f32::INFINITY; iw * ih];
    rgb.par_chunks_mut(3 * iw * BAND_ROWS)
        .zip(depth.par_chunks_mut(iw * BAND_ROWS))
        .enumerate()
        .for_each(|(band, (rgb, depth))| {
            let y_begin = band * BAND_ROWS;
            let mut r = Raster {
                w: iw,
                y_begin,
                y_end: (y_begin + BAND_ROWS).min(ih),
                rgb,
                depth,
                ortho: view.ortho,
            };
            for c in &cmds {
                match *c {
                    Cmd::Triangle {
                        v,
                        paint,
                        flip,
                        opacity,
                    } => r.triangle(v, paint, &light, flip, opacity),
                    Cmd::Capsule {
                        a,
                        b,
                        r: rad,
                        color,
                        bias,
                    } => r.capsule(a, b, rad, color, bias),
                }
            }
        });

    // Downsample into the output canvas.
    let mut c = Canvas::new(scene.width as usize, scene.height as usize);
    let inv = 1.0 / (ssf * ssf);
    for j in 0..c.h {
        for i in 0..c.w {
            let mut acc = [0.0f64; 3];
            for dj in 0..ss {
                let row = (j * ss + dj) * iw;
                for di in 0..ss {
                    let k = 3 * (row + i * ss + di);
                    acc[0] += f64::from(rgb[k]);
                    acc[1] += f64::from(rgb[k + 1]);
                    acc[2] += f64::from(rgb[k + 2]);
                }
            }
            c.put(i, j, acc.map(|a| (a * inv).round() as u8));
        }
    }
    drop((rgb, depth));

    // 2-D furniture.
    if !scene.title.is_empty() {
        c.text(&scene.title, 0.5 * w, th.pad, &th.title_spec())?;
    }
    if !scene.legend.is_empty() {
        let entries: Vec<LegendEntry> = scene
            .legend
            .iter()
            .map(|(col, label)| LegendEntry {
                swatch: Swatch::Patch(*col),
                label: label.clone(),
            })
            .collect();
        draw_legend(&mut c, &entries, th.pad, top + 0.3 * th.pad, &th)?;
    }
    if let (Some((cs, ticks, bar_h)), Some(spec)) = (cb, &scene.colorbar) {
        let bx0 = right + 0.5 * th.pad;
        let by0 = (top + 0.5 * (h - top - bar_h)).round();
        let rect = [
            bx0,
            by0,
            bx0 + colorbar_bar_width(&th),
            (by0 + bar_h).round(),
        ];
        draw_colorbar(&mut c, rect, &cs, &ticks, &spec.label, &th)?;
    }
    if scene.axes_triad {
        draw_triad(
            &mut c,
            &view,
            [th.pad + 48.0 * th.s, h - th.pad - 48.0 * th.s],
            &th,
        )?;
    }
    c.to_png()
}

/// Where the 3-D picture goes and the colour bar set-up.
pub(super) struct SceneLayout {
    /// Bottom of the title band \[px\].
    pub(super) top: f64,
    /// `[x0, y0, x1, y1]` of the 3-D picture \[px\].
    pub(super) viewport: [f64; 4],
    /// Colour scale, ticks and bar height \[px\].
    pub(super) cb: Option<(ColorScale, crate::ticks::Ticks, f64)>,
}

/// Title band on top, colour bar column on the right, the rest for the picture.
pub(super) fn layout(scene: &Scene, th: &Theme) -> Result<SceneLayout, PlotError> {
    let (w, h) = (f64::from(scene.width), f64::from(scene.height));
    let top = if scene.title.is_empty() {
        0.0
    } else {
        th.pad + th.title_band(&scene.title)
    };
    let mut right = w;
    let mut cb = None;
    if let Some(spec) = &scene.colorbar {
        let cs = ColorScale {
            cmap: spec.colormap,
            scale: Scale::linear(spec.min, spec.max),
        };
        let bar_h = (0.55 * (h - top)).max(60.0);
        let ticks = colorbar_ticks(&cs, bar_h, th);
        let cw = colorbar_width(&ticks, &spec.label, th)?;
        right = w - th.pad - cw - 0.5 * th.pad;
        cb = Some((cs, ticks, bar_h));
    }
    Ok(SceneLayout {
        top,
        viewport: [0.0, top, right, h],
        cb,
    })
}

/// Projects, clips and rasterizes triangle `ti` of mesh `m`.
pub(super) fn draw_triangle(
    cmds: &mut Vec<Cmd>,
    view: &View,
    m: &SceneMesh,
    normals: &[V3],
    ti: usize,
) {
    let t = m.triangles[ti];
    let p = t.map(|i| m.vertices[i as usize]);
    let face = cross(sub(p[1], p[0]), sub(p[2], p[0]));
    if norm(face) == 0.0 {
        return;
    }
    let centroid = mul(add(add(p[0], p[1]), p[2]), 1.0 / 3.0);
    let front = dot(face, view.to_eye(centroid)) > 0.0;
    if !front && !m.two_sided {
        return;
    }
    let face_n = normalize(face);
    let (paint, scalars) = match &m.color {
        MeshColor::Uniform(c) => (Paint::Uniform(c.map(f64::from)), [0.0; 3]),
        MeshColor::PerVertexScalar {
            values,
            min,
            max,
            colormap,
        } => (
            Paint::Scalar {
                min: *min,
                max: *max,
                cmap: *colormap,
            },
            t.map(|i| values[i as usize]),
        ),
    };
    let mut poly: Vec<CamVert> = (0..3)
        .map(|k| CamVert {
            c: view.to_cam(p[k]),
            n: match m.shading {
                Shading::Flat => face_n,
                Shading::Smooth => normals[t[k] as usize],
            },
            s: scalars[k],
        })
        .collect();
    if !view.ortho {
        poly = clip_near(&poly, view.near);
        if poly.len() < 3 {
            return;
        }
    }
    let sv: Vec<ScreenVert> = poly
        .iter()
        .map(|v| {
            let q = view.project(v.c);
            ScreenVert {
                x: q[0],
                y: q[1],
                z: v.c[2],
                n: v.n,
                s: v.s,
            }
        })
        .collect();
    for k in 1..sv.len() - 1 {
        cmds.push(Cmd::Triangle {
            v: [sv[0], sv[k], sv[k + 1]],
            paint,
            flip: !front,
            opacity: m.opacity,
        });
    }
}

/// Area-weighted vertex normals (unit length; zero for unused vertices).
pub(super) fn vertex_normals(m: &SceneMesh) -> Vec<V3> {
    if m.shading == Shading::Flat {
        return Vec::new();
    }
    let mut n = vec![[0.0; 3]; m.vertices.len()];
    for t in &m.triangles {
        let p = t.map(|i| m.vertices[i as usize]);
        let f = cross(sub(p[1], p[0]), sub(p[2], p[0]));
        for &i in t {
            n[i as usize] = add(n[i as usize], f);
        }
    }
    n.into_iter().map(normalize).collect()
}

/// x/y/z axes triad at `origin` \[px\], using only the camera rotation.
pub(super) fn draw_triad(
    c: &mut Canvas,
    view: &View,
    origin: [f64; 2],
    th: &Theme,
) -> Result<(), PlotError> {
    let len = 40.0 * th.s;
    let axes: [(V3, &str, Rgb); 3] = [
        ([1.0, 0.0, 0.0], "x", [200, 40, 40]),
        ([0.0, 1.0, 0.0], "y", [30, 140, 50]),
        ([0.0, 0.0, 1.0], "z", [40, 70, 200]),
    ];
    let mut order: Vec<usize> = (0..3).collect();
    // Far-pointing axes first so that near ones are drawn on top.
    order.sort_by(|&a, &b| dot(axes[b].0, view.fwd).total_cmp(&dot(axes[a].0, view.fwd)));
    for &k in &order {
        let (e, name, col) = axes[k];
        let d = [dot(e, view.right), -dot(e, view.up)];
        let tip = [origin[0] + len * d[0], origin[1] + len * d[1]];
        c.stroke(&[origin, tip], &Stroke::solid(col, 2.2 * th.s));
        let l = d[0].hypot(d[1]);
        if l > 0.15 {
            let (ux, uy) = (d[0] / l, d[1] / l);
            let hl = 8.0 * th.s;
            let base = [tip[0] - hl * ux, tip[1] - hl * uy];
            c.fill_polygon(
                &[
                    [tip[0] + 2.0 * ux, tip[1] + 2.0 * uy],
                    [base[0] - 0.45 * hl * uy, base[1] + 0.45 * hl * ux],
                    [base[0] + 0.45 * hl * uy, base[1] - 0.45 * hl * ux],
                ],
                col,
                1.0,
            );
        }
        let lp = if l > 0.3 {
            [
                origin[0] + (len + 0.75 * th.tick) * d[0],
                origin[1] + (len + 0.75 * th.tick) * d[1],
            ]
        } else {
            // Axis along the line of sight: put its label beside the origin.
            [origin[0] + 0.8 * th.tick, origin[1] + 0.8 * th.tick]
        };
        let spec = TextSpec::new(th.tick, HAlign::Center, VAlign::Middle).color(col);
        c.text(name, lp[0], lp[1], &spec)?;
    }
    c.fill_circle(origin[0], origin[1], 2.0 * th.s, [60, 60, 60], 1.0);
    Ok(())
}
