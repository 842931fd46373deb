//! Telemetry through the bridge: default rates and SET_MESSAGE_INTERVAL.

use super::{acks, Rig, ACCEPTED, DENIED, FAILED};
use crate::mavlink::telemetry;
use crate::mavlink::wire::{Dest, OutMsg};
use ::mavlink::dialects::common::MavCmd;
use std::collections::HashMap;

/// Per link (GCS 0, API 1), count each message id the bridge streams over `seconds` at 1 kHz.
pub(super) fn streams(r: &mut Rig, seconds: f64) -> [HashMap<u32, usize>; 2] {
    use ::mavlink::Message;
    let mut counts = [HashMap::new(), HashMap::new()];
    let start = r.now_s;
    let ticks = (seconds * 1000.0).round() as u64;
    for k in 1..=ticks {
        r.now_s = start + k as f64 * 1e-3;
        let snap = r.extra.snapshot(r.now_s, &r.state, &r.vehicle);
        r.bridge.telemetry(&snap);
        for o in r.bridge.out.drain(..) {
            let Dest::Endpoint(link) = o.dest else {
                panic!("telemetry to {:?}", o.dest)
            };
            if let OutMsg::Msg(m) = o.msg {
                *counts[link].entry(m.message_id()).or_insert(0) += 1;
            }
        }
    }
    counts
}

/// Count each message id the bridge streams to the GCS link over `seconds` at 1 kHz.
fn stream(r: &mut Rig, seconds: f64) -> HashMap<u32, usize> {
    let [gcs, _] = streams(r, seconds);
    gcs
}

#[test]
fn telemetry_follows_the_default_rates() {
    let mut r = Rig::new();
    r.step(); // home set: HOME_POSITION is streamed too
    let c = stream(&mut r, 10.0);
    let expect = |id: u32, interval_s: f64| {
        let n = c.get(&id).copied().unwrap_or(0) as f64;
        let want = 10.0 / interval_s;
        assert!(
            (n - want).abs() <= 1.0,
            "id {id}: {n} messages, want {want}"
        );
    };
    // PX4's "Normal" set on the GCS link (telemetry::sets::NORMAL).
    for (id, hz) in telemetry::sets::NORMAL {
        if id == 65 {
            continue; // RC_CHANNELS: only while RC input is fresh
        }
        expect(id, 1.0 / hz);
    }
    assert_eq!(c.get(&0), Some(&10));
    assert_eq!(c.get(&30), Some(&150));
    // Only the default streams (RC_CHANNELS needs RC input).
    assert_eq!(c.len(), telemetry::sets::NORMAL.len() - 1);
}

#[test]
fn set_message_interval_changes_the_rate() {
    let mut r = Rig::new();
    let interval = MavCmd::MAV_CMD_SET_MESSAGE_INTERVAL;
    // ATTITUDE at 10 Hz (100 000 us).
    let out = r.command(interval, [30.0, 100_000.0, 0.0, 0.0, 0.0, 0.0, 0.0], 0);
    assert_eq!(acks(&out), vec![(511, ACCEPTED)]);
    let c = stream(&mut r, 10.0);
    assert!((c[&30] as i64 - 100).abs() <= 1, "{}", c[&30]);
    // -1 stops it.
    r.command(interval, [30.0, -1.0, 0.0, 0.0, 0.0, 0.0, 0.0], 0);
    assert_eq!(stream(&mut r, 2.0).get(&30), None);
    // 0 restores the default (15 Hz, PX4 Normal).
    r.command(interval, [30.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0], 0);
    let c = stream(&mut r, 2.0);
    assert!((c[&30] as i64 - 30).abs() <= 1, "{}", c[&30]);
    // HEARTBEAT's interval is refused (FAILED, as PX4), whatever the value.
    for iv in [-1.0, 0.0, 2e6] {
        let out = r.command(interval, [0.0, iv, 0.0, 0.0, 0.0, 0.0, 0.0], 0);
        assert_eq!(acks(&out), vec![(511, FAILED)], "{iv}");
    }
    assert_eq!(stream(&mut r, 3.0).get(&0), Some(&3));
    // A message that cannot be streamed is denied.
    let out = r.command(interval, [9999.0, 1000.0, 0.0, 0.0, 0.0, 0.0, 0.0], 0);
    assert_eq!(acks(&out), vec![(511, DENIED)]);
}
