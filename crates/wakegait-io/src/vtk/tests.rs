//! Unit tests of the private pieces: base64, exact f64 text, escaping, the XML parser.

use super::encoding::*;
use super::validate::*;
use super::write::*;
use super::xml::*;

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
