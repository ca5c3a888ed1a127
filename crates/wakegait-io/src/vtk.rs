//! VTK XML writers (and matching readers) for ParaView: `.vtp` PolyData, `.vti` ImageData
//! and `.pvd` time collections.
//!
//! Reference: "VTK File Formats", section "XML File Formats" (VTK documentation, also in
//! the VTK User's Guide). The layout is the one VTK 9's own `vtkXMLPolyDataWriter` writes
//! with `SetDataModeToBinary()`, no compressor and `SetHeaderTypeToUInt64()` (checked
//! against VTK 9.7.2), minus its optional `RangeMin`/`RangeMax` hints and empty sections:
//!
//! - `<VTKFile version="1.0" byte_order="LittleEndian" header_type="UInt64">`.
//! - Every `DataArray` is `format="binary"`: inline base64 text. With [`Encoding::Raw`] it is
//!   **one** byte stream made of a `UInt64` little-endian byte count followed by the raw
//!   little-endian values (header and data encoded together, as VTK does for uncompressed
//!   data). With [`Encoding::Zlib`] (`compressor="vtkZLibDataCompressor"` on `<VTKFile>`, what
//!   the program's result files use) the values are cut into blocks of 32768 bytes, each
//!   zlib-compressed (RFC 1950, `flate2`), and the text is the base64 of the header
//!   `[n_blocks, block_size, last_block_size, compressed_size_1 … compressed_size_n]` (UInt64
//!   each) followed, encoded separately, by the base64 of the concatenated compressed blocks —
//!   the layout of VTK's `vtkXMLWriter` with a `vtkZLibDataCompressor`.
//! - Floating-point data (points, point/cell arrays) are `Float64`, so values round-trip
//!   bitwise; cell `connectivity` and `offsets` are `Int64`. `offsets[c]` is the *end*
//!   index into `connectivity` of cell `c` (no leading 0), as the XML format requires.
//! - ImageData `Origin`/`Spacing` are XML attributes written with the shortest decimal that
//!   parses back to the same `f64` (Rust's `Display`/`LowerExp`), so they are exact too;
//!   `Direction` is written as the identity.
//! - Names and file paths are XML-escaped (`& < > " '` and tab/newline/CR as character
//!   references). Text that XML 1.0 cannot carry at all (other control characters, U+FFFE,
//!   U+FFFF) and empty names are rejected with [`VtkError::InvalidText`].
//!
//! Conventions:
//! - A [`DataArray`] stores tuples contiguously: `values[t * components + c]` is component
//!   `c` of tuple `t` (VTK's interleaved order).
//! - PolyData **cell order** follows VTK: cell ids run over Verts, then Lines, then Strips,
//!   then Polys. We write only lines and polygons, so `cell_data` has one tuple per cell
//!   with all of [`PolyData::lines`] first, then all of [`PolyData::polys`].
//! - ImageData point index is `i + nx * (j + ny * k)` (x fastest, VTK order); see
//!   [`ImageData::point_index`]. `dims` counts points, not cells, per axis.
//! - Non-finite values (NaN, ±inf) inside data arrays and points are written as they are
//!   (ParaView shows NaN with its NaN colour); only origin, spacing and `.pvd` times, which
//!   are text attributes, must be finite.
//! - Writers validate first and return a [`VtkError`] naming the array, cell or field that
//!   is inconsistent; they never panic on user data and never print.
//!
//! The readers ([`read_polydata`], [`read_imagedata`], [`read_pvd`]) parse what these
//! writers produce (and the same layout written by VTK itself, binary or ascii, with a
//! `UInt32` or `UInt64` header), for round-trip tests and for reading results back. They
//! do not handle appended data, compression, big-endian files, multiple pieces or other
//! cell types; those give [`VtkError::Unsupported`]. The XML parser underneath is a small
//! well-formedness-checking one (matched tags, quoted unique attributes, entities), not a
//! validating parser.

use std::borrow::Cow;
use std::collections::HashSet;
use std::fmt;

use thiserror::Error;

// ---------------------------------------------------------------------------------------
// Data model
// ---------------------------------------------------------------------------------------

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
    fn compressed(self) -> bool {
        self != Encoding::Raw
    }
    /// VTK type name and little-endian bytes of floating-point values.
    fn floats(self, values: &[f64]) -> (&'static str, Vec<u8>) {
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
const ZLIB_BLOCK: usize = 32768;

/// A named point or cell array.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct DataArray {
    /// Name shown in ParaView; non-empty and unique within its `point_data`/`cell_data`.
    pub name: String,
    /// Components per tuple (1 = scalar, 3 = vector, 9 = tensor); must be ≥ 1.
    pub components: usize,
    /// Interleaved tuples, `values[t * components + c]`; len = n_tuples × components.
    pub values: Vec<f64>,
}

impl DataArray {
    /// An array with `components` values per tuple.
    pub fn new(name: impl Into<String>, components: usize, values: Vec<f64>) -> Self {
        Self {
            name: name.into(),
            components,
            values,
        }
    }

    /// A one-component array, one value per tuple.
    pub fn scalars(name: impl Into<String>, values: Vec<f64>) -> Self {
        Self::new(name, 1, values)
    }

    /// A three-component array from 3-vectors.
    pub fn vectors(name: impl Into<String>, vectors: &[[f64; 3]]) -> Self {
        Self::new(name, 3, vectors.iter().flatten().copied().collect())
    }

    /// Number of whole tuples (`values.len() / components`; 0 when `components == 0`).
    pub fn n_tuples(&self) -> usize {
        self.values.len().checked_div(self.components).unwrap_or(0)
    }
}

/// Points with polylines and polygons: a `.vtp` file.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct PolyData {
    /// Point positions \[m\], len = n_points.
    pub points: Vec<[f64; 3]>,
    /// Polygons, each a non-empty list of indices into `points`, in VTK winding order
    /// (counter-clockwise seen from the side the normal points to).
    pub polys: Vec<Vec<u32>>,
    /// Polylines, each a non-empty list of indices into `points`, in order along the line.
    pub lines: Vec<Vec<u32>>,
    /// Arrays with one tuple per point.
    pub point_data: Vec<DataArray>,
    /// Arrays with one tuple per cell, ordered all `lines` first, then all `polys`
    /// (VTK's Verts, Lines, Strips, Polys cell-id order); n_tuples = lines.len() + polys.len().
    pub cell_data: Vec<DataArray>,
}

impl PolyData {
    /// Number of cells (`lines.len() + polys.len()`), the tuple count of every `cell_data` array.
    pub fn n_cells(&self) -> usize {
        self.lines.len() + self.polys.len()
    }
}

/// A uniform rectilinear grid of points: a `.vti` file.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ImageData {
    /// Position of point (0, 0, 0) \[m\].
    pub origin: [f64; 3],
    /// Distance between neighbouring points along x, y, z \[m\]; finite.
    pub spacing: [f64; 3],
    /// Points per axis `[nx, ny, nz]`, each ≥ 1 (use 1 for a 2-D slice).
    pub dims: [usize; 3],
    /// Arrays with one tuple per point, point index `i + nx * (j + ny * k)`.
    pub point_data: Vec<DataArray>,
}

impl ImageData {
    /// Total number of points `nx * ny * nz`, or `None` on overflow.
    pub fn n_points(&self) -> Option<usize> {
        self.dims[0]
            .checked_mul(self.dims[1])?
            .checked_mul(self.dims[2])
    }

    /// Flat point index of grid point `(i, j, k)`: `i + nx * (j + ny * k)` (x fastest).
    pub fn point_index(&self, i: usize, j: usize, k: usize) -> usize {
        i + self.dims[0] * (j + self.dims[1] * k)
    }
}

/// One dataset in a `.pvd` collection.
#[derive(Debug, Clone, PartialEq)]
pub struct PvdEntry {
    /// Simulation time of this dataset \[s\]; finite.
    pub time: f64,
    /// Path of the dataset file relative to the `.pvd` file.
    pub file: String,
    /// Part number, for several datasets at the same time (e.g. wing = 0, wake = 1).
    pub part: usize,
}

/// Where an array lives: on points or on cells.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Location {
    /// `PointData`.
    Point,
    /// `CellData`.
    Cell,
}

impl fmt::Display for Location {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Location::Point => "point",
            Location::Cell => "cell",
        })
    }
}

/// Which PolyData cell list a cell belongs to.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CellKind {
    /// [`PolyData::lines`].
    Line,
    /// [`PolyData::polys`].
    Poly,
}

impl fmt::Display for CellKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            CellKind::Line => "line",
            CellKind::Poly => "polygon",
        })
    }
}

/// Errors of the VTK writers (inconsistent input) and readers (bad or unsupported file).
#[derive(Debug, Clone, PartialEq, Error)]
pub enum VtkError {
    /// An array's length is not (expected tuples) × components.
    #[error(
        "{location} array \"{array}\": {len} values, expected {expected_tuples} tuples × {components} components"
    )]
    ArrayLength {
        location: Location,
        array: String,
        expected_tuples: usize,
        components: usize,
        len: usize,
    },
    /// An array declares zero components per tuple.
    #[error("{location} array \"{array}\" has 0 components (must be ≥ 1)")]
    ZeroComponents { location: Location, array: String },
    /// Two arrays in the same section share a name.
    #[error("{location} array name \"{array}\" is used more than once")]
    DuplicateName { location: Location, array: String },
    /// A name or path that cannot be written as XML text.
    #[error("{what} {value:?} cannot be written: {reason}")]
    InvalidText {
        what: &'static str,
        value: String,
        reason: &'static str,
    },
    /// A cell refers to a point that does not exist (`cell` counts within its kind).
    #[error("{kind} {cell} refers to point {index}, but there are only {n_points} points")]
    IndexOutOfRange {
        kind: CellKind,
        cell: usize,
        index: u32,
        n_points: usize,
    },
    /// A cell with no points (`cell` counts within its kind).
    #[error("{kind} {cell} has no points")]
    EmptyCell { kind: CellKind, cell: usize },
    /// A value written as a text attribute is NaN or infinite.
    #[error("{field} must be finite, got {value}")]
    NonFinite { field: String, value: f64 },
    /// ImageData dims with a zero axis, or whose product overflows.
    #[error("image dims {dims:?}: each axis needs ≥ 1 point and nx·ny·nz must fit in usize")]
    InvalidDims { dims: [usize; 3] },
    /// Reader: the text is not well-formed XML (byte offset into the input).
    #[error("malformed XML at byte {offset}: {message}")]
    Malformed { offset: usize, message: String },
    /// Reader: well-formed XML that is not a consistent VTK file of the expected type.
    #[error("invalid VTK file: {0}")]
    Invalid(String),
    /// Reader: a valid VTK feature these readers do not handle.
    #[error("unsupported VTK feature: {0}")]
    Unsupported(String),
}

// ---------------------------------------------------------------------------------------
// Writers
// ---------------------------------------------------------------------------------------

const XML_DECL: &str = "<?xml version=\"1.0\"?>\n";

/// Serialise `p` as a `.vtp` (VTK XML PolyData) document.
///
/// # Errors
/// [`VtkError::EmptyCell`] / [`VtkError::IndexOutOfRange`] for a bad cell;
/// [`VtkError::ArrayLength`], [`VtkError::ZeroComponents`], [`VtkError::DuplicateName`] or
/// [`VtkError::InvalidText`] for a bad point or cell array (naming it).
pub fn polydata_xml(p: &PolyData) -> Result<String, VtkError> {
    polydata_xml_encoded(p, Encoding::Raw)
}

/// [`polydata_xml`] with the data arrays stored as `encoding` says.
pub fn polydata_xml_encoded(p: &PolyData, encoding: Encoding) -> Result<String, VtkError> {
    validate_polydata(p)?;
    let mut out = String::new();
    out.push_str(XML_DECL);
    open_vtkfile(&mut out, "PolyData", encoding);
    out.push_str("  <PolyData>\n");
    out.push_str(&format!(
        "    <Piece NumberOfPoints=\"{}\" NumberOfVerts=\"0\" NumberOfLines=\"{}\" \
         NumberOfStrips=\"0\" NumberOfPolys=\"{}\">\n",
        p.points.len(),
        p.lines.len(),
        p.polys.len()
    ));
    write_attribute_section(&mut out, "PointData", &p.point_data, encoding);
    write_attribute_section(&mut out, "CellData", &p.cell_data, encoding);
    out.push_str("      <Points>\n");
    let flat: Vec<f64> = p.points.iter().flatten().copied().collect();
    let (ty, bytes) = encoding.floats(&flat);
    write_data_array(&mut out, ty, "Points", Some(3), &bytes, encoding);
    out.push_str("      </Points>\n");
    write_cells(&mut out, "Lines", &p.lines, encoding);
    write_cells(&mut out, "Polys", &p.polys, encoding);
    out.push_str("    </Piece>\n  </PolyData>\n</VTKFile>\n");
    Ok(out)
}

/// Serialise `g` as a `.vti` (VTK XML ImageData) document.
///
/// # Errors
/// [`VtkError::InvalidDims`] for a zero axis or overflowing point count;
/// [`VtkError::NonFinite`] for a NaN/infinite origin or spacing; the array errors of
/// [`polydata_xml`] for a bad point array.
pub fn imagedata_xml(g: &ImageData) -> Result<String, VtkError> {
    imagedata_xml_encoded(g, Encoding::Raw)
}

/// [`imagedata_xml`] with the data arrays stored as `encoding` says.
pub fn imagedata_xml_encoded(g: &ImageData, encoding: Encoding) -> Result<String, VtkError> {
    validate_imagedata(g)?;
    let extent = format!(
        "0 {} 0 {} 0 {}",
        g.dims[0] - 1,
        g.dims[1] - 1,
        g.dims[2] - 1
    );
    let mut out = String::new();
    out.push_str(XML_DECL);
    open_vtkfile(&mut out, "ImageData", encoding);
    out.push_str(&format!(
        "  <ImageData WholeExtent=\"{extent}\" Origin=\"{} {} {}\" Spacing=\"{} {} {}\" \
         Direction=\"1 0 0 0 1 0 0 0 1\">\n",
        Exact(g.origin[0]),
        Exact(g.origin[1]),
        Exact(g.origin[2]),
        Exact(g.spacing[0]),
        Exact(g.spacing[1]),
        Exact(g.spacing[2]),
    ));
    out.push_str(&format!("    <Piece Extent=\"{extent}\">\n"));
    write_attribute_section(&mut out, "PointData", &g.point_data, encoding);
    write_attribute_section(&mut out, "CellData", &[], encoding);
    out.push_str("    </Piece>\n  </ImageData>\n</VTKFile>\n");
    Ok(out)
}

/// Serialise a `.pvd` collection listing `entries` in the given order.
///
/// ParaView reads the `timestep` attribute as the time and `part` to group datasets that
/// share a time step; `group` is written empty.
///
/// # Errors
/// [`VtkError::NonFinite`] for a NaN/infinite time; [`VtkError::InvalidText`] for an empty
/// file name or one XML cannot carry.
pub fn pvd_xml(entries: &[PvdEntry]) -> Result<String, VtkError> {
    let mut out = String::new();
    out.push_str(XML_DECL);
    open_vtkfile(&mut out, "Collection", Encoding::Raw);
    out.push_str("  <Collection>\n");
    for (n, e) in entries.iter().enumerate() {
        if !e.time.is_finite() {
            return Err(VtkError::NonFinite {
                field: format!("pvd entry {n} time"),
                value: e.time,
            });
        }
        check_text("pvd file", &e.file)?;
        out.push_str(&format!(
            "    <DataSet timestep=\"{}\" group=\"\" part=\"{}\" file=\"{}\"/>\n",
            Exact(e.time),
            e.part,
            escape(&e.file)
        ));
    }
    out.push_str("  </Collection>\n</VTKFile>\n");
    Ok(out)
}

fn open_vtkfile(out: &mut String, ty: &str, encoding: Encoding) {
    let compressor = if encoding.compressed() {
        " compressor=\"vtkZLibDataCompressor\""
    } else {
        ""
    };
    out.push_str(&format!(
        "<VTKFile type=\"{ty}\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\"{compressor}>\n"
    ));
}

/// `<PointData>`/`<CellData>` at piece level (6 spaces), arrays inside.
fn write_attribute_section(
    out: &mut String,
    section: &str,
    arrays: &[DataArray],
    encoding: Encoding,
) {
    out.push_str(&format!("      <{section}>\n"));
    for a in arrays {
        let (ty, bytes) = encoding.floats(&a.values);
        write_data_array(out, ty, &a.name, Some(a.components), &bytes, encoding);
    }
    out.push_str(&format!("      </{section}>\n"));
}

/// `<Lines>`/`<Polys>` with Int64 `connectivity` and end `offsets`.
fn write_cells(out: &mut String, section: &str, cells: &[Vec<u32>], encoding: Encoding) {
    let conn: Vec<i64> = cells.iter().flatten().map(|&i| i64::from(i)).collect();
    let mut end = 0i64;
    let offsets: Vec<i64> = cells
        .iter()
        .map(|c| {
            // A cell's length is bounded by memory, far below i64::MAX.
            end += c.len() as i64;
            end
        })
        .collect();
    out.push_str(&format!("      <{section}>\n"));
    write_data_array(
        out,
        "Int64",
        "connectivity",
        None,
        &i64_bytes(&conn),
        encoding,
    );
    write_data_array(
        out,
        "Int64",
        "offsets",
        None,
        &i64_bytes(&offsets),
        encoding,
    );
    out.push_str(&format!("      </{section}>\n"));
}

/// One binary `<DataArray>` (8-space indent) holding the little-endian `bytes` of its values.
fn write_data_array(
    out: &mut String,
    ty: &str,
    name: &str,
    components: Option<usize>,
    bytes: &[u8],
    encoding: Encoding,
) {
    out.push_str(&format!(
        "        <DataArray type=\"{ty}\" Name=\"{}\"",
        escape(name)
    ));
    if let Some(c) = components {
        out.push_str(&format!(" NumberOfComponents=\"{c}\""));
    }
    out.push_str(" format=\"binary\">\n          ");
    match encoding {
        Encoding::Raw => {
            let mut payload = Vec::with_capacity(8 + bytes.len());
            payload.extend_from_slice(&(bytes.len() as u64).to_le_bytes());
            payload.extend_from_slice(bytes);
            base64_encode_into(out, &payload);
        }
        Encoding::Zlib | Encoding::ZlibF32 => {
            let blocks: Vec<Vec<u8>> = bytes.chunks(ZLIB_BLOCK).map(zlib_compress).collect();
            let last = match bytes.len() % ZLIB_BLOCK {
                0 if !bytes.is_empty() => ZLIB_BLOCK,
                r => r,
            };
            let mut header = Vec::with_capacity(8 * (3 + blocks.len()));
            for v in [blocks.len(), ZLIB_BLOCK, last]
                .into_iter()
                .chain(blocks.iter().map(Vec::len))
            {
                header.extend_from_slice(&(v as u64).to_le_bytes());
            }
            base64_encode_into(out, &header);
            base64_encode_into(out, &blocks.concat());
        }
    }
    out.push_str("\n        </DataArray>\n");
}

/// zlib stream (RFC 1950) of `block`, at flate2's fast level (the result files are mostly
/// smooth f64 fields; a higher level saves a few per cent at several times the cost).
fn zlib_compress(block: &[u8]) -> Vec<u8> {
    use std::io::Write;
    let mut e = flate2::write::ZlibEncoder::new(Vec::new(), flate2::Compression::fast());
    // Writing into a Vec cannot fail.
    let _ = e.write_all(block);
    e.finish().unwrap_or_default()
}

/// The values as little-endian Float64 bytes.
fn f64_bytes(values: &[f64]) -> Vec<u8> {
    values.iter().flat_map(|v| v.to_le_bytes()).collect()
}

/// The values as little-endian Int64 bytes.
fn i64_bytes(values: &[i64]) -> Vec<u8> {
    values.iter().flat_map(|v| v.to_le_bytes()).collect()
}

/// Formats an `f64` with the shortest decimal that parses back to the same bits,
/// switching to exponent notation for very large or small magnitudes.
struct Exact(f64);

impl fmt::Display for Exact {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let a = self.0.abs();
        if a == 0.0 || (1e-4..1e15).contains(&a) {
            write!(f, "{}", self.0)
        } else {
            write!(f, "{:e}", self.0)
        }
    }
}

// ---------------------------------------------------------------------------------------
// Validation (shared by writers and readers)
// ---------------------------------------------------------------------------------------

fn validate_polydata(p: &PolyData) -> Result<(), VtkError> {
    let n_points = p.points.len();
    for (kind, cells) in [(CellKind::Line, &p.lines), (CellKind::Poly, &p.polys)] {
        for (cell, c) in cells.iter().enumerate() {
            if c.is_empty() {
                return Err(VtkError::EmptyCell { kind, cell });
            }
            if let Some(&index) = c.iter().find(|&&i| i as usize >= n_points) {
                return Err(VtkError::IndexOutOfRange {
                    kind,
                    cell,
                    index,
                    n_points,
                });
            }
        }
    }
    validate_arrays(&p.point_data, Location::Point, n_points)?;
    validate_arrays(&p.cell_data, Location::Cell, p.n_cells())
}

fn validate_imagedata(g: &ImageData) -> Result<(), VtkError> {
    let n_points = match g.n_points() {
        Some(n) if g.dims.iter().all(|&d| d >= 1) => n,
        _ => return Err(VtkError::InvalidDims { dims: g.dims }),
    };
    for (what, v) in [("origin", g.origin), ("spacing", g.spacing)] {
        for (axis, &x) in v.iter().enumerate() {
            if !x.is_finite() {
                return Err(VtkError::NonFinite {
                    field: format!("{what}[{axis}]"),
                    value: x,
                });
            }
        }
    }
    validate_arrays(&g.point_data, Location::Point, n_points)
}

fn validate_arrays(
    arrays: &[DataArray],
    location: Location,
    n_tuples: usize,
) -> Result<(), VtkError> {
    let mut seen = HashSet::new();
    for a in arrays {
        check_text("array name", &a.name)?;
        if !seen.insert(a.name.as_str()) {
            return Err(VtkError::DuplicateName {
                location,
                array: a.name.clone(),
            });
        }
        if a.components == 0 {
            return Err(VtkError::ZeroComponents {
                location,
                array: a.name.clone(),
            });
        }
        if n_tuples.checked_mul(a.components) != Some(a.values.len()) {
            return Err(VtkError::ArrayLength {
                location,
                array: a.name.clone(),
                expected_tuples: n_tuples,
                components: a.components,
                len: a.values.len(),
            });
        }
    }
    Ok(())
}

/// Non-empty, and only characters XML 1.0 can represent.
fn check_text(what: &'static str, s: &str) -> Result<(), VtkError> {
    let reason = if s.is_empty() {
        "must not be empty"
    } else if s.chars().any(|c| {
        (c < ' ' && !matches!(c, '\t' | '\n' | '\r')) || c == '\u{FFFE}' || c == '\u{FFFF}'
    }) {
        "contains a character XML 1.0 cannot represent"
    } else {
        return Ok(());
    };
    Err(VtkError::InvalidText {
        what,
        value: s.to_string(),
        reason,
    })
}

/// Escape for use inside a double-quoted attribute value.
fn escape(s: &str) -> Cow<'_, str> {
    if !s.contains(['&', '<', '>', '"', '\'', '\t', '\n', '\r']) {
        return Cow::Borrowed(s);
    }
    let mut out = String::with_capacity(s.len() + 16);
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            '\t' => out.push_str("&#9;"),
            '\n' => out.push_str("&#10;"),
            '\r' => out.push_str("&#13;"),
            c => out.push(c),
        }
    }
    Cow::Owned(out)
}

// ---------------------------------------------------------------------------------------
// Base64 (RFC 4648, standard alphabet, with padding)
// ---------------------------------------------------------------------------------------

const B64: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";

/// Base64 (RFC 4648, standard alphabet, padded) of `bytes`: what the VTK arrays and the
/// viewer's script twins of its `.glb` files carry.
pub fn base64_encode(bytes: &[u8]) -> String {
    let mut s = String::new();
    base64_encode_into(&mut s, bytes);
    s
}

fn base64_encode_into(out: &mut String, bytes: &[u8]) {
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

// ---------------------------------------------------------------------------------------
// Minimal XML parser (well-formedness only)
// ---------------------------------------------------------------------------------------

/// Deepest element nesting accepted; VTK files nest 5 deep.
const MAX_DEPTH: usize = 64;

#[derive(Debug)]
struct Element {
    name: String,
    attrs: Vec<(String, String)>,
    children: Vec<Element>,
    text: String,
}

impl Element {
    fn attr(&self, key: &str) -> Option<&str> {
        self.attrs
            .iter()
            .find(|(k, _)| k == key)
            .map(|(_, v)| v.as_str())
    }

    fn req_attr(&self, key: &str) -> Result<&str, VtkError> {
        self.attr(key)
            .ok_or_else(|| VtkError::Invalid(format!("<{}> has no {key} attribute", self.name)))
    }

    fn child(&self, name: &str) -> Option<&Element> {
        self.children.iter().find(|c| c.name == name)
    }

    fn req_child(&self, name: &str) -> Result<&Element, VtkError> {
        self.child(name)
            .ok_or_else(|| VtkError::Invalid(format!("<{}> has no <{name}>", self.name)))
    }

    fn children_named<'a>(&'a self, name: &'a str) -> impl Iterator<Item = &'a Element> + 'a {
        self.children.iter().filter(move |c| c.name == name)
    }
}

fn malformed(offset: usize, message: impl Into<String>) -> VtkError {
    VtkError::Malformed {
        offset,
        message: message.into(),
    }
}

/// Parse a whole document into its root element, checking that every tag is closed by
/// a matching end tag, attributes are quoted and unique, and entities are known.
fn parse_xml(src: &str) -> Result<Element, VtkError> {
    let mut pos = 0;
    let mut stack: Vec<Element> = Vec::new();
    let mut root: Option<Element> = None;

    fn attach(el: Element, stack: &mut [Element], root: &mut Option<Element>) {
        match stack.last_mut() {
            Some(parent) => parent.children.push(el),
            None => *root = Some(el),
        }
    }
    let find = |from: usize, pat: &str, what: &str| -> Result<usize, VtkError> {
        src[from..]
            .find(pat)
            .map(|i| from + i)
            .ok_or_else(|| malformed(from, format!("unterminated {what}")))
    };

    while pos < src.len() {
        let rest = &src[pos..];
        if !rest.starts_with('<') {
            let end = rest.find('<').map_or(src.len(), |i| pos + i);
            let text = &src[pos..end];
            match stack.last_mut() {
                Some(top) => top.text.push_str(&unescape(text, pos, false)?),
                None if text.trim().is_empty() => {}
                None => return Err(malformed(pos, "text outside the root element")),
            }
            pos = end;
        } else if rest.starts_with("<?") {
            pos = find(pos, "?>", "processing instruction")? + 2;
        } else if rest.starts_with("<!--") {
            pos = find(pos, "-->", "comment")? + 3;
        } else if rest.starts_with("<![CDATA[") {
            let end = find(pos, "]]>", "CDATA section")?;
            match stack.last_mut() {
                Some(top) => top.text.push_str(&src[pos + 9..end]),
                None => return Err(malformed(pos, "CDATA outside the root element")),
            }
            pos = end + 3;
        } else if rest.starts_with("<!") {
            return Err(VtkError::Unsupported(
                "DOCTYPE/DTD declarations in XML".into(),
            ));
        } else if let Some(after) = rest.strip_prefix("</") {
            let end = find(pos, ">", "end tag")?;
            let name = after[..end - pos - 2].trim_end();
            let Some(el) = stack.pop() else {
                return Err(malformed(pos, format!("</{name}> closes nothing")));
            };
            if el.name != name {
                return Err(malformed(
                    pos,
                    format!("</{name}> found where </{}> was expected", el.name),
                ));
            }
            attach(el, &mut stack, &mut root);
            pos = end + 1;
        } else {
            if stack.is_empty() && root.is_some() {
                return Err(malformed(pos, "a second root element"));
            }
            let (el, self_closing, len) = parse_start_tag(rest, pos)?;
            if self_closing {
                attach(el, &mut stack, &mut root);
            } else if stack.len() >= MAX_DEPTH {
                return Err(malformed(pos, "elements nested too deeply"));
            } else {
                stack.push(el);
            }
            pos += len;
        }
    }
    if let Some(open) = stack.last() {
        return Err(malformed(
            src.len(),
            format!("<{}> is never closed", open.name),
        ));
    }
    root.ok_or_else(|| malformed(0, "no root element"))
}

/// Parse `<name a="v" ...>` or `<name .../>` at the start of `rest` (which begins at byte
/// `base` of the document). Returns the element, whether it self-closes, and its length.
fn parse_start_tag(rest: &str, base: usize) -> Result<(Element, bool, usize), VtkError> {
    let b = rest.as_bytes();
    let is_delim = |c: u8| c.is_ascii_whitespace() || matches!(c, b'>' | b'/' | b'=' | b'<');
    let mut i = 1;
    while i < b.len() && !is_delim(b[i]) {
        i += 1;
    }
    if i == 1 {
        return Err(malformed(base, "'<' not followed by a tag name"));
    }
    let mut el = Element {
        name: rest[1..i].to_string(),
        attrs: Vec::new(),
        children: Vec::new(),
        text: String::new(),
    };
    loop {
        let had_space = i < b.len() && b[i].is_ascii_whitespace();
        while i < b.len() && b[i].is_ascii_whitespace() {
            i += 1;
        }
        match b.get(i) {
            None => return Err(malformed(base, format!("unterminated <{}> tag", el.name))),
            Some(b'>') => return Ok((el, false, i + 1)),
            Some(b'/') if b.get(i + 1) == Some(&b'>') => return Ok((el, true, i + 2)),
            Some(_) if !had_space => {
                return Err(malformed(base + i, "expected whitespace, '>' or '/>'"));
            }
            Some(_) => {}
        }
        let start = i;
        while i < b.len() && !is_delim(b[i]) {
            i += 1;
        }
        if i == start {
            return Err(malformed(base + i, "expected an attribute name"));
        }
        let key = &rest[start..i];
        while i < b.len() && b[i].is_ascii_whitespace() {
            i += 1;
        }
        if b.get(i) != Some(&b'=') {
            return Err(malformed(base + i, format!("attribute {key} has no '='")));
        }
        i += 1;
        while i < b.len() && b[i].is_ascii_whitespace() {
            i += 1;
        }
        let quote = match b.get(i) {
            Some(&q @ (b'"' | b'\'')) => q,
            _ => {
                return Err(malformed(
                    base + i,
                    format!("attribute {key} is not quoted"),
                ));
            }
        };
        i += 1;
        let len = rest[i..]
            .find(char::from(quote))
            .ok_or_else(|| malformed(base + i, format!("attribute {key} is not closed")))?;
        let raw = &rest[i..i + len];
        if raw.contains('<') {
            return Err(malformed(base + i, format!("'<' in attribute {key}")));
        }
        let value = unescape(raw, base + i, true)?.into_owned();
        if el.attr(key).is_some() {
            return Err(malformed(
                base + start,
                format!("duplicate attribute {key}"),
            ));
        }
        el.attrs.push((key.to_string(), value));
        i += len + 1;
    }
}

/// Replace entity and character references. In attribute values (`attr`), literal
/// tab/newline/CR become spaces (XML attribute-value normalisation).
fn unescape(raw: &str, offset: usize, attr: bool) -> Result<Cow<'_, str>, VtkError> {
    let needs_norm = attr && raw.contains(['\t', '\n', '\r']);
    if !raw.contains('&') && !needs_norm {
        return Ok(Cow::Borrowed(raw));
    }
    let mut out = String::with_capacity(raw.len());
    let mut rest = raw;
    while let Some(amp) = rest.find('&') {
        push_normalised(&mut out, &rest[..amp], attr);
        let after = &rest[amp + 1..];
        let semi = after
            .find(';')
            .ok_or_else(|| malformed(offset, "'&' without a closing ';'"))?;
        let entity = &after[..semi];
        let c = match entity {
            "lt" => Some('<'),
            "gt" => Some('>'),
            "amp" => Some('&'),
            "quot" => Some('"'),
            "apos" => Some('\''),
            _ => entity
                .strip_prefix("#x")
                .map(|h| u32::from_str_radix(h, 16))
                .or_else(|| entity.strip_prefix('#').map(str::parse::<u32>))
                .and_then(Result::ok)
                .and_then(char::from_u32),
        };
        match c {
            Some(c) => out.push(c),
            None => return Err(malformed(offset, format!("unknown entity &{entity};"))),
        }
        rest = &after[semi + 1..];
    }
    push_normalised(&mut out, rest, attr);
    Ok(Cow::Owned(out))
}

fn push_normalised(out: &mut String, s: &str, attr: bool) {
    if attr {
        out.extend(s.chars().map(|c| {
            if matches!(c, '\t' | '\n' | '\r') {
                ' '
            } else {
                c
            }
        }));
    } else {
        out.push_str(s);
    }
}

// ---------------------------------------------------------------------------------------
// Readers
// ---------------------------------------------------------------------------------------

/// Size of the binary block header declared by `header_type`.
#[derive(Debug, Clone, Copy)]
enum Header {
    U32 { compressed: bool },
    U64 { compressed: bool },
}

/// Check `<VTKFile type=ty>` and the encoding attributes; return the header size.
fn check_root(root: &Element, ty: &str) -> Result<Header, VtkError> {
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

/// The uncompressed bytes of a compressed binary array: `bytes` = header ++ blocks.
fn inflate_blocks(bytes: &[u8], hsize: usize, name: &str) -> Result<Vec<u8>, VtkError> {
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

/// An 8-byte element type a `DataArray` can be read as.
trait Elem: Copy + std::str::FromStr {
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
fn values_from_bytes<T: Elem>(data: &[u8], width: usize) -> Vec<T> {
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
fn read_values<T: Elem>(el: &Element, header: Header) -> Result<Vec<T>, VtkError> {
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

fn components_of(el: &Element) -> Result<usize, VtkError> {
    match el.attr("NumberOfComponents") {
        None => Ok(1),
        Some(s) => parse_count(el, "NumberOfComponents", s),
    }
}

fn parse_count(el: &Element, key: &str, s: &str) -> Result<usize, VtkError> {
    s.trim().parse().map_err(|_| {
        VtkError::Invalid(format!(
            "<{}> {key}={s:?} is not a non-negative integer",
            el.name
        ))
    })
}

/// Optional count attribute, default 0.
fn count_attr(el: &Element, key: &str) -> Result<usize, VtkError> {
    el.attr(key).map_or(Ok(0), |s| parse_count(el, key, s))
}

/// All `<DataArray>`s of an optional `<PointData>`/`<CellData>` element.
fn read_arrays(section: Option<&Element>, header: Header) -> Result<Vec<DataArray>, VtkError> {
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
fn single_piece(dataset: &Element) -> Result<&Element, VtkError> {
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
fn read_cells(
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
fn parse_numbers<T: std::str::FromStr + Copy + Default, const N: usize>(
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

#[cfg(test)]
mod tests {
    use super::*;

    fn enc(b: &[u8]) -> String {
        let mut s = String::new();
        base64_encode_into(&mut s, b);
        s
    }

    /// RFC 4648 §10 test vectors, both directions.
    #[test]
    fn base64_rfc4648_vectors() {
        let cases = [
            ("", ""),
            ("f", "Zg=="),
            ("fo", "Zm8="),
            ("foo", "Zm9v"),
            ("foob", "Zm9vYg=="),
            ("fooba", "Zm9vYmE="),
            ("foobar", "Zm9vYmFy"),
        ];
        for (plain, coded) in cases {
            assert_eq!(enc(plain.as_bytes()), coded);
            assert_eq!(base64_decode(coded).unwrap(), plain.as_bytes());
        }
    }

    #[test]
    fn base64_all_bytes_round_trip_and_bad_input() {
        let all: Vec<u8> = (0..=255u8).chain((0..=255u8).rev()).collect();
        for n in 0..all.len() {
            assert_eq!(base64_decode(&enc(&all[..n])).unwrap(), &all[..n]);
        }
        // Separately padded segments concatenate (VTK's compressed-header layout).
        assert_eq!(base64_decode("Zg==Zm8=").unwrap(), b"ffo");
        assert_eq!(base64_decode(" Zm9v\nYmFy ").unwrap(), b"foobar");
        for bad in ["Zm9", "Z===", "Zg=a", "Zm9v!", "=Zm9"] {
            assert!(base64_decode(bad).is_err(), "{bad:?} accepted");
        }
    }

    #[test]
    fn exact_f64_formatting_round_trips() {
        for v in [
            0.0,
            -0.0,
            0.1,
            1.0 / 3.0,
            1e-300,
            -2.5e-7,
            123456.789,
            1e15,
            f64::MAX,
            f64::MIN_POSITIVE,
            5e-324,
        ] {
            let s = Exact(v).to_string();
            assert_eq!(s.parse::<f64>().unwrap().to_bits(), v.to_bits(), "{s}");
        }
        assert_eq!(Exact(0.5).to_string(), "0.5");
        assert_eq!(Exact(1e-7).to_string(), "1e-7");
    }

    #[test]
    fn escape_and_unescape_are_inverse() {
        let s = "a&b<c>d\"e'f\tg\nh\ri ü";
        let e = escape(s);
        assert!(!e.contains(['<', '"', '\n', '\t']));
        assert_eq!(unescape(&e, 0, true).unwrap(), s);
        assert_eq!(unescape("&#x41;&#66;", 0, false).unwrap(), "AB");
        assert!(unescape("&bogus;", 0, false).is_err());
        assert!(unescape("a & b", 0, false).is_err());
    }

    #[test]
    fn xml_parser_rejects_broken_documents() {
        for bad in [
            "<a><b></a>",
            "<a>",
            "<a></a><b/>",
            "</a>",
            "<a x=1/>",
            "<a x=\"1\" x=\"2\"/>",
            "<a x=\"1\"y=\"2\"/>",
            "text<a/>",
            "<a x=\"<\"/>",
            "<!DOCTYPE a><a/>",
            "",
        ] {
            assert!(parse_xml(bad).is_err(), "{bad:?} accepted");
        }
        let ok =
            parse_xml("<?xml version=\"1.0\"?><!-- c --><a k='v &amp; w'><b/>t<![CDATA[<x>]]></a>")
                .unwrap();
        assert_eq!(ok.attr("k"), Some("v & w"));
        assert_eq!(ok.children.len(), 1);
        assert_eq!(ok.text, "t<x>");
    }
}
