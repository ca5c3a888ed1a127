//! How the bytes of a VTK `DataArray` are laid out (see the parent module's docs): the
//! [`Encoding`] choice, little-endian value bytes, the zlib block layout of
//! `vtkZLibDataCompressor` (compression for the writers, inflation for the readers) and base64
//! (RFC 4648, standard alphabet, with padding), which carries the bytes inside the XML.

use super::*;

/// How the binary data arrays are stored (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Encoding {
    /// Uncompressed: a byte count and the raw values.
    #[default]
    Raw,
    /// zlib-compressed blocks (`vtkZLibDataCompressor`), what ParaView writes by default.
    Zlib,
    /// As [`Encoding::Zlib`], with the floating-point arrays (points, point and cell data)
    /// stored as `Float32` (7 significant digits: 0.03 µm at 0.3 m), half the size of f64
    /// wake data, which compresses poorly; cell connectivity stays `Int64`. The result files use
    /// it: ParaView needs no more for display, and every number a user computes with is in the
    /// CSV files at full precision.
    ZlibF32,
}

impl Encoding {
    pub(super) fn compressed(self) -> bool {
        self != Encoding::Raw
    }
    /// VTK type name and little-endian bytes of floating-point values.
    pub(super) fn floats(self, values: &[f64]) -> (&'static str, Vec<u8>) {
        match self {
            Encoding::ZlibF32 => (
                "Float32",
                values
                    .iter()
                    .flat_map(|&v| (v as f32).to_le_bytes())
                    .collect(),
            ),
            _ => ("Float64", f64_bytes(values)),
        }
    }
}

/// Block size of the compressed layout \[bytes\] (VTK's default).
pub(super) const ZLIB_BLOCK: usize = 32768;

/// zlib stream (RFC 1950) of `block`, at flate2's fast level (the result files are mostly
/// smooth f64 fields; a higher level saves a few per cent at several times the cost).
pub(super) fn zlib_compress(block: &[u8]) -> Vec<u8> {
    use std::io::Write;
    let mut e = flate2::write::ZlibEncoder::new(Vec::new(), flate2::Compression::fast());
    // Writing into a Vec cannot fail.
    let _ = e.write_all(block);
    e.finish().unwrap_or_default()
}

/// The values as little-endian Float64 bytes.
pub(super) fn f64_bytes(values: &[f64]) -> Vec<u8> {
    values.iter().flat_map(|v| v.to_le_bytes()).collect()
}

/// The values as little-endian Int64 bytes.
pub(super) fn i64_bytes(values: &[i64]) -> Vec<u8> {
    values.iter().flat_map(|v| v.to_le_bytes()).collect()
}

// ---------------------------------------------------------------------------------------
// Base64 (RFC 4648, standard alphabet, with padding)
// ---------------------------------------------------------------------------------------

pub(super) const B64: &[u8; 64] =
    b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";

/// Base64 (RFC 4648, standard alphabet, padded) of `bytes`: what the VTK arrays and the
/// viewer's script twins of its `.glb` files carry.
pub fn base64_encode(bytes: &[u8]) -> String {
    let mut s = String::new();
    base64_encode_into(&mut s, bytes);
    s
}

pub(super) fn base64_encode_into(out: &mut String, bytes: &[u8]) {
    out.reserve(bytes.len().div_ceil(3) * 4);
    for chunk in bytes.chunks(3) {
        let b1 = chunk.get(1).copied().unwrap_or(0);
        let b2 = chunk.get(2).copied().unwrap_or(0);
        let n = (u32::from(chunk[0]) << 16) | (u32::from(b1) << 8) | u32::from(b2);
        let sym = |shift: u32| char::from(B64[((n >> shift) & 63) as usize]);
        out.push(sym(18));
        out.push(sym(12));
        out.push(if chunk.len() > 1 { sym(6) } else { '=' });
        out.push(if chunk.len() > 2 { sym(0) } else { '=' });
    }
}

/// Decode base64, ignoring whitespace. Each padded group ends a segment and decoding
/// continues, so concatenated separately-encoded blocks (VTK's compressed layout) work too.
pub fn base64_decode(text: &str) -> Result<Vec<u8>, String> {
    let mut out = Vec::with_capacity(text.len() / 4 * 3);
    let mut group = [0u32; 4];
    let mut n = 0;
    let mut pad = 0;
    for c in text.bytes() {
        let v = match c {
            b'A'..=b'Z' => c - b'A',
            b'a'..=b'z' => c - b'a' + 26,
            b'0'..=b'9' => c - b'0' + 52,
            b'+' => 62,
            b'/' => 63,
            b'=' if n >= 2 => {
                pad += 1;
                0
            }
            b'=' => return Err("'=' padding in the first two places of a group".into()),
            c if c.is_ascii_whitespace() => continue,
            c => return Err(format!("invalid base64 byte 0x{c:02x}")),
        };
        if pad > 0 && c != b'=' {
            return Err("base64 data after '=' padding within a group".into());
        }
        group[n] = u32::from(v);
        n += 1;
        if n == 4 {
            let x = (group[0] << 18) | (group[1] << 12) | (group[2] << 6) | group[3];
            out.push((x >> 16) as u8);
            if pad < 2 {
                out.push((x >> 8) as u8);
            }
            if pad < 1 {
                out.push(x as u8);
            }
            n = 0;
            pad = 0;
        }
    }
    if n != 0 {
        return Err("base64 text ends inside a 4-character group".into());
    }
    Ok(out)
}

/// The uncompressed bytes of a compressed binary array: `bytes` = header ++ blocks.
pub(super) fn inflate_blocks(bytes: &[u8], hsize: usize, name: &str) -> Result<Vec<u8>, VtkError> {
    use std::io::Read;
    let bad = |what: String| VtkError::Invalid(format!("DataArray \"{name}\": {what}"));
    let word = |k: usize| -> Result<usize, VtkError> {
        let b = bytes
            .get(k * hsize..(k + 1) * hsize)
            .ok_or_else(|| bad(format!("compressed header ends at word {k}")))?;
        let mut h = [0u8; 8];
        h[..hsize].copy_from_slice(b);
        usize::try_from(u64::from_le_bytes(h)).map_err(|_| bad("header word too large".into()))
    };
    let (n, block, last) = (word(0)?, word(1)?, word(2)?);
    if n > bytes.len() {
        return Err(bad(format!("{n} blocks in {} bytes", bytes.len())));
    }
    let mut offset = (3 + n) * hsize;
    let mut out = Vec::new();
    for k in 0..n {
        let size = word(3 + k)?;
        let chunk = bytes
            .get(offset..offset.saturating_add(size))
            .ok_or_else(|| bad(format!("block {k} runs past the data")))?;
        offset += size;
        let want = if k + 1 == n { last } else { block };
        let mut plain = Vec::with_capacity(want.min(1 << 24));
        flate2::read::ZlibDecoder::new(chunk)
            .take(want as u64 + 1)
            .read_to_end(&mut plain)
            .map_err(|e| bad(format!("block {k}: {e}")))?;
        if plain.len() != want {
            return Err(bad(format!(
                "block {k} inflates to {} bytes, header says {want}",
                plain.len()
            )));
        }
        out.extend_from_slice(&plain);
    }
    if offset != bytes.len() {
        return Err(bad(format!(
            "{} bytes after the last block",
            bytes.len() - offset
        )));
    }
    Ok(out)
}
