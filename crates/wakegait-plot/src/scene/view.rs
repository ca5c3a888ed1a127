//! Camera space: small 3-vector helpers, the camera basis and projection onto the internal
//! (supersampled) image ([`View`], conventions in the parent module's docs) and the clipping of
//! triangles and segments at the near plane (perspective only).

use super::*;
use raster::{CamVert, lerp_vert};

pub(super) type V3 = [f64; 3];

pub(super) fn sub(a: V3, b: V3) -> V3 {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
pub(super) fn add(a: V3, b: V3) -> V3 {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}
pub(super) fn mul(a: V3, k: f64) -> V3 {
    [a[0] * k, a[1] * k, a[2] * k]
}
pub(super) fn dot(a: V3, b: V3) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
pub(super) fn cross(a: V3, b: V3) -> V3 {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}
pub(super) fn norm(a: V3) -> f64 {
    dot(a, a).sqrt()
}
pub(super) fn normalize(a: V3) -> V3 {
    let n = norm(a);
    if n > 0.0 { mul(a, 1.0 / n) } else { a }
}

/// Camera basis and projection onto the internal (supersampled) image.
pub(super) struct View {
    pub(super) eye: V3,
    pub(super) right: V3,
    pub(super) up: V3,
    pub(super) fwd: V3,
    pub(super) ortho: bool,
    /// Focal length (perspective) or scale (orthographic) [internal px per m].
    pub(super) focal: f64,
    pub(super) cx: f64,
    pub(super) cy: f64,
    pub(super) near: f64,
}

impl View {
    pub(super) fn new(cam: &Camera, viewport: [f64; 4]) -> View {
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

    pub(super) fn to_cam(&self, p: V3) -> V3 {
        let d = sub(p, self.eye);
        [dot(d, self.right), dot(d, self.up), dot(d, self.fwd)]
    }

    pub(super) fn project(&self, c: V3) -> [f64; 2] {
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
    pub(super) fn to_eye(&self, p: V3) -> V3 {
        if self.ortho {
            mul(self.fwd, -1.0)
        } else {
            normalize(sub(self.eye, p))
        }
    }
}

/// Sutherland–Hodgman clip of a convex polygon against the plane z_cam = near.
pub(super) fn clip_near(poly: &[CamVert], near: f64) -> Vec<CamVert> {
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
pub(super) fn clip_segment(view: &View, a: V3, b: V3) -> Option<(V3, V3)> {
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
