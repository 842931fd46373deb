//! The SITL's own parameters: the simulated world (wind, payload, external wrench), the sensor
//! models (`SIM_SENS_MODEL`, `SIM_GPS_USED`, `SIM_BARO_OFF_P`, `SIM_MAG_OFFSET_*`) and whether
//! failures may be injected (`SYS_FAILURE_EN`). The flight software does not know them (a real
//! vehicle has no `SIM_WIND_N`); the parameter protocol serves them after the firmware's table.
//!
//! # One list, stable indices
//! MAVLink `param_index` 0..[`PARAM_COUNT`] are the firmware's table
//! (`firmware::params::PARAM_DEFS`, in its order), then
//! [`PARAM_COUNT`]..[`TOTAL_PARAM_COUNT`] this table, in [`SIM_PARAM_DEFS`] order; `param_count`
//! is [`TOTAL_PARAM_COUNT`] in every PARAM_VALUE. Both tables are compile-time constants, so an
//! index means the same parameter for the whole life of a build (PX4 needs `_HASH_CHECK` because
//! its list changes with the modules loaded; ours does not, and no `_HASH_CHECK` is sent:
//! QGroundControl then simply loads the full list). Names are unique across both tables (tested).
//!
//! Set rules are the firmware's ([`ParamDef::check`]: type, finite, range, integral); a refused
//! set changes nothing. The real-time vehicle applies a change at its next tick
//! ([`SimParams::generation`] moves on every accepted set) through `Plant::set_disturbance`.
//!
//! May use `firmware::params` and the plant's bounds ([`crate::physics::plant`]).

use firmware::params::{ParamDef, ParamError, ParamType, PARAM_COUNT};

const fn def(
    name: &'static str,
    ty: ParamType,
    unit: &'static str,
    min: f64,
    max: f64,
    description: &'static str,
) -> ParamDef {
    ParamDef::new(name, ty, unit, min, max, 0.0, description)
}

/// Largest wind component accepted, m/s (so |wind| <= 43 m/s, inside the plant's
/// [`crate::physics::plant::MAX_WIND_M_S`]; a 1-2 kg multirotor cannot hold position far beyond
/// ~15 m/s).
pub const MAX_WIND_M_S: f64 = 25.0;
/// Largest gust amplitude accepted, m/s (the plant's bound).
pub const MAX_GUST_M_S: f64 = crate::physics::plant::MAX_GUST_M_S;
/// Largest payload accepted, kg (the plant also refuses 10x its own mass or more: a refused value
/// is put back, see `realtime::vehicle`).
pub const MAX_PAYLOAD_KG: f64 = 10.0;
/// Largest external force component accepted, N (|F| <= 173 N, inside the plant's bound).
pub const MAX_EXT_FORCE_N: f64 = 100.0;
/// Largest external torque component accepted, N m (|tau| <= 17 N m, inside the plant's bound).
pub const MAX_EXT_TORQUE_NM: f64 = 10.0;

/// Typed handle of a SITL parameter; `id as usize` is its index in [`SIM_PARAM_DEFS`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SimParamId {
    /// SIM_WIND_N.
    WindN,
    /// SIM_WIND_E.
    WindE,
    /// SIM_WIND_D.
    WindD,
    /// SIM_WIND_GUST.
    WindGust,
    /// SIM_PAYLOAD_KG.
    PayloadKg,
    /// SIM_EXT_FX.
    ExtFx,
    /// SIM_EXT_FY.
    ExtFy,
    /// SIM_EXT_FZ.
    ExtFz,
    /// SIM_EXT_TX.
    ExtTx,
    /// SIM_EXT_TY.
    ExtTy,
    /// SIM_EXT_TZ.
    ExtTz,
    /// SYS_FAILURE_EN.
    FailureEn,
    /// SIM_SENS_MODEL.
    SensModel,
    /// SIM_GPS_USED.
    GpsUsed,
    /// SIM_BARO_OFF_P.
    BaroOffP,
    /// SIM_MAG_OFFSET_X.
    MagOffsetX,
    /// SIM_MAG_OFFSET_Y.
    MagOffsetY,
    /// SIM_MAG_OFFSET_Z.
    MagOffsetZ,
}

/// Number of SITL parameters.
pub const SIM_PARAM_COUNT: usize = 18;
/// `param_count` of the whole list (firmware, then SITL).
pub const TOTAL_PARAM_COUNT: usize = PARAM_COUNT + SIM_PARAM_COUNT;

/// Largest |SIM_BARO_OFF_P|, Pa (about +-80 m of altitude).
pub const MAX_BARO_OFF_PA: f64 = 1000.0;
/// Largest |SIM_MAG_OFFSET_*|, gauss (PX4's bound).
pub const MAX_MAG_OFFSET_GAUSS: f64 = 2.0;

/// [`def`] with a default other than 0.
const fn def_d(d: ParamDef, default: f64) -> ParamDef {
    d.with_default(default)
}

/// The SITL's table, in index order (defaults 0: no wind, no payload, no wrench, failure
/// injection disabled as in PX4, no sensor offsets; PX4-like sensor noise and PX4's 10 GPS
/// satellites).
pub static SIM_PARAM_DEFS: [ParamDef; SIM_PARAM_COUNT] = [
    def("SIM_WIND_N", ParamType::F32, "m/s", -MAX_WIND_M_S, MAX_WIND_M_S,
        "SITL: mean wind towards north (NED x), m/s; drag acts on the body's velocity relative to it."),
    def("SIM_WIND_E", ParamType::F32, "m/s", -MAX_WIND_M_S, MAX_WIND_M_S,
        "SITL: mean wind towards east (NED y), m/s."),
    def("SIM_WIND_D", ParamType::F32, "m/s", -MAX_WIND_M_S, MAX_WIND_M_S,
        "SITL: mean wind downwards (NED z), m/s."),
    def("SIM_WIND_GUST", ParamType::F32, "m/s", 0.0, MAX_GUST_M_S,
        "SITL: gust amplitude (standard deviation of the seeded random gust process), m/s."),
    def("SIM_PAYLOAD_KG", ParamType::F32, "kg", 0.0, MAX_PAYLOAD_KG,
        "SITL: mass added to the true vehicle (picked up or dropped in flight), kg, >= 0."),
    def("SIM_EXT_FX", ParamType::F32, "N", -MAX_EXT_FORCE_N, MAX_EXT_FORCE_N,
        "SITL: constant external force, north (NED x), N."),
    def("SIM_EXT_FY", ParamType::F32, "N", -MAX_EXT_FORCE_N, MAX_EXT_FORCE_N,
        "SITL: constant external force, east (NED y), N."),
    def("SIM_EXT_FZ", ParamType::F32, "N", -MAX_EXT_FORCE_N, MAX_EXT_FORCE_N,
        "SITL: constant external force, down (NED z), N."),
    def("SIM_EXT_TX", ParamType::F32, "N m", -MAX_EXT_TORQUE_NM, MAX_EXT_TORQUE_NM,
        "SITL: constant external torque about body x (FRD, forward), N m."),
    def("SIM_EXT_TY", ParamType::F32, "N m", -MAX_EXT_TORQUE_NM, MAX_EXT_TORQUE_NM,
        "SITL: constant external torque about body y (FRD, right), N m."),
    def("SIM_EXT_TZ", ParamType::F32, "N m", -MAX_EXT_TORQUE_NM, MAX_EXT_TORQUE_NM,
        "SITL: constant external torque about body z (FRD, down), N m."),
    def("SYS_FAILURE_EN", ParamType::I32, "", 0.0, 1.0,
        "Failure injection (MAV_CMD_INJECT_FAILURE): 0 disabled (DENIED), 1 enabled. As PX4."),
    def_d(def("SIM_SENS_MODEL", ParamType::I32, "", 0.0, 1.0,
        "SITL: sensor models, 0 ideal (the true state, no noise), 1 PX4-like noise, bias and GPS latency (docs/estimation.md)."), 1.0),
    def_d(def("SIM_GPS_USED", ParamType::I32, "", 0.0, 50.0,
        "SITL: satellites the simulated GPS reports (PX4's SIM_GPS_USED; EKF2_REQ_NSATS refuses too few)."), 10.0),
    def("SIM_BARO_OFF_P", ParamType::F32, "Pa", -MAX_BARO_OFF_PA, MAX_BARO_OFF_PA,
        "SITL: barometer pressure offset, Pa (PX4's SIM_BARO_OFF_P; +12 Pa reads about 1 m lower)."),
    def("SIM_MAG_OFFSET_X", ParamType::F32, "gauss", -MAX_MAG_OFFSET_GAUSS, MAX_MAG_OFFSET_GAUSS,
        "SITL: magnetometer hard-iron offset, body x (FRD), gauss (PX4's SIM_MAG_OFFSET_X)."),
    def("SIM_MAG_OFFSET_Y", ParamType::F32, "gauss", -MAX_MAG_OFFSET_GAUSS, MAX_MAG_OFFSET_GAUSS,
        "SITL: magnetometer hard-iron offset, body y (FRD), gauss."),
    def("SIM_MAG_OFFSET_Z", ParamType::F32, "gauss", -MAX_MAG_OFFSET_GAUSS, MAX_MAG_OFFSET_GAUSS,
        "SITL: magnetometer hard-iron offset, body z (FRD), gauss."),
];

/// Current values of the SITL parameters.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SimParams {
    values: [f64; SIM_PARAM_COUNT],
    generation: u64,
}

impl Default for SimParams {
    fn default() -> Self {
        let mut values = [0.0; SIM_PARAM_COUNT];
        for (v, d) in values.iter_mut().zip(SIM_PARAM_DEFS.iter()) {
            *v = d.stored_default();
        }
        Self {
            values,
            generation: 0,
        }
    }
}

impl SimParams {
    /// Index in [`SIM_PARAM_DEFS`] of the parameter called `name`.
    pub fn index_of(name: &str) -> Option<usize> {
        SIM_PARAM_DEFS.iter().position(|d| d.name() == name)
    }

    /// Value at `index` of this table.
    pub fn get(&self, index: usize) -> Option<f64> {
        self.values.get(index).copied()
    }

    /// Value of `id`.
    pub fn get_id(&self, id: SimParamId) -> f64 {
        self.values.get(id as usize).copied().unwrap_or(0.0)
    }

    /// Set the parameter called `name` (firmware set rules); returns the stored value. On error
    /// nothing changes.
    pub fn set(&mut self, name: &str, value: f64, ty: ParamType) -> Result<f64, ParamError> {
        let i = Self::index_of(name).ok_or(ParamError::UnknownName)?;
        let def = SIM_PARAM_DEFS.get(i).ok_or(ParamError::UnknownName)?;
        let stored = def.check(value, ty)?;
        if let Some(v) = self.values.get_mut(i) {
            *v = stored;
        }
        self.generation += 1;
        Ok(stored)
    }

    /// Set `id` with its own type (tests, `--vehicle` files).
    pub fn set_id(&mut self, id: SimParamId, value: f64) -> Result<f64, ParamError> {
        let d = SIM_PARAM_DEFS
            .get(id as usize)
            .ok_or(ParamError::UnknownName)?;
        self.set(d.name(), value, d.ty)
    }

    /// Counts accepted sets: the loop re-applies the disturbance when it moves.
    pub fn generation(&self) -> u64 {
        self.generation
    }

    /// Mean wind, NED, m/s.
    pub fn wind_ned_m_s(&self) -> [f64; 3] {
        use SimParamId as P;
        [
            self.get_id(P::WindN),
            self.get_id(P::WindE),
            self.get_id(P::WindD),
        ]
    }

    /// Gust amplitude, m/s (>= 0).
    pub fn gust_amplitude_m_s(&self) -> f64 {
        self.get_id(SimParamId::WindGust)
    }

    /// Added payload, kg (>= 0).
    pub fn payload_kg(&self) -> f64 {
        self.get_id(SimParamId::PayloadKg)
    }

    /// Constant external force, NED, N.
    pub fn ext_force_ned_n(&self) -> [f64; 3] {
        use SimParamId as P;
        [
            self.get_id(P::ExtFx),
            self.get_id(P::ExtFy),
            self.get_id(P::ExtFz),
        ]
    }

    /// Constant external torque, body FRD, N m.
    pub fn ext_torque_frd_nm(&self) -> [f64; 3] {
        use SimParamId as P;
        [
            self.get_id(P::ExtTx),
            self.get_id(P::ExtTy),
            self.get_id(P::ExtTz),
        ]
    }

    /// `SYS_FAILURE_EN` = 1.
    pub fn failure_injection_enabled(&self) -> bool {
        self.get_id(SimParamId::FailureEn) >= 1.0
    }

    /// `SIM_SENS_MODEL` = 1: PX4-like sensor noise (else ideal sensors).
    pub fn noisy_sensors(&self) -> bool {
        self.get_id(SimParamId::SensModel) >= 1.0
    }

    /// `SIM_GPS_USED`: satellites reported.
    pub fn gps_satellites(&self) -> u8 {
        self.get_id(SimParamId::GpsUsed) as u8
    }

    /// `SIM_BARO_OFF_P`, Pa.
    pub fn baro_offset_pa(&self) -> f64 {
        self.get_id(SimParamId::BaroOffP)
    }

    /// `SIM_MAG_OFFSET_X/Y/Z`: hard-iron offset, body FRD, gauss.
    pub fn mag_offset_frd_gauss(&self) -> [f64; 3] {
        use SimParamId as P;
        [
            self.get_id(P::MagOffsetX),
            self.get_id(P::MagOffsetY),
            self.get_id(P::MagOffsetZ),
        ]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use firmware::params::Params;

    #[test]
    fn table_is_well_formed_and_names_unique_across_both_tables() {
        for (i, d) in SIM_PARAM_DEFS.iter().enumerate() {
            assert!(d.name().len() <= 16 && !d.name().is_empty(), "{}", d.name());
            assert_eq!(SimParams::index_of(d.name()), Some(i));
            assert_eq!(Params::index_of(d.name()), None, "{} in both", d.name());
            assert!(d.min() <= d.stored_default() && d.stored_default() <= d.max());
        }
        for (i, id) in [
            SimParamId::WindN,
            SimParamId::WindE,
            SimParamId::WindD,
            SimParamId::WindGust,
            SimParamId::PayloadKg,
            SimParamId::ExtFx,
            SimParamId::ExtFy,
            SimParamId::ExtFz,
            SimParamId::ExtTx,
            SimParamId::ExtTy,
            SimParamId::ExtTz,
            SimParamId::FailureEn,
            SimParamId::SensModel,
            SimParamId::GpsUsed,
            SimParamId::BaroOffP,
            SimParamId::MagOffsetX,
            SimParamId::MagOffsetY,
            SimParamId::MagOffsetZ,
        ]
        .into_iter()
        .enumerate()
        {
            assert_eq!(id as usize, i);
        }
    }

    #[test]
    fn refused_sets_change_nothing() {
        let mut p = SimParams::default();
        let before = p;
        for (name, v, ty) in [
            ("SIM_PAYLOAD_KG", -5.0, ParamType::F32),
            ("SIM_PAYLOAD_KG", f64::NAN, ParamType::F32),
            ("SIM_WIND_N", 26.0, ParamType::F32),
            ("SIM_WIND_GUST", 21.0, ParamType::F32),
            ("SIM_WIND_GUST", -0.1, ParamType::F32),
            ("SYS_FAILURE_EN", 1.0, ParamType::F32),
            ("SYS_FAILURE_EN", 2.0, ParamType::I32),
            ("SIM_NOPE", 1.0, ParamType::F32),
        ] {
            assert!(p.set(name, v, ty).is_err(), "{name} {v}");
            assert_eq!(p, before);
        }
        assert_eq!(
            p.set("SIM_PAYLOAD_KG", 0.3, ParamType::F32),
            Ok(0.3_f32 as f64)
        );
        assert_eq!(p.generation(), 1);
        assert!(!p.failure_injection_enabled());
        p.set_id(SimParamId::FailureEn, 1.0).unwrap();
        assert!(p.failure_injection_enabled());
        p.set_id(SimParamId::WindN, 4.0).unwrap();
        assert_eq!(p.wind_ned_m_s(), [4.0, 0.0, 0.0]);
    }
}
