//! The parameter protocol through the bridge.

use super::{param_values, texts, Rig};
use crate::mavlink::bridge::params;
use crate::mavlink::bridge::sim_params::TOTAL_PARAM_COUNT;
use crate::mavlink::wire::{Dest, InMsg, Outbound};
use ::mavlink::dialects::common::{
    MavMessage, MavParamType, MavSeverity, PARAM_REQUEST_LIST_DATA, PARAM_REQUEST_READ_DATA,
    PARAM_SET_DATA, PARAM_VALUE_DATA,
};
use firmware::params::Params;

fn request_list(r: &mut Rig) -> Vec<Outbound> {
    r.send(InMsg::Msg(MavMessage::PARAM_REQUEST_LIST(
        PARAM_REQUEST_LIST_DATA {
            target_system: 1,
            target_component: 1,
        },
    )))
}

/// One tick of `dt_s` (s): the bridge's per-tick pass; the PARAM_VALUEs it queued.
fn tick(r: &mut Rig, dt_s: f64) -> Vec<(Dest, PARAM_VALUE_DATA)> {
    r.now_s += dt_s;
    let snap = r.extra.snapshot(r.now_s, &r.state, &r.vehicle);
    r.bridge.telemetry(&snap);
    let out: Vec<Outbound> = r.bridge.out.drain(..).collect();
    param_values(&out)
}

#[test]
fn param_request_list_streams_every_parameter_with_consecutive_indices() {
    let mut r = Rig::new();
    // Nothing at once: the list is streamed by the per-tick pass.
    assert!(param_values(&request_list(&mut r)).is_empty());
    let n = TOTAL_PARAM_COUNT;
    assert!(n > 10);
    let mut values = Vec::new();
    for _ in 0..1000 {
        let v = tick(&mut r, 0.001);
        // 1 ms at 2000/s: at most 2 (plus the one credit a new stream starts with).
        assert!(v.len() <= 3, "{} in one tick", v.len());
        values.extend(v);
        if values.len() >= n {
            break;
        }
    }
    assert_eq!(values.len(), n);
    for (i, (dest, p)) in values.iter().enumerate() {
        assert_eq!(usize::from(p.param_index), i);
        assert_eq!(usize::from(p.param_count), n);
        assert_eq!(*dest, Dest::Peer(0, ([127, 0, 0, 1], 14550).into()));
    }
    let names: Vec<String> = values
        .iter()
        .map(|(_, p)| params::char16(&p.param_id))
        .collect();
    assert!(names.iter().any(|n| n == "MIS_TAKEOFF_ALT"));
    // Finished: nothing more, no stream left.
    assert!(tick(&mut r, 1.0).is_empty());
    assert_eq!(r.bridge.param_streams.active(), 0);
}

#[test]
fn param_stream_is_bounded_per_tick_even_after_a_long_stall() {
    let mut r = Rig::new();
    request_list(&mut r);
    let v = tick(&mut r, 10.0);
    assert_eq!(v.len(), params::PARAM_STREAM_MAX_PER_TICK);
}

#[test]
fn a_repeated_request_restarts_the_list_and_never_runs_two() {
    let mut r = Rig::new();
    request_list(&mut r);
    let first = tick(&mut r, 0.005);
    assert!(first.len() > 3);
    // 4,000 more requests from the same peer (a packed flood): still one stream, from index 0.
    for _ in 0..4000 {
        request_list(&mut r);
    }
    assert_eq!(r.bridge.param_streams.active(), 1);
    assert_eq!(r.bridge.param_streams.restarted, 4000);
    let mut values = Vec::new();
    while values.len() < TOTAL_PARAM_COUNT {
        let v = tick(&mut r, 0.001);
        assert!(!v.is_empty() || values.len() == TOTAL_PARAM_COUNT);
        values.extend(v);
    }
    assert_eq!(values[0].1.param_index, 0);
    assert_eq!(values.len(), TOTAL_PARAM_COUNT);
    assert!(tick(&mut r, 1.0).is_empty());
}

#[test]
fn the_stream_waits_while_the_transport_has_no_room() {
    let mut s = params::ParamStreams::default();
    s.request(Dest::All, 0.0);
    s.room = 0;
    let mut due = Vec::new();
    s.due(1.0, &mut due);
    assert!(due.is_empty());
    s.room = 3;
    s.due(2.0, &mut due);
    assert_eq!(due.iter().map(|d| d.1).collect::<Vec<_>>(), vec![0, 1, 2]);
    s.room = usize::MAX;
    while s.active() > 0 {
        s.due(3.0 + due.len() as f64, &mut due);
    }
    assert_eq!(due.len(), TOTAL_PARAM_COUNT);
}

#[test]
fn requesters_beyond_the_stream_bound_are_ignored_and_counted() {
    let mut s = params::ParamStreams::default();
    for k in 0..(params::MAX_PARAM_STREAMS as u16 + 10) {
        s.request(Dest::Peer(0, ([127, 0, 0, 1], 1000 + k).into()), 0.0);
    }
    assert_eq!(s.active(), params::MAX_PARAM_STREAMS);
    assert_eq!(s.ignored, 10);
    // Each tick sends at most MAX_PER_TICK per stream.
    let mut due = Vec::new();
    s.due(100.0, &mut due);
    assert_eq!(
        due.len(),
        params::MAX_PARAM_STREAMS * params::PARAM_STREAM_MAX_PER_TICK
    );
}

fn param_set(r: &mut Rig, name: &str, value: f32, ty: MavParamType) -> Vec<Outbound> {
    r.send(InMsg::Msg(MavMessage::PARAM_SET(PARAM_SET_DATA {
        param_value: value,
        target_system: 1,
        target_component: 1,
        param_id: name.into(),
        param_type: ty,
    })))
}

#[test]
fn param_set_of_a_known_parameter_echoes_the_new_value_to_all() {
    let mut r = Rig::new();
    let out = param_set(
        &mut r,
        "MIS_TAKEOFF_ALT",
        5.0,
        MavParamType::MAV_PARAM_TYPE_REAL32,
    );
    let v = param_values(&out);
    assert_eq!(v.len(), 1);
    assert_eq!(v[0].0, Dest::All);
    assert_eq!(params::char16(&v[0].1.param_id), "MIS_TAKEOFF_ALT");
    assert_eq!(v[0].1.param_value, 5.0);
    assert_eq!(r.vehicle.params().mis_takeoff_alt_m(), 5.0);
    // INT32 values travel bytewise in the float.
    let bits = f32::from_bits(20);
    let out = param_set(
        &mut r,
        "COM_DL_LOSS_T",
        bits,
        MavParamType::MAV_PARAM_TYPE_INT32,
    );
    let v = param_values(&out);
    assert_eq!(v[0].1.param_value.to_bits(), 20);
    assert_eq!(v[0].1.param_type, MavParamType::MAV_PARAM_TYPE_INT32);
    // Read back by name (index -1).
    let out = r.send(InMsg::Msg(MavMessage::PARAM_REQUEST_READ(
        PARAM_REQUEST_READ_DATA {
            param_index: -1,
            target_system: 1,
            target_component: 1,
            param_id: "MIS_TAKEOFF_ALT".into(),
        },
    )));
    let v = param_values(&out);
    assert_eq!(v.len(), 1);
    assert_eq!(v[0].1.param_value, 5.0);
    assert_eq!(
        Some(usize::from(v[0].1.param_index)),
        Params::index_of("MIS_TAKEOFF_ALT")
    );
}

#[test]
fn param_set_refusals_leave_the_value_unchanged() {
    let mut r = Rig::new();
    let before = r.vehicle.params().mis_takeoff_alt_m();
    // Unknown name: a STATUSTEXT, no PARAM_VALUE.
    let out = param_set(
        &mut r,
        "NO_SUCH_PARAM",
        1.0,
        MavParamType::MAV_PARAM_TYPE_REAL32,
    );
    assert!(param_values(&out).is_empty());
    assert_eq!(
        texts(&out),
        vec![(
            MavSeverity::MAV_SEVERITY_WARNING,
            "unknown parameter NO_SUCH_PARAM".to_string()
        )]
    );
    // NaN, and out of range: STATUSTEXT + the unchanged value to the sender only.
    for bad in [f32::NAN, 1000.0] {
        let out = param_set(
            &mut r,
            "MIS_TAKEOFF_ALT",
            bad,
            MavParamType::MAV_PARAM_TYPE_REAL32,
        );
        let v = param_values(&out);
        assert_eq!(v.len(), 1, "{bad}");
        assert_eq!(v[0].0, Dest::Peer(0, ([127, 0, 0, 1], 14550).into()));
        assert_eq!(f64::from(v[0].1.param_value), before);
        assert_eq!(texts(&out).len(), 1);
        assert!(texts(&out)[0].1.starts_with("MIS_TAKEOFF_ALT: "));
        assert_eq!(r.vehicle.params().mis_takeoff_alt_m(), before);
    }
}
