//! Consistency checks shared by the writers and the readers (cell indices, array lengths and
//! names, text XML can carry) and XML escaping of names and paths.

use std::borrow::Cow;
use std::collections::HashSet;

use super::*;

pub(super) fn validate_polydata(p: &PolyData) -> Result<(), VtkError> {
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

pub(super) fn validate_imagedata(g: &ImageData) -> Result<(), VtkError> {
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

pub(super) fn validate_arrays(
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
pub(super) fn check_text(what: &'static str, s: &str) -> Result<(), VtkError> {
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
pub(super) fn escape(s: &str) -> Cow<'_, str> {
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
