//! The handler driven directly: listing, download, past-the-end, erase.

use super::*;
use crate::mavlink::wire::{InMsg, OutMsg};
use ::mavlink::dialects::common::{
    LOG_ERASE_DATA, LOG_REQUEST_DATA_DATA, LOG_REQUEST_END_DATA, LOG_REQUEST_LIST_DATA,
};
use ::mavlink::MavHeader;

fn inbound() -> Inbound {
    Inbound {
        endpoint: 1,
        peer: ([127, 0, 0, 1], 14540).into(),
        header: MavHeader {
            system_id: 245,
            component_id: 190,
            sequence: 0,
        },
        msg: InMsg::Msg(MavMessage::HEARTBEAT(Default::default())),
    }
}

fn run(h: &mut LogHandler, msg: MavMessage) -> Vec<MavMessage> {
    h.handle(&inbound(), &msg);
    let mut out = Vec::new();
    let mut room = usize::MAX;
    for _ in 0..10_000 {
        h.tick(&mut room, &mut out);
    }
    out.into_iter()
        .map(|o| match o.msg {
            OutMsg::Msg(m) => m,
            other => panic!("{other:?}"),
        })
        .collect()
}

fn list() -> MavMessage {
    MavMessage::LOG_REQUEST_LIST(LOG_REQUEST_LIST_DATA {
        start: 0,
        end: u16::MAX,
        target_system: 1,
        target_component: 1,
    })
}

fn data(id: u16, ofs: u32, count: u32) -> MavMessage {
    MavMessage::LOG_REQUEST_DATA(LOG_REQUEST_DATA_DATA {
        ofs,
        count,
        id,
        target_system: 1,
        target_component: 1,
    })
}

fn log_dir() -> (tempfile::TempDir, PathBuf, Vec<u8>) {
    let d = tempfile::tempdir().unwrap();
    let log = d.path().join("log");
    std::fs::create_dir_all(log.join("2026-01-01")).unwrap();
    let bytes: Vec<u8> = (0..1000u32).map(|i| (i * 7 % 256) as u8).collect();
    std::fs::write(log.join("2026-01-01/a.ulg"), &bytes).unwrap();
    std::fs::write(log.join("notes.txt"), b"not a log").unwrap();
    (d, log, bytes)
}

#[test]
fn list_then_download_byte_for_byte() {
    let (_d, log, bytes) = log_dir();
    let mut h = LogHandler::new(Some(log));
    let entries = run(&mut h, list());
    assert_eq!(entries.len(), 1);
    let MavMessage::LOG_ENTRY(e) = &entries[0] else {
        panic!()
    };
    assert_eq!((e.id, e.num_logs, e.last_log_num, e.size), (0, 1, 0, 1000));
    let mut got = Vec::new();
    for m in run(&mut h, data(0, 0, u32::MAX)) {
        let MavMessage::LOG_DATA(d) = m else { panic!() };
        assert_eq!(d.ofs as usize, got.len());
        got.extend_from_slice(&d.data[..usize::from(d.count)]);
    }
    assert_eq!(got, bytes);
}

#[test]
fn data_past_the_end_is_one_empty_log_data() {
    let (_d, log, _) = log_dir();
    let mut h = LogHandler::new(Some(log.clone()));
    run(&mut h, list());
    for (id, ofs) in [(0u16, 1000u32), (0, 5000), (7, 0)] {
        let r = run(&mut h, data(id, ofs, 90));
        assert_eq!(r.len(), 1, "{r:?}");
        let MavMessage::LOG_DATA(d) = &r[0] else {
            panic!()
        };
        assert_eq!((d.id, d.ofs, d.count), (id, ofs, 0));
    }
    assert_eq!(
        std::fs::metadata(log.join("2026-01-01/a.ulg"))
            .unwrap()
            .len(),
        1000
    );
}

#[test]
fn no_logs_is_one_entry_with_zero_logs() {
    let d = tempfile::tempdir().unwrap();
    let mut h = LogHandler::new(Some(d.path().join("log")));
    let r = run(&mut h, list());
    let [MavMessage::LOG_ENTRY(e)] = r.as_slice() else {
        panic!("{r:?}")
    };
    assert_eq!((e.num_logs, e.size), (0, 0));
    let mut h = LogHandler::new(None);
    assert_eq!(run(&mut h, list()).len(), 1);
}

#[test]
fn erase_removes_ulogs_only_and_end_stops() {
    let (_d, log, _) = log_dir();
    let mut h = LogHandler::new(Some(log.clone()));
    run(&mut h, list());
    h.handle(&inbound(), &data(0, 0, u32::MAX));
    let end = MavMessage::LOG_REQUEST_END(LOG_REQUEST_END_DATA {
        target_system: 1,
        target_component: 1,
    });
    assert!(run(&mut h, end).is_empty(), "END stops the transfer");
    let erase = MavMessage::LOG_ERASE(LOG_ERASE_DATA {
        target_system: 1,
        target_component: 1,
    });
    run(&mut h, erase);
    assert!(!log.join("2026-01-01").exists());
    assert!(log.join("notes.txt").exists());
    let r = run(&mut h, list());
    let [MavMessage::LOG_ENTRY(e)] = r.as_slice() else {
        panic!("{r:?}")
    };
    assert_eq!(e.num_logs, 0);
}
