//! A minimal XML parser for the readers: well-formedness only (matched tags, quoted unique
//! attributes, entities and character references, comments, CDATA, a nesting limit), not a
//! validating parser. Errors are [`VtkError::Malformed`] with the byte offset.

use std::borrow::Cow;

use super::*;

/// Deepest element nesting accepted; VTK files nest 5 deep.
pub(super) const MAX_DEPTH: usize = 64;

#[derive(Debug)]
pub(super) struct Element {
    pub(super) name: String,
    pub(super) attrs: Vec<(String, String)>,
    pub(super) children: Vec<Element>,
    pub(super) text: String,
}

impl Element {
    pub(super) fn attr(&self, key: &str) -> Option<&str> {
        self.attrs
            .iter()
            .find(|(k, _)| k == key)
            .map(|(_, v)| v.as_str())
    }

    pub(super) fn req_attr(&self, key: &str) -> Result<&str, VtkError> {
        self.attr(key)
            .ok_or_else(|| VtkError::Invalid(format!("<{}> has no {key} attribute", self.name)))
    }

    pub(super) fn child(&self, name: &str) -> Option<&Element> {
        self.children.iter().find(|c| c.name == name)
    }

    pub(super) fn req_child(&self, name: &str) -> Result<&Element, VtkError> {
        self.child(name)
            .ok_or_else(|| VtkError::Invalid(format!("<{}> has no <{name}>", self.name)))
    }

    pub(super) fn children_named<'a>(
        &'a self,
        name: &'a str,
    ) -> impl Iterator<Item = &'a Element> + 'a {
        self.children.iter().filter(move |c| c.name == name)
    }
}

pub(super) fn malformed(offset: usize, message: impl Into<String>) -> VtkError {
    VtkError::Malformed {
        offset,
        message: message.into(),
    }
}

/// Parse a whole document into its root element, checking that every tag is closed by
/// a matching end tag, attributes are quoted and unique, and entities are known.
pub(super) fn parse_xml(src: &str) -> Result<Element, VtkError> {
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
pub(super) fn parse_start_tag(rest: &str, base: usize) -> Result<(Element, bool, usize), VtkError> {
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
pub(super) fn unescape(raw: &str, offset: usize, attr: bool) -> Result<Cow<'_, str>, VtkError> {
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

pub(super) fn push_normalised(out: &mut String, s: &str, attr: bool) {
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
