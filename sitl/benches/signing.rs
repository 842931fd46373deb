//! Cost of MAVLink 2 signing per frame (docs/security-signing.md): encode + sign of one outbound
//! ATTITUDE, and decode of one inbound signed COMMAND_LONG with the signature check, against the
//! same without a key.
use criterion::{black_box, criterion_group, criterion_main, Criterion};
use mavlink::dialects::common::{MavCmd, MavMessage, ATTITUDE_DATA, COMMAND_LONG_DATA};
use mavlink::{MavHeader, SigningConfig, SigningData};
use sitl::mavlink::signing::LinkSigning;
use sitl::mavlink::transport::{decode_datagram_signed, encode};
use sitl::mavlink::wire::OutMsg;

const KEY: [u8; 32] = [7; 32];

fn bench_signing(c: &mut Criterion) {
    let header = MavHeader {
        system_id: 1,
        component_id: 1,
        sequence: 0,
    };
    let att = OutMsg::Msg(MavMessage::ATTITUDE(ATTITUDE_DATA::default()));
    let keyed = LinkSigning::new(Some(KEY), None);
    let open = LinkSigning::disabled();
    c.bench_function("encode_attitude_unsigned", |b| {
        b.iter(|| black_box(open.sign(encode(black_box(header), &att))))
    });
    c.bench_function("encode_attitude_signed", |b| {
        b.iter(|| black_box(keyed.sign(encode(black_box(header), &att))))
    });

    let cmd = MavMessage::COMMAND_LONG(COMMAND_LONG_DATA {
        command: MavCmd::MAV_CMD_COMPONENT_ARM_DISARM,
        target_system: 1,
        target_component: 1,
        ..Default::default()
    });
    let gcs = MavHeader {
        system_id: 255,
        component_id: 190,
        sequence: 0,
    };
    let unsigned = encode(gcs, &OutMsg::Msg(cmd.clone()));
    c.bench_function("decode_command_long_no_key", |b| {
        b.iter(|| black_box(decode_datagram_signed(black_box(&unsigned), Some(&open))))
    });
    // A fresh receiver: the sender above signed millions of frames, +1 timestamp each, which put
    // its local timestamp minutes ahead of the clock, so a new stream stamped "now" would be
    // refused as more than 60 s old (the spec's rule; real links send ~1e3 frames/s, not 1e6).
    let keyed = LinkSigning::new(Some(KEY), None);
    // Every iteration needs a fresh timestamp, or the replay rule drops the frame: sign a batch.
    let client = SigningData::from_config(SigningConfig::new(KEY, 1, true, false));
    c.bench_function("decode_command_long_signed_verified", |b| {
        b.iter_batched(
            || {
                let mut v = Vec::new();
                let _ = mavlink::write_v2_msg_signed(&mut v, gcs, &cmd, Some(&client));
                v
            },
            |frame| {
                let (f, _) = decode_datagram_signed(&frame, Some(&keyed));
                assert_eq!(f.len(), 1);
            },
            criterion::BatchSize::SmallInput,
        )
    });
    let wrong = {
        let other = SigningData::from_config(SigningConfig::new([8; 32], 1, true, false));
        let mut v = Vec::new();
        let _ = mavlink::write_v2_msg_signed(&mut v, gcs, &cmd, Some(&other));
        v
    };
    c.bench_function("decode_command_long_wrong_key_dropped", |b| {
        b.iter(|| black_box(decode_datagram_signed(black_box(&wrong), Some(&keyed))))
    });
}

criterion_group!(benches, bench_signing);
criterion_main!(benches);
