//! The writer's bytes, read back by a minimal ULog reader (pyulog reads the real files in
//! `tests/test_logs*.py`).

use super::topics::{self, Rec};
use super::*;

/// (msg_type, payload) of every message after the 16-byte header.
fn messages(b: &[u8]) -> Vec<(u8, Vec<u8>)> {
    let mut out = Vec::new();
    let mut i = 16;
    while i + 3 <= b.len() {
        let n = u16::from_le_bytes([b[i], b[i + 1]]) as usize;
        out.push((b[i + 2], b[i + 3..i + 3 + n].to_vec()));
        i += 3 + n;
    }
    assert_eq!(i, b.len(), "trailing bytes");
    out
}

#[test]
fn file_has_header_definitions_then_data() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("t.ulg");
    let mut w = UlogWriter::create(
        &path,
        1234,
        &[("sys_name", SYS_NAME), ("ver_sw", "abc")],
        &Params::new(),
        &topics::ALL,
    )
    .unwrap();
    let lp = &topics::VEHICLE_LAND_DETECTED;
    assert!(w.data(lp, Rec::at(5).bool(false).bool(true).bool(true).bool(true)));
    assert!(!w.data(lp, Rec::at(6).bool(false)), "short sample refused");
    w.log(LogLevel::Warning, 7, "hello");
    w.close();
    let b = std::fs::read(&path).unwrap();
    assert_eq!(&b[..7], &format::MAGIC);
    assert_eq!(b[7], 1);
    assert_eq!(u64::from_le_bytes(b[8..16].try_into().unwrap()), 1234);
    let m = messages(&b);
    assert_eq!(m[0].0, b'B');
    assert_eq!(m[0].1.len(), 40);
    let types: Vec<u8> = m.iter().map(|x| x.0).collect();
    let first_a = types.iter().position(|t| *t == b'A').unwrap();
    assert!(types[..first_a].iter().all(|t| b"BIPF".contains(t)));
    assert_eq!(
        types.iter().filter(|t| **t == b'F').count(),
        topics::ALL.len()
    );
    assert_eq!(
        types.iter().filter(|t| **t == b'P').count(),
        Params::count()
    );
    let d: Vec<_> = m.iter().filter(|x| x.0 == b'D').collect();
    assert_eq!(d.len(), 1);
    assert_eq!(d[0].1.len(), 2 + lp.size());
    let l = m.iter().find(|x| x.0 == b'L').unwrap();
    assert_eq!(l.1[0], b'4');
    assert_eq!(&l.1[9..], b"hello");
    let info = m.iter().find(|x| x.0 == b'I').unwrap();
    assert_eq!(&info.1[1..], b"char[8] sys_nameOctolink");
}

#[test]
fn every_topic_starts_with_its_timestamp() {
    for t in topics::ALL {
        assert_eq!(t.fields[0], ("uint64_t", "timestamp"), "{}", t.name);
        assert!(t.size() > 8);
        assert!(t
            .format_string()
            .starts_with(&format!("{}:uint64_t timestamp;", t.name)));
    }
}
