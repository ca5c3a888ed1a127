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
//!
//! # Layout
//! - this file: the scene description ([`Scene`], [`Camera`], [`SceneMesh`], [`Polyline`],
//!   [`ColorbarSpec`]), its validation and [`Scene::fit_camera`];
//! - `view`: vector helpers, the camera basis and projection, near-plane clipping;
//! - `raster`: lighting and the band rasterizer (triangles with depth and blending, polyline
//!   capsules);
//! - `render`: [`render_scene`], the assembly — sorting, recording the drawing operations,
//!   replaying them in parallel, downsampling, and the 2-D furniture.

use crate::axes::Theme;
use crate::colormap::Colormap;
use crate::error::PlotError;

mod raster;
mod render;
mod view;

use render::layout;
pub use render::render_scene;
use view::*;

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

pub(super) fn validate(scene: &Scene) -> Result<(), PlotError> {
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
