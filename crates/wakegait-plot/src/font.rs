//! Horizontal metrics of the embedded DejaVu Sans, read from its `hhea`, `hmtx` and `cmap`
//! tables.
//!
//! Why: plotters 0.3.7's `ab_glyph` text path places each glyph's ink at the pen position and
//! drops the glyph's left side bearing, so a glyph with a wide bearing (`[`, `(`, `1`) sits too
//! close to the previous one ("T\[N\]" instead of "T \[N\]"), and it truncates text widths to
//! whole pixels. [`Canvas::text`](crate::canvas::Canvas) therefore lays out the string itself
//! with these metrics and asks plotters to draw one glyph at a time at `pen + bearing`.

use std::sync::OnceLock;

/// Advance width and left side bearing per glyph plus the character map.
pub(crate) struct Metrics {
    /// Font units per pixel of plotters font size: ascent − descent (ab_glyph's `PxScale`).
    height_units: f64,
    /// `(advance, lsb)` per glyph id [font units].
    hmetrics: Vec<(u16, i16)>,
    /// Format-4 segments `(start, end, delta, range_offset_pos or 0)` and the table bytes.
    segments: Vec<(u16, u16, i16, usize)>,
    cmap: &'static [u8],
}

fn u16_at(b: &[u8], o: usize) -> Option<u16> {
    Some(u16::from_be_bytes([*b.get(o)?, *b.get(o + 1)?]))
}

fn u32_at(b: &[u8], o: usize) -> Option<u32> {
    Some(u32::from_be_bytes([
        *b.get(o)?,
        *b.get(o + 1)?,
        *b.get(o + 2)?,
        *b.get(o + 3)?,
    ]))
}

fn table(font: &'static [u8], tag: &[u8; 4]) -> Option<&'static [u8]> {
    let n = usize::from(u16_at(font, 4)?);
    (0..n).find_map(|k| {
        let rec = 12 + 16 * k;
        if font.get(rec..rec + 4)? == tag {
            let off = u32_at(font, rec + 8)? as usize;
            let len = u32_at(font, rec + 12)? as usize;
            font.get(off..off + len)
        } else {
            None
        }
    })
}

impl Metrics {
    fn parse(font: &'static [u8]) -> Option<Metrics> {
        let hhea = table(font, b"hhea")?;
        let ascent = u16_at(hhea, 4)? as i16;
        let descent = u16_at(hhea, 6)? as i16;
        let n_hm = usize::from(u16_at(hhea, 34)?);
        let hmtx = table(font, b"hmtx")?;
        let mut hmetrics = Vec::with_capacity(n_hm);
        for g in 0..n_hm {
            hmetrics.push((u16_at(hmtx, 4 * g)?, u16_at(hmtx, 4 * g + 2)? as i16));
        }
        // Glyphs past numberOfHMetrics repeat the last advance with their own bearing.
        let last_adv = hmetrics.last()?.0;
        let mut o = 4 * n_hm;
        while let Some(lsb) = u16_at(hmtx, o) {
            hmetrics.push((last_adv, lsb as i16));
            o += 2;
        }
        let cmap = table(font, b"cmap")?;
        let n_sub = usize::from(u16_at(cmap, 2)?);
        let sub = (0..n_sub).find_map(|k| {
            let rec = 4 + 8 * k;
            let (pid, eid) = (u16_at(cmap, rec)?, u16_at(cmap, rec + 2)?);
            let off = u32_at(cmap, rec + 4)? as usize;
            (pid == 3 && eid == 1 && u16_at(cmap, off)? == 4).then_some(off)
        })?;
        let seg_count = usize::from(u16_at(cmap, sub + 6)? / 2);
        let ends = sub + 14;
        let starts = ends + 2 * seg_count + 2;
        let deltas = starts + 2 * seg_count;
        let ranges = deltas + 2 * seg_count;
        let mut segments = Vec::with_capacity(seg_count);
        for s in 0..seg_count {
            let ro = usize::from(u16_at(cmap, ranges + 2 * s)?);
            segments.push((
                u16_at(cmap, starts + 2 * s)?,
                u16_at(cmap, ends + 2 * s)?,
                u16_at(cmap, deltas + 2 * s)? as i16,
                if ro == 0 { 0 } else { ranges + 2 * s + ro },
            ));
        }
        Some(Metrics {
            height_units: f64::from(ascent) - f64::from(descent),
            hmetrics,
            segments,
            cmap,
        })
    }

    fn glyph(&self, c: char) -> usize {
        let Ok(code) = u16::try_from(u32::from(c)) else {
            return 0;
        };
        let Some(&(start, _, delta, ro)) = self.segments.iter().find(|s| s.1 >= code) else {
            return 0;
        };
        if code < start {
            return 0;
        }
        if ro == 0 {
            return usize::from(code.wrapping_add(delta as u16));
        }
        match u16_at(self.cmap, ro + 2 * usize::from(code - start)) {
            Some(0) | None => 0,
            Some(g) => usize::from(g.wrapping_add(delta as u16)),
        }
    }

    /// `(advance, left side bearing)` of `c` at font size `size` \[px\].
    pub(crate) fn h_metrics(&self, c: char, size: f64) -> (f64, f64) {
        let (adv, lsb) = self.hmetrics.get(self.glyph(c)).copied().unwrap_or((0, 0));
        let k = size / self.height_units;
        (f64::from(adv) * k, f64::from(lsb) * k)
    }

    /// Advance width of `text` at font size `size` \[px\] (no kerning).
    pub(crate) fn width(&self, text: &str, size: f64) -> f64 {
        text.chars().map(|c| self.h_metrics(c, size).0).sum()
    }
}

/// Metrics of `dejavu::sans::regular()`, parsed once.
pub(crate) fn metrics() -> Option<&'static Metrics> {
    static M: OnceLock<Option<Metrics>> = OnceLock::new();
    M.get_or_init(|| Metrics::parse(dejavu::sans::regular()))
        .as_ref()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dejavu_metrics_are_read() {
        let m = metrics().expect("parse DejaVu Sans");
        // DejaVu Sans: ascent 1901, descent −483, 'H' advance 1540, '[' bearing 176 units.
        assert_eq!(m.height_units, 2384.0);
        let (adv, _) = m.h_metrics('H', 2384.0);
        assert_eq!(adv, 1540.0);
        let (_, lsb) = m.h_metrics('[', 2384.0);
        assert!(lsb > 100.0, "bearing of '[' = {lsb}");
        assert!(m.h_metrics('Γ', 20.0).0 > 5.0);
    }
}
