//! Unit tests of the scenario schema, validation and conversion.

use super::*;

#[test]
fn defaults_validate_and_round_trip() {
    let s = Scenario::default();
    s.validate().unwrap();
    let text = s.to_toml_string();
    assert_eq!(Scenario::from_toml_str(&text).unwrap(), s);
    assert_eq!(Scenario::from_toml_str("").unwrap(), s);
}

#[test]
fn derived_values() {
    let mut s = Scenario::default();
    s.plant.physics_rate_hz = 4000;
    s.controller.rate_hz = 500;
    s.output.record_rate_hz = 50;
    s.validate().unwrap();
    assert_eq!(s.physics_substeps(), 8);
    assert_eq!(s.record_decimation(), 10);
    assert_eq!(s.plant_mass_kg(), 1.5);
    s.plant.mass_kg = Some(1.25);
    assert_eq!(s.plant_mass_kg(), 1.25);
    assert_eq!(s.plant_inertia_kgm2(), SEED_INERTIA_KGM2);
}

#[test]
fn impossible_inertia_named() {
    let mut s = Scenario::default();
    s.vehicle.inertia_kgm2 = [0.01, 0.01, 1.0];
    let e = s.validate().unwrap_err();
    assert_eq!(e.key(), Some("vehicle.inertia_kgm2[2]"));
}

const DISTURBED: &str = "duration_s = 10.0\n\
    [disturbance]\nwind_ned_m_s = [3, 0, 0]\npayload_kg = 0.3\npayload_at_s = 2.0\n\
    ext_force_ned_n = [0, 0.5, 0]\next_wrench_at_s = 4.0\n\
    [[disturbance.rotor_failure]]\nmotor = 2\nkind = \"off\"\nat_s = 5.0\ndetected_after_s = 0.5\n\
    [[disturbance.rotor_failure]]\nmotor = 2\nkind = \"ok\"\nat_s = 7.0\ndetected_after_s = 0.0\n";

#[test]
fn disturbance_table_round_trips_and_sets_drag() {
    let s = Scenario::from_toml_str(DISTURBED).unwrap();
    assert_eq!(Scenario::from_toml_str(&s.to_toml_string()).unwrap(), s);
    // Wind without plant.drag_area_m2: the presets' drag area; without air: none.
    assert_eq!(s.plant_params().unwrap().drag_area_m2, 0.05);
    assert_eq!(
        Scenario::default().plant_params().unwrap().drag_area_m2,
        0.0
    );
    let mut t = s.clone();
    t.plant.drag_area_m2 = Some(0.02);
    assert_eq!(t.plant_params().unwrap().drag_area_m2, 0.02);
}

#[test]
fn schedule_applies_payload_wrench_and_failures_on_time() {
    use crate::physics::plant::{Plant, RotorFault};
    let s = Scenario::from_toml_str(DISTURBED).unwrap();
    let mut plant = Plant::new(
        s.plant_params().unwrap(),
        firmware::state::VehicleState::at_rest(firmware::Vec3::new(0.0, 0.0, -5.0)),
    )
    .unwrap();
    let mut sched = DisturbanceSchedule::new(&s);
    let at = |sched: &mut DisturbanceSchedule, plant: &mut Plant, t: f64| {
        sched.apply(plant, t).unwrap();
        (
            plant.disturbance(),
            plant.rotor_faults()[1],
            sched.known_healthy_mask(t, 4),
        )
    };
    let (d, f, m) = at(&mut sched, &mut plant, 0.0);
    assert_eq!(
        (d.payload_kg, d.ext_force_ned_n.y, f, m),
        (0.0, 0.0, RotorFault::Healthy, 0b1111)
    );
    assert_eq!(d.wind_ned_m_s.x, 3.0);
    let (d, _, _) = at(&mut sched, &mut plant, 2.0);
    assert_eq!((d.payload_kg, d.ext_force_ned_n.y), (0.3, 0.0));
    let (d, f, m) = at(&mut sched, &mut plant, 5.0);
    assert_eq!((d.ext_force_ned_n.y, f, m), (0.5, RotorFault::Off, 0b1111));
    let (_, f, m) = at(&mut sched, &mut plant, 5.5);
    assert_eq!((f, m), (RotorFault::Off, 0b1101), "detected 0.5 s later");
    let (_, f, m) = at(&mut sched, &mut plant, 7.0);
    assert_eq!((f, m), (RotorFault::Healthy, 0b1111), "restored");
}
