//! Telemetry through the bridge: default rates and SET_MESSAGE_INTERVAL.

use super::{acks, Rig, ACCEPTED, DENIED};
use crate::mavlink::telemetry;
use crate::mavlink::wire::{Dest, OutMsg};
use ::mavlink::dialects::common::MavCmd;

/// Count each message id the bridge streams over `seconds` at 1 kHz.
fn stream(r: &mut Rig, seconds: f64) -> std::collections::HashMap<u32, usize> {
    use ::mavlink::Message;
    let mut counts = std::collections::HashMap::new();
    let start = r.now_s;
    let ticks = (seconds * 1000.0).round() as u64;
    for k in 1..=ticks {
        r.now_s = start + k as f64 * 1e-3;
        let snap = r.extra.snapshot(r.now_s, &r.state, &r.vehicle);
        r.bridge.telemetry(&snap);
        for o in r.bridge.out.drain(..) {
            assert_eq!(o.dest, Dest::All);
            if let OutMsg::Msg(m) = o.msg {
                *counts.entry(m.message_id()).or_insert(0) += 1;
            }
        }
    }
    counts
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
    expect(0, 1.0); // HEARTBEAT
    expect(1, 0.2); // SYS_STATUS
    expect(30, 0.02); // ATTITUDE
    expect(31, 0.02); // ATTITUDE_QUATERNION
    expect(32, 0.033); // LOCAL_POSITION_NED
    expect(33, 0.02); // GLOBAL_POSITION_INT
    expect(74, 0.25); // VFR_HUD
    expect(147, 1.0); // BATTERY_STATUS
    expect(242, 2.0); // HOME_POSITION
    expect(245, 0.2); // EXTENDED_SYS_STATE
    assert_eq!(c.get(&0), Some(&10));
    assert_eq!(c.get(&30), Some(&500));
    // Only the default streams.
    assert_eq!(c.len(), telemetry::DEFAULT_STREAMS.len());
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
    // 0 restores the default (50 Hz).
    r.command(interval, [30.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0], 0);
    let c = stream(&mut r, 2.0);
    assert!((c[&30] as i64 - 100).abs() <= 1, "{}", c[&30]);
    // A message that cannot be streamed is denied.
    let out = r.command(interval, [9999.0, 1000.0, 0.0, 0.0, 0.0, 0.0, 0.0], 0);
    assert_eq!(acks(&out), vec![(511, DENIED)]);
}
