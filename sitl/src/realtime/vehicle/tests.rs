//! The SITL vehicle ticked without sockets: MAVLink in through the bridge, plant motion out.

use super::*;
use crate::mavlink::wire::{Dest, InMsg, OutMsg};
use ::mavlink::dialects::common::{
    MavAutopilot, MavCmd, MavMessage, MavResult, MavType, COMMAND_LONG_DATA, HEARTBEAT_DATA,
};
use ::mavlink::MavHeader;
use firmware::commander::FlightMode;

const DT_S: f64 = 0.001;

fn spec() -> VehicleSpec {
    VehicleSpec {
        vehicle: VehicleDescription::from_airframe("quad-x").unwrap(),
        system_id: 1,
        params: Params::new(),
        core: Scalar::F64,
    }
}

fn from_gcs(msg: MavMessage) -> Inbound {
    Inbound {
        endpoint: 1,
        peer: ([127, 0, 0, 1], 14540).into(),
        header: MavHeader {
            system_id: 245,
            component_id: 190,
            sequence: 0,
        },
        msg: InMsg::Msg(msg),
    }
}

fn gcs_heartbeat() -> Inbound {
    from_gcs(MavMessage::HEARTBEAT(HEARTBEAT_DATA {
        mavtype: MavType::MAV_TYPE_GCS,
        autopilot: MavAutopilot::MAV_AUTOPILOT_INVALID,
        ..Default::default()
    }))
}

fn command(command: MavCmd, param1: f32, param7: f32) -> Inbound {
    from_gcs(MavMessage::COMMAND_LONG(COMMAND_LONG_DATA {
        param1,
        param7,
        command,
        target_system: 1,
        target_component: 1,
        ..Default::default()
    }))
}

#[test]
fn sys_id_parameter_follows_the_spec() {
    let mut s = spec();
    s.system_id = 7;
    let v = SimVehicle::new(&s, GeoOrigin::PX4_DEFAULT).unwrap();
    let id = firmware::params::Params::index_of("MAV_SYS_ID").unwrap();
    assert_eq!(v.vehicle().params().get(id), Some(7.0));
    assert_eq!(v.bridge().system_id, 7);
    // On the ground, the estimate is at z = 0 (gear height removed).
    assert!(v.estimate().pos_ned_m.z.abs() < 1e-12);
}

#[test]
fn arm_and_takeoff_through_the_bridge_climb_to_mis_takeoff_alt() {
    arm_and_takeoff_on(Scalar::F64);
}

/// The same flight on the f32 core (`--core f32`): the bridge, the commander and the controller
/// of the single-precision core fly the f64 plant to the same altitude and hold it.
#[test]
fn the_f32_core_arms_takes_off_and_holds_through_the_bridge() {
    arm_and_takeoff_on(Scalar::F32);
}

fn arm_and_takeoff_on(core: Scalar) {
    let mut v = SimVehicle::new(&VehicleSpec { core, ..spec() }, GeoOrigin::PX4_DEFAULT).unwrap();
    assert_eq!(v.vehicle().scalar(), core);
    let target = v.vehicle().params().mis_takeoff_alt_m();
    assert!(target > 1.0);
    let mut acks = Vec::new();
    let mut heartbeats = 0;
    let mut reached_s = None;
    let mut max_alt: f64 = 0.0;
    for k in 1..=20_000u32 {
        let now_s = f64::from(k) * DT_S;
        let mut inbound = Vec::new();
        if k % 1000 == 1 {
            inbound.push(gcs_heartbeat());
        }
        if k == 1000 {
            inbound.push(command(MavCmd::MAV_CMD_COMPONENT_ARM_DISARM, 1.0, 0.0));
        }
        if k == 1100 {
            // p7 NaN: climb to MIS_TAKEOFF_ALT.
            inbound.push(command(MavCmd::MAV_CMD_NAV_TAKEOFF, 0.0, f32::NAN));
        }
        v.tick(now_s, DT_S, inbound);
        for o in v.drain_outbound() {
            match o.msg {
                OutMsg::Ack {
                    command, result, ..
                } => acks.push((command, result)),
                // One schedule per link: count the GCS link's.
                OutMsg::Msg(MavMessage::HEARTBEAT(_)) if o.dest == Dest::Endpoint(0) => {
                    heartbeats += 1
                }
                OutMsg::Msg(_) => {}
            }
        }
        let alt = -v.estimate().pos_ned_m.z;
        max_alt = max_alt.max(alt);
        if reached_s.is_none() && (alt - target).abs() < 0.1 {
            reached_s = Some(now_s);
        }
    }
    let accepted = MavResult::MAV_RESULT_ACCEPTED as u8;
    assert_eq!(acks, vec![(400, accepted), (22, accepted)]);
    // 1 Hz heartbeats over 20 s.
    assert!((19..=21).contains(&heartbeats), "{heartbeats}");
    let reached_s = reached_s.expect("never reached the takeoff altitude");
    assert!(reached_s < 10.0, "reached after {reached_s} s");
    // It holds there: no large overshoot, and at the end within 0.2 m.
    let alt = -v.estimate().pos_ned_m.z;
    assert!((alt - target).abs() < 0.2, "{alt} vs {target}");
    assert!(max_alt < target + 0.5, "overshoot to {max_alt}");
    assert!(v.vehicle().commander().armed());
    assert_eq!(v.vehicle().commander().mode(), FlightMode::Hold);
    // The plant itself moved (not only the estimate): gear height below the centre of mass.
    let plant_z = v.plant().state().pos_ned_m.z;
    assert!((plant_z + v.plant().params().landing_gear_height_m + alt).abs() < 1e-9);
}

thread_local! {
    /// Test-only: `tick` panics while handling a message from this MAVLink system id.
    static PANIC_ON_SYSID: std::cell::Cell<Option<u32>> = const { std::cell::Cell::new(None) };
}

/// Called by `tick` before each message in test builds: a stand-in for a handler bug.
pub(super) fn panic_hook(inb: &Inbound) {
    if PANIC_ON_SYSID.with(|c| c.get()) == Some(inb.header.system_id) {
        panic!("test handler bug on system {}", inb.header.system_id);
    }
}

#[test]
fn a_panicking_handler_is_counted_and_the_tick_goes_on() {
    let mut v = SimVehicle::new(&spec(), GeoOrigin::PX4_DEFAULT).unwrap();
    PANIC_ON_SYSID.with(|c| c.set(Some(66)));
    let mut bad = gcs_heartbeat();
    bad.header.system_id = 66;
    // The poisoned message sits between two good ones in the same tick.
    v.tick(
        DT_S,
        DT_S,
        [
            gcs_heartbeat(),
            bad,
            command(MavCmd::MAV_CMD_COMPONENT_ARM_DISARM, 1.0, 0.0),
        ],
    );
    PANIC_ON_SYSID.with(|c| c.set(None));
    assert_eq!(v.handler_panics(), 1);
    // The message after the panicking one was handled: the arm command got an ACK.
    let acks: Vec<_> = v
        .drain_outbound()
        .filter_map(|o| match o.msg {
            OutMsg::Ack {
                command, result, ..
            } => Some((command, result)),
            _ => None,
        })
        .collect();
    assert_eq!(acks.len(), 1, "{acks:?}");
    assert_eq!(acks[0].0, MavCmd::MAV_CMD_COMPONENT_ARM_DISARM as u16);
    // And the vehicle keeps ticking.
    for i in 2..100 {
        v.tick(f64::from(i) * DT_S, DT_S, []);
    }
    assert_eq!(v.handler_panics(), 1);
}

#[test]
fn sim_parameters_and_injected_failures_reach_the_plant_and_the_battery_reading() {
    use crate::mavlink::bridge::sim_params::SimParamId;
    use crate::physics::plant::RotorFault;
    let mut v = SimVehicle::new(&spec(), GeoOrigin::PX4_DEFAULT).unwrap();
    v.tick(DT_S, DT_S, [gcs_heartbeat()]);
    assert_eq!(v.plant().disturbance().payload_kg, 0.0);
    // The bridge takes the sets; the plant gets them at the next tick.
    let b = v.bridge_mut();
    b.sim_params.set_id(SimParamId::PayloadKg, 0.3).unwrap();
    b.sim_params.set_id(SimParamId::WindN, 4.0).unwrap();
    b.sim_params.set_id(SimParamId::FailureEn, 1.0).unwrap();
    v.tick(2.0 * DT_S, DT_S, []);
    let d = v.plant().disturbance();
    assert_eq!(d.payload_kg, 0.3_f32 as f64);
    assert_eq!(d.wind_ned_m_s.x, 4.0);
    assert_eq!(d.gust_seed, 1, "gusts seeded with the system id");
    // Motor 3 OFF and the battery OFF through MAV_CMD_INJECT_FAILURE.
    let inject = |p1: f32, p2: f32, p3: f32| {
        from_gcs(MavMessage::COMMAND_LONG(COMMAND_LONG_DATA {
            param1: p1,
            param2: p2,
            param3: p3,
            command: MavCmd::MAV_CMD_INJECT_FAILURE,
            target_system: 1,
            target_component: 1,
            ..Default::default()
        }))
    };
    v.tick(
        3.0 * DT_S,
        DT_S,
        [inject(101.0, 1.0, 3.0), inject(100.0, 1.0, 0.0)],
    );
    assert_eq!(v.plant().rotor_faults()[2], RotorFault::Off);
    assert_eq!(v.plant().rotor_faults()[0], RotorFault::Healthy);
    assert_eq!(v.sensors().battery_remaining, Some(0.0));
    assert_eq!(v.extra().battery.remaining(), 0.0);
    assert!(v.battery.remaining() > 0.99, "the pack itself is untouched");
    // ESC telemetry is the plant's true rotor speeds.
    assert_eq!(
        v.sensors().rotor_speed_rad_s,
        Some(v.plant().rotor_speeds_rad_s())
    );
    // OK restores both.
    v.tick(
        4.0 * DT_S,
        DT_S,
        [inject(101.0, 0.0, 0.0), inject(100.0, 0.0, 0.0)],
    );
    assert_eq!(v.plant().rotor_faults()[2], RotorFault::Healthy);
    assert!(v.sensors().battery_remaining.unwrap() > 0.99);
    // A value in the table's range that the plant refuses (6 kg on a 0.5 kg plant: over 10x its
    // mass; no preset is that light) is put back and the plant keeps the previous disturbance.
    let mut light = spec();
    light.vehicle.plant.mass_kg = 0.5;
    let mut w = SimVehicle::new(&light, GeoOrigin::PX4_DEFAULT).unwrap();
    w.bridge_mut()
        .sim_params
        .set_id(SimParamId::PayloadKg, 6.0)
        .unwrap();
    w.tick(DT_S, DT_S, []);
    assert_eq!(w.plant().disturbance().payload_kg, 0.0);
    assert_eq!(w.bridge().sim_params.payload_kg(), 0.0, "put back");
}

/// A vehicle on its EKF (EKF2_EN 1) with the default PX4-like sensor noise, ticked `n` ms
/// without messages; its estimate and estimator status.
fn ekf_run(
    n: usize,
) -> (
    firmware::state::VehicleState,
    firmware::estimation::EstimatorStatus,
) {
    let mut s = spec();
    s.params.set("EKF2_EN", 1.0, ParamType::I32).unwrap();
    let mut v = SimVehicle::new(&s, GeoOrigin::PX4_DEFAULT).unwrap();
    for k in 1..=n {
        v.tick(k as f64 * DT_S, DT_S, std::iter::empty());
    }
    (v.vehicle().estimate(), v.vehicle().estimator_status())
}

#[test]
fn same_seed_gives_bit_identical_estimator_output_with_sensors_on() {
    let (a, sa) = ekf_run(3000);
    let (b, sb) = ekf_run(3000);
    assert_eq!(a, b);
    assert_eq!(sa, sb);
    // The sensors are noisy and the estimate is not the truth (z = 0 at rest), but close.
    assert_ne!(a.pos_ned_m.z, 0.0);
    assert!(a.pos_ned_m.norm() < 1.0, "{}", a.pos_ned_m);
}
