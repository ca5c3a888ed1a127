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
//!
//! # Layout
//! - this file: the data model ([`DataArray`], [`PolyData`], [`ImageData`], [`PvdEntry`]) and
//!   [`VtkError`];
//! - `encoding`: [`Encoding`], the byte layouts (little-endian values, zlib blocks) and base64
//!   ([`base64_encode`], [`base64_decode`]);
//! - `write`: the `.vtp`, `.vti` and `.pvd` writers;
//! - `validate`: the consistency checks and XML escaping shared by writers and readers;
//! - `xml`: the small well-formedness-checking XML parser under the readers;
//! - `read`: the readers.

use std::fmt;

use thiserror::Error;

mod encoding;
mod read;
mod validate;
mod write;
mod xml;

pub use encoding::{Encoding, base64_decode, base64_encode};
pub use read::{read_imagedata, read_polydata, read_pvd};
pub use write::{
    imagedata_xml, imagedata_xml_encoded, polydata_xml, polydata_xml_encoded, pvd_xml,
};

// ---------------------------------------------------------------------------------------
// Data model
// ---------------------------------------------------------------------------------------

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

#[cfg(test)]
mod tests;
