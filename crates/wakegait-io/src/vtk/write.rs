//! The writers: `.vtp` PolyData, `.vti` ImageData and `.pvd` collections, in the layout of the
//! parent module's docs. Each validates its input first ([`super::validate`]) and never panics
//! on user data.

use super::encoding::*;
use super::validate::*;
use super::*;

pub(super) const XML_DECL: &str = "<?xml version=\"1.0\"?>\n";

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

pub(super) fn open_vtkfile(out: &mut String, ty: &str, encoding: Encoding) {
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
pub(super) fn write_attribute_section(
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
pub(super) fn write_cells(out: &mut String, section: &str, cells: &[Vec<u32>], encoding: Encoding) {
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
pub(super) fn write_data_array(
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

/// Formats an `f64` with the shortest decimal that parses back to the same bits,
/// switching to exponent notation for very large or small magnitudes.
pub(super) struct Exact(pub(super) f64);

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
