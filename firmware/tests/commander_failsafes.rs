//! Commander tests: geofence, battery and data link failsafes.

use firmware::commander::*;
use firmware::params::{ParamId, Params};

mod common;
use common::commander_sim::Sim;
use common::DT;

#[test]
#[cfg(feature = "geofence")]
fn geofence_breach_holds() {
    let mut p = Params::new();
    p.set_id(ParamId::GfMaxHorDist, 10.0).unwrap();
    let mut s = Sim::with_params(p);
    s.take_off();
    s.request(Request::Reposition {
        pos_ned_m: firmware::Vec3::new(30.0, 0.0, -2.5),
        yaw_rad: None,
        speed_m_s: None,
    })
    .unwrap();
    s.run_until(20.0, |s| s.c.failsafe_active())
        .expect("breach");
    assert!(s.events().contains(&Event::GeofenceBreach));
    assert_eq!(s.c.mode(), FlightMode::Hold);
    s.run(10.0);
    let x = s.state.pos_ned_m.x;
    assert!(x > 10.0 && x < 16.0, "stopped just outside the fence: {x}");
}

#[test]
fn critical_battery_lands_when_configured() {
    let mut p = Params::new();
    p.set_id(ParamId::ComLowBatAct, 2.0).unwrap();
    let mut s = Sim::with_params(p);
    s.battery = Some(0.8);
    s.take_off();
    s.battery = Some(0.14);
    s.step();
    assert!(s.events().contains(&Event::BatteryLow));
    assert_eq!(s.c.mode(), FlightMode::Hold, "low: warning only");
    s.battery = Some(0.06);
    s.step();
    assert!(s.events().contains(&Event::BatteryCritical));
    assert_eq!(s.c.mode(), FlightMode::Land);
    assert_eq!(s.c.system_status(), SystemStatus::Critical);
}

#[test]
fn data_link_loss_action() {
    let mut p = Params::new();
    p.set_id(ParamId::NavDllAct, 3.0).unwrap();
    let mut s = Sim::with_params(p);
    s.take_off();
    let t_hb = s.t;
    // A GCS heartbeat that stops at t_hb.
    s.gcs_heartbeat_s = Some(t_hb);
    let mut landed_mode = None;
    for _ in 0..(12.0 / DT) as usize {
        s.step();
        if s.c.mode() == FlightMode::Land && landed_mode.is_none() {
            landed_mode = Some(s.t - DT);
        }
    }
    let t = landed_mode.expect("NAV_DLL_ACT = 3: Land");
    assert!(
        (t - t_hb - 10.0).abs() <= DT + 1e-6,
        "after COM_DL_LOSS_T = 10 s: {}",
        t - t_hb
    );
    assert!(s.events().contains(&Event::DataLinkLost));
}
