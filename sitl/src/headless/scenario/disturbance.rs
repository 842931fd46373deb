//! The `[disturbance]` table of a scenario: wind and gust (through the plant's body drag), a
//! payload dropped on at a time, an external wrench switched on at a time, and rotor failures at
//! given times; its validation (naming the key) and the schedule the runner applies
//! ([`DisturbanceSchedule`]).
//!
//! May use the siblings [`super::schema`], [`super::error`], [`super::validate`] and
//! [`crate::physics::plant`] (the [`Disturbance`] and [`RotorFault`] it sets) only. Frames: wind,
//! force world NED; torque body FRD. SI units. Semantics in `docs/disturbances.md`.

use serde::{Deserialize, Serialize};

use crate::physics::plant::{
    Disturbance, Plant, PlantError, RotorFault, MAX_EXT_FORCE_N, MAX_EXT_TORQUE_NM, MAX_GUST_M_S,
    MAX_PAYLOAD_MASS_RATIO, MAX_WIND_M_S,
};
use firmware::Vec3;

use super::error::ScenarioError;
use super::schema::Scenario;
use super::validate::{each, finite, non_negative};

/// `[disturbance]`: every key optional; the default table disturbs nothing.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DisturbanceConfig {
    /// Mean wind, world NED, m/s (the air moves towards +x for [4, 0, 0]); |wind| <= 50.
    pub wind_ned_m_s: [f64; 3],
    /// Gust standard deviation per world axis, m/s, in [0, 20] (seeded Gauss-Markov process).
    pub gust_amplitude_m_s: f64,
    /// Seed of the gust process (integer >= 0).
    pub gust_seed: u64,
    /// Payload at the centre of mass, kg, in [0, 10 x plant mass).
    pub payload_kg: f64,
    /// Time the payload is dropped on, s, >= 0 (0 = carried from the start).
    pub payload_at_s: f64,
    /// External force, world NED, N, |F| <= 1000 (on top of `plant.force_ned_n`).
    pub ext_force_ned_n: [f64; 3],
    /// External torque, body FRD, N m, |tau| <= 100 (on top of `plant.torque_frd_nm`).
    pub ext_torque_frd_nm: [f64; 3],
    /// Time the external wrench starts, s, >= 0 (0 = from the start).
    pub ext_wrench_at_s: f64,
    /// Rotor failures (`[[disturbance.rotor_failure]]`), any number.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub rotor_failure: Vec<RotorFailureConfig>,
}

/// One `[[disturbance.rotor_failure]]`: motor `motor` fails as `kind` at `at_s`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RotorFailureConfig {
    /// Motor number, 1-based as PX4's failure instance (1..=rotor count).
    pub motor: usize,
    /// What happens to it.
    pub kind: RotorFailureKind,
    /// When, s, >= 0.
    pub at_s: f64,
    /// The allocator learns of it this long after `at_s`, s, >= 0, and reallocates without the
    /// rotor (the latency of a failure detector; `kind = "ok"` gives the rotor back the same way);
    /// absent = never: the headless runner has no failure detector of its own.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub detected_after_s: Option<f64>,
}

/// The failure of one rotor (`kind = "off" | "stuck" | "slow" | "ok"`), see
/// [`crate::physics::plant::RotorFault`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum RotorFailureKind {
    /// Restored (follows its command again).
    Ok,
    /// Off: spins down to 0.
    Off,
    /// Frozen at its speed.
    Stuck,
    /// Half thrust.
    Slow,
}

impl RotorFailureKind {
    /// The plant's fault.
    pub fn fault(self) -> RotorFault {
        match self {
            Self::Ok => RotorFault::Healthy,
            Self::Off => RotorFault::Off,
            Self::Stuck => RotorFault::Stuck,
            Self::Slow => RotorFault::Slow,
        }
    }
}

impl DisturbanceConfig {
    /// Wind or gust set: the air moves, so the plant's drag matters.
    pub fn has_air(&self) -> bool {
        self.wind_ned_m_s.iter().any(|w| *w != 0.0) || self.gust_amplitude_m_s != 0.0
    }

    /// The plant disturbance at time `t_s`.
    pub fn at(&self, t_s: f64) -> Disturbance {
        let wrench_on = t_s >= self.ext_wrench_at_s;
        Disturbance {
            wind_ned_m_s: Vec3::from(self.wind_ned_m_s),
            gust_amplitude_m_s: self.gust_amplitude_m_s,
            gust_seed: self.gust_seed,
            payload_kg: if t_s >= self.payload_at_s {
                self.payload_kg
            } else {
                0.0
            },
            ext_force_ned_n: Vec3::from(self.ext_force_ned_n) * f64::from(u8::from(wrench_on)),
            ext_torque_frd_nm: Vec3::from(self.ext_torque_frd_nm) * f64::from(u8::from(wrench_on)),
        }
    }
}

fn norm_at_most(key: &str, v: &[f64; 3], max: f64, unit: &str) -> Result<(), ScenarioError> {
    each(key, v, finite)?;
    let n = Vec3::from(*v).norm();
    if n > max {
        return Err(ScenarioError::invalid(
            key,
            format!("must have a norm <= {max} {unit}, got {n}"),
        ));
    }
    Ok(())
}

impl Scenario {
    /// Checks `[disturbance]` and `plant.drag_area_m2`, naming the key.
    pub(super) fn validate_disturbance(&self) -> Result<(), ScenarioError> {
        if let Some(a) = self.plant.drag_area_m2 {
            non_negative("plant.drag_area_m2", a)?;
        }
        let d = &self.disturbance;
        norm_at_most(
            "disturbance.wind_ned_m_s",
            &d.wind_ned_m_s,
            MAX_WIND_M_S,
            "m/s",
        )?;
        let g = d.gust_amplitude_m_s;
        non_negative("disturbance.gust_amplitude_m_s", g)?;
        if g > MAX_GUST_M_S {
            return Err(ScenarioError::invalid(
                "disturbance.gust_amplitude_m_s",
                format!("must be <= {MAX_GUST_M_S} m/s, got {g}"),
            ));
        }
        non_negative("disturbance.payload_kg", d.payload_kg)?;
        let limit = MAX_PAYLOAD_MASS_RATIO * self.plant_mass_kg();
        if d.payload_kg >= limit {
            return Err(ScenarioError::invalid(
                "disturbance.payload_kg",
                format!(
                    "must be below {MAX_PAYLOAD_MASS_RATIO} x the plant mass = {limit} kg, got {}",
                    d.payload_kg
                ),
            ));
        }
        non_negative("disturbance.payload_at_s", d.payload_at_s)?;
        norm_at_most(
            "disturbance.ext_force_ned_n",
            &d.ext_force_ned_n,
            MAX_EXT_FORCE_N,
            "N",
        )?;
        norm_at_most(
            "disturbance.ext_torque_frd_nm",
            &d.ext_torque_frd_nm,
            MAX_EXT_TORQUE_NM,
            "N m",
        )?;
        non_negative("disturbance.ext_wrench_at_s", d.ext_wrench_at_s)?;
        let rotors = self.plant_airframe()?.rotor_count();
        for (i, f) in d.rotor_failure.iter().enumerate() {
            let key = format!("disturbance.rotor_failure[{i}]");
            if self.plant.ideal_actuators {
                return Err(ScenarioError::invalid(
                    format!("{key}.motor"),
                    "a rotor failure needs rotors; plant.ideal_actuators = true bypasses them",
                ));
            }
            if f.motor == 0 || f.motor > rotors {
                return Err(ScenarioError::invalid(
                    format!("{key}.motor"),
                    format!(
                        "must be in 1..={rotors} (1-based motor number), got {}",
                        f.motor
                    ),
                ));
            }
            non_negative(&format!("{key}.at_s"), f.at_s)?;
            if let Some(d) = f.detected_after_s {
                non_negative(&format!("{key}.detected_after_s"), d)?;
            }
        }
        Ok(())
    }
}

/// What the runner applies to the plant as time goes on: the disturbance of
/// [`DisturbanceConfig::at`] (set when it changes) and each rotor failure once, at the first
/// controller step at or after its time.
#[derive(Clone, Debug)]
pub struct DisturbanceSchedule {
    config: DisturbanceConfig,
    current: Option<Disturbance>,
    failures_done: Vec<bool>,
}

impl DisturbanceSchedule {
    /// The schedule of a validated scenario.
    pub fn new(sc: &Scenario) -> Self {
        Self {
            config: sc.disturbance.clone(),
            current: None,
            failures_done: vec![false; sc.disturbance.rotor_failure.len()],
        }
    }

    /// Applies what is due at `t_s` (s) to `plant`.
    pub fn apply(&mut self, plant: &mut Plant, t_s: f64) -> Result<(), PlantError> {
        let d = self.config.at(t_s);
        if self.current != Some(d) {
            plant.set_disturbance(d)?;
            self.current = Some(d);
        }
        for (f, done) in self
            .config
            .rotor_failure
            .iter()
            .zip(&mut self.failures_done)
        {
            if !*done && t_s >= f.at_s {
                plant.set_rotor_fault(f.motor - 1, f.kind.fault())?;
                *done = true;
            }
        }
        Ok(())
    }

    /// The healthy-rotor mask the allocator knows at `t_s` for `rotor_count` rotors (bit i =
    /// motor i + 1): every rotor, minus those whose failure has been detected
    /// (`at_s + detected_after_s <= t_s`, in file order; `kind = "ok"` restores the bit).
    pub fn known_healthy_mask(&self, t_s: f64, rotor_count: usize) -> u16 {
        let mut mask = firmware::allocation::all_rotors_mask(rotor_count);
        for f in &self.config.rotor_failure {
            let Some(d) = f.detected_after_s else {
                continue;
            };
            if t_s >= f.at_s + d && (1..=rotor_count).contains(&f.motor) {
                let bit = 1u16 << (f.motor - 1);
                if f.kind == RotorFailureKind::Ok {
                    mask |= bit;
                } else {
                    mask &= !bit;
                }
            }
        }
        mask
    }
}
