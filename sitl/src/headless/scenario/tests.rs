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
