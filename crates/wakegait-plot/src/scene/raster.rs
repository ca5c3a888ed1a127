//! The rasterizer: lighting (Lambert key light, head-light, ambient, faint specular) and the
//! drawing operations ([`Cmd`]: triangles with perspective-correct depth and attributes,
//! top-left fill rule and "over" blending; polylines as depth-tested capsules) replayed on one
//! horizontal band of the supersampled image.

use super::*;
use crate::canvas::Rgb;

/// Lighting in world space.
pub(super) struct Light {
    pub(super) key: V3,
    pub(super) head: V3,
    pub(super) half: V3,
}

pub(super) const AMBIENT: f64 = 0.30;
pub(super) const KEY: f64 = 0.55;
pub(super) const HEAD: f64 = 0.22;
pub(super) const SPECULAR: f64 = 0.16;
pub(super) const SHININESS: i32 = 40;

impl Light {
    pub(super) fn new(v: &View) -> Light {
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
    pub(super) fn shade(&self, base: [f64; 3], n: V3) -> [f64; 3] {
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
pub(super) struct CamVert {
    pub(super) c: V3,
    /// Unit normal (world).
    pub(super) n: V3,
    /// Scalar (or 0 for uniform colour).
    pub(super) s: f64,
}

pub(super) fn lerp_vert(a: &CamVert, b: &CamVert, t: f64) -> CamVert {
    CamVert {
        c: add(a.c, mul(sub(b.c, a.c), t)),
        n: add(a.n, mul(sub(b.n, a.n), t)),
        s: a.s + t * (b.s - a.s),
    }
}

/// Screen-space vertex: position [internal px], camera depth, attributes.
#[derive(Clone, Copy)]
pub(super) struct ScreenVert {
    pub(super) x: f64,
    pub(super) y: f64,
    pub(super) z: f64,
    pub(super) n: V3,
    pub(super) s: f64,
}

/// How one triangle is coloured.
#[derive(Clone, Copy)]
pub(super) enum Paint {
    Uniform([f64; 3]),
    Scalar { min: f64, max: f64, cmap: Colormap },
}

/// One horizontal band (rows `y_begin..y_end`) of the supersampled colour and depth buffers.
pub(super) struct Raster<'a> {
    pub(super) w: usize,
    pub(super) y_begin: usize,
    pub(super) y_end: usize,
    pub(super) rgb: &'a mut [u8],
    pub(super) depth: &'a mut [f32],
    pub(super) ortho: bool,
}

/// One drawing operation in screen space, replayed in order on every band.
pub(super) enum Cmd {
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
pub(super) const BAND_ROWS: usize = 64;

pub(super) fn edge(a: &ScreenVert, b: &ScreenVert, p: [f64; 2]) -> f64 {
    (b.x - a.x) * (p[1] - a.y) - (b.y - a.y) * (p[0] - a.x)
}

/// Top-left style ownership of pixels exactly on an edge: exactly one of the two triangles
/// sharing the edge (which see it in opposite directions) owns it.
pub(super) fn owns(a: &ScreenVert, b: &ScreenVert) -> bool {
    let (dx, dy) = (b.x - a.x, b.y - a.y);
    dy > 0.0 || (dy == 0.0 && dx < 0.0)
}

impl Raster<'_> {
    /// Scan-converts one triangle. `flip` negates the normals (back face of a two-sided
    /// mesh); `opacity < 1` blends without writing depth.
    pub(super) fn triangle(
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
    pub(super) fn capsule(
        &mut self,
        a: (f64, f64, f64),
        b: (f64, f64, f64),
        r: f64,
        color: Rgb,
        bias: f64,
    ) {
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
