//! The server driven directly with payloads (no sockets): sessions, bursts, quota, refusals.

use super::codec::{errno, op, Nak, Payload, MAX_DATA_LEN, PAYLOAD_LEN};
use super::*;
use crate::mavlink::wire::{InMsg, OutMsg};
use ::mavlink::MavHeader;

struct Rig {
    _dir: tempfile::TempDir,
    root: std::path::PathBuf,
    ftp: FtpServer,
    seq: u16,
}

fn rig() -> Rig {
    let dir = tempfile::tempdir().unwrap();
    let root = dir.path().join("data");
    let ftp = FtpServer::rooted(&root);
    Rig {
        root: ftp.root().unwrap().to_path_buf(),
        _dir: dir,
        ftp,
        seq: 0,
    }
}

fn inbound(endpoint: usize) -> Inbound {
    Inbound {
        endpoint,
        peer: ([127, 0, 0, 1], 14550).into(),
        header: MavHeader {
            system_id: 255,
            component_id: 190,
            sequence: 0,
        },
        msg: InMsg::Msg(MavMessage::HEARTBEAT(Default::default())),
    }
}

fn payloads(out: &[Outbound]) -> Vec<Payload> {
    out.iter()
        .map(|o| match &o.msg {
            OutMsg::Msg(MavMessage::FILE_TRANSFER_PROTOCOL(f)) => {
                assert_eq!((f.target_system, f.target_component), (255, 190));
                Payload::decode(&f.payload)
            }
            other => panic!("{other:?}"),
        })
        .collect()
}

impl Rig {
    fn raw(&mut self, p: &Payload) -> Vec<Payload> {
        let f = FILE_TRANSFER_PROTOCOL_DATA {
            target_network: 0,
            target_system: 1,
            target_component: 1,
            payload: p.encode(),
        };
        let mut out = Vec::new();
        self.ftp.handle(&inbound(1), &f, &mut out);
        let mut room = usize::MAX;
        for _ in 0..200 {
            self.ftp.tick(&mut room, &mut out);
        }
        payloads(&out)
    }

    fn req(&mut self, opcode: u8, offset: u32, data: &[u8]) -> Vec<Payload> {
        let mut p = Payload::decode(&[0; PAYLOAD_LEN]);
        self.seq = self.seq.wrapping_add(2);
        p.seq = self.seq;
        p.opcode = opcode;
        p.offset = offset;
        p.set_data(data);
        self.raw(&p)
    }

    fn one(&mut self, opcode: u8, offset: u32, data: &[u8]) -> Payload {
        let r = self.req(opcode, offset, data);
        assert_eq!(r.len(), 1, "{r:?}");
        r.into_iter().next().unwrap()
    }

    fn nak(&mut self, opcode: u8, offset: u32, data: &[u8]) -> Nak {
        let r = self.one(opcode, offset, data);
        assert_eq!(r.opcode, op::NAK, "{r:?}");
        match r.bytes() {
            [2, e] => Nak::FailErrno(*e),
            [c] => match c {
                1 => Nak::Fail,
                3 => Nak::InvalidDataSize,
                4 => Nak::InvalidSession,
                5 => Nak::NoSessionsAvailable,
                6 => Nak::Eof,
                7 => Nak::UnknownCommand,
                8 => Nak::FileExists,
                9 => Nak::FileProtected,
                10 => Nak::FileNotFound,
                _ => panic!("{r:?}"),
            },
            _ => panic!("{r:?}"),
        }
    }
}

#[test]
fn upload_then_burst_download_round_trips() {
    let mut r = rig();
    let data: Vec<u8> = (0..100_000u32).map(|i| (i % 253) as u8).collect();
    assert_eq!(r.one(op::CREATE_FILE, 0, b"/up.bin\0").opcode, op::ACK);
    for (k, chunk) in data.chunks(MAX_DATA_LEN).enumerate() {
        let a = r.one(op::WRITE_FILE, (k * MAX_DATA_LEN) as u32, chunk);
        assert_eq!(a.opcode, op::ACK);
    }
    assert_eq!(r.one(op::TERMINATE_SESSION, 0, b"").opcode, op::ACK);
    assert_eq!(std::fs::read(r.root.join("up.bin")).unwrap(), data);

    let open = r.one(op::OPEN_FILE_RO, 0, b"up.bin\0");
    assert_eq!(open.bytes(), &100_000u32.to_le_bytes());
    let mut got = Vec::new();
    while got.len() < data.len() {
        let burst = r.req(op::BURST_READ_FILE, got.len() as u32, b"");
        assert!(burst.last().unwrap().burst_complete == 1);
        for p in burst {
            assert_eq!(p.opcode, op::ACK);
            assert_eq!(p.offset as usize, got.len());
            got.extend_from_slice(p.bytes());
        }
    }
    assert_eq!(got, data);
    assert_eq!(r.nak(op::BURST_READ_FILE, 100_000, b""), Nak::Eof);
    assert_eq!(r.nak(op::READ_FILE, 100_000, b""), Nak::Eof);
    // One session per link, as PX4.
    assert_eq!(
        r.nak(op::OPEN_FILE_RO, 0, b"up.bin"),
        Nak::NoSessionsAvailable
    );
    r.one(op::TERMINATE_SESSION, 0, b"");
    let crc = r.one(op::CALC_FILE_CRC32, 0, b"/up.bin");
    let mut c = ops::Crc32::default();
    c.update(&data);
    assert_eq!(crc.bytes(), &c.value().to_le_bytes());
}

#[test]
fn sessions_never_opened_are_invalid() {
    let mut r = rig();
    std::fs::write(r.root.join("f"), b"abc").unwrap();
    assert_eq!(r.nak(op::READ_FILE, 0, b""), Nak::InvalidSession);
    assert_eq!(r.nak(op::WRITE_FILE, 0, b"xyz"), Nak::InvalidSession);
    assert_eq!(r.nak(op::BURST_READ_FILE, 0, b""), Nak::InvalidSession);
    assert_eq!(r.nak(op::TERMINATE_SESSION, 0, b""), Nak::InvalidSession);
    r.one(op::OPEN_FILE_RO, 0, b"f");
    let mut p = Payload::decode(&[0; PAYLOAD_LEN]);
    p.seq = 100;
    p.opcode = op::READ_FILE;
    p.session = 7;
    assert_eq!(r.raw(&p)[0].bytes(), &[4]);
    assert_eq!(std::fs::read(r.root.join("f")).unwrap(), b"abc");
}

#[test]
fn malformed_payloads_get_their_codes() {
    let mut r = rig();
    let mut p = Payload::decode(&[0; PAYLOAD_LEN]);
    p.opcode = op::CREATE_FILE;
    p.size = 240;
    p.data[..4].copy_from_slice(b"x\0\0\0");
    assert_eq!(r.raw(&p)[0].bytes(), &[3], "size > 239");
    assert!(!r.root.join("x").exists());
    assert_eq!(r.nak(200, 0, b""), Nak::UnknownCommand);
    assert_eq!(r.nak(op::ACK, 0, b""), Nak::UnknownCommand);
    assert_eq!(
        r.nak(op::RENAME, 0, b"only-one"),
        Nak::FailErrno(errno::EINVAL)
    );
}

#[test]
fn escapes_are_refused_and_nothing_outside_changes() {
    let mut r = rig();
    let outside = r.root.parent().unwrap().join("outside");
    std::fs::create_dir(&outside).unwrap();
    std::fs::write(outside.join("secret"), b"s").unwrap();
    std::os::unix::fs::symlink(&outside, r.root.join("out")).unwrap();
    let denied = Nak::FailErrno(errno::EACCES);
    assert_eq!(r.nak(op::OPEN_FILE_RO, 0, b"../outside/secret"), denied);
    assert_eq!(r.nak(op::OPEN_FILE_RO, 0, b"/out/secret"), denied);
    assert_eq!(r.nak(op::REMOVE_FILE, 0, b"/out/secret"), denied);
    assert_eq!(r.nak(op::CREATE_FILE, 0, b"/out/new"), denied);
    assert_eq!(r.nak(op::LIST_DIRECTORY, 0, b"/out"), denied);
    assert_eq!(r.nak(op::RENAME, 0, b"/out/secret\0/stolen"), denied);
    assert_eq!(r.nak(op::REMOVE_DIRECTORY, 0, b"/"), denied);
    assert_eq!(
        r.nak(op::OPEN_FILE_RO, 0, b"/etc/passwd"),
        Nak::FileNotFound
    );
    assert_eq!(std::fs::read(outside.join("secret")).unwrap(), b"s");
    assert_eq!(std::fs::read_dir(&outside).unwrap().count(), 1);
}

#[test]
fn quota_refuses_writes_and_truncates_without_change() {
    let mut r = rig();
    r.ftp.quota_bytes = 10_000;
    r.one(op::CREATE_FILE, 0, b"q");
    assert_eq!(r.one(op::WRITE_FILE, 0, &[1; 200]).opcode, op::ACK);
    assert_eq!(
        r.nak(op::WRITE_FILE, 9_900, &[1; 200]),
        Nak::FailErrno(errno::ENOSPC)
    );
    assert_eq!(std::fs::metadata(r.root.join("q")).unwrap().len(), 200);
    r.one(op::TERMINATE_SESSION, 0, b"");
    assert_eq!(
        r.nak(op::TRUNCATE_FILE, 20_000, b"q"),
        Nak::FailErrno(errno::ENOSPC)
    );
    assert_eq!(std::fs::metadata(r.root.join("q")).unwrap().len(), 200);
    assert_eq!(r.one(op::TRUNCATE_FILE, 50, b"q").opcode, op::ACK);
    assert_eq!(std::fs::metadata(r.root.join("q")).unwrap().len(), 50);
}

#[test]
fn list_mkdir_rename_remove() {
    let mut r = rig();
    assert_eq!(r.one(op::CREATE_DIRECTORY, 0, b"/d").opcode, op::ACK);
    assert_eq!(r.nak(op::CREATE_DIRECTORY, 0, b"/d"), Nak::FileExists);
    std::fs::write(r.root.join("d/a.txt"), b"12345").unwrap();
    let l = r.one(op::LIST_DIRECTORY, 0, b"/");
    assert_eq!(l.bytes(), b"Dd\0");
    let l = r.one(op::LIST_DIRECTORY, 0, b"/d");
    assert_eq!(l.bytes(), b"Fa.txt\t5\0");
    assert_eq!(r.nak(op::LIST_DIRECTORY, 1, b"/d"), Nak::Eof);
    assert_eq!(r.nak(op::LIST_DIRECTORY, 0, b"/nope"), Nak::FileNotFound);
    assert_eq!(
        r.one(op::RENAME, 0, b"/d/a.txt\0/d/b.txt\0").opcode,
        op::ACK
    );
    assert!(r.root.join("d/b.txt").exists());
    assert_eq!(r.nak(op::REMOVE_DIRECTORY, 0, b"/d"), Nak::FailErrno(39));
    assert_eq!(r.one(op::REMOVE_FILE, 0, b"/d/b.txt").opcode, op::ACK);
    assert_eq!(r.one(op::REMOVE_DIRECTORY, 0, b"/d").opcode, op::ACK);
    assert_eq!(std::fs::read_dir(&r.root).unwrap().count(), 0);
}

#[test]
fn a_retransmitted_request_gets_the_same_reply_and_runs_once() {
    let mut r = rig();
    let mut p = Payload::decode(&[0; PAYLOAD_LEN]);
    p.seq = 41;
    p.opcode = op::CREATE_DIRECTORY;
    p.set_data(b"/once");
    let a = r.raw(&p);
    let b = r.raw(&p);
    assert_eq!(a, b);
    assert_eq!(
        a[0].opcode,
        op::ACK,
        "the second was not executed (it would be FileExists)"
    );
    assert_eq!(r.ftp.stats.resent, 1);
}

#[test]
fn disabled_server_naks_fail() {
    let mut ftp = FtpServer::disabled();
    let mut out = Vec::new();
    let f = FILE_TRANSFER_PROTOCOL_DATA {
        target_network: 0,
        target_system: 1,
        target_component: 1,
        payload: [0; PAYLOAD_LEN],
    };
    let mut p = Payload::decode(&f.payload);
    p.opcode = op::LIST_DIRECTORY;
    let f = FILE_TRANSFER_PROTOCOL_DATA {
        payload: p.encode(),
        ..f
    };
    ftp.handle(&inbound(0), &f, &mut out);
    assert_eq!(payloads(&out)[0].bytes(), &[1]);
    assert!(!ftp.available());
}

#[test]
fn recorder_dirs_are_read_and_cleaned_but_not_written() {
    let mut r = rig();
    std::fs::create_dir_all(r.root.join("log")).unwrap();
    std::fs::create_dir_all(r.root.join("tlog")).unwrap();
    std::fs::write(r.root.join("log/a.ulg"), vec![7u8; 5000]).unwrap();
    std::fs::write(r.root.join("log/b.ulg"), vec![7u8; 5000]).unwrap();
    r.ftp.quota_bytes = 4000;
    // Logs do not count: an upload fits although log/ holds 10 000 bytes.
    r.one(op::CREATE_FILE, 0, b"/up");
    assert_eq!(r.one(op::WRITE_FILE, 0, &[1; 200]).opcode, op::ACK);
    r.one(op::TERMINATE_SESSION, 0, b"");
    for (opcode, path) in [
        (op::CREATE_FILE, &b"/log/x.ulg"[..]),
        (op::OPEN_FILE_WO, b"/log/a.ulg"),
        (op::TRUNCATE_FILE, b"/log/a.ulg"),
        (op::CREATE_DIRECTORY, b"/tlog/d"),
        (op::REMOVE_DIRECTORY, b"/log"),
        (op::RENAME, b"/up\0/log/up.ulg"),
        (op::RENAME, b"/log\0/old-log"),
    ] {
        assert_eq!(
            r.nak(opcode, 0, path),
            Nak::FileProtected,
            "{opcode} {path:?}"
        );
    }
    assert_eq!(
        r.nak(op::RENAME, 0, b"/log/a.ulg\0/a.ulg"),
        Nak::FailErrno(errno::ENOSPC)
    );
    assert_eq!(r.one(op::OPEN_FILE_RO, 0, b"/log/a.ulg").opcode, op::ACK);
    r.one(op::TERMINATE_SESSION, 0, b"");
    assert_eq!(r.one(op::REMOVE_FILE, 0, b"/log/b.ulg").opcode, op::ACK);
    assert_eq!(
        std::fs::metadata(r.root.join("log/a.ulg")).unwrap().len(),
        5000
    );
    assert!(!r.root.join("log/b.ulg").exists());
}

#[test]
fn the_signing_record_is_not_listed_read_or_removed() {
    let mut r = rig();
    let name = crate::mavlink::signing::store::RECORD_FILE;
    std::fs::write(r.root.join(name), b"secret key").unwrap();
    std::fs::write(r.root.join("params"), b"p").unwrap();
    assert_eq!(r.one(op::LIST_DIRECTORY, 0, b"/").bytes(), b"Fparams\t1\0");
    let path = format!("/{name}");
    for opcode in [
        op::OPEN_FILE_RO,
        op::CALC_FILE_CRC32,
        op::REMOVE_FILE,
        op::CREATE_FILE,
    ] {
        assert_eq!(r.nak(opcode, 0, path.as_bytes()), Nak::FileProtected);
    }
    let rename = format!("{path}\0/stolen");
    assert_eq!(r.nak(op::RENAME, 0, rename.as_bytes()), Nak::FileProtected);
    assert_eq!(std::fs::read(r.root.join(name)).unwrap(), b"secret key");
}
