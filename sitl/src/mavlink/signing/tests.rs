use super::store::{parse_key, KeyError, KeyStore, Record, RECORD_FILE};
use super::*;
use crate::mavlink::transport::{decode_datagram_signed, encode};
use crate::mavlink::wire::OutMsg;
use ::mavlink::dialects::common::{MavCmd, COMMAND_LONG_DATA, RADIO_STATUS_DATA};
use ::mavlink::{MavlinkReader, MessageData};

const KEY: [u8; 32] = [7; 32];

fn gcs() -> MavHeader {
    MavHeader {
        system_id: 255,
        component_id: 190,
        sequence: 1,
    }
}

fn arm() -> MavMessage {
    MavMessage::COMMAND_LONG(COMMAND_LONG_DATA {
        command: MavCmd::MAV_CMD_COMPONENT_ARM_DISARM,
        param1: 1.0,
        target_system: 1,
        target_component: 1,
        ..Default::default()
    })
}

/// A frame signed by a client holding `key` (the crate's writer, as a GCS would use it).
fn client_frame(key: [u8; 32], msg: &MavMessage) -> Vec<u8> {
    let data = SigningData::from_config(SigningConfig::new(key, 3, true, false));
    let mut v = Vec::new();
    ::mavlink::write_v2_msg_signed(&mut v, gcs(), msg, Some(&data)).unwrap();
    v
}

fn unsigned(msg: &MavMessage) -> Vec<u8> {
    encode(gcs(), &OutMsg::Msg(msg.clone()))
}

fn passes(s: &LinkSigning, frame: &[u8]) -> usize {
    let (f, e) = decode_datagram_signed(frame, Some(s));
    assert_eq!(e, 0, "a refused frame is not malformed");
    f.len()
}

#[test]
fn sign_verify_round_trip_with_the_crate() {
    let s = LinkSigning::new(Some(KEY), None);
    let out = s.sign(unsigned(&arm()));
    assert_eq!(out[2] & IFLAG_SIGNED, IFLAG_SIGNED);
    assert_eq!(out.len(), unsigned(&arm()).len() + 13);
    // A client with the key accepts it (the crate's reader with signing data).
    let data = SigningData::from_config(SigningConfig::new(KEY, 0, false, false));
    let mut r = MavlinkReader::new(&out[..]);
    let (_, m) = r
        .read_any_message_signed::<MavMessage>(Some(&data))
        .expect("valid signature");
    assert_eq!(m, arm());
    // A client with another key does not.
    let other = SigningData::from_config(SigningConfig::new([8; 32], 0, false, false));
    let mut r = MavlinkReader::new(&out[..]);
    assert!(r
        .read_any_message_signed::<MavMessage>(Some(&other))
        .is_err());
    // And frames the vehicle receives signed by a key holder pass.
    assert_eq!(passes(&s, &client_frame(KEY, &arm())), 1);
    // Raw COMMAND_ACK frames are signed too.
    let ack = OutMsg::Ack {
        command: 400,
        result: 0,
        target_system: 255,
        target_component: 190,
    };
    let signed_ack = s.sign(encode(gcs(), &ack));
    let mut r = MavlinkReader::new(&signed_ack[..]);
    assert!(r.read_any_message_signed::<MavMessage>(Some(&data)).is_ok());
}

#[test]
fn without_a_key_everything_passes_and_nothing_is_signed() {
    let s = LinkSigning::disabled();
    assert!(!s.is_active());
    assert_eq!(passes(&s, &unsigned(&arm())), 1);
    assert_eq!(passes(&s, &client_frame([9; 32], &arm())), 1);
    let f = unsigned(&arm());
    assert_eq!(s.sign(f.clone()), f);
}

#[test]
fn wrong_key_and_unsigned_are_dropped_and_counted() {
    let s = LinkSigning::new(Some(KEY), None);
    assert_eq!(passes(&s, &client_frame([8; 32], &arm())), 0);
    assert_eq!(passes(&s, &unsigned(&arm())), 0);
    let mut v1 = Vec::new();
    ::mavlink::write_v1_msg(&mut v1, gcs(), &arm()).unwrap();
    assert_eq!(passes(&s, &v1), 0);
    // A tampered payload breaks the signature even with a recomputed CRC.
    let mut t = client_frame(KEY, &arm());
    t[10] ^= 1;
    let n = t.len() - 13;
    let crc = ::mavlink::calculate_crc(&t[1..n - 2], COMMAND_LONG_DATA::EXTRA_CRC);
    t[n - 2..n].copy_from_slice(&crc.to_le_bytes());
    assert_eq!(passes(&s, &t), 0);
    let [unsigned_dropped, bad, replayed, accepted, _] = s.stats.snapshot();
    assert_eq!((unsigned_dropped, bad, replayed, accepted), (2, 2, 0, 0));
}

#[test]
fn replayed_frame_is_dropped() {
    let s = LinkSigning::new(Some(KEY), None);
    // One client, so that its timestamps increase (+1 per frame) even within one 10 us tick.
    let client = SigningData::from_config(SigningConfig::new(KEY, 3, true, false));
    let frame = || {
        let mut v = Vec::new();
        ::mavlink::write_v2_msg_signed(&mut v, gcs(), &arm(), Some(&client)).unwrap();
        v
    };
    let f = frame();
    assert_eq!(passes(&s, &f), 1);
    assert_eq!(passes(&s, &f), 0, "same timestamp again");
    // An older timestamp on the same stream (rebuilt and re-signed by a key holder).
    let mut raw = MAVLinkV2MessageRaw::new();
    raw.serialize_message_for_signing(gcs(), &arm());
    *raw.signature_link_id_mut() = 3;
    let old = (MAVLinkV2MessageRaw::from_bytes_unparsed({
        let mut b = [0u8; ::mavlink::consts::MAX_FRAME_SIZE];
        b[..f.len()].copy_from_slice(&f);
        b
    })
    .signature_timestamp()
        - 100)
        .to_le_bytes();
    raw.signature_timestamp_bytes_mut()
        .copy_from_slice(&old[..6]);
    let mut sig = [0u8; 6];
    raw.calculate_signature(&KEY, &mut sig);
    raw.signature_value_mut().copy_from_slice(&sig);
    assert_eq!(passes(&s, raw.raw_bytes()), 0);
    assert_eq!(s.stats.snapshot()[2], 2);
    // A newer frame of the same stream still passes.
    assert_eq!(passes(&s, &frame()), 1);
}

#[test]
fn new_stream_far_behind_the_stored_timestamp_is_dropped() {
    let dir = tempfile::tempdir().unwrap();
    let store = KeyStore::new(dir.path().to_path_buf());
    // A stored timestamp one hour ahead of the clock: a fresh stream signed now is > 60 s behind.
    let now = {
        let mut raw = MAVLinkV2MessageRaw::new();
        raw.as_mut_slice()[..].copy_from_slice(&[0; ::mavlink::consts::MAX_FRAME_SIZE]);
        let f = client_frame(KEY, &arm());
        raw.as_mut_slice()[..f.len()].copy_from_slice(&f);
        raw.signature_timestamp()
    };
    store
        .save(&Record {
            key: KEY,
            timestamp: now + 3600 * 100_000,
        })
        .unwrap();
    let s = LinkSigning::new(None, Some(dir.path().to_path_buf()));
    assert!(s.is_active(), "the stored key is reloaded");
    assert_eq!(passes(&s, &client_frame(KEY, &arm())), 0);
    assert_eq!(s.stats.snapshot()[2], 1);
}

#[test]
fn accepted_unsigned_exceptions_pass() {
    let s = LinkSigning::new(Some(KEY), None);
    let radio = MavMessage::RADIO_STATUS(RADIO_STATUS_DATA::default());
    assert_eq!(passes(&s, &unsigned(&radio)), 1);
    assert_eq!(s.stats.snapshot()[3], 1);
    for id in ACCEPTED_UNSIGNED {
        assert!(MavMessage::default_message_from_id(id).is_some(), "{id}");
    }
}

#[test]
fn setup_signing_installs_stores_and_only_a_signed_one_replaces_the_key() {
    let dir = tempfile::tempdir().unwrap();
    let s = LinkSigning::new(None, Some(dir.path().to_path_buf()));
    let setup = |key: [u8; 32], target| {
        MavMessage::SETUP_SIGNING(SETUP_SIGNING_DATA {
            initial_timestamp: 0,
            target_system: target,
            target_component: 1,
            secret_key: key,
        })
    };
    // A blank key while none is active: nothing to do, nothing written.
    assert!(s.observe(&InMsg::Msg(setup([0; 32], 1)), 1));
    assert!(!dir.path().join(RECORD_FILE).exists());
    // For another system: ignored.
    assert_eq!(passes(&s, &unsigned(&setup(KEY, 9))), 1);
    assert!(!s.observe(&InMsg::Msg(setup(KEY, 9)), 1));
    assert!(!s.is_active());
    // Without a key, the first SETUP_SIGNING sets it.
    assert!(s.observe(&InMsg::Msg(setup(KEY, 1)), 1));
    assert!(s.is_active());
    let stored = KeyStore::new(dir.path().to_path_buf()).load().unwrap();
    assert_eq!(stored.key, KEY);
    use std::os::unix::fs::PermissionsExt;
    let mode = std::fs::metadata(dir.path().join(RECORD_FILE))
        .unwrap()
        .permissions()
        .mode();
    assert_eq!(mode & 0o777, 0o600);
    // Now an unsigned SETUP_SIGNING never reaches `observe`.
    assert_eq!(passes(&s, &unsigned(&setup([5; 32], 1))), 0);
    // A signed blank one turns signing off, and that is stored.
    assert_eq!(passes(&s, &client_frame(KEY, &setup([0; 32], 1))), 1);
    assert!(s.observe(&InMsg::Msg(setup([0; 32], 1)), 1));
    assert!(!s.is_active());
    let again = LinkSigning::new(None, Some(dir.path().to_path_buf()));
    assert!(!again.is_active());
}

#[test]
fn key_file_parsing() {
    let raw: Vec<u8> = (1..=32).collect();
    assert_eq!(parse_key(&raw).unwrap().to_vec(), raw);
    let hex: String = raw.iter().map(|b| format!("{b:02X}")).collect();
    assert_eq!(
        parse_key(format!("{hex}\n").as_bytes()).unwrap().to_vec(),
        raw
    );
    assert_eq!(
        parse_key(hex.to_lowercase().as_bytes()).unwrap().to_vec(),
        raw
    );
    assert!(matches!(parse_key(&raw[..31]), Err(KeyError::Length(31))));
    assert!(matches!(parse_key(&[1; 33]), Err(KeyError::Length(33))));
    assert!(matches!(parse_key(b""), Err(KeyError::Length(0))));
    let mut bad = hex.clone().into_bytes();
    bad[5] = b'g';
    assert!(matches!(parse_key(&bad), Err(KeyError::Hex(5))));
    assert!(matches!(parse_key(&[0; 32]), Err(KeyError::Blank)));
    assert!(matches!(parse_key(&[b'0'; 64]), Err(KeyError::Blank)));
    assert!(parse_key(&KeyError::Length(1).to_string().into_bytes()).is_err());
}

#[test]
fn store_round_trip_and_corrupt_record_renamed_aside() {
    let dir = tempfile::tempdir().unwrap();
    let sub = dir.path().join("0");
    let store = KeyStore::new(sub.clone());
    assert_eq!(store.load(), None, "missing is not an error");
    let r = Record {
        key: KEY,
        timestamp: 123_456_789,
    };
    store.save(&r).unwrap();
    assert_eq!(store.load(), Some(r));
    store.save(&Record { timestamp: 5, ..r }).unwrap();
    assert_eq!(store.load().unwrap().timestamp, 5);
    assert!(!sub.join(format!("{RECORD_FILE}.tmp")).exists());
    // Flip one byte: the CRC catches it; the file is moved aside and never used.
    let path = sub.join(RECORD_FILE);
    let mut b = std::fs::read(&path).unwrap();
    b[20] ^= 0x40;
    std::fs::write(&path, &b).unwrap();
    assert_eq!(store.load(), None);
    assert!(!path.exists());
    let aside: Vec<_> = std::fs::read_dir(&sub)
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().contains(".corrupt-"))
        .collect();
    assert_eq!(aside.len(), 1);
    // Truncated garbage too; and the vehicle starts unsigned rather than crash.
    std::fs::write(&path, b"xx").unwrap();
    let s = LinkSigning::new(None, Some(sub.clone()));
    assert!(!s.is_active());
}

#[test]
fn timestamp_survives_a_restart() {
    let dir = tempfile::tempdir().unwrap();
    let s = LinkSigning::new(Some(KEY), Some(dir.path().to_path_buf()));
    let f = s.sign(unsigned(&arm()));
    s.persist();
    let stored = KeyStore::new(dir.path().to_path_buf()).load().unwrap();
    let mut raw = MAVLinkV2MessageRaw::new();
    raw.as_mut_slice()[..f.len()].copy_from_slice(&f);
    assert!(stored.timestamp >= raw.signature_timestamp());
    assert_eq!(stored.key, KEY);
    // After a restart the first frame we send is newer than anything sent before it.
    let s2 = LinkSigning::new(None, Some(dir.path().to_path_buf()));
    let g = s2.sign(unsigned(&arm()));
    let mut raw2 = MAVLinkV2MessageRaw::new();
    raw2.as_mut_slice()[..g.len()].copy_from_slice(&g);
    assert!(raw2.signature_timestamp() > raw.signature_timestamp());
}
