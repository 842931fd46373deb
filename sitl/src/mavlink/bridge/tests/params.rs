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
    // `_HASH_CHECK` first (index -1 = 65535), then every parameter.
    if values.len() < n + 1 {
        values.extend(tick(&mut r, 0.001));
    }
    assert_eq!(values.len(), n + 1);
    let (_, hash) = values.remove(0);
    assert_eq!(params::char16(&hash.param_id), params::HASH_CHECK);
    assert_eq!(hash.param_index, u16::MAX);
    assert_eq!(hash.param_type, MavParamType::MAV_PARAM_TYPE_UINT32);
    assert_eq!(
        hash.param_value.to_bits(),
        params::param_hash(r.vehicle.params(), &r.bridge.sim_params)
    );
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
    while values.len() < TOTAL_PARAM_COUNT + 1 {
        let v = tick(&mut r, 0.001);
        assert!(!v.is_empty());
        values.extend(v);
    }
    assert_eq!(values[0].1.param_index, u16::MAX, "_HASH_CHECK first");
    assert_eq!(values[1].1.param_index, 0);
    assert_eq!(values.len(), TOTAL_PARAM_COUNT + 1);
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
    assert_eq!(
        due.iter().map(|d| d.1).collect::<Vec<_>>(),
        vec![params::HASH_SLOT, 0, 1]
    );
    s.room = usize::MAX;
    while s.active() > 0 {
        s.due(3.0 + due.len() as f64, &mut due);
    }
    assert_eq!(due.len(), TOTAL_PARAM_COUNT + 1);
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
            MavSeverity::MAV_SEVERITY_INFO,
            "[pm] unknown param: NO_SUCH_PARAM".to_string()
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

#[test]
fn param_hash_is_px4s_crc_over_sorted_names_and_values() {
    let mut r = Rig::new();
    let hash = |r: &Rig| params::param_hash(r.vehicle.params(), &r.bridge.sim_params);
    let h0 = hash(&r);
    // Independent reference over the PARAM_VALUEs a client receives (QGC's cache): bitwise CRC-32
    // (reflected 0xEDB88320, no pre/post inversion) over name bytes + the 4 value bytes, in
    // byte order of the names.
    let mut entries: Vec<(String, [u8; 4])> = (0..TOTAL_PARAM_COUNT)
        .map(
            |i| match params::param_value(r.vehicle.params(), &r.bridge.sim_params, i) {
                Some(MavMessage::PARAM_VALUE(p)) => {
                    (params::char16(&p.param_id), p.param_value.to_le_bytes())
                }
                other => panic!("{i}: {other:?}"),
            },
        )
        .collect();
    entries.sort();
    let feed = |crc: &mut u32, bytes: &[u8]| {
        for b in bytes {
            *crc ^= u32::from(*b);
            for _ in 0..8 {
                *crc = if *crc & 1 != 0 {
                    (*crc >> 1) ^ 0xEDB8_8320
                } else {
                    *crc >> 1
                };
            }
        }
    };
    let mut crc = 0u32;
    for (name, bytes) in &entries {
        feed(&mut crc, name.as_bytes());
        feed(&mut crc, bytes);
    }
    assert_eq!(h0, crc);
    // A changed value changes the hash.
    param_set(
        &mut r,
        "MIS_TAKEOFF_ALT",
        7.0,
        MavParamType::MAV_PARAM_TYPE_REAL32,
    );
    assert_ne!(hash(&r), h0);
}

#[test]
fn hash_check_read_answers_and_hash_check_set_stops_the_list() {
    let mut r = Rig::new();
    let out = r.send(InMsg::Msg(MavMessage::PARAM_REQUEST_READ(
        PARAM_REQUEST_READ_DATA {
            param_index: -1,
            target_system: 1,
            target_component: 1,
            param_id: params::HASH_CHECK.into(),
        },
    )));
    let v = param_values(&out);
    assert_eq!(v.len(), 1);
    assert_eq!(v[0].1.param_index, u16::MAX);
    // A list, then PARAM_SET _HASH_CHECK (QGC's cache matched): the stream stops.
    request_list(&mut r);
    assert!(!tick(&mut r, 0.002).is_empty());
    let out = param_set(
        &mut r,
        params::HASH_CHECK,
        0.0,
        MavParamType::MAV_PARAM_TYPE_UINT32,
    );
    assert!(param_values(&out).is_empty() && texts(&out).is_empty());
    assert_eq!(r.bridge.param_streams.active(), 0);
    assert!(tick(&mut r, 0.01).is_empty());
}

#[test]
fn unknown_reads_get_what_px4_sends() {
    let mut r = Rig::new();
    let read = |r: &mut Rig, index: i16, name: &str| {
        r.send(InMsg::Msg(MavMessage::PARAM_REQUEST_READ(
            PARAM_REQUEST_READ_DATA {
                param_index: index,
                target_system: 1,
                target_component: 1,
                param_id: name.into(),
            },
        )))
    };
    // By name: nothing at all.
    assert!(read(&mut r, -1, "NO_SUCH_PARAM").is_empty());
    // By index out of range: an INFO STATUSTEXT.
    let out = read(&mut r, 30000, "");
    assert!(param_values(&out).is_empty());
    assert_eq!(
        texts(&out),
        vec![(
            MavSeverity::MAV_SEVERITY_INFO,
            "[pm] unknown param ID: 30000".to_string()
        )]
    );
}
