//! Binary glTF 2.0 (`.glb`) writer for the browser viewer (DESIGN.md §11, outputs): triangle
//! meshes with per-vertex colours and optional normals, one node per mesh, in one file.
//!
//! Format (Khronos glTF 2.0 specification, §4.4 "GLB File Format Specification"): a 12-byte
//! header (`magic = 0x46546C67` "glTF", `version = 2`, total length), a JSON chunk (type
//! `0x4E4F534A`, padded with spaces to a multiple of 4 bytes) and a BIN chunk (type
//! `0x004E4942`, padded with zeros). Every mesh contributes, in this order, to the one buffer:
//! `POSITION` (`VEC3` float32, with the `min`/`max` the specification requires), optional
//! `NORMAL` (`VEC3` float32, unit length), optional `COLOR_0` (`VEC4` unsigned byte,
//! normalized: 4 bytes keep the 4-byte vertex-attribute alignment) and the indices (`SCALAR`
//! uint32, `mode = 4` triangles). Each view starts on a 4-byte boundary.
//!
//! Conventions: positions are the program's inertial frame in metres (x forward along the
//! flight path… as in DESIGN.md §2), converted to float32, which is ample for display (relative
//! error 6e-8). glTF's +Y-up convention is not imposed here; the viewer turns the scene. A mesh
//! with `unlit = true` uses `KHR_materials_unlit` (colours exactly as given: colour maps), the
//! others a matte PBR material (`metallicFactor = 0`, `roughnessFactor = 1`).
//! Meshes without triangles are left out (glTF forbids empty accessors).
//!
//! The output is checked by the Khronos validator (npm `gltf-validator`) in `.ci/run` and by
//! the round-trip tests below.

use serde_json::{Value, json};

/// One triangle mesh.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct GlbMesh {
    /// Node and mesh name (the viewer finds meshes by name).
    pub name: String,
    /// Vertex positions \[m\].
    pub positions: Vec<[f64; 3]>,
    /// Unit normals per vertex, len = positions (empty: none; the viewer shades flat).
    pub normals: Vec<[f64; 3]>,
    /// RGBA colours per vertex, len = positions (empty: `color` for all).
    pub colors: Vec<[u8; 4]>,
    /// Triangles as vertex indices.
    pub triangles: Vec<[u32; 3]>,
    /// Base colour (RGBA, 0–1), multiplied with the vertex colours.
    pub color: [f32; 4],
    /// Unlit material (`KHR_materials_unlit`).
    pub unlit: bool,
}

/// Why a mesh cannot be written.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum GltfError {
    #[error("mesh {mesh}: {what}")]
    Mesh { mesh: String, what: String },
}

fn pad4(n: usize) -> usize {
    n.div_ceil(4) * 4
}

fn check(m: &GlbMesh) -> Result<(), GltfError> {
    let bad = |what: String| GltfError::Mesh {
        mesh: m.name.clone(),
        what,
    };
    let n = m.positions.len();
    if !m.normals.is_empty() && m.normals.len() != n {
        return Err(bad(format!("{} normals for {n} vertices", m.normals.len())));
    }
    if !m.colors.is_empty() && m.colors.len() != n {
        return Err(bad(format!("{} colours for {n} vertices", m.colors.len())));
    }
    if let Some(t) = m
        .triangles
        .iter()
        .find(|t| t.iter().any(|&i| i as usize >= n))
    {
        return Err(bad(format!("triangle {t:?} indexes past {n} vertices")));
    }
    if let Some(p) = m
        .positions
        .iter()
        .find(|p| p.iter().any(|v| !v.is_finite()))
    {
        return Err(bad(format!("vertex {p:?} is not finite")));
    }
    Ok(())
}

/// The `.glb` bytes of `meshes` (one node each, in order).
pub fn glb(meshes: &[GlbMesh]) -> Result<Vec<u8>, GltfError> {
    let mut bin: Vec<u8> = Vec::new();
    let (mut views, mut accessors, mut gl_meshes, mut nodes, mut materials) =
        (vec![], vec![], vec![], vec![], vec![]);
    let mut unlit_used = false;
    // Appends a view of `bytes` and an accessor over it; returns the accessor index.
    let mut push = |bin: &mut Vec<u8>, bytes: Vec<u8>, target: u32, acc: Value| -> usize {
        bin.resize(pad4(bin.len()), 0);
        views.push(json!({
            "buffer": 0,
            "byteOffset": bin.len(),
            "byteLength": bytes.len(),
            "target": target,
        }));
        bin.extend_from_slice(&bytes);
        let mut acc = acc;
        acc["bufferView"] = json!(views.len() - 1);
        accessors.push(acc);
        accessors.len() - 1
    };
    for m in meshes {
        check(m)?;
        if m.triangles.is_empty() {
            continue;
        }
        let n = m.positions.len();
        let p32: Vec<[f32; 3]> = m
            .positions
            .iter()
            .map(|p| [p[0] as f32, p[1] as f32, p[2] as f32])
            .collect();
        let mut lo = [f32::MAX; 3];
        let mut hi = [f32::MIN; 3];
        for p in &p32 {
            for d in 0..3 {
                lo[d] = lo[d].min(p[d]);
                hi[d] = hi[d].max(p[d]);
            }
        }
        let bytes: Vec<u8> = p32.iter().flatten().flat_map(|v| v.to_le_bytes()).collect();
        let mut attributes = serde_json::Map::new();
        let pos = push(
            &mut bin,
            bytes,
            34962,
            json!({"componentType": 5126, "count": n, "type": "VEC3", "min": lo, "max": hi}),
        );
        attributes.insert("POSITION".into(), json!(pos));
        if !m.normals.is_empty() {
            let bytes: Vec<u8> = m
                .normals
                .iter()
                .flat_map(|v| {
                    let l = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
                    let u = if l > 0.0 && l.is_finite() {
                        [v[0] / l, v[1] / l, v[2] / l]
                    } else {
                        [0.0, 0.0, 1.0]
                    };
                    u.map(|c| c as f32)
                })
                .flat_map(|v| v.to_le_bytes())
                .collect();
            let a = push(
                &mut bin,
                bytes,
                34962,
                json!({"componentType": 5126, "count": n, "type": "VEC3"}),
            );
            attributes.insert("NORMAL".into(), json!(a));
        }
        if !m.colors.is_empty() {
            let bytes: Vec<u8> = m.colors.iter().flatten().copied().collect();
            let a = push(
                &mut bin,
                bytes,
                34962,
                json!({"componentType": 5121, "normalized": true, "count": n, "type": "VEC4"}),
            );
            attributes.insert("COLOR_0".into(), json!(a));
        }
        let bytes: Vec<u8> = m
            .triangles
            .iter()
            .flatten()
            .flat_map(|i| i.to_le_bytes())
            .collect();
        let idx = push(
            &mut bin,
            bytes,
            34963,
            json!({"componentType": 5125, "count": 3 * m.triangles.len(), "type": "SCALAR"}),
        );
        let blend = m.color[3] < 1.0 || m.colors.iter().any(|c| c[3] < 255);
        let mut material = json!({
            "name": m.name,
            "pbrMetallicRoughness": {
                "baseColorFactor": m.color,
                "metallicFactor": 0.0,
                "roughnessFactor": 1.0,
            },
            "doubleSided": true,
            "alphaMode": if blend { "BLEND" } else { "OPAQUE" },
        });
        if m.unlit {
            material["extensions"] = json!({"KHR_materials_unlit": {}});
            unlit_used = true;
        }
        materials.push(material);
        gl_meshes.push(json!({
            "name": m.name,
            "primitives": [{
                "attributes": attributes,
                "indices": idx,
                "material": materials.len() - 1,
                "mode": 4,
            }],
        }));
        nodes.push(json!({"name": m.name, "mesh": gl_meshes.len() - 1}));
    }
    bin.resize(pad4(bin.len()), 0);
    let mut doc = json!({
        "asset": {"version": "2.0", "generator": "wakegait"},
        "scene": 0,
        "scenes": [{"nodes": (0..nodes.len()).collect::<Vec<_>>()}],
        "nodes": nodes,
    });
    if !gl_meshes.is_empty() {
        doc["meshes"] = json!(gl_meshes);
        doc["materials"] = json!(materials);
        doc["accessors"] = json!(accessors);
        doc["bufferViews"] = json!(views);
        doc["buffers"] = json!([{"byteLength": bin.len()}]);
    }
    if unlit_used {
        doc["extensionsUsed"] = json!(["KHR_materials_unlit"]);
    }
    let mut text = doc.to_string().into_bytes();
    text.resize(pad4(text.len()), b' ');
    let total = 12 + 8 + text.len() + if bin.is_empty() { 0 } else { 8 + bin.len() };
    let mut out = Vec::with_capacity(total);
    out.extend_from_slice(&0x4654_6C67u32.to_le_bytes());
    out.extend_from_slice(&2u32.to_le_bytes());
    out.extend_from_slice(&(total as u32).to_le_bytes());
    out.extend_from_slice(&(text.len() as u32).to_le_bytes());
    out.extend_from_slice(&0x4E4F_534Au32.to_le_bytes());
    out.extend_from_slice(&text);
    if !bin.is_empty() {
        out.extend_from_slice(&(bin.len() as u32).to_le_bytes());
        out.extend_from_slice(&0x004E_4942u32.to_le_bytes());
        out.extend_from_slice(&bin);
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn u32_at(b: &[u8], i: usize) -> u32 {
        u32::from_le_bytes([b[i], b[i + 1], b[i + 2], b[i + 3]])
    }

    fn quad() -> GlbMesh {
        GlbMesh {
            name: "quad".into(),
            positions: vec![
                [0.0, 0.0, 0.0],
                [1.0, 0.0, 0.0],
                [1.0, 2.0, 0.0],
                [0.0, 2.0, -0.5],
            ],
            colors: vec![[255, 0, 0, 255]; 4],
            triangles: vec![[0, 1, 2], [0, 2, 3]],
            color: [1.0; 4],
            unlit: true,
            ..Default::default()
        }
    }

    /// Header, chunk layout and lengths (GLB spec §4.4), and the JSON's accessors read back.
    #[test]
    fn layout_and_round_trip() {
        let b = glb(&[quad()]).unwrap();
        assert_eq!(u32_at(&b, 0), 0x4654_6C67);
        assert_eq!(u32_at(&b, 4), 2);
        assert_eq!(u32_at(&b, 8) as usize, b.len());
        let jlen = u32_at(&b, 12) as usize;
        assert_eq!(jlen % 4, 0);
        assert_eq!(u32_at(&b, 16), 0x4E4F_534A);
        let doc: Value = serde_json::from_slice(&b[20..20 + jlen]).unwrap();
        let blen = u32_at(&b, 20 + jlen) as usize;
        assert_eq!(u32_at(&b, 24 + jlen), 0x004E_4942);
        assert_eq!(blen % 4, 0);
        assert_eq!(b.len(), 28 + jlen + blen);
        assert_eq!(doc["buffers"][0]["byteLength"], json!(blen));
        let bin = &b[28 + jlen..];
        // Positions: 4 × VEC3 f32 at the first view, min/max as written.
        let acc = &doc["accessors"][0];
        assert_eq!(acc["count"], json!(4));
        assert_eq!(acc["min"], json!([0.0, 0.0, -0.5]));
        assert_eq!(acc["max"], json!([1.0, 2.0, 0.0]));
        let view = &doc["bufferViews"][0];
        let off = view["byteOffset"].as_u64().unwrap() as usize;
        let y2 = f32::from_le_bytes([bin[off + 28], bin[off + 29], bin[off + 30], bin[off + 31]]);
        assert_eq!(y2, 2.0);
        // Indices: the last accessor, 6 uint32.
        let ia = doc["meshes"][0]["primitives"][0]["indices"]
            .as_u64()
            .unwrap() as usize;
        let iv = &doc["bufferViews"][doc["accessors"][ia]["bufferView"].as_u64().unwrap() as usize];
        let io = iv["byteOffset"].as_u64().unwrap() as usize;
        let idx: Vec<u32> = (0..6).map(|k| u32_at(bin, io + 4 * k)).collect();
        assert_eq!(idx, vec![0, 1, 2, 0, 2, 3]);
        for v in doc["bufferViews"].as_array().unwrap() {
            assert_eq!(v["byteOffset"].as_u64().unwrap() % 4, 0);
        }
        assert_eq!(doc["extensionsUsed"], json!(["KHR_materials_unlit"]));
    }

    #[test]
    fn empty_meshes_are_left_out_and_bad_ones_rejected() {
        let empty = GlbMesh {
            name: "none".into(),
            ..Default::default()
        };
        let b = glb(&[empty.clone(), quad()]).unwrap();
        let jlen = u32_at(&b, 12) as usize;
        let doc: Value = serde_json::from_slice(&b[20..20 + jlen]).unwrap();
        assert_eq!(doc["nodes"].as_array().unwrap().len(), 1);
        assert_eq!(doc["nodes"][0]["name"], json!("quad"));
        let only_empty = glb(&[empty]).unwrap();
        assert_eq!(u32_at(&only_empty, 8) as usize, only_empty.len());
        let mut bad = quad();
        bad.triangles.push([0, 1, 4]);
        assert!(matches!(glb(&[bad]), Err(GltfError::Mesh { .. })));
        let mut nan = quad();
        nan.positions[1][2] = f64::NAN;
        assert!(glb(&[nan]).is_err());
    }
}
