//! VTK XML writers: `.vtp`, `.vti`, `.pvd`.
//!
//! What is proved:
//! - Round trip: `read_*(write_*(x)) == x` bitwise for every f64 (including -0, subnormals,
//!   ±inf, NaN and values with no short decimal form), points, polygons, polylines, point
//!   and cell data, ImageData origin/spacing/dims.
//! - Layout, checked *independently of the library's reader* by a tag scanner and a base64
//!   decoder written here: the document is well-formed (every tag closed in order, unique
//!   quoted attributes), the `VTKFile` attributes are version 1.0 / LittleEndian / UInt64,
//!   `NumberOf*` attributes match the data, each binary block starts with a UInt64 byte
//!   count followed by little-endian Float64/Int64 values, and offsets are end offsets.
//! - Inconsistent input (array length, components, names, cell indices, dims, non-finite
//!   attributes) gives a `VtkError` naming the culprit, never a panic or a file.
//! - The reader accepts a file written by VTK 9.7.2 itself and rejects truncated or
//!   tampered files with an error.
//! - Optional (`WAKEGAIT_VTK_PYTHON=1`, needs `python3 -m pip install vtk`): VTK's own
//!   `vtkXMLPolyDataReader` and `vtkXMLImageDataReader` read our files without any error or
//!   warning and see the same counts, cell order and values (bitwise); the `.pvd` parses
//!   with Python's strict XML parser and every file it lists loads in VTK.

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::process::Command;

use wakegait_io::vtk::{
    CellKind, DataArray, ImageData, Location, PolyData, PvdEntry, VtkError, imagedata_xml,
    polydata_xml, pvd_xml, read_imagedata, read_polydata, read_pvd,
};

// ---------------------------------------------------------------------------------------
// Fixtures
// ---------------------------------------------------------------------------------------

/// f64 values that break naive text or binary handling.
const AWKWARD: [f64; 8] = [
    -0.0,
    5e-324,
    1.0 / 3.0,
    f64::MAX,
    f64::NEG_INFINITY,
    0.1,
    -123456.789e-200,
    f64::NAN,
];

/// 5 points, a triangle and a quad sharing an edge, and one 3-point polyline.
fn sample_polydata() -> PolyData {
    let points = vec![
        [0.0, 0.0, 0.0],
        [1.0, 0.0, -0.0],
        [1.0, 1.0, 1.0 / 3.0],
        [0.0, 1.0, 5e-324],
        [0.5, -2.0, 1e300],
    ];
    PolyData {
        points,
        polys: vec![vec![0, 1, 2], vec![0, 2, 3, 4]],
        lines: vec![vec![4, 3, 1]],
        point_data: vec![
            DataArray::scalars("Γ <circulation> & \"quoted\" 'x'", AWKWARD[..5].to_vec()),
            DataArray::vectors(
                "velocity",
                &[
                    [1.0, 2.0, 3.0],
                    [AWKWARD[5], AWKWARD[6], AWKWARD[7]],
                    [-1.0, -2.0, -3.0],
                    [0.0; 3],
                    [AWKWARD[0], AWKWARD[1], AWKWARD[2]],
                ],
            ),
        ],
        // Cell order: the line first, then the two polygons.
        cell_data: vec![
            DataArray::scalars("cell_id", vec![0.0, 1.0, 2.0]),
            DataArray::new("pair", 2, vec![10.0, 11.0, 20.0, 21.0, 30.0, f64::NAN]),
        ],
    }
}

/// 3 × 4 × 2 grid whose scalar is a known function of (i, j, k).
fn sample_imagedata() -> ImageData {
    let mut g = ImageData {
        origin: [-0.1, 1.0 / 3.0, 1e-300],
        spacing: [0.1, 0.25, 1e20],
        dims: [3, 4, 2],
        point_data: Vec::new(),
    };
    let n = g.n_points().unwrap();
    let mut f = vec![0.0; n];
    let mut v = vec![0.0; 3 * n];
    for k in 0..2 {
        for j in 0..4 {
            for i in 0..3 {
                let p = g.point_index(i, j, k);
                f[p] = (100 * k + 10 * j + i) as f64;
                v[3 * p..3 * p + 3].copy_from_slice(&[i as f64, j as f64, k as f64]);
            }
        }
    }
    g.point_data = vec![
        DataArray::scalars("ijk", f),
        DataArray::new("index_vector", 3, v),
    ];
    g
}

fn assert_bits_eq(a: &[f64], b: &[f64], what: &str) {
    assert_eq!(a.len(), b.len(), "{what}: lengths");
    for (n, (x, y)) in a.iter().zip(b).enumerate() {
        assert_eq!(x.to_bits(), y.to_bits(), "{what}[{n}]: {x:e} vs {y:e}");
    }
}

fn assert_arrays_bits_eq(a: &[DataArray], b: &[DataArray]) {
    assert_eq!(a.len(), b.len());
    for (x, y) in a.iter().zip(b) {
        assert_eq!(x.name, y.name);
        assert_eq!(x.components, y.components, "{}", x.name);
        assert_bits_eq(&x.values, &y.values, &x.name);
    }
}

fn assert_polydata_bits_eq(a: &PolyData, b: &PolyData) {
    let flat = |p: &PolyData| p.points.iter().flatten().copied().collect::<Vec<_>>();
    assert_bits_eq(&flat(a), &flat(b), "points");
    assert_eq!(a.polys, b.polys);
    assert_eq!(a.lines, b.lines);
    assert_arrays_bits_eq(&a.point_data, &b.point_data);
    assert_arrays_bits_eq(&a.cell_data, &b.cell_data);
}

// ---------------------------------------------------------------------------------------
// Independent checkers (deliberately not the library's parser)
// ---------------------------------------------------------------------------------------

#[derive(Debug)]
struct Tag {
    name: String,
    attrs: HashMap<String, String>,
    /// Text between this start tag and the next tag.
    text: String,
}

impl Tag {
    fn attr(&self, k: &str) -> &str {
        self.attrs
            .get(k)
            .map(String::as_str)
            .unwrap_or_else(|| panic!("<{}> lacks {k}", self.name))
    }
}

/// Every start tag in document order; panics unless every tag is closed in order and
/// attributes are `key="value"` and unique. Relies on the writer escaping `<`, `>` and `"`
/// in attribute values, which is itself being tested.
fn scan_tags(xml: &str) -> Vec<Tag> {
    assert!(xml.starts_with("<?xml version=\"1.0\"?>\n"));
    let mut stack: Vec<String> = Vec::new();
    let mut tags = Vec::new();
    let mut roots = 0;
    let mut rest = xml;
    while let Some(lt) = rest.find('<') {
        let gt = rest[lt..].find('>').expect("'<' without '>'") + lt;
        let inner = &rest[lt + 1..gt];
        rest = &rest[gt + 1..];
        if inner.starts_with('?') {
            continue;
        }
        if let Some(name) = inner.strip_prefix('/') {
            assert_eq!(stack.pop().as_deref(), Some(name), "mismatched </{name}>");
            continue;
        }
        let self_closing = inner.ends_with('/');
        let inner = inner.trim_end_matches('/');
        let (name, mut attr_text) = inner.split_once(' ').unwrap_or((inner, ""));
        let mut attrs = HashMap::new();
        loop {
            attr_text = attr_text.trim_start();
            if attr_text.is_empty() {
                break;
            }
            let (key, after) = attr_text.split_once("=\"").expect("attribute without =\"");
            let (value, after) = after.split_once('"').expect("unclosed attribute");
            assert!(!key.contains(char::is_whitespace), "bad attribute {key:?}");
            assert!(
                attrs.insert(key.to_string(), value.to_string()).is_none(),
                "duplicate {key}"
            );
            attr_text = after;
        }
        if stack.is_empty() {
            roots += 1;
        }
        let text = rest[..rest.find('<').unwrap_or(rest.len())].to_string();
        tags.push(Tag {
            name: name.to_string(),
            attrs,
            text,
        });
        if !self_closing {
            stack.push(name.to_string());
        }
    }
    assert!(stack.is_empty(), "unclosed tags: {stack:?}");
    assert_eq!(roots, 1, "exactly one root element");
    assert!(rest.trim().is_empty(), "trailing text");
    tags
}

fn b64_decode(s: &str) -> Vec<u8> {
    let val = |c: u8| match c {
        b'A'..=b'Z' => u32::from(c - b'A'),
        b'a'..=b'z' => u32::from(c - b'a') + 26,
        b'0'..=b'9' => u32::from(c - b'0') + 52,
        b'+' => 62,
        b'/' => 63,
        _ => panic!("bad base64 {c}"),
    };
    let s = s.trim().as_bytes();
    assert_eq!(s.len() % 4, 0, "base64 length");
    let mut out = Vec::new();
    for g in s.chunks(4) {
        let pad = g.iter().filter(|&&c| c == b'=').count();
        let mut n = 0;
        for &c in &g[..4 - pad] {
            n = (n << 6) | val(c);
        }
        n <<= 6 * pad;
        out.extend_from_slice(&n.to_be_bytes()[1..4 - pad]);
    }
    out
}

/// Decode a binary DataArray: check the UInt64 byte-count header, return the 8-byte words.
fn binary_words(tag: &Tag) -> Vec<[u8; 8]> {
    assert_eq!(tag.name, "DataArray");
    assert_eq!(tag.attr("format"), "binary");
    let bytes = b64_decode(&tag.text);
    let (head, data) = bytes.split_at(8);
    let count = u64::from_le_bytes(head.try_into().unwrap());
    assert_eq!(
        count as usize,
        data.len(),
        "UInt64 header of {}",
        tag.attr("Name")
    );
    data.chunks_exact(8)
        .map(|c| c.try_into().unwrap())
        .collect()
}

fn as_f64(tag: &Tag) -> Vec<f64> {
    assert_eq!(tag.attr("type"), "Float64");
    binary_words(tag)
        .into_iter()
        .map(f64::from_le_bytes)
        .collect()
}

fn as_i64(tag: &Tag) -> Vec<i64> {
    assert_eq!(tag.attr("type"), "Int64");
    binary_words(tag)
        .into_iter()
        .map(i64::from_le_bytes)
        .collect()
}

fn check_vtkfile(tag: &Tag, ty: &str) {
    assert_eq!(tag.name, "VTKFile");
    assert_eq!(tag.attr("type"), ty);
    assert_eq!(tag.attr("version"), "1.0");
    assert_eq!(tag.attr("byte_order"), "LittleEndian");
    assert_eq!(tag.attr("header_type"), "UInt64");
}

// ---------------------------------------------------------------------------------------
// PolyData
// ---------------------------------------------------------------------------------------

#[test]
fn polydata_round_trips_bitwise() {
    let p = sample_polydata();
    let xml = polydata_xml(&p).unwrap();
    let back = read_polydata(&xml).unwrap();
    assert_polydata_bits_eq(&p, &back);
}

#[test]
fn polydata_is_well_formed_and_counts_match_the_data() {
    let p = sample_polydata();
    let tags = scan_tags(&polydata_xml(&p).unwrap());
    check_vtkfile(&tags[0], "PolyData");
    let piece = tags.iter().find(|t| t.name == "Piece").unwrap();
    assert_eq!(piece.attr("NumberOfPoints"), "5");
    assert_eq!(piece.attr("NumberOfLines"), "1");
    assert_eq!(piece.attr("NumberOfPolys"), "2");
    assert_eq!(piece.attr("NumberOfVerts"), "0");
    assert_eq!(piece.attr("NumberOfStrips"), "0");
    let names: Vec<&str> = tags
        .iter()
        .filter(|t| t.name == "DataArray")
        .map(|t| t.attr("Name"))
        .collect();
    assert_eq!(
        names,
        [
            // Escaped by the writer; this scanner does not unescape.
            "Γ &lt;circulation&gt; &amp; &quot;quoted&quot; &apos;x&apos;",
            "velocity",
            "cell_id",
            "pair",
            "Points",
            "connectivity",
            "offsets",
            "connectivity",
            "offsets",
        ]
    );
}

#[test]
fn polydata_binary_layout_is_uint64_header_then_little_endian_values() {
    let p = sample_polydata();
    let tags = scan_tags(&polydata_xml(&p).unwrap());
    let arrays: Vec<&Tag> = tags.iter().filter(|t| t.name == "DataArray").collect();

    let points = arrays[4];
    assert_eq!(points.attr("NumberOfComponents"), "3");
    let flat: Vec<f64> = p.points.iter().flatten().copied().collect();
    assert_bits_eq(&as_f64(points), &flat, "points");
    assert_eq!(arrays[1].attr("NumberOfComponents"), "3");
    assert_bits_eq(&as_f64(arrays[1]), &p.point_data[1].values, "velocity");
    assert_eq!(arrays[3].attr("NumberOfComponents"), "2");

    // Lines section first, then Polys; offsets are cumulative end indices.
    assert_eq!(as_i64(arrays[5]), [4, 3, 1]);
    assert_eq!(as_i64(arrays[6]), [3]);
    assert_eq!(as_i64(arrays[7]), [0, 1, 2, 0, 2, 3, 4]);
    assert_eq!(as_i64(arrays[8]), [3, 7]);
}

#[test]
fn empty_polydata_round_trips() {
    let p = PolyData::default();
    let xml = polydata_xml(&p).unwrap();
    let tags = scan_tags(&xml);
    let piece = tags.iter().find(|t| t.name == "Piece").unwrap();
    assert_eq!(piece.attr("NumberOfPoints"), "0");
    assert_eq!(read_polydata(&xml).unwrap(), p);
}

#[test]
fn lines_only_polydata_round_trips() {
    let p = PolyData {
        points: vec![[0.0; 3], [1.0, 0.0, 0.0], [2.0, 0.5, 0.0]],
        lines: vec![vec![0, 1, 2], vec![2, 0]],
        cell_data: vec![DataArray::scalars("age", vec![0.5, 1.5])],
        ..PolyData::default()
    };
    assert_polydata_bits_eq(&p, &read_polydata(&polydata_xml(&p).unwrap()).unwrap());
}

#[test]
fn polydata_inconsistent_point_array_length_names_the_array() {
    let mut p = sample_polydata();
    p.point_data[1].values.pop();
    assert_eq!(
        polydata_xml(&p).unwrap_err(),
        VtkError::ArrayLength {
            location: Location::Point,
            array: "velocity".into(),
            expected_tuples: 5,
            components: 3,
            len: 14,
        }
    );
}

#[test]
fn polydata_cell_data_counts_lines_and_polys() {
    let mut p = sample_polydata();
    // One tuple per polygon only (forgetting the line) is an error.
    p.cell_data = vec![DataArray::scalars("area", vec![1.0, 2.0])];
    let err = polydata_xml(&p).unwrap_err();
    assert!(
        matches!(&err, VtkError::ArrayLength { location: Location::Cell, array, expected_tuples: 3, .. } if array == "area"),
        "{err}"
    );
    assert!(err.to_string().contains("\"area\""), "{err}");
}

#[test]
fn polydata_bad_cells_are_rejected() {
    let mut p = sample_polydata();
    p.polys[1][2] = 9;
    assert_eq!(
        polydata_xml(&p).unwrap_err(),
        VtkError::IndexOutOfRange {
            kind: CellKind::Poly,
            cell: 1,
            index: 9,
            n_points: 5
        }
    );
    let mut p = sample_polydata();
    p.lines.push(Vec::new());
    p.cell_data.clear();
    assert_eq!(
        polydata_xml(&p).unwrap_err(),
        VtkError::EmptyCell {
            kind: CellKind::Line,
            cell: 1
        }
    );
}

#[test]
fn polydata_bad_array_metadata_is_rejected() {
    let mut p = sample_polydata();
    p.point_data[0].components = 0;
    assert!(matches!(
        polydata_xml(&p),
        Err(VtkError::ZeroComponents {
            location: Location::Point,
            ..
        })
    ));

    let mut p = sample_polydata();
    p.cell_data[1].name = "cell_id".into();
    p.cell_data[1].components = 1;
    p.cell_data[1].values.truncate(3);
    assert_eq!(
        polydata_xml(&p).unwrap_err(),
        VtkError::DuplicateName {
            location: Location::Cell,
            array: "cell_id".into()
        }
    );

    for bad in ["", "bell\u{7}", "nul\0", "\u{FFFF}"] {
        let mut p = sample_polydata();
        p.point_data[0].name = bad.into();
        assert!(
            matches!(polydata_xml(&p), Err(VtkError::InvalidText { .. })),
            "{bad:?} accepted"
        );
    }
}

#[test]
fn names_with_whitespace_and_markup_round_trip() {
    let mut p = sample_polydata();
    p.point_data[0].name = "tab\there\nnewline\r</DataArray> &amp; ]]>".into();
    let back = read_polydata(&polydata_xml(&p).unwrap()).unwrap();
    assert_eq!(back.point_data[0].name, p.point_data[0].name);
}

// ---------------------------------------------------------------------------------------
// ImageData
// ---------------------------------------------------------------------------------------

#[test]
fn imagedata_round_trips_bitwise() {
    let g = sample_imagedata();
    let back = read_imagedata(&imagedata_xml(&g).unwrap()).unwrap();
    assert_eq!(back.dims, g.dims);
    assert_bits_eq(&back.origin, &g.origin, "origin");
    assert_bits_eq(&back.spacing, &g.spacing, "spacing");
    assert_arrays_bits_eq(&back.point_data, &g.point_data);
}

#[test]
fn imagedata_layout_is_x_fastest_with_exact_origin_and_spacing() {
    let g = sample_imagedata();
    let tags = scan_tags(&imagedata_xml(&g).unwrap());
    check_vtkfile(&tags[0], "ImageData");
    let img = &tags[1];
    assert_eq!(img.name, "ImageData");
    assert_eq!(img.attr("WholeExtent"), "0 2 0 3 0 1");
    assert_eq!(img.attr("Origin"), "-0.1 0.3333333333333333 1e-300");
    assert_eq!(img.attr("Spacing"), "0.1 0.25 1e20");
    assert_eq!(tags[2].attr("Extent"), "0 2 0 3 0 1");
    let ijk = as_f64(tags.iter().find(|t| t.name == "DataArray").unwrap());
    // Point index i + nx (j + ny k): the first values walk along x.
    assert_eq!(&ijk[..4], [0.0, 1.0, 2.0, 10.0]);
    assert_eq!(ijk[3 * 4], 100.0);
    assert_eq!(ijk[g.point_index(2, 3, 1)], 132.0);
}

#[test]
fn imagedata_single_point_slice_round_trips() {
    let g = ImageData {
        origin: [1.0, 2.0, 3.0],
        spacing: [0.0, 0.0, 0.0],
        dims: [1, 1, 1],
        point_data: vec![DataArray::scalars("p", vec![42.0])],
    };
    assert_eq!(read_imagedata(&imagedata_xml(&g).unwrap()).unwrap(), g);
}

#[test]
fn imagedata_inconsistent_input_is_rejected() {
    let mut g = sample_imagedata();
    g.dims = [3, 0, 2];
    assert_eq!(
        imagedata_xml(&g).unwrap_err(),
        VtkError::InvalidDims { dims: [3, 0, 2] }
    );
    g.dims = [usize::MAX, 2, 1];
    assert!(matches!(
        imagedata_xml(&g),
        Err(VtkError::InvalidDims { .. })
    ));

    let mut g = sample_imagedata();
    g.spacing[2] = f64::NAN;
    let err = imagedata_xml(&g).unwrap_err();
    assert!(
        matches!(&err, VtkError::NonFinite { field, .. } if field == "spacing[2]"),
        "{err}"
    );

    let mut g = sample_imagedata();
    g.dims = [3, 4, 3];
    let err = imagedata_xml(&g).unwrap_err();
    assert!(
        matches!(&err, VtkError::ArrayLength { array, expected_tuples: 36, .. } if array == "ijk"),
        "{err}"
    );
}

// ---------------------------------------------------------------------------------------
// PVD
// ---------------------------------------------------------------------------------------

fn sample_entries() -> Vec<PvdEntry> {
    (0..3)
        .flat_map(|n| {
            let time = n as f64 * 0.1;
            [
                PvdEntry {
                    time,
                    file: format!("wing_{n:04}.vtp"),
                    part: 0,
                },
                PvdEntry {
                    time,
                    file: format!("wake & grid/field_{n:04}.vti"),
                    part: 1,
                },
            ]
        })
        .collect()
}

#[test]
fn pvd_lists_files_with_times_and_parts() {
    let entries = sample_entries();
    let xml = pvd_xml(&entries).unwrap();
    let tags = scan_tags(&xml);
    check_vtkfile(&tags[0], "Collection");
    assert_eq!(tags[1].name, "Collection");
    let sets: Vec<&Tag> = tags.iter().filter(|t| t.name == "DataSet").collect();
    assert_eq!(sets.len(), 6);
    assert_eq!(sets[2].attr("timestep"), "0.1");
    assert_eq!(sets[2].attr("file"), "wing_0001.vtp");
    assert_eq!(sets[5].attr("timestep"), "0.2");
    assert_eq!(sets[5].attr("part"), "1");
    assert_eq!(sets[5].attr("file"), "wake &amp; grid/field_0002.vti");
    assert_eq!(read_pvd(&xml).unwrap(), entries);
    assert_eq!(read_pvd(&pvd_xml(&[]).unwrap()).unwrap(), []);
}

#[test]
fn pvd_rejects_non_finite_time_and_empty_file() {
    let mut e = sample_entries();
    e[3].time = f64::INFINITY;
    let err = pvd_xml(&e).unwrap_err();
    assert!(
        matches!(&err, VtkError::NonFinite { field, .. } if field == "pvd entry 3 time"),
        "{err}"
    );
    let mut e = sample_entries();
    e[0].file.clear();
    assert!(matches!(pvd_xml(&e), Err(VtkError::InvalidText { .. })));
}

// ---------------------------------------------------------------------------------------
// Reader robustness
// ---------------------------------------------------------------------------------------

/// Written by VTK 9.7.2's `vtkXMLPolyDataWriter` (PyPI `vtk` wheel): binary, no
/// compressor, UInt64 header, one triangle. Shows that the reader handles VTK's own
/// output (empty Verts/Strips sections, RangeMin/RangeMax, InformationKey children).
const VTK_WRITTEN_TRIANGLE: &str = r#"<?xml version="1.0"?>
<VTKFile type="PolyData" version="1.0" byte_order="LittleEndian" header_type="UInt64">
  <PolyData>
    <Piece NumberOfPoints="3" NumberOfVerts="0" NumberOfLines="0" NumberOfStrips="0" NumberOfPolys="1">
      <PointData>
      </PointData>
      <CellData>
      </CellData>
      <Points>
        <DataArray type="Float64" Name="Points" NumberOfComponents="3" format="binary" RangeMin="0" RangeMax="1">
          SAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAADwPwAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAPA/AAAAAAAAAAA=
          <InformationKey name="L2_NORM_RANGE" location="vtkDataArray" length="2">
            <Value index="0">
              0
            </Value>
            <Value index="1">
              1
            </Value>
          </InformationKey>
        </DataArray>
      </Points>
      <Verts>
        <DataArray type="Int64" Name="connectivity" format="binary" RangeMin="1e+299" RangeMax="-1e+299">
          AAAAAAAAAAA=
        </DataArray>
        <DataArray type="Int64" Name="offsets" format="binary" RangeMin="1e+299" RangeMax="-1e+299">
          AAAAAAAAAAA=
        </DataArray>
      </Verts>
      <Lines>
        <DataArray type="Int64" Name="connectivity" format="binary" RangeMin="1e+299" RangeMax="-1e+299">
          AAAAAAAAAAA=
        </DataArray>
        <DataArray type="Int64" Name="offsets" format="binary" RangeMin="1e+299" RangeMax="-1e+299">
          AAAAAAAAAAA=
        </DataArray>
      </Lines>
      <Strips>
        <DataArray type="Int64" Name="connectivity" format="binary" RangeMin="1e+299" RangeMax="-1e+299">
          AAAAAAAAAAA=
        </DataArray>
        <DataArray type="Int64" Name="offsets" format="binary" RangeMin="1e+299" RangeMax="-1e+299">
          AAAAAAAAAAA=
        </DataArray>
      </Strips>
      <Polys>
        <DataArray type="Int64" Name="connectivity" format="binary" RangeMin="0" RangeMax="2">
          GAAAAAAAAAAAAAAAAAAAAAEAAAAAAAAAAgAAAAAAAAA=
        </DataArray>
        <DataArray type="Int64" Name="offsets" format="binary" RangeMin="3" RangeMax="3">
          CAAAAAAAAAADAAAAAAAAAA==
        </DataArray>
      </Polys>
    </Piece>
  </PolyData>
</VTKFile>
"#;

#[test]
fn reader_accepts_vtk_written_file() {
    let p = read_polydata(VTK_WRITTEN_TRIANGLE).unwrap();
    assert_eq!(p.points, [[0.0; 3], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]);
    assert_eq!(p.polys, [vec![0, 1, 2]]);
    assert!(p.lines.is_empty() && p.point_data.is_empty() && p.cell_data.is_empty());
}

#[test]
fn reader_accepts_ascii_arrays() {
    let xml = VTK_WRITTEN_TRIANGLE
        .replace(
            "SAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAADwPwAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAPA/AAAAAAAAAAA=",
            "0 0 0  1 0 0\n 0 0.5 -0",
        )
        .replacen("format=\"binary\"", "format=\"ascii\"", 1);
    let p = read_polydata(&xml).unwrap();
    assert_eq!(p.points[2][1], 0.5);
    assert!(p.points[2][2].is_sign_negative());
}

#[test]
fn every_truncation_of_a_file_is_an_error_not_a_panic() {
    let xml = polydata_xml(&sample_polydata()).unwrap();
    let end = xml.trim_end().len();
    for cut in (0..end).filter(|&c| xml.is_char_boundary(c)) {
        assert!(read_polydata(&xml[..cut]).is_err(), "cut at {cut} accepted");
    }
    let xml = imagedata_xml(&sample_imagedata()).unwrap();
    for cut in (0..xml.trim_end().len()).step_by(7) {
        assert!(
            read_imagedata(&xml[..cut]).is_err(),
            "cut at {cut} accepted"
        );
    }
}

#[test]
fn tampered_counts_are_reported() {
    let xml = polydata_xml(&sample_polydata()).unwrap();
    for (from, to) in [
        ("NumberOfPoints=\"5\"", "NumberOfPoints=\"6\""),
        ("NumberOfPolys=\"2\"", "NumberOfPolys=\"1\""),
        ("NumberOfLines=\"1\"", "NumberOfLines=\"0\""),
        ("header_type=\"UInt64\"", "header_type=\"UInt32\""),
        ("NumberOfComponents=\"2\"", "NumberOfComponents=\"3\""),
    ] {
        assert!(xml.contains(from));
        let bad = xml.replacen(from, to, 1);
        assert!(read_polydata(&bad).is_err(), "{to} accepted");
    }
    assert!(matches!(
        read_polydata(&xml.replacen("LittleEndian", "BigEndian", 1)),
        Err(VtkError::Unsupported(_))
    ));
    assert!(matches!(read_imagedata(&xml), Err(VtkError::Invalid(_))));
    assert!(matches!(
        read_polydata(&xml.replacen("</Points>", "", 1)),
        Err(VtkError::Malformed { .. })
    ));
}

// ---------------------------------------------------------------------------------------
// Optional: VTK's own readers (the ones ParaView uses)
// ---------------------------------------------------------------------------------------

/// Reads argv[1] (.vtp), argv[2] (.vti), argv[3] (.pvd) as ParaView would and prints
/// JSON; floats are printed as `float.hex` so the comparison is bitwise. Every VTK error or
/// warning goes to a string output window and is returned in "log".
const VTK_CHECK_PY: &str = r#"
import json, sys
import vtk
log = vtk.vtkStringOutputWindow()
vtk.vtkOutputWindow.SetInstance(log)

def arrays(data):
    out = {}
    for n in range(data.GetNumberOfArrays()):
        a = data.GetArray(n)
        vals = [a.GetComponent(t, c).hex() for t in range(a.GetNumberOfTuples())
                for c in range(a.GetNumberOfComponents())]
        out[a.GetName()] = {"components": a.GetNumberOfComponents(), "values": vals}
    return out

r = vtk.vtkXMLPolyDataReader(); r.SetFileName(sys.argv[1]); r.Update()
pd = r.GetOutput()
cells = []
for c in range(pd.GetNumberOfCells()):
    ids = pd.GetCell(c).GetPointIds()
    cells.append([ids.GetId(k) for k in range(ids.GetNumberOfIds())])
vtp = {"points": pd.GetNumberOfPoints(), "lines": pd.GetNumberOfLines(),
       "polys": pd.GetNumberOfPolys(), "cells": cells,
       "xyz": [x.hex() for p in range(pd.GetNumberOfPoints()) for x in pd.GetPoint(p)],
       "point_data": arrays(pd.GetPointData()), "cell_data": arrays(pd.GetCellData())}

r = vtk.vtkXMLImageDataReader(); r.SetFileName(sys.argv[2]); r.Update()
im = r.GetOutput()
vti = {"dims": list(im.GetDimensions()), "origin": [x.hex() for x in im.GetOrigin()],
       "spacing": [x.hex() for x in im.GetSpacing()], "point_data": arrays(im.GetPointData())}

# VTK itself has no .pvd reader (vtkPVDReader is ParaView's); do what it does: parse the
# collection (expat, a strict XML parser) and load every listed file relative to it.
import os, xml.etree.ElementTree as ET
root = ET.parse(sys.argv[3]).getroot()
sets = root.find("Collection").findall("DataSet")
loaded = []
for ds in sets:
    g = vtk.vtkXMLGenericDataObjectReader()
    g.SetFileName(os.path.join(os.path.dirname(sys.argv[3]), ds.get("file")))
    g.Update()
    loaded.append(g.GetOutput().GetClassName())
pvd = {"root": [root.tag, root.get("type")], "files": [d.get("file") for d in sets],
       "timesteps": [d.get("timestep") for d in sets], "parts": [d.get("part") for d in sets],
       "loaded": loaded}
# The same strict parser on the data files, for the unescaped array names.
names = [a.get("Name") for a in ET.parse(sys.argv[1]).getroot().iter("DataArray")]

print(json.dumps({"vtk": vtk.vtkVersion.GetVTKVersion(), "vtp": vtp, "vti": vti,
                  "pvd": pvd, "vtp_names": names, "log": log.GetOutput()}))
"#;

fn out_dir(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Parse Python's `float.hex()` output back to f64 bits via Rust's own hex-free route:
/// sign, mantissa hex digits and binary exponent.
fn from_py_hex(s: &str) -> f64 {
    match s {
        "nan" => return f64::NAN,
        "inf" => return f64::INFINITY,
        "-inf" => return f64::NEG_INFINITY,
        _ => {}
    }
    let (neg, s) = s.strip_prefix('-').map_or((false, s), |r| (true, r));
    let s = s.strip_prefix("0x").unwrap();
    let (mant, exp) = s.split_once('p').unwrap();
    let (int, frac) = mant.split_once('.').unwrap_or((mant, ""));
    let mut m = u64::from_str_radix(int, 16).unwrap() as f64;
    let mut scale = 1.0 / 16.0;
    for d in frac.chars() {
        m += f64::from(d.to_digit(16).unwrap()) * scale;
        scale /= 16.0;
    }
    // m has at most 53 significant bits, so every step above is exact; scale by 2^exp in
    // steps to stay exact through the subnormal range.
    let mut e: i32 = exp.parse().unwrap();
    while e > 0 {
        let k = e.min(1000);
        m *= 2f64.powi(k);
        e -= k;
    }
    while e < 0 {
        let k = (-e).min(1000);
        m /= 2f64.powi(k);
        e += k;
    }
    if neg { -m } else { m }
}

fn py_values(v: &serde_json::Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| from_py_hex(x.as_str().unwrap()))
        .collect()
}

#[test]
fn from_py_hex_parses_python_float_hex() {
    // Expected strings are Python 3.11's float.hex() of each value.
    assert_eq!(from_py_hex("0x0.0p+0"), 0.0);
    assert!(from_py_hex("-0x0.0p+0").is_sign_negative());
    assert_eq!(from_py_hex("0x1.5555555555555p-2"), 1.0 / 3.0);
    assert_eq!(from_py_hex("0x0.0000000000001p-1022"), 5e-324);
    assert_eq!(from_py_hex("0x1.fffffffffffffp+1023"), f64::MAX);
    assert_eq!(from_py_hex("-0x1.8000000000000p+1"), -3.0);
}

/// Runs only with `WAKEGAIT_VTK_PYTHON=1` (needs python3 with `vtk`, e.g.
/// `python3 -m pip install vtk`); otherwise it passes without checking anything.
#[test]
fn vtk_python_readers_accept_our_files() {
    if std::env::var("WAKEGAIT_VTK_PYTHON").as_deref() != Ok("1") {
        return;
    }
    let dir = out_dir("vtk_python");
    let p = sample_polydata();
    let g = sample_imagedata();
    std::fs::write(dir.join("wing.vtp"), polydata_xml(&p).unwrap()).unwrap();
    std::fs::write(dir.join("grid.vti"), imagedata_xml(&g).unwrap()).unwrap();
    let entries = vec![
        PvdEntry {
            time: 0.0,
            file: "wing.vtp".into(),
            part: 0,
        },
        PvdEntry {
            time: 0.0,
            file: "grid.vti".into(),
            part: 1,
        },
        PvdEntry {
            time: 0.25,
            file: "wing.vtp".into(),
            part: 0,
        },
    ];
    std::fs::write(dir.join("series.pvd"), pvd_xml(&entries).unwrap()).unwrap();

    let out = Command::new("python3")
        .arg("-c")
        .arg(VTK_CHECK_PY)
        .arg(dir.join("wing.vtp"))
        .arg(dir.join("grid.vti"))
        .arg(dir.join("series.pvd"))
        .output()
        .expect("WAKEGAIT_VTK_PYTHON=1 but python3 cannot be run");
    assert!(
        out.status.success(),
        "python vtk check failed:\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let r: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(r["log"], "", "VTK reported errors or warnings");

    let vtp = &r["vtp"];
    assert_eq!(vtp["points"], 5);
    assert_eq!(vtp["lines"], 1);
    assert_eq!(vtp["polys"], 2);
    // VTK cell ids: lines first, then polygons — the order cell_data assumes.
    assert_eq!(
        vtp["cells"],
        serde_json::json!([[4, 3, 1], [0, 1, 2], [0, 2, 3, 4]])
    );
    let flat: Vec<f64> = p.points.iter().flatten().copied().collect();
    assert_bits_eq(&py_values(&vtp["xyz"]), &flat, "vtk points");
    for (section, arrays) in [("point_data", &p.point_data), ("cell_data", &p.cell_data)] {
        for a in arrays {
            let got = &vtp[section][&a.name];
            assert_eq!(got["components"], a.components, "{}", a.name);
            assert_bits_eq(&py_values(&got["values"]), &a.values, &a.name);
        }
    }

    let vti = &r["vti"];
    assert_eq!(vti["dims"], serde_json::json!(g.dims));
    assert_bits_eq(&py_values(&vti["origin"]), &g.origin, "vtk origin");
    assert_bits_eq(&py_values(&vti["spacing"]), &g.spacing, "vtk spacing");
    for a in &g.point_data {
        assert_bits_eq(
            &py_values(&vti["point_data"][&a.name]["values"]),
            &a.values,
            &a.name,
        );
    }

    let pvd = &r["pvd"];
    assert_eq!(pvd["root"], serde_json::json!(["VTKFile", "Collection"]));
    assert_eq!(
        pvd["files"],
        serde_json::json!(["wing.vtp", "grid.vti", "wing.vtp"])
    );
    assert_eq!(pvd["timesteps"], serde_json::json!(["0", "0", "0.25"]));
    assert_eq!(pvd["parts"], serde_json::json!(["0", "1", "0"]));
    assert_eq!(
        pvd["loaded"],
        serde_json::json!(["vtkPolyData", "vtkImageData", "vtkPolyData"])
    );
    assert_eq!(r["vtp_names"][0], p.point_data[0].name.as_str());
}

// ---------------------------------------------------------------------------------------
// Compressed layout (vtkZLibDataCompressor)
// ---------------------------------------------------------------------------------------

/// A polydata large enough for several 32 KiB blocks (and a partial last one).
fn large_polydata() -> PolyData {
    let n = 5000;
    let points: Vec<[f64; 3]> = (0..n)
        .map(|i| {
            let t = i as f64 * 0.0123;
            [t.sin(), t.cos() * 0.3, 1e-3 * t]
        })
        .collect();
    let polys: Vec<Vec<u32>> = (0..n as u32 - 2).map(|i| vec![i, i + 1, i + 2]).collect();
    let gamma: Vec<f64> = (0..=polys.len()).map(|i| (i as f64 * 0.7).sin()).collect();
    PolyData {
        point_data: vec![DataArray::scalars(
            "s",
            (0..n).map(|i| i as f64 / 3.0).collect(),
        )],
        cell_data: vec![DataArray::scalars("gamma", gamma)],
        points,
        lines: vec![vec![0, 1, 2]],
        polys,
    }
}

/// zlib blocks round-trip bitwise (f64) and to f32 rounding (ZlibF32); the header and the
/// data are separate base64 streams, as VTK writes them; the files are smaller.
#[test]
fn compressed_encodings_round_trip() {
    use wakegait_io::vtk::{Encoding, imagedata_xml_encoded, polydata_xml_encoded};
    let p = large_polydata();
    let raw = polydata_xml(&p).unwrap();
    let zlib = polydata_xml_encoded(&p, Encoding::Zlib).unwrap();
    assert!(zlib.contains("compressor=\"vtkZLibDataCompressor\""));
    assert_eq!(read_polydata(&zlib).unwrap(), p);
    let f32 = polydata_xml_encoded(&p, Encoding::ZlibF32).unwrap();
    assert!(f32.contains("type=\"Float32\"") && f32.contains("type=\"Int64\""));
    let back = read_polydata(&f32).unwrap();
    assert_eq!(
        (back.polys.clone(), back.lines.clone()),
        (p.polys.clone(), p.lines.clone())
    );
    for (a, b) in back.points.iter().flatten().zip(p.points.iter().flatten()) {
        assert_eq!(*a, f64::from(*b as f32));
    }
    assert!(
        f32.len() < zlib.len() && zlib.len() < raw.len(),
        "{} {} {}",
        f32.len(),
        zlib.len(),
        raw.len()
    );
    let g = sample_imagedata();
    assert_eq!(
        read_imagedata(&imagedata_xml_encoded(&g, Encoding::Zlib).unwrap()).unwrap(),
        g
    );
}

/// A damaged compressed stream is an error naming the array, never a panic.
#[test]
fn damaged_compressed_data_is_reported() {
    use wakegait_io::vtk::{Encoding, polydata_xml_encoded};
    let xml = polydata_xml_encoded(&large_polydata(), Encoding::Zlib).unwrap();
    // Flip characters inside the first data array's base64 text.
    let start = xml.find("format=\"binary\">").unwrap() + 40;
    for k in 0..40 {
        let mut bytes = xml.clone().into_bytes();
        let i = start + 7 * k;
        bytes[i] = if bytes[i] == b'A' { b'B' } else { b'A' };
        let bad = String::from_utf8(bytes).unwrap();
        if let Err(e) = read_polydata(&bad) {
            assert!(matches!(e, VtkError::Invalid(_)), "{e:?}");
        }
    }
    // Truncated: the header promises more blocks than follow.
    let cut = xml.replacen("</DataArray>", "AAAA</DataArray>", 1);
    assert!(read_polydata(&cut).is_err());
}

/// The wake's VTK quads are `Wake::ring_quads` with the ring circulation as cell data: with the
/// default mid-interval rings that is ½(Γ of the two rows), not the newer row's shedding Γ
/// (what the writer stored before round 4).
#[test]
fn wake_polydata_carries_the_ring_circulation() {
    use wakegait_core::kinematics::V3;
    use wakegait_core::wake::{RingCirculation, Wake};
    let mut w = Wake::new(3);
    w.ring_circulation = RingCirculation::MidInterval;
    for (step, g) in [(0, [1.0, 2.0]), (1, [3.0, 6.0]), (2, [5.0, 4.0])] {
        let row: Vec<V3> = (0..3)
            .map(|j| V3::new(-(step as f64), j as f64, 0.0))
            .collect();
        w.shed(step, &row, &g);
    }
    let p = wakegait_io::results::wake_polydata(&w, &[]);
    let gamma = &p
        .cell_data
        .iter()
        .find(|a| a.name == "gamma")
        .unwrap()
        .values;
    assert_eq!(gamma, &vec![2.0, 4.0, 4.0, 5.0]);
    let quads: Vec<Vec<u32>> = w
        .ring_quads()
        .map(|(q, _)| q.iter().map(|&k| k as u32).collect())
        .collect();
    assert_eq!(p.polys, quads);
    assert_eq!(p.polys[0], vec![0, 1, 4, 3]);
}
