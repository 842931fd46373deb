//! Telemetry through the bridge: default rates and SET_MESSAGE_INTERVAL.

use super::{acks, Rig, ACCEPTED, FAILED};
use crate::mavlink::telemetry;
use crate::mavlink::wire::{Dest, OutMsg};
use ::mavlink::dialects::common::{MavCmd, MavMessage};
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
        if id == 65 || id == 250 || id == 251 || id == 360 {
            continue; // RC_CHANNELS: only while RC input is fresh; the estimate: estimator off
        }
        expect(id, 1.0 / hz);
    }
    assert_eq!(c.get(&0), Some(&10));
    assert_eq!(c.get(&30), Some(&150));
    // Only the default streams: RC_CHANNELS needs RC input, the estimate (DEBUG_VECT 250,
    // NAMED_VALUE_FLOAT 251) the estimator (OCT_EST_EN 0 here), ORBIT_EXECUTION_STATUS (360)
    // Orbit mode.
    assert_eq!(c.len(), telemetry::sets::NORMAL.len() - 4);
    assert!(!c.contains_key(&250) && !c.contains_key(&251) && !c.contains_key(&360));
}

#[test]
fn the_estimate_goes_out_at_10_hz_on_the_api_link_while_the_estimator_runs() {
    let mut r = Rig::new();
    r.vehicle
        .set_param("OCT_EST_EN", 1.0, firmware::params::ParamType::I32)
        .unwrap();
    r.step();
    let mut names = std::collections::HashMap::<String, usize>::new();
    for _ in 0..10_000 {
        r.now_s += 0.001;
        let snap = r.extra.snapshot(r.now_s, &r.state, &r.vehicle);
        r.bridge.telemetry(&snap);
        for o in r.bridge.out.drain(..) {
            let name = match &o.msg {
                OutMsg::Msg(MavMessage::DEBUG_VECT(d)) if o.dest == Dest::Endpoint(1) => {
                    assert!(d.x.is_finite() && d.y.is_finite() && d.z.is_finite());
                    d.name.to_str().unwrap_or_default().to_string()
                }
                OutMsg::Msg(MavMessage::NAMED_VALUE_FLOAT(n)) if o.dest == Dest::Endpoint(1) => {
                    // At rest the estimate is the nominal mass.
                    assert!((n.value - 1.5).abs() < 0.05, "{}", n.value);
                    n.name.to_str().unwrap_or_default().to_string()
                }
                _ => continue,
            };
            *names.entry(name).or_default() += 1;
        }
    }
    for n in [
        telemetry::EST_FORCE_NAME,
        telemetry::EST_TORQUE_NAME,
        telemetry::EST_MASS_NAME,
    ] {
        let k = names.get(n).copied().unwrap_or(0);
        assert!((99..=101).contains(&k), "{n}: {k} in 10 s");
    }
    assert_eq!(names.len(), 3, "{names:?}");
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
    // A message that cannot be streamed: FAILED, as PX4.
    let out = r.command(interval, [9999.0, 1000.0, 0.0, 0.0, 0.0, 0.0, 0.0], 0);
    assert_eq!(acks(&out), vec![(511, FAILED)]);
}
