//! The readers: [`read_polydata`], [`read_imagedata`] and [`read_pvd`] parse what the writers
//! produce and the same layout written by VTK itself (binary or ascii, `UInt32` or `UInt64`
//! headers, zlib-compressed or not; see the parent module's docs for what is unsupported).

use super::encoding::*;
use super::validate::*;
use super::xml::*;
use super::*;

/// Size of the binary block header declared by `header_type`.
#[derive(Debug, Clone, Copy)]
pub(super) enum Header {
    U32 { compressed: bool },
    U64 { compressed: bool },
}

/// Check `<VTKFile type=ty>` and the encoding attributes; return the header size.
pub(super) fn check_root(root: &Element, ty: &str) -> Result<Header, VtkError> {
    if root.name != "VTKFile" {
        return Err(VtkError::Invalid(format!(
            "root element is <{}>, not <VTKFile>",
            root.name
        )));
    }
    let found = root.req_attr("type")?;
    if found != ty {
        return Err(VtkError::Invalid(format!(
            "VTKFile type is {found}, expected {ty}"
        )));
    }
    if let Some(order) = root.attr("byte_order")
        && order != "LittleEndian"
    {
        return Err(VtkError::Unsupported(format!("byte_order {order}")));
    }
    let compressed = match root.attr("compressor") {
        None | Some("") => false,
        Some("vtkZLibDataCompressor") => true,
        Some(c) => return Err(VtkError::Unsupported(format!("compressor {c}"))),
    };
    match root.attr("header_type") {
        None | Some("UInt32") => Ok(Header::U32 { compressed }),
        Some("UInt64") => Ok(Header::U64 { compressed }),
        Some(h) => Err(VtkError::Unsupported(format!("header_type {h}"))),
    }
}

/// An 8-byte element type a `DataArray` can be read as.
pub(super) trait Elem: Copy + std::str::FromStr {
    const VTK_TYPE: &'static str;
    /// A 4-byte VTK type also read as this type (Float32 as f64).
    const NARROW_TYPE: Option<&'static str>;
    fn from_le(b: [u8; 8]) -> Self;
    fn from_narrow_le(b: [u8; 4]) -> Self;
}

impl Elem for f64 {
    const VTK_TYPE: &'static str = "Float64";
    const NARROW_TYPE: Option<&'static str> = Some("Float32");
    fn from_le(b: [u8; 8]) -> Self {
        f64::from_le_bytes(b)
    }
    fn from_narrow_le(b: [u8; 4]) -> Self {
        f64::from(f32::from_le_bytes(b))
    }
}

impl Elem for i64 {
    const VTK_TYPE: &'static str = "Int64";
    const NARROW_TYPE: Option<&'static str> = None;
    fn from_le(b: [u8; 8]) -> Self {
        i64::from_le_bytes(b)
    }
    fn from_narrow_le(b: [u8; 4]) -> Self {
        i64::from(i32::from_le_bytes(b))
    }
}

/// Little-endian values of `width` (4 or 8) bytes each.
pub(super) fn values_from_bytes<T: Elem>(data: &[u8], width: usize) -> Vec<T> {
    if width == 4 {
        data.chunks_exact(4)
            .map(|c| T::from_narrow_le([c[0], c[1], c[2], c[3]]))
            .collect()
    } else {
        data.chunks_exact(8)
            .map(|c| {
                let mut b = [0u8; 8];
                b.copy_from_slice(c);
                T::from_le(b)
            })
            .collect()
    }
}

/// Values of a `<DataArray>` of type `T::VTK_TYPE`, binary (inline base64) or ascii.
pub(super) fn read_values<T: Elem>(el: &Element, header: Header) -> Result<Vec<T>, VtkError> {
    let name = el.attr("Name").unwrap_or("");
    let ty = el.req_attr("type")?;
    let width = if ty == T::VTK_TYPE {
        8
    } else if Some(ty) == T::NARROW_TYPE {
        4
    } else {
        return Err(VtkError::Unsupported(format!(
            "DataArray \"{name}\" has type {ty}; only {} is read here",
            T::VTK_TYPE
        )));
    };
    match el.attr("format").unwrap_or("ascii") {
        "binary" => {
            let bytes = base64_decode(&el.text)
                .map_err(|e| VtkError::Invalid(format!("DataArray \"{name}\": bad base64: {e}")))?;
            let (hsize, compressed) = match header {
                Header::U32 { compressed } => (4, compressed),
                Header::U64 { compressed } => (8, compressed),
            };
            if compressed {
                let data = inflate_blocks(&bytes, hsize, name)?;
                if data.len() % width != 0 {
                    return Err(VtkError::Invalid(format!(
                        "DataArray \"{name}\": {} bytes, not a multiple of {width}",
                        data.len()
                    )));
                }
                return Ok(values_from_bytes(&data, width));
            }
            if bytes.len() < hsize {
                return Err(VtkError::Invalid(format!(
                    "DataArray \"{name}\": {} bytes, too short for the {hsize}-byte header",
                    bytes.len()
                )));
            }
            let (head, data) = bytes.split_at(hsize);
            let mut h = [0u8; 8];
            h[..hsize].copy_from_slice(head);
            let nbytes = u64::from_le_bytes(h);
            if nbytes != data.len() as u64 || nbytes % width as u64 != 0 {
                return Err(VtkError::Invalid(format!(
                    "DataArray \"{name}\": header says {nbytes} bytes, {} follow (need equal, multiple of {width})",
                    data.len()
                )));
            }
            Ok(values_from_bytes(data, width))
        }
        "ascii" => el
            .text
            .split_ascii_whitespace()
            .map(|s| {
                s.parse::<T>().map_err(|_| {
                    VtkError::Invalid(format!("DataArray \"{name}\": {s:?} is not a {ty}"))
                })
            })
            .collect(),
        f => Err(VtkError::Unsupported(format!(
            "DataArray \"{name}\" format {f}"
        ))),
    }
}

pub(super) fn components_of(el: &Element) -> Result<usize, VtkError> {
    match el.attr("NumberOfComponents") {
        None => Ok(1),
        Some(s) => parse_count(el, "NumberOfComponents", s),
    }
}

pub(super) fn parse_count(el: &Element, key: &str, s: &str) -> Result<usize, VtkError> {
    s.trim().parse().map_err(|_| {
        VtkError::Invalid(format!(
            "<{}> {key}={s:?} is not a non-negative integer",
            el.name
        ))
    })
}

/// Optional count attribute, default 0.
pub(super) fn count_attr(el: &Element, key: &str) -> Result<usize, VtkError> {
    el.attr(key).map_or(Ok(0), |s| parse_count(el, key, s))
}

/// All `<DataArray>`s of an optional `<PointData>`/`<CellData>` element.
pub(super) fn read_arrays(
    section: Option<&Element>,
    header: Header,
) -> Result<Vec<DataArray>, VtkError> {
    let Some(section) = section else {
        return Ok(Vec::new());
    };
    section
        .children_named("DataArray")
        .map(|el| {
            Ok(DataArray {
                name: el.req_attr("Name")?.to_string(),
                components: components_of(el)?,
                values: read_values::<f64>(el, header)?,
            })
        })
        .collect()
}

/// The single `<Piece>` of a dataset element.
pub(super) fn single_piece(dataset: &Element) -> Result<&Element, VtkError> {
    let mut pieces = dataset.children_named("Piece");
    match (pieces.next(), pieces.next()) {
        (Some(p), None) => Ok(p),
        (None, _) => Err(VtkError::Invalid(format!(
            "<{}> has no <Piece>",
            dataset.name
        ))),
        (Some(_), Some(_)) => Err(VtkError::Unsupported("more than one <Piece>".into())),
    }
}

/// Cells of `<Lines>`/`<Polys>`, checking the count against `declared`.
pub(super) fn read_cells(
    piece: &Element,
    section: &str,
    declared: usize,
    header: Header,
) -> Result<Vec<Vec<u32>>, VtkError> {
    let Some(sec) = piece.child(section) else {
        return if declared == 0 {
            Ok(Vec::new())
        } else {
            Err(VtkError::Invalid(format!(
                "Number{section}={declared} but there is no <{section}>"
            )))
        };
    };
    let named = |n: &str| {
        sec.children_named("DataArray")
            .find(|a| a.attr("Name") == Some(n))
            .ok_or_else(|| VtkError::Invalid(format!("<{section}> has no {n} array")))
    };
    let conn = read_values::<i64>(named("connectivity")?, header)?;
    let offsets = read_values::<i64>(named("offsets")?, header)?;
    if offsets.len() != declared {
        return Err(VtkError::Invalid(format!(
            "Number{section}={declared} but {section} offsets has {} entries",
            offsets.len()
        )));
    }
    let mut cells = Vec::with_capacity(offsets.len());
    let mut start = 0usize;
    for (cell, &end) in offsets.iter().enumerate() {
        let end = usize::try_from(end)
            .ok()
            .filter(|&e| e >= start && e <= conn.len())
            .ok_or_else(|| {
                VtkError::Invalid(format!(
                    "{section} offset {cell} = {end} is outside {start}..={}",
                    conn.len()
                ))
            })?;
        let ids = conn[start..end]
            .iter()
            .map(|&v| {
                u32::try_from(v).map_err(|_| {
                    VtkError::Invalid(format!("{section} cell {cell}: point index {v}"))
                })
            })
            .collect::<Result<Vec<u32>, _>>()?;
        cells.push(ids);
        start = end;
    }
    if start != conn.len() {
        return Err(VtkError::Invalid(format!(
            "{section} connectivity has {} entries past the last offset",
            conn.len() - start
        )));
    }
    Ok(cells)
}

/// Parse a `.vtp` document written by [`polydata_xml`] (or by VTK in the same layout).
///
/// Checks well-formedness, that `NumberOfPoints`/`NumberOfLines`/`NumberOfPolys` match
/// the data, and then the same consistency rules as the writer.
///
/// # Errors
/// [`VtkError::Malformed`] for broken XML, [`VtkError::Invalid`] for inconsistent
/// counts or data, [`VtkError::Unsupported`] for verts, strips, appended or compressed
/// data, and the writer's validation errors.
pub fn read_polydata(xml: &str) -> Result<PolyData, VtkError> {
    let root = parse_xml(xml)?;
    let header = check_root(&root, "PolyData")?;
    let piece = single_piece(root.req_child("PolyData")?)?;
    for key in ["NumberOfVerts", "NumberOfStrips"] {
        if count_attr(piece, key)? != 0 {
            return Err(VtkError::Unsupported(format!("{key} > 0")));
        }
    }
    let n_points = parse_count(piece, "NumberOfPoints", piece.req_attr("NumberOfPoints")?)?;
    let points = match piece.child("Points") {
        Some(pts) => {
            let arr = pts.req_child("DataArray")?;
            let comps = components_of(arr)?;
            let flat = read_values::<f64>(arr, header)?;
            if comps != 3 || flat.len() != 3 * n_points {
                return Err(VtkError::Invalid(format!(
                    "NumberOfPoints={n_points} but Points holds {} values with {comps} components",
                    flat.len()
                )));
            }
            flat.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect()
        }
        None if n_points == 0 => Vec::new(),
        None => {
            return Err(VtkError::Invalid(format!(
                "NumberOfPoints={n_points} but there is no <Points>"
            )));
        }
    };
    let lines = read_cells(piece, "Lines", count_attr(piece, "NumberOfLines")?, header)?;
    let polys = read_cells(piece, "Polys", count_attr(piece, "NumberOfPolys")?, header)?;
    let p = PolyData {
        points,
        polys,
        lines,
        point_data: read_arrays(piece.child("PointData"), header)?,
        cell_data: read_arrays(piece.child("CellData"), header)?,
    };
    validate_polydata(&p)?;
    Ok(p)
}

/// Whitespace-separated numbers of an attribute, exactly `N` of them.
pub(super) fn parse_numbers<T: std::str::FromStr + Copy + Default, const N: usize>(
    el: &Element,
    key: &str,
    s: &str,
) -> Result<[T; N], VtkError> {
    let bad = || VtkError::Invalid(format!("<{}> {key}={s:?}: expected {N} numbers", el.name));
    let mut out = [T::default(); N];
    let mut it = s.split_ascii_whitespace();
    for slot in &mut out {
        *slot = it.next().and_then(|t| t.parse().ok()).ok_or_else(bad)?;
    }
    if it.next().is_some() {
        return Err(bad());
    }
    Ok(out)
}

/// Parse a `.vti` document written by [`imagedata_xml`] (or by VTK in the same layout).
///
/// # Errors
/// As [`read_polydata`]; also [`VtkError::Unsupported`] for an extent not starting at 0,
/// a non-identity `Direction`, or cell data (which [`ImageData`] does not hold).
pub fn read_imagedata(xml: &str) -> Result<ImageData, VtkError> {
    let root = parse_xml(xml)?;
    let header = check_root(&root, "ImageData")?;
    let img = root.req_child("ImageData")?;
    let whole_s = img.req_attr("WholeExtent")?;
    let whole: [i64; 6] = parse_numbers(img, "WholeExtent", whole_s)?;
    let mut dims = [0usize; 3];
    for axis in 0..3 {
        let (lo, hi) = (whole[2 * axis], whole[2 * axis + 1]);
        if lo != 0 {
            return Err(VtkError::Unsupported(format!(
                "WholeExtent {whole_s:?} does not start at 0"
            )));
        }
        dims[axis] = usize::try_from(hi)
            .ok()
            .and_then(|h| h.checked_add(1))
            .ok_or_else(|| VtkError::Invalid(format!("WholeExtent {whole_s:?}")))?;
    }
    let origin = match img.attr("Origin") {
        Some(s) => parse_numbers(img, "Origin", s)?,
        None => [0.0; 3],
    };
    let spacing = match img.attr("Spacing") {
        Some(s) => parse_numbers(img, "Spacing", s)?,
        None => [1.0; 3],
    };
    if let Some(s) = img.attr("Direction") {
        let d: [f64; 9] = parse_numbers(img, "Direction", s)?;
        if d != [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0] {
            return Err(VtkError::Unsupported(format!("Direction {s:?}")));
        }
    }
    let piece = single_piece(img)?;
    let extent: [i64; 6] = parse_numbers(piece, "Extent", piece.req_attr("Extent")?)?;
    if extent != whole {
        return Err(VtkError::Unsupported(
            "a piece extent different from WholeExtent".into(),
        ));
    }
    if !read_arrays(piece.child("CellData"), header)?.is_empty() {
        return Err(VtkError::Unsupported("ImageData cell data".into()));
    }
    let g = ImageData {
        origin,
        spacing,
        dims,
        point_data: read_arrays(piece.child("PointData"), header)?,
    };
    validate_imagedata(&g)?;
    Ok(g)
}

/// Parse a `.pvd` collection into its entries, in file order (`part` defaults to 0).
///
/// # Errors
/// [`VtkError::Malformed`] for broken XML, [`VtkError::Invalid`] for a missing or
/// non-numeric `timestep`/`file`/`part`.
pub fn read_pvd(xml: &str) -> Result<Vec<PvdEntry>, VtkError> {
    let root = parse_xml(xml)?;
    check_root(&root, "Collection")?;
    root.req_child("Collection")?
        .children_named("DataSet")
        .map(|ds| {
            let t = ds.req_attr("timestep")?;
            let time = t
                .trim()
                .parse()
                .map_err(|_| VtkError::Invalid(format!("DataSet timestep={t:?}")))?;
            Ok(PvdEntry {
                time,
                file: ds.req_attr("file")?.to_string(),
                part: count_attr(ds, "part")?,
            })
        })
        .collect()
}
