//! Iso-surfaces of scalar grid fields by marching cubes (DESIGN.md §7).
//!
//! # Method
//!
//! Marching cubes (Lorensen & Cline, "Marching cubes: a high resolution 3D surface construction
//! algorithm", SIGGRAPH 1987, Comput. Graph. 21(4) 163–169) with the 256-case triangle table
//! in the public-domain form by Cory Bloyd published with Paul Bourke's "Polygonising a scalar
//! field" (1994). Cube corner c has the offset `CORNERS[c]` and sets bit c of the case index when
//! its value is *below* the level; edge e joins the corners `EDGE_CORNERS[e]`.
//!
//! - **Classification**: a grid value f is *above* when f ≥ level, *below* otherwise (NaN is
//!   below). The region {f ≥ level} is the *inside*.
//! - **Vertices**: one per cut grid edge (the two ends on different sides), at the linear
//!   interpolation f = level along the edge, welded: every cube touching an edge uses the same
//!   vertex, so the mesh is indexed, with no duplicates.
//! - **Orientation**: triangles are counter-clockwise seen from the outside, so face normals
//!   point *toward decreasing values* (outward from the region f ≥ level). A closed surface then
//!   has a positive [`TriMesh::enclosed_volume`], the volume of the region above the level. For
//!   a negative level around a negative core (ω_x = −300 1/s), the core is the *outside*: negate
//!   both the field and the level to get outward normals around it, or call
//!   [`TriMesh::reverse_orientation`].
//! - **Normals**: per vertex, n = −∇f/|∇f|, with ∇f by the finite differences of
//!   [`crate::field::differences`] at the edge ends, interpolated along the edge. Where ∇f vanishes the normal
//!   is the normalized sum of the adjacent face normals.
//! - **Watertightness**: a cube face with two above and two below corners on a diagonal is
//!   ambiguous. Bloyd's table resolves every such face the same way, from the face's four signs
//!   alone: the below corners are separated, the above corners joined (the inside region
//!   stays connected across the face). Two cubes sharing a face therefore cut it by the same
//!   segments, in opposite directions, and the welded mesh is closed and consistently oriented
//!   wherever the level set does not reach the grid boundary. Joining the above corners keeps
//!   thin tubes of f ≥ level (vortex cores at a positive threshold) from breaking up at
//!   ambiguous faces; for a negative threshold, negate field and level so that the core is again
//!   the above side. This is tested exhaustively on
//!   every pair of adjacent cubes (3 · 2¹² sign patterns) in `tests/isosurface.rs`. The table
//!   does not follow the trilinear interpolant's topology inside the cube (Chernyaev's
//!   MC33 does): a tunnel or a pinch smaller than a cell may be resolved the other way.
//!
//! # Parallelism
//!
//! Vertices are created plane by plane (in the order of their grid edge id), triangles cube
//! layer by layer (in cube order), each plane or layer by one task; the pieces are joined in
//! plane order, so the mesh is identical for every thread count.
//!
//! Units: those of the grid (positions \[m\]) and of the field.

use super::Grid;
use super::differences::axis_derivative;
use super::mc_tables::{EDGE_BASE, TRI_TABLE};
use super::vec3::{cross, dot, norm, sub};
use crate::error::ParamError;
use rayon::prelude::*;

pub use super::mc_tables::{CORNERS, EDGE_CORNERS};

/// An indexed triangle mesh.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct TriMesh {
    /// Vertex positions \[m\], len = n_v.
    pub vertices: Vec<[f64; 3]>,
    /// Unit vertex normals (toward decreasing field values for [`marching_cubes`]), len = n_v.
    pub normals: Vec<[f64; 3]>,
    /// Vertex indices, counter-clockwise seen from the side the normals point to, len = n_t.
    pub triangles: Vec<[u32; 3]>,
}

/// Edge statistics of a [`TriMesh`] (undirected edges).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct EdgeStats {
    /// Number of distinct edges.
    pub edges: usize,
    /// Edges used by exactly one triangle (0 for a closed surface).
    pub boundary: usize,
    /// Edges used by more than two triangles.
    pub non_manifold: usize,
    /// Edges shared by two triangles that traverse them in the same direction (the two
    /// triangles are oriented inconsistently).
    pub misoriented: usize,
}

impl TriMesh {
    /// Number of triangles.
    pub fn len(&self) -> usize {
        self.triangles.len()
    }

    /// True if the mesh has no triangles.
    pub fn is_empty(&self) -> bool {
        self.triangles.is_empty()
    }

    fn corners(&self, t: &[u32; 3]) -> Option<[[f64; 3]; 3]> {
        Some([
            *self.vertices.get(t[0] as usize)?,
            *self.vertices.get(t[1] as usize)?,
            *self.vertices.get(t[2] as usize)?,
        ])
    }

    /// Total area \[m²\]; +0 for an empty surface (`f64::sum` of nothing is −0, which
    /// `summary.json` would print as `-0.0`). Triangles with an out-of-range index are skipped.
    pub fn area(&self) -> f64 {
        self.triangles
            .iter()
            .filter_map(|t| self.corners(t))
            .fold(0.0, |s, [a, b, c]| {
                s + 0.5 * norm(cross(sub(b, a), sub(c, a)))
            })
    }

    /// Area \[m²\] of each connected component (triangles sharing a vertex; marching-cubes
    /// vertices are welded, so this is edge-connectivity too), in order of each component's
    /// first triangle. Triangles with an out-of-range index are skipped.
    pub fn component_areas(&self) -> Vec<f64> {
        let n = self.vertices.len();
        let mut parent: Vec<usize> = (0..n).collect();
        fn find(p: &mut [usize], mut x: usize) -> usize {
            while p[x] != x {
                p[x] = p[p[x]];
                x = p[x];
            }
            x
        }
        let valid = |t: &[u32; 3]| t.iter().all(|&i| (i as usize) < n);
        for t in self.triangles.iter().filter(|t| valid(t)) {
            let a = find(&mut parent, t[0] as usize);
            for &v in &t[1..] {
                let b = find(&mut parent, v as usize);
                if a != b {
                    parent[b] = a;
                }
            }
        }
        let mut index = vec![usize::MAX; n];
        let mut areas = vec![];
        for t in self.triangles.iter().filter(|t| valid(t)) {
            let root = find(&mut parent, t[0] as usize);
            if index[root] == usize::MAX {
                index[root] = areas.len();
                areas.push(0.0);
            }
            if let Some([a, b, c]) = self.corners(t) {
                areas[index[root]] += 0.5 * norm(cross(sub(b, a), sub(c, a)));
            }
        }
        areas
    }

    /// Fragment share: the fraction of the total area held by components that each hold less
    /// than `fraction` of it (issue 10 uses 0.02: a coherent surface has a share ≤ 0.02).
    /// 0 for an empty mesh.
    pub fn fragment_share(&self, fraction: f64) -> f64 {
        let areas = self.component_areas();
        let total: f64 = areas.iter().sum();
        if !(total > 0.0) {
            return 0.0;
        }
        // `+ 0.0`: an empty f64 sum is −0.0.
        (areas.iter().filter(|&&a| a < fraction * total).sum::<f64>() + 0.0) / total
    }

    /// Volume enclosed by the surface \[m³\] by the divergence theorem, Σ a·(b×c)/6 over the
    /// triangles, positions taken relative to the vertex centroid. Positive when the normals
    /// point outward. Only meaningful for a closed surface (otherwise it depends on the
    /// reference point).
    pub fn enclosed_volume(&self) -> f64 {
        if self.vertices.is_empty() {
            return 0.0;
        }
        let n = self.vertices.len() as f64;
        let mut c = [0.0; 3];
        for v in &self.vertices {
            for a in 0..3 {
                c[a] += v[a] / n;
            }
        }
        self.triangles
            .iter()
            .filter_map(|t| self.corners(t))
            .map(|[a, b, d]| dot(sub(a, c), cross(sub(b, c), sub(d, c))) / 6.0)
            .sum()
    }

    /// Counts of edges by the number (and direction) of the triangles using them.
    pub fn edge_stats(&self) -> EdgeStats {
        // Key: (min, max) vertex pair; sign: direction of traversal.
        let mut keys: Vec<(u64, i8)> = Vec::with_capacity(3 * self.triangles.len());
        for t in &self.triangles {
            for (a, b) in [(t[0], t[1]), (t[1], t[2]), (t[2], t[0])] {
                let (lo, hi, dir) = if a < b { (a, b, 1) } else { (b, a, -1) };
                keys.push(((u64::from(lo) << 32) | u64::from(hi), dir));
            }
        }
        keys.par_sort_unstable_by_key(|k| k.0);
        let mut s = EdgeStats::default();
        let mut i = 0;
        while i < keys.len() {
            let mut j = i;
            let mut dirs = 0i64;
            while j < keys.len() && keys[j].0 == keys[i].0 {
                dirs += i64::from(keys[j].1);
                j += 1;
            }
            s.edges += 1;
            match j - i {
                1 => s.boundary += 1,
                2 if dirs != 0 => s.misoriented += 1,
                2 => {}
                _ => s.non_manifold += 1,
            }
            i = j;
        }
        s
    }

    /// Edges used by exactly one triangle (0 for a closed surface).
    pub fn boundary_edge_count(&self) -> usize {
        self.edge_stats().boundary
    }

    /// Edges used by more than two triangles.
    pub fn non_manifold_edge_count(&self) -> usize {
        self.edge_stats().non_manifold
    }

    /// Edges whose two triangles are oriented inconsistently.
    pub fn misoriented_edge_count(&self) -> usize {
        self.edge_stats().misoriented
    }

    /// V − E + F, counting the vertices used by triangles: 2 per sphere-like closed component,
    /// 0 for a torus, 2 − 2g for genus g.
    pub fn euler_characteristic(&self) -> i64 {
        let mut used = vec![false; self.vertices.len()];
        let mut extra = std::collections::BTreeSet::new();
        for t in &self.triangles {
            for &v in t {
                match used.get_mut(v as usize) {
                    Some(u) => *u = true,
                    None => {
                        extra.insert(v);
                    }
                }
            }
        }
        let v = used.iter().filter(|&&u| u).count() + extra.len();
        v as i64 - self.edge_stats().edges as i64 + self.triangles.len() as i64
    }

    /// Flips every triangle and normal (outside becomes inside).
    pub fn reverse_orientation(&mut self) {
        for t in &mut self.triangles {
            t.swap(1, 2);
        }
        for n in &mut self.normals {
            *n = n.map(|v| -v);
        }
    }
}

/// The iso-surface f = `level` of a scalar field on `grid` (one value per grid point, index
/// order), by marching cubes (see the module docs for the conventions). An empty mesh when some
/// axis has fewer than two points. Errors: invalid grid, NaN level, or a grid with more than
/// u32::MAX/3 points (vertex indices are u32).
pub fn marching_cubes(field: &[f64], grid: &Grid, level: f64) -> Result<TriMesh, ParamError> {
    grid.validate()?;
    assert_eq!(field.len(), grid.len(), "one field value per grid point");
    if level.is_nan() {
        return Err(ParamError::new("iso level", level, "not NaN".into()));
    }
    let [nx, ny, nz] = grid.dims;
    if nx < 2 || ny < 2 || nz < 2 {
        return Ok(TriMesh::default());
    }
    let n = grid.len();
    if 3 * n >= u32::MAX as usize {
        return Err(ParamError::new(
            "iso-surface grid points",
            n as f64,
            format!("< {}", u32::MAX / 3),
        ));
    }
    let plane = nx * ny;
    let below = |v: f64| !(v >= level);

    // Pass 1: one vertex per cut edge, numbered plane by plane. `edge_vertex[3·p + axis]` is the
    // vertex on the edge from point p along +axis (plane-local first, global after pass 2).
    let mut edge_vertex = vec![u32::MAX; 3 * n];
    let per_plane: Vec<Vec<([f64; 3], [f64; 3])>> = edge_vertex
        .par_chunks_mut(3 * plane)
        .enumerate()
        .map(|(k, ev)| {
            let mut verts = Vec::new();
            for j in 0..ny {
                for i in 0..nx {
                    let idx = grid.index(i, j, k);
                    let f0 = field[idx];
                    for axis in 0..3 {
                        let (exists, next) = match axis {
                            0 => (i + 1 < nx, idx + 1),
                            1 => (j + 1 < ny, idx + nx),
                            _ => (k + 1 < nz, idx + plane),
                        };
                        if !exists || below(f0) == below(field[next]) {
                            continue;
                        }
                        ev[3 * (idx - k * plane) + axis] = verts.len() as u32;
                        verts.push(edge_vertex_data(field, grid, [i, j, k], axis, next, level));
                    }
                }
            }
            verts
        })
        .collect();

    // Pass 2: global numbering.
    let mut offsets = Vec::with_capacity(nz);
    let mut total = 0usize;
    for v in &per_plane {
        offsets.push(total as u32);
        total += v.len();
    }
    edge_vertex
        .par_chunks_mut(3 * plane)
        .zip(offsets.par_iter())
        .for_each(|(ev, &off)| {
            for e in ev.iter_mut().filter(|e| **e != u32::MAX) {
                *e += off;
            }
        });
    let mut vertices = Vec::with_capacity(total);
    let mut normals = Vec::with_capacity(total);
    for (p, nrm) in per_plane.into_iter().flatten() {
        vertices.push(p);
        normals.push(nrm);
    }

    // Pass 3: triangles, cube layer by cube layer.
    let corner_offset = CORNERS.map(|c| c[0] + nx * (c[1] + ny * c[2]));
    let edge_offset = EDGE_BASE.map(|(c, axis)| 3 * (c[0] + nx * (c[1] + ny * c[2])) + axis);
    let triangles: Vec<[u32; 3]> = (0..nz - 1)
        .into_par_iter()
        .map(|k| {
            let mut tris = Vec::new();
            for j in 0..ny - 1 {
                for i in 0..nx - 1 {
                    let base = grid.index(i, j, k);
                    let mut case = 0usize;
                    for (c, off) in corner_offset.iter().enumerate() {
                        if below(field[base + off]) {
                            case |= 1 << c;
                        }
                    }
                    for tri in TRI_TABLE[case].chunks_exact(3).take_while(|t| t[0] >= 0) {
                        let v = |e: i8| edge_vertex[3 * base + edge_offset[e as usize]];
                        tris.push([v(tri[0]), v(tri[1]), v(tri[2])]);
                    }
                }
            }
            tris
        })
        .flatten_iter()
        .collect();

    let mut mesh = TriMesh {
        vertices,
        normals,
        triangles,
    };
    fill_missing_normals(&mut mesh);
    Ok(mesh)
}

/// Position and normal of the vertex on the edge from grid point `ijk` (index via the grid)
/// along `axis` to the point with index `next`.
fn edge_vertex_data(
    field: &[f64],
    grid: &Grid,
    ijk: [usize; 3],
    axis: usize,
    next: usize,
    level: f64,
) -> ([f64; 3], [f64; 3]) {
    let idx = grid.index(ijk[0], ijk[1], ijk[2]);
    let (f0, f1) = (field[idx], field[next]);
    let mut t = (level - f0) / (f1 - f0);
    if !t.is_finite() {
        t = 0.5;
    }
    let t = t.clamp(0.0, 1.0);
    let mut p = grid.point(ijk[0], ijk[1], ijk[2]);
    p[axis] += t * grid.spacing[axis];
    let mut ijk1 = ijk;
    ijk1[axis] += 1;
    let g0 = [0, 1, 2].map(|a| axis_derivative(grid, ijk, a, |m| field[m]));
    let g1 = [0, 1, 2].map(|a| axis_derivative(grid, ijk1, a, |m| field[m]));
    let g = [0, 1, 2].map(|a| -((1.0 - t) * g0[a] + t * g1[a]));
    let len = norm(g);
    let nrm = if len > 0.0 && len.is_finite() {
        g.map(|v| v / len)
    } else {
        [0.0; 3]
    };
    (p, nrm)
}

/// Replaces zero normals (vanishing gradient) by the normalized sum of adjacent face normals.
fn fill_missing_normals(mesh: &mut TriMesh) {
    if !mesh.normals.contains(&[0.0; 3]) {
        return;
    }
    let mut acc = vec![[0.0; 3]; mesh.vertices.len()];
    for t in &mesh.triangles {
        let [a, b, c] = t.map(|v| mesh.vertices[v as usize]);
        let face = cross(sub(b, a), sub(c, a));
        for &v in t {
            for d in 0..3 {
                acc[v as usize][d] += face[d];
            }
        }
    }
    for (n, s) in mesh.normals.iter_mut().zip(&acc) {
        if *n == [0.0; 3] {
            let len = norm(*s);
            if len > 0.0 && len.is_finite() {
                *n = s.map(|v| v / len);
            }
        }
    }
}
