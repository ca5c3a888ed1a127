//! A small software 3-D renderer (no GPU, no display) for wake pictures: vorticity
//! iso-surfaces, the wake sheet coloured by circulation, the wing coloured by Γ.
//!
//! # Conventions
//! World coordinates are right-handed with **x forward, y left, z up**. The [`Camera`] looks
//! at `target` from the direction given by two angles:
//!
//! ```text
//! eye = target + distance · (cos el · cos az, cos el · sin az, sin el)
//! ```
//!
//! with the azimuth `az` measured from +x towards +y (counter-clockwise seen from above) and
//! the elevation `el` above the x–y plane. So `az = 0, el = 0` looks from the front (from +x)
//! back along −x with +y to the right of the image; `az = 180°` looks from behind with +y to
//! the left; `el = 90°` looks straight down. The image's up direction is world +z projected
//! (world +x when looking straight up or down). `fov_deg` is the vertical field of view; an
//! orthographic camera shows the same height as the perspective one at `target`
//! (`2 · distance · tan(fov/2)`), so switching between them keeps the framing.
//!
//! # Pipeline
//! Triangles are transformed to camera space, clipped at a near plane (perspective only),
//! projected and scan-converted with edge functions (top-left fill rule, so shared edges are
//! drawn once) into a depth-buffered image `supersample` times larger than the output, which
//! is then box-filtered down (anti-aliasing). Depth and attributes are interpolated
//! perspective-correctly. Opaque triangles go first, sorted front to back by centroid depth
//! (hidden fragments then fail the depth test before they are shaded: 2× faster on a folded
//! wake sheet), then polylines (depth-tested, with a
//! small bias so that a curve lying on a surface stays visible), then all translucent
//! triangles of all meshes sorted back to front by centroid depth and blended "over" without
//! writing depth. Shading is Lambert with a key light above-left of the camera, a weak
//! head-light, ambient light and a faint specular highlight; normals are per face
//! ([`Shading::Flat`]) or interpolated from area-weighted vertex normals ([`Shading::Smooth`]).
//! Two-sided meshes flip the normal of back faces; one-sided meshes cull them. Per-vertex
//! scalars are interpolated and mapped per pixel, so colour bands stay sharp.
//! The drawing operations are recorded once in screen space and replayed on horizontal bands
//! of the image in parallel (rayon); each pixel sees the same operations in the same order, so
//! the image does not depend on the number of threads.
//! Title, legend, colour bar and axes triad are drawn afterwards at output resolution.

use crate::axes::{
    ColorScale, LegendEntry, Scale, Swatch, Theme, colorbar_bar_width, colorbar_ticks,
    colorbar_width, draw_colorbar, draw_legend,
};
use crate::canvas::{Canvas, HAlign, Rgb, Stroke, TextSpec, VAlign};
use crate::colormap::Colormap;
use crate::error::{PlotError, check_size};
use rayon::prelude::*;

/// A 3-D scene to render.
#[derive(Debug, Clone)]
pub struct Scene {
    /// Image width \[px\].
    pub width: u32,
    /// Image height \[px\].
    pub height: u32,
    /// Title (empty for none).
    pub title: String,
    /// The viewpoint.
    pub camera: Camera,
    /// Triangle meshes.
    pub meshes: Vec<SceneMesh>,
    /// 3-D curves, e.g. vortex filaments or the wing's trailing edge.
    pub polylines: Vec<Polyline>,
    /// Colour bar on the right, e.g. for Γ on the wing.
    pub colorbar: Option<ColorbarSpec>,
    /// Legend entries `(colour, label)`, drawn top left (e.g. "ω_x = +50 1/s").
    pub legend: Vec<([u8; 3], String)>,
    /// Draw a small x/y/z axes triad bottom left.
    pub axes_triad: bool,
    /// Supersampling factor per side, 1..=4 (default 2: 4 samples per pixel).
    pub supersample: u32,
    /// Multiplies all font sizes.
    pub font_scale: f64,
}

impl Default for Scene {
    fn default() -> Self {
        Scene {
            width: 1200,
            height: 900,
            title: String::new(),
            camera: Camera::default(),
            meshes: Vec::new(),
            polylines: Vec::new(),
            colorbar: None,
            legend: Vec::new(),
            axes_triad: true,
            supersample: 2,
            font_scale: 1.0,
        }
    }
}

/// A camera orbiting `target`; see the module documentation for the angle conventions.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Camera {
    /// Azimuth from +x towards +y \[deg\].
    pub azimuth_deg: f64,
    /// Elevation above the x–y plane \[deg\], in [−90, 90].
    pub elevation_deg: f64,
    /// Vertical field of view \[deg\], in (0, 170).
    pub fov_deg: f64,
    /// Orthographic instead of perspective projection.
    pub orthographic: bool,
    /// Point looked at \[m\].
    pub target: [f64; 3],
    /// Distance from the eye to `target` \[m\], > 0.
    pub distance: f64,
}

impl Default for Camera {
    /// A three-quarter view from behind, right and above: az = −135°, el = 25°, 30° fov.
    fn default() -> Self {
        Camera {
            azimuth_deg: -135.0,
            elevation_deg: 25.0,
            fov_deg: 30.0,
            orthographic: false,
            target: [0.0; 3],
            distance: 5.0,
        }
    }
}

impl Camera {
    /// A perspective camera (30° fov) at the given angles that frames the axis-aligned box
    /// `[min, max]`: it aims at the box centre from far enough for the bounding sphere to fit.
    pub fn fit(min: [f64; 3], max: [f64; 3], azimuth_deg: f64, elevation_deg: f64) -> Camera {
        let target = [
            0.5 * (min[0] + max[0]),
            0.5 * (min[1] + max[1]),
            0.5 * (min[2] + max[2]),
        ];
        let r = 0.5 * norm(sub(max, min));
        let fov_deg: f64 = 30.0;
        let distance = if r > 0.0 {
            1.05 * r / (0.5 * fov_deg.to_radians()).sin()
        } else {
            1.0
        };
        Camera {
            azimuth_deg,
            elevation_deg,
            fov_deg,
            orthographic: false,
            target,
            distance,
        }
    }
}

/// A triangle mesh.
#[derive(Debug, Clone)]
pub struct SceneMesh {
    /// Vertex positions \[m\], len = nv.
    pub vertices: Vec<[f64; 3]>,
    /// Vertex indices per triangle (counter-clockwise seen from the front side).
    pub triangles: Vec<[u32; 3]>,
    /// How to colour the surface.
    pub color: MeshColor,
    /// 1 = opaque; in (0, 1) blended over what is behind.
    pub opacity: f64,
    /// Light both sides (default); false culls back faces.
    pub two_sided: bool,
    /// Flat or smooth normals (default smooth).
    pub shading: Shading,
}

impl Default for SceneMesh {
    fn default() -> Self {
        SceneMesh {
            vertices: Vec::new(),
            triangles: Vec::new(),
            color: MeshColor::Uniform([180, 180, 180]),
            opacity: 1.0,
            two_sided: true,
            shading: Shading::Smooth,
        }
    }
}

/// Colouring of a [`SceneMesh`].
#[derive(Debug, Clone)]
pub enum MeshColor {
    /// One colour for the whole mesh.
    Uniform([u8; 3]),
    /// A scalar per vertex mapped through `colormap` over `[min, max]` (values outside are
    /// clamped), e.g. Γ on the wing.
    PerVertexScalar {
        /// One value per vertex, len = nv; must be finite.
        values: Vec<f64>,
        /// Value at the low end of the colormap.
        min: f64,
        /// Value at the high end of the colormap.
        max: f64,
        /// The colormap.
        colormap: Colormap,
    },
}

/// Normal interpolation.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Shading {
    /// One normal per triangle (faceted look; shows the discretisation).
    Flat,
    /// Area-weighted vertex normals interpolated per pixel.
    #[default]
    Smooth,
}

/// A 3-D polyline.
#[derive(Debug, Clone)]
pub struct Polyline {
    /// Points \[m\], len ≥ 2.
    pub points: Vec<[f64; 3]>,
    /// Colour.
    pub color: [u8; 3],
    /// Width \[px\] in the output image.
    pub width_px: f64,
}

/// A colour bar for a [`Scene`] (normally matching a [`MeshColor::PerVertexScalar`]).
#[derive(Debug, Clone)]
pub struct ColorbarSpec {
    /// Label with unit, e.g. `"Γ [m²/s]"`.
    pub label: String,
    /// Value at the bottom.
    pub min: f64,
    /// Value at the top.
    pub max: f64,
    /// The colormap.
    pub colormap: Colormap,
}

type V3 = [f64; 3];

fn sub(a: V3, b: V3) -> V3 {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
fn add(a: V3, b: V3) -> V3 {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}
fn mul(a: V3, k: f64) -> V3 {
    [a[0] * k, a[1] * k, a[2] * k]
}
fn dot(a: V3, b: V3) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
fn cross(a: V3, b: V3) -> V3 {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}
fn norm(a: V3) -> f64 {
    dot(a, a).sqrt()
}
fn normalize(a: V3) -> V3 {
    let n = norm(a);
    if n > 0.0 { mul(a, 1.0 / n) } else { a }
}

/// Camera basis and projection onto the internal (supersampled) image.
struct View {
    eye: V3,
    right: V3,
    up: V3,
    fwd: V3,
    ortho: bool,
    /// Focal length (perspective) or scale (orthographic) [internal px per m].
    focal: f64,
    cx: f64,
    cy: f64,
    near: f64,
}

impl View {
    fn new(cam: &Camera, viewport: [f64; 4]) -> View {
        let (az, el) = (cam.azimuth_deg.to_radians(), cam.elevation_deg.to_radians());
        let dir = [el.cos() * az.cos(), el.cos() * az.sin(), el.sin()];
        let eye = add(cam.target, mul(dir, cam.distance));
        let fwd = mul(dir, -1.0);
        let mut right = cross(fwd, [0.0, 0.0, 1.0]);
        if norm(right) < 1e-9 {
            // Looking straight up or down: use world +x as the image's up direction.
            right = cross(fwd, [1.0, 0.0, 0.0]);
        }
        let right = normalize(right);
        let up = cross(right, fwd);
        let half_h = 0.5 * (viewport[3] - viewport[1]);
        let t = (0.5 * cam.fov_deg.to_radians()).tan();
        let focal = if cam.orthographic {
            half_h / (cam.distance * t)
        } else {
            half_h / t
        };
        View {
            eye,
            right,
            up,
            fwd,
            ortho: cam.orthographic,
            focal,
            cx: 0.5 * (viewport[0] + viewport[2]),
            cy: 0.5 * (viewport[1] + viewport[3]),
            near: 1e-3 * cam.distance,
        }
    }

    fn to_cam(&self, p: V3) -> V3 {
        let d = sub(p, self.eye);
        [dot(d, self.right), dot(d, self.up), dot(d, self.fwd)]
    }

    fn project(&self, c: V3) -> [f64; 2] {
        if self.ortho {
            [self.cx + self.focal * c[0], self.cy - self.focal * c[1]]
        } else {
            [
                self.cx + self.focal * c[0] / c[2],
                self.cy - self.focal * c[1] / c[2],
            ]
        }
    }

    /// Direction from a world point towards the eye.
    fn to_eye(&self, p: V3) -> V3 {
        if self.ortho {
            mul(self.fwd, -1.0)
        } else {
            normalize(sub(self.eye, p))
        }
    }
}

/// Lighting in world space.
struct Light {
    key: V3,
    head: V3,
    half: V3,
}

const AMBIENT: f64 = 0.30;
const KEY: f64 = 0.55;
const HEAD: f64 = 0.22;
const SPECULAR: f64 = 0.16;
const SHININESS: i32 = 40;

impl Light {
    fn new(v: &View) -> Light {
        let head = mul(v.fwd, -1.0);
        let key = normalize(add(
            add(mul(v.right, -0.45), mul(v.up, 0.6)),
            mul(v.fwd, -0.65),
        ));
        Light {
            key,
            head,
            half: normalize(add(key, head)),
        }
    }

    /// Shaded colour (components in [0, 255]) for base colour `base` and unit normal `n`
    /// facing the viewer.
    fn shade(&self, base: [f64; 3], n: V3) -> [f64; 3] {
        let diff = dot(n, self.key).max(0.0);
        let head = dot(n, self.head).max(0.0);
        let spec = dot(n, self.half).max(0.0).powi(SHININESS) * SPECULAR * 255.0;
        let k = AMBIENT + KEY * diff + HEAD * head;
        [
            (base[0] * k + spec).min(255.0),
            (base[1] * k + spec).min(255.0),
            (base[2] * k + spec).min(255.0),
        ]
    }
}

/// A vertex in camera space with its attributes.
#[derive(Clone, Copy)]
struct CamVert {
    c: V3,
    /// Unit normal (world).
    n: V3,
    /// Scalar (or 0 for uniform colour).
    s: f64,
}

fn lerp_vert(a: &CamVert, b: &CamVert, t: f64) -> CamVert {
    CamVert {
        c: add(a.c, mul(sub(b.c, a.c), t)),
        n: add(a.n, mul(sub(b.n, a.n), t)),
        s: a.s + t * (b.s - a.s),
    }
}

/// Screen-space vertex: position [internal px], camera depth, attributes.
#[derive(Clone, Copy)]
struct ScreenVert {
    x: f64,
    y: f64,
    z: f64,
    n: V3,
    s: f64,
}

/// How one triangle is coloured.
#[derive(Clone, Copy)]
enum Paint {
    Uniform([f64; 3]),
    Scalar { min: f64, max: f64, cmap: Colormap },
}

/// One horizontal band (rows `y_begin..y_end`) of the supersampled colour and depth buffers.
struct Raster<'a> {
    w: usize,
    y_begin: usize,
    y_end: usize,
    rgb: &'a mut [u8],
    depth: &'a mut [f32],
    ortho: bool,
}

/// One drawing operation in screen space, replayed in order on every band.
enum Cmd {
    Triangle {
        v: [ScreenVert; 3],
        paint: Paint,
        flip: bool,
        opacity: f64,
    },
    Capsule {
        a: (f64, f64, f64),
        b: (f64, f64, f64),
        r: f64,
        color: Rgb,
        bias: f64,
    },
}

/// Rows per band of the parallel rasterization. Every pixel sees the same operations in the
/// same order whatever the banding, so the image does not depend on it (or on threads).
const BAND_ROWS: usize = 64;

fn edge(a: &ScreenVert, b: &ScreenVert, p: [f64; 2]) -> f64 {
    (b.x - a.x) * (p[1] - a.y) - (b.y - a.y) * (p[0] - a.x)
}

/// Top-left style ownership of pixels exactly on an edge: exactly one of the two triangles
/// sharing the edge (which see it in opposite directions) owns it.
fn owns(a: &ScreenVert, b: &ScreenVert) -> bool {
    let (dx, dy) = (b.x - a.x, b.y - a.y);
    dy > 0.0 || (dy == 0.0 && dx < 0.0)
}

impl Raster<'_> {
    /// Scan-converts one triangle. `flip` negates the normals (back face of a two-sided
    /// mesh); `opacity < 1` blends without writing depth.
    fn triangle(
        &mut self,
        v: [ScreenVert; 3],
        paint: Paint,
        light: &Light,
        flip: bool,
        opacity: f64,
    ) {
        let [v0, mut v1, mut v2] = v;
        let mut area = edge(&v0, &v1, [v2.x, v2.y]);
        if !(area.abs() > 1e-12) {
            return;
        }
        if area < 0.0 {
            std::mem::swap(&mut v1, &mut v2);
            area = -area;
        }
        let x0 = v0.x.min(v1.x).min(v2.x).floor().max(0.0) as usize;
        let y0 = (v0.y.min(v1.y).min(v2.y).floor().max(0.0) as usize).max(self.y_begin);
        let x1 = (v0.x.max(v1.x).max(v2.x).ceil().max(0.0) as usize).min(self.w);
        let y1 = (v0.y.max(v1.y).max(v2.y).ceil().max(0.0) as usize).min(self.y_end);
        let (o0, o1, o2) = (owns(&v1, &v2), owns(&v2, &v0), owns(&v0, &v1));
        let sign = if flip { -1.0 } else { 1.0 };
        let edges = [(&v1, &v2), (&v2, &v0), (&v0, &v1)];
        for py in y0..y1 {
            // Span of the scanline inside all three half-planes (each edge function is linear
            // in x), widened by a pixel against round-off: the exact tests below decide, so
            // only pixels that certainly fail are skipped (long slivers stay cheap).
            let yc = py as f64 + 0.5;
            let (mut lo, mut hi) = (x0 as f64, x1 as f64);
            for (a, b) in edges {
                let slope = -(b.y - a.y);
                let at0 = (b.x - a.x) * (yc - a.y) + (b.y - a.y) * a.x;
                if slope > 0.0 {
                    lo = lo.max(-at0 / slope);
                } else if slope < 0.0 {
                    hi = hi.min(-at0 / slope);
                } else if at0 < 0.0 {
                    hi = lo - 1.0;
                }
            }
            if !(hi >= lo) {
                continue;
            }
            let xa = ((lo - 1.5).floor().max(x0 as f64) as usize).max(x0);
            let xb = ((hi + 1.5).ceil().max(0.0) as usize).min(x1);
            for px in xa..xb {
                let p = [px as f64 + 0.5, yc];
                let w0 = edge(&v1, &v2, p);
                let w1 = edge(&v2, &v0, p);
                let w2 = edge(&v0, &v1, p);
                if w0 < 0.0 || w1 < 0.0 || w2 < 0.0 {
                    continue;
                }
                if (w0 == 0.0 && !o0) || (w1 == 0.0 && !o1) || (w2 == 0.0 && !o2) {
                    continue;
                }
                let b = [w0 / area, w1 / area, w2 / area];
                let (z, wt) = if self.ortho {
                    (b[0] * v0.z + b[1] * v1.z + b[2] * v2.z, b)
                } else {
                    let q = [b[0] / v0.z, b[1] / v1.z, b[2] / v2.z];
                    let sq = q[0] + q[1] + q[2];
                    (1.0 / sq, [q[0] / sq, q[1] / sq, q[2] / sq])
                };
                let k = (py - self.y_begin) * self.w + px;
                if z as f32 >= self.depth[k] {
                    continue;
                }
                let n = normalize(mul(
                    add(add(mul(v0.n, wt[0]), mul(v1.n, wt[1])), mul(v2.n, wt[2])),
                    sign,
                ));
                let base = match paint {
                    Paint::Uniform(c) => c,
                    Paint::Scalar { min, max, cmap } => {
                        let s = wt[0] * v0.s + wt[1] * v1.s + wt[2] * v2.s;
                        let c = cmap.map_f((s - min) / (max - min));
                        [c[0] * 255.0, c[1] * 255.0, c[2] * 255.0]
                    }
                };
                let col = light.shade(base, n);
                let dst = &mut self.rgb[3 * k..3 * k + 3];
                if opacity >= 1.0 {
                    for (d, c) in dst.iter_mut().zip(col) {
                        *d = c.round() as u8;
                    }
                    self.depth[k] = z as f32;
                } else {
                    for (d, c) in dst.iter_mut().zip(col) {
                        *d = (f64::from(*d) * (1.0 - opacity) + c * opacity).round() as u8;
                    }
                }
            }
        }
    }

    /// A depth-tested screen-space capsule from `a` to `b` of radius `r` [internal px].
    fn capsule(&mut self, a: (f64, f64, f64), b: (f64, f64, f64), r: f64, color: Rgb, bias: f64) {
        let x0 = (a.0.min(b.0) - r).floor().max(0.0) as usize;
        let y0 = ((a.1.min(b.1) - r).floor().max(0.0) as usize).max(self.y_begin);
        let x1 = ((a.0.max(b.0) + r).ceil().max(0.0) as usize).min(self.w);
        let y1 = ((a.1.max(b.1) + r).ceil().max(0.0) as usize).min(self.y_end);
        let (dx, dy) = (b.0 - a.0, b.1 - a.1);
        let len2 = dx * dx + dy * dy;
        for py in y0..y1 {
            for px in x0..x1 {
                let (cx, cy) = (px as f64 + 0.5, py as f64 + 0.5);
                let t = if len2 > 0.0 {
                    (((cx - a.0) * dx + (cy - a.1) * dy) / len2).clamp(0.0, 1.0)
                } else {
                    0.0
                };
                let d2 = (cx - a.0 - t * dx).powi(2) + (cy - a.1 - t * dy).powi(2);
                if d2 > r * r {
                    continue;
                }
                let z = if self.ortho {
                    a.2 + t * (b.2 - a.2)
                } else {
                    1.0 / ((1.0 - t) / a.2 + t / b.2)
                } - bias;
                let k = (py - self.y_begin) * self.w + px;
                if (z as f32) < self.depth[k] {
                    self.depth[k] = z as f32;
                    self.rgb[3 * k..3 * k + 3].copy_from_slice(&color);
                }
            }
        }
    }
}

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
struct SceneLayout {
    /// Bottom of the title band \[px\].
    top: f64,
    /// `[x0, y0, x1, y1]` of the 3-D picture \[px\].
    viewport: [f64; 4],
    /// Colour scale, ticks and bar height \[px\].
    cb: Option<(ColorScale, crate::ticks::Ticks, f64)>,
}

/// Title band on top, colour bar column on the right, the rest for the picture.
fn layout(scene: &Scene, th: &Theme) -> Result<SceneLayout, PlotError> {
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
fn draw_triangle(cmds: &mut Vec<Cmd>, view: &View, m: &SceneMesh, normals: &[V3], ti: usize) {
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

/// Sutherland–Hodgman clip of a convex polygon against the plane z_cam = near.
fn clip_near(poly: &[CamVert], near: f64) -> Vec<CamVert> {
    if poly.iter().all(|v| v.c[2] >= near) {
        return poly.to_vec();
    }
    let mut out = Vec::with_capacity(poly.len() + 1);
    for k in 0..poly.len() {
        let a = &poly[k];
        let b = &poly[(k + 1) % poly.len()];
        let (ina, inb) = (a.c[2] >= near, b.c[2] >= near);
        if ina {
            out.push(*a);
        }
        if ina != inb {
            let t = (near - a.c[2]) / (b.c[2] - a.c[2]);
            out.push(lerp_vert(a, b, t));
        }
    }
    out
}

/// Clips a camera-space segment at the near plane (perspective only).
fn clip_segment(view: &View, a: V3, b: V3) -> Option<(V3, V3)> {
    if view.ortho {
        return Some((a, b));
    }
    let n = view.near;
    match (a[2] >= n, b[2] >= n) {
        (true, true) => Some((a, b)),
        (false, false) => None,
        (ina, _) => {
            let t = (n - a[2]) / (b[2] - a[2]);
            let p = add(a, mul(sub(b, a), t));
            if ina { Some((a, p)) } else { Some((p, b)) }
        }
    }
}

/// Area-weighted vertex normals (unit length; zero for unused vertices).
fn vertex_normals(m: &SceneMesh) -> Vec<V3> {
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
fn draw_triad(c: &mut Canvas, view: &View, origin: [f64; 2], th: &Theme) -> Result<(), PlotError> {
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

fn validate(scene: &Scene) -> Result<(), PlotError> {
    if !(1..=4).contains(&scene.supersample) {
        return Err(PlotError::input("supersample", "must be 1, 2, 3 or 4"));
    }
    let cam = &scene.camera;
    let finite = cam.azimuth_deg.is_finite()
        && cam.elevation_deg.is_finite()
        && cam.target.iter().all(|v| v.is_finite())
        && cam.distance.is_finite()
        && cam.fov_deg.is_finite();
    if !finite {
        return Err(PlotError::input("camera", "all fields must be finite"));
    }
    if cam.distance <= 0.0 {
        return Err(PlotError::input("camera.distance", "must be > 0"));
    }
    if !(cam.fov_deg > 0.0 && cam.fov_deg < 170.0) {
        return Err(PlotError::input(
            "camera.fov_deg",
            "must be in (0, 170) deg",
        ));
    }
    if cam.elevation_deg.abs() > 90.0 {
        return Err(PlotError::input(
            "camera.elevation_deg",
            "must be in [−90, 90] deg",
        ));
    }
    for (k, m) in scene.meshes.iter().enumerate() {
        let nv = m.vertices.len();
        if let Some(i) = m
            .vertices
            .iter()
            .position(|v| !v.iter().all(|c| c.is_finite()))
        {
            return Err(PlotError::input(
                format!("meshes[{k}].vertices[{i}]"),
                "must be finite",
            ));
        }
        if let Some(i) = m
            .triangles
            .iter()
            .position(|t| t.iter().any(|&v| v as usize >= nv))
        {
            return Err(PlotError::input(
                format!("meshes[{k}].triangles[{i}]"),
                format!("vertex index out of range (mesh has {nv} vertices)"),
            ));
        }
        if !(m.opacity.is_finite() && m.opacity > 0.0 && m.opacity <= 1.0) {
            return Err(PlotError::input(
                format!("meshes[{k}].opacity"),
                "must be in (0, 1]",
            ));
        }
        if let MeshColor::PerVertexScalar {
            values, min, max, ..
        } = &m.color
        {
            if values.len() != nv {
                return Err(PlotError::mismatch(
                    format!("meshes[{k}].color.values (one per vertex)"),
                    nv,
                    values.len(),
                ));
            }
            if let Some(i) = values.iter().position(|v| !v.is_finite()) {
                return Err(PlotError::input(
                    format!("meshes[{k}].color.values[{i}]"),
                    "must be finite",
                ));
            }
            crate::error::check_range(&format!("meshes[{k}].color min/max"), (*min, *max))?;
        }
    }
    for (k, p) in scene.polylines.iter().enumerate() {
        if p.points.len() < 2 {
            return Err(PlotError::input(
                format!("polylines[{k}].points"),
                "needs at least 2 points",
            ));
        }
        if p.points.iter().any(|q| !q.iter().all(|c| c.is_finite())) {
            return Err(PlotError::input(
                format!("polylines[{k}].points"),
                "must be finite",
            ));
        }
        if !(p.width_px.is_finite() && p.width_px > 0.0 && p.width_px <= 100.0) {
            return Err(PlotError::input(
                format!("polylines[{k}].width_px"),
                "must be in (0, 100] px",
            ));
        }
    }
    if let Some(cb) = &scene.colorbar {
        crate::error::check_range("colorbar min/max", (cb.min, cb.max))?;
    }
    Ok(())
}

impl Scene {
    /// Points the camera at the scene from the given angles and sets `target` and `distance`
    /// so that every mesh vertex and polyline point fits the picture with a small margin
    /// (keeps `fov_deg` and `orthographic`). Does nothing for an empty scene.
    pub fn fit_camera(&mut self, azimuth_deg: f64, elevation_deg: f64) {
        let th = Theme::new(self.width, self.font_scale);
        let (w, h) = (f64::from(self.width), f64::from(self.height));
        let vp = layout(self, &th)
            .map(|l| l.viewport)
            .unwrap_or([0.0, 0.0, w, h]);
        let aspect = ((vp[2] - vp[0]) / (vp[3] - vp[1])).max(1e-3);
        let Some((lo, hi)) = self.bounds() else {
            return;
        };
        let mut cam = Camera {
            azimuth_deg,
            elevation_deg,
            target: [
                0.5 * (lo[0] + hi[0]),
                0.5 * (lo[1] + hi[1]),
                0.5 * (lo[2] + hi[2]),
            ],
            distance: 1.0,
            ..self.camera
        };
        if !(cam.fov_deg > 0.0 && cam.fov_deg < 170.0) {
            cam.fov_deg = 30.0;
        }
        let v = View::new(&cam, [0.0, 0.0, 1.0, 1.0]);
        let points: Vec<V3> = self
            .meshes
            .iter()
            .flat_map(|m| m.vertices.iter().copied())
            .chain(self.polylines.iter().flat_map(|p| p.points.iter().copied()))
            .filter(|p| p.iter().all(|c| c.is_finite()))
            .collect();
        // Centre the projected extent (exact for orthographic, close for perspective).
        let (mut xmin, mut xmax, mut ymin, mut ymax) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
        for &p in &points {
            let q = sub(p, cam.target);
            let (x, y) = (dot(q, v.right), dot(q, v.up));
            xmin = xmin.min(x);
            xmax = xmax.max(x);
            ymin = ymin.min(y);
            ymax = ymax.max(y);
        }
        cam.target = add(
            cam.target,
            add(
                mul(v.right, 0.5 * (xmin + xmax)),
                mul(v.up, 0.5 * (ymin + ymax)),
            ),
        );
        let t = (0.5 * cam.fov_deg.to_radians()).tan();
        let margin = 0.92;
        let mut d = 0.0f64;
        let mut extent = 0.0f64;
        for &p in &points {
            let q = sub(p, cam.target);
            let (x, y, z) = (dot(q, v.right).abs(), dot(q, v.up).abs(), dot(q, v.fwd));
            extent = extent.max(norm(q));
            let need = (y / (t * margin)).max(x / (t * aspect * margin));
            d = d.max(if cam.orthographic { need } else { need - z });
        }
        cam.distance = d.max(0.2 * extent).max(1e-9);
        self.camera = cam;
    }

    /// Axis-aligned bounds `(min, max)` of all mesh vertices and polyline points \[m\], or
    /// `None` for an empty scene; handy with [`Camera::fit`].
    pub fn bounds(&self) -> Option<([f64; 3], [f64; 3])> {
        let pts = self
            .meshes
            .iter()
            .flat_map(|m| m.vertices.iter())
            .chain(self.polylines.iter().flat_map(|p| p.points.iter()))
            .filter(|p| p.iter().all(|c| c.is_finite()));
        let mut it = pts.peekable();
        it.peek()?;
        let (mut lo, mut hi) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
        for p in it {
            for k in 0..3 {
                lo[k] = lo[k].min(p[k]);
                hi[k] = hi[k].max(p[k]);
            }
        }
        Some((lo, hi))
    }
}
