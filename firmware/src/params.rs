//! The parameter table: one typed list that drives the MAVLink parameter protocol (in `sitl::mavlink::bridge`),
//! validation and the parameter docs.
//!
//! Every parameter has a name of at most 16 characters (the MAVLink `param_id` width), a wire type
//! ([`ParamType::F32`] or [`ParamType::I32`]), a unit, an inclusive range and a default. PX4's name,
//! default and range are used wherever PX4 has the parameter; Octolink's own parameters start with
//! `OCT_`. The table is checked at compile time (name length, uniqueness, default within range,
//! integral `I32` values), so a bad edit does not build.
//!
//! Values are stored at the precision of their wire type, as in PX4: an `F32` value is rounded to
//! `f32`, an `I32` value must be integral. What a ground station reads back is then exactly what the
//! firmware uses, and writing back a value just read never changes anything.
//!
//! # Set rules (PX4 `PARAM_SET` semantics)
//! - the type of the request must equal the parameter's type ([`ParamError::WrongType`]); the link
//!   decodes INT32 values bytewise from the float field (PX4 style) before calling [`Params::set`];
//! - the value must be finite ([`ParamError::NotFinite`]), inside `[min, max]` (compared at the wire
//!   precision, [`ParamError::OutOfRange`]) and, for `I32`, integral ([`ParamError::NotInteger`]);
//! - a refused set changes nothing; the link answers with the unchanged value.
//!
//! # Controller gains (`OCT_K*`)
//! Defaults suit the default SITL quad-X (m = 1.5 kg, J = diag(0.029125, 0.029125, 0.055225) kg m^2)
//! with the geometric controller of Lee, Leok, McClamroch (2010) (seed eqs. 50-58), whose error
//! dynamics are `m e_x'' = -k_x e_x - k_v e_v` per axis and, to first order,
//! `J e_R'' = -k_R e_R - k_W e_W`. With natural frequency w and damping ratio z:
//! `k_x = m w^2`, `k_v = 2 z w m`, `k_R = J w^2`, `k_W = 2 z w J`.
//! - position, horizontal: w = 2 rad/s, z = 0.9 -> kp_xy = 6.0 N/m, kv_xy = 5.4 N s/m;
//! - position, vertical: w = sqrt(6) = 2.45 rad/s, z = 0.9 -> kp_z = 9.0 N/m, kv_z = 6.6 N s/m;
//! - attitude, roll/pitch: w = 10 rad/s (5x the position loop), z = 0.9 -> kr_xy = 2.9 N m,
//!   kw_xy = 0.52 N m s;
//! - attitude, yaw (weak authority, c_Q/c_T = 0.06 m): w = 4 rad/s, z = 0.9 -> kr_z = 0.88 N m,
//!   kw_z = 0.40 N m s.
//!
//! The seed scenarios set their own gains in the scenario file; these are for `octolink sitl`.

use crate::Real;
use core::fmt;

/// Wire type of a parameter (MAVLink `MAV_PARAM_TYPE_REAL32` / `MAV_PARAM_TYPE_INT32`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum ParamType {
    /// 32-bit float.
    F32,
    /// 32-bit signed integer (enums and booleans too, as in PX4).
    I32,
}

impl ParamType {
    /// "FLOAT" or "INT32", as in PX4's parameter docs.
    pub fn name(self) -> &'static str {
        match self {
            ParamType::F32 => "FLOAT",
            ParamType::I32 => "INT32",
        }
    }
}

/// One row of the parameter table.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ParamDef {
    /// Name, ASCII, 1..=16 characters (the MAVLink `param_id` width).
    pub name: &'static str,
    /// Wire type.
    pub ty: ParamType,
    /// Unit ("m", "m/s", "deg", "s", "norm" for 0..1 fractions, "" for enums and counts).
    pub unit: &'static str,
    /// Smallest accepted value (inclusive).
    pub min: f64,
    /// Largest accepted value (inclusive).
    pub max: f64,
    /// Value after boot / reset.
    pub default: f64,
    /// One-line description; enum values are listed in it.
    pub description: &'static str,
}

/// Why a parameter set was refused. A refused set changes nothing.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum ParamError {
    /// No parameter has this name (or index).
    UnknownName,
    /// The request's type differs from the parameter's type.
    WrongType,
    /// The value is outside `[min, max]`.
    OutOfRange,
    /// The value is NaN or infinite.
    NotFinite,
    /// An `I32` parameter was given a value with a fractional part.
    NotInteger,
}

impl ParamError {
    /// Short text for a STATUSTEXT or a log line.
    pub fn text(self) -> &'static str {
        match self {
            ParamError::UnknownName => "Parameter set denied: unknown parameter",
            ParamError::WrongType => "Parameter set denied: wrong type",
            ParamError::OutOfRange => "Parameter set denied: value out of range",
            ParamError::NotFinite => "Parameter set denied: value not finite",
            ParamError::NotInteger => "Parameter set denied: value not an integer",
        }
    }
}

impl fmt::Display for ParamError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.text())
    }
}

impl ParamDef {
    /// Validate `value` sent with type `ty`; `Ok` holds the value as it would be stored (rounded
    /// to `f32` for `F32` parameters).
    pub fn check(&self, value: f64, ty: ParamType) -> Result<f64, ParamError> {
        if ty != self.ty {
            return Err(ParamError::WrongType);
        }
        if !value.is_finite() {
            return Err(ParamError::NotFinite);
        }
        match self.ty {
            ParamType::F32 => {
                // Compare at wire precision: 0.7f32 < 0.7f64, and a client that sends back the
                // f32 it read must not be refused.
                let v = value as f32;
                if !(v >= self.min as f32 && v <= self.max as f32) {
                    return Err(ParamError::OutOfRange);
                }
                Ok(v as f64)
            }
            ParamType::I32 => {
                if !(value >= self.min && value <= self.max) {
                    return Err(ParamError::OutOfRange);
                }
                // In range, so |value| < 2^31 and the cast is exact for integers.
                if (value as i32) as f64 != value {
                    return Err(ParamError::NotInteger);
                }
                Ok(value)
            }
        }
    }

    /// The default as stored (rounded to `f32` for `F32` parameters).
    pub fn stored_default(&self) -> f64 {
        match self.ty {
            ParamType::F32 => self.default as f32 as f64,
            ParamType::I32 => self.default,
        }
    }
}

macro_rules! param_table {
    ($( $id:ident = $name:literal, $ty:ident, $unit:literal, [$min:expr, $max:expr], $default:expr,
        $desc:literal; )*) => {
        /// Typed handle of a parameter; `id as usize` is its index in [`PARAM_DEFS`].
        #[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
        #[repr(u8)]
        pub enum ParamId {
            $( #[doc = $name] #[doc = ": "] #[doc = $desc] $id, )*
        }

        impl ParamId {
            /// Every parameter, in table order.
            pub const ALL: [ParamId; PARAM_COUNT] = [$( ParamId::$id ),*];
        }

        /// Number of parameters (MAVLink `param_count`).
        pub const PARAM_COUNT: usize = [$( ParamId::$id ),*].len();

        const PARAM_TABLE: [ParamDef; PARAM_COUNT] = [$(
            ParamDef {
                name: $name,
                ty: ParamType::$ty,
                unit: $unit,
                min: $min,
                max: $max,
                default: $default,
                description: $desc,
            },
        )*];
    };
}

param_table! {
    // --- Mission / takeoff ---------------------------------------------------------------------
    MisTakeoffAlt = "MIS_TAKEOFF_ALT", F32, "m", [0.0, 80.0], 2.5,
        "Takeoff altitude above home (NAV_TAKEOFF without altitude, AUTO.TAKEOFF).";
    // --- Multicopter position control ------------------------------------------------------------
    MpcXyCruise = "MPC_XY_CRUISE", F32, "m/s", [3.0, 20.0], 5.0,
        "Default horizontal speed in auto modes (Hold reposition, RTL, mission).";
    MpcXyVelMax = "MPC_XY_VEL_MAX", F32, "m/s", [0.0, 20.0], 12.0,
        "Maximum horizontal speed in any mode.";
    MpcVelManual = "MPC_VEL_MANUAL", F32, "m/s", [3.0, 20.0], 10.0,
        "Horizontal speed at full stick in Position mode.";
    MpcZVelMaxUp = "MPC_Z_VEL_MAX_UP", F32, "m/s", [0.5, 8.0], 3.0,
        "Maximum climb rate (auto modes and full stick).";
    MpcZVelMaxDn = "MPC_Z_VEL_MAX_DN", F32, "m/s", [0.5, 4.0], 1.5,
        "Maximum descent rate (auto modes and full stick).";
    MpcAccHor = "MPC_ACC_HOR", F32, "m/s^2", [2.0, 15.0], 3.0,
        "Horizontal acceleration limit of the reference in auto and Position modes.";
    MpcAccUpMax = "MPC_ACC_UP_MAX", F32, "m/s^2", [1.0, 15.0], 4.0,
        "Upward acceleration limit of the reference.";
    MpcAccDownMax = "MPC_ACC_DOWN_MAX", F32, "m/s^2", [1.0, 15.0], 3.0,
        "Downward acceleration limit of the reference.";
    MpcTiltmaxAir = "MPC_TILTMAX_AIR", F32, "deg", [20.0, 89.0], 45.0,
        "Maximum tilt of the thrust axis the position controller may command.";
    MpcManTiltMax = "MPC_MAN_TILT_MAX", F32, "deg", [1.0, 90.0], 35.0,
        "Tilt at full stick in Stabilized/Manual and Altitude modes.";
    MpcManYMax = "MPC_MAN_Y_MAX", F32, "deg/s", [0.0, 400.0], 150.0,
        "Yaw rate at full stick in manual modes.";
    MpcYawrautoMax = "MPC_YAWRAUTO_MAX", F32, "deg/s", [5.0, 360.0], 45.0,
        "Maximum yaw rate of the reference in auto modes.";
    MpcHoldDz = "MPC_HOLD_DZ", F32, "norm", [0.0, 1.0], 0.1,
        "Stick deadzone (fraction of full deflection) in Position and Altitude modes.";
    MpcLandSpeed = "MPC_LAND_SPEED", F32, "m/s", [0.6, 4.0], 0.7,
        "Descent rate below MPC_LAND_ALT2 when landing.";
    MpcLandAlt1 = "MPC_LAND_ALT1", F32, "m", [0.0, 122.0], 10.0,
        "Above this altitude over home, land at MPC_Z_VEL_MAX_DN.";
    MpcLandAlt2 = "MPC_LAND_ALT2", F32, "m", [0.0, 122.0], 5.0,
        "Below this altitude over home, land at MPC_LAND_SPEED (linear in between).";
    MpcTkoSpeed = "MPC_TKO_SPEED", F32, "m/s", [1.0, 5.0], 1.5,
        "Climb rate in Takeoff mode.";
    // --- Commander -------------------------------------------------------------------------------
    ComOfLossT = "COM_OF_LOSS_T", F32, "s", [0.0, 60.0], 1.0,
        "Offboard setpoint timeout: older setpoints count as lost.";
    ComOblRcAct = "COM_OBL_RC_ACT", I32, "", [0.0, 7.0], 0.0,
        "Offboard loss action: 0 Position, 1 Altitude, 2 Manual, 3 Return, 4 Land, 5 Hold, 6 Terminate, 7 Lockdown (manual modes fall back to Hold without manual input).";
    ComRcLossT = "COM_RC_LOSS_T", F32, "s", [0.0, 35.0], 0.5,
        "Manual control (MANUAL_CONTROL) timeout.";
    NavRclAct = "NAV_RCL_ACT", I32, "", [0.0, 6.0], 2.0,
        "Manual control loss action in manual modes: 0 Disabled, 1 Hold, 2 Return, 3 Land, 5 Terminate, 6 Lockdown.";
    ComDisarmLand = "COM_DISARM_LAND", F32, "s", [-1.0, 20.0], 2.0,
        "Auto-disarm this long after landing is detected; <= 0 disables.";
    ComDisarmPrflt = "COM_DISARM_PRFLT", F32, "s", [-1.0, 20.0], 10.0,
        "Auto-disarm this long after arming when no takeoff happened; <= 0 disables.";
    ComDlLossT = "COM_DL_LOSS_T", I32, "s", [5.0, 300.0], 10.0,
        "GCS heartbeat timeout before the data link counts as lost.";
    NavDllAct = "NAV_DLL_ACT", I32, "", [0.0, 6.0], 0.0,
        "Data link loss action: 0 Disabled, 1 Hold, 2 Return, 3 Land, 5 Terminate, 6 Lockdown.";
    ComLowBatAct = "COM_LOW_BAT_ACT", I32, "", [0.0, 3.0], 0.0,
        "Battery failsafe: 0 Warning, 2 Land at critical, 3 Return at critical and Land at emergency.";
    // --- Return mode -----------------------------------------------------------------------------
    RtlReturnAlt = "RTL_RETURN_ALT", F32, "m", [0.0, 150.0], 60.0,
        "Return altitude above home (the current altitude if higher).";
    RtlDescendAlt = "RTL_DESCEND_ALT", F32, "m", [2.0, 100.0], 30.0,
        "Altitude above home to descend to over home before landing.";
    // --- Navigator -------------------------------------------------------------------------------
    NavAccRad = "NAV_ACC_RAD", F32, "m", [0.05, 200.0], 2.0,
        "Horizontal acceptance radius of a target (waypoint, return home).";
    NavMcAltRad = "NAV_MC_ALT_RAD", F32, "m", [0.05, 200.0], 0.8,
        "Vertical acceptance radius of a target.";
    // --- Battery ---------------------------------------------------------------------------------
    BatLowThr = "BAT_LOW_THR", F32, "norm", [0.12, 0.5], 0.15,
        "Low battery: warning, and arming is refused at or below it.";
    BatCritThr = "BAT_CRIT_THR", F32, "norm", [0.05, 0.25], 0.07,
        "Critical battery: COM_LOW_BAT_ACT applies.";
    BatEmergenThr = "BAT_EMERGEN_THR", F32, "norm", [0.03, 0.1], 0.05,
        "Emergency battery: land (when COM_LOW_BAT_ACT is not 0).";
    // --- Geofence --------------------------------------------------------------------------------
    GfAction = "GF_ACTION", I32, "", [0.0, 5.0], 2.0,
        "Geofence breach action: 0 None, 1 Warning, 2 Hold, 3 Return, 4 Terminate, 5 Land.";
    GfMaxHorDist = "GF_MAX_HOR_DIST", F32, "m", [0.0, 10000.0], 0.0,
        "Maximum horizontal distance from home; 0 disables.";
    GfMaxVerDist = "GF_MAX_VER_DIST", F32, "m", [0.0, 10000.0], 0.0,
        "Maximum altitude above home; 0 disables.";
    // --- MAVLink ---------------------------------------------------------------------------------
    MavSysId = "MAV_SYS_ID", I32, "", [1.0, 255.0], 1.0,
        "MAVLink system id (the SITL sets 1 + instance).";
    MavType = "MAV_TYPE", I32, "", [0.0, 255.0], 2.0,
        "MAVLink vehicle type: 2 quadrotor, 13 hexarotor, 14 octorotor.";
    // --- Octolink controller gains (geometric controller, see module docs) ---------------------
    OctKpXy = "OCT_KP_XY", F32, "N/m", [0.01, 1000.0], 6.0,
        "Position gain k_x, north and east.";
    OctKpZ = "OCT_KP_Z", F32, "N/m", [0.01, 1000.0], 9.0,
        "Position gain k_x, down.";
    OctKvXy = "OCT_KV_XY", F32, "N s/m", [0.01, 500.0], 5.4,
        "Velocity gain k_v, north and east.";
    OctKvZ = "OCT_KV_Z", F32, "N s/m", [0.01, 500.0], 6.6,
        "Velocity gain k_v, down.";
    OctKrXy = "OCT_KR_XY", F32, "N m", [0.001, 1000.0], 2.9,
        "Attitude gain k_R, roll and pitch (per unit e_R).";
    OctKrZ = "OCT_KR_Z", F32, "N m", [0.001, 1000.0], 0.88,
        "Attitude gain k_R, yaw (per unit e_R).";
    OctKwXy = "OCT_KW_XY", F32, "N m s", [0.0001, 100.0], 0.52,
        "Angular velocity gain k_W, roll and pitch.";
    OctKwZ = "OCT_KW_Z", F32, "N m s", [0.0001, 100.0], 0.40,
        "Angular velocity gain k_W, yaw.";
    // --- Simulation (SITL only) --------------------------------------------------------------------
    SimBatDrain = "SIM_BAT_DRAIN", F32, "s", [0.0, 86400.0], 0.0,
        "SITL battery: a hovering vehicle empties a full pack in this time (current still follows thrust); 0 = the physical 5000 mAh pack.";
}

/// The table itself, in index order (MAVLink `param_index`).
pub static PARAM_DEFS: [ParamDef; PARAM_COUNT] = PARAM_TABLE;

const fn str_eq(a: &str, b: &str) -> bool {
    let (a, b) = (a.as_bytes(), b.as_bytes());
    if a.len() != b.len() {
        return false;
    }
    let mut i = 0;
    while i < a.len() {
        if a[i] != b[i] {
            return false;
        }
        i += 1;
    }
    true
}

// Compile-time checks of the table: a bad row does not build.
const _: () = {
    assert!(PARAM_COUNT <= u8::MAX as usize);
    let mut i = 0;
    while i < PARAM_COUNT {
        let d = &PARAM_TABLE[i];
        assert!(
            !d.name.is_empty() && d.name.len() <= 16,
            "parameter name longer than 16"
        );
        let bytes = d.name.as_bytes();
        let mut k = 0;
        while k < bytes.len() {
            let c = bytes[k];
            assert!(
                c.is_ascii_uppercase() || c.is_ascii_digit() || c == b'_',
                "bad name"
            );
            k += 1;
        }
        assert!(
            d.min <= d.default && d.default <= d.max,
            "default out of range"
        );
        if let ParamType::I32 = d.ty {
            assert!(
                (d.default as i64) as f64 == d.default,
                "I32 default not integral"
            );
            assert!((d.min as i64) as f64 == d.min && (d.max as i64) as f64 == d.max);
            assert!(d.min >= i32::MIN as f64 && d.max <= i32::MAX as f64);
        }
        let mut j = i + 1;
        while j < PARAM_COUNT {
            assert!(
                !str_eq(d.name, PARAM_TABLE[j].name),
                "duplicate parameter name"
            );
            j += 1;
        }
        i += 1;
    }
};

impl ParamId {
    /// This parameter's row of the table.
    pub fn def(self) -> &'static ParamDef {
        &PARAM_DEFS[self as usize]
    }
    /// Index in [`PARAM_DEFS`] (MAVLink `param_index`).
    pub fn index(self) -> usize {
        self as usize
    }
    /// The parameter at `index`, if any.
    pub fn from_index(index: usize) -> Option<ParamId> {
        ParamId::ALL.get(index).copied()
    }
    /// The parameter called `name` (exact, case-sensitive, as PX4).
    pub fn from_name(name: &str) -> Option<ParamId> {
        ParamId::ALL
            .iter()
            .copied()
            .find(|id| id.def().name == name)
    }
}

/// Current values of all parameters. Small and `Copy`: hand out snapshots freely.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Params {
    values: [f64; PARAM_COUNT],
}

impl Default for Params {
    fn default() -> Self {
        Self::new()
    }
}

impl Params {
    /// All parameters at their defaults.
    pub fn new() -> Self {
        let mut values = [0.0; PARAM_COUNT];
        for (v, d) in values.iter_mut().zip(PARAM_DEFS.iter()) {
            *v = d.stored_default();
        }
        Self { values }
    }

    /// Number of parameters (MAVLink `param_count`).
    pub fn count() -> usize {
        PARAM_COUNT
    }

    /// Definition of the parameter at `index`.
    pub fn def(index: usize) -> Option<&'static ParamDef> {
        PARAM_DEFS.get(index)
    }

    /// Index of the parameter called `name` (exact match, as PX4's `param_find`).
    pub fn index_of(name: &str) -> Option<usize> {
        PARAM_DEFS.iter().position(|d| d.name == name)
    }

    /// Value of the parameter at `index`.
    pub fn get(&self, index: usize) -> Option<f64> {
        self.values.get(index).copied()
    }

    /// Value of the parameter `id`.
    pub fn get_id(&self, id: ParamId) -> f64 {
        self.values[id as usize]
    }

    /// Value of the parameter called `name`.
    pub fn get_by_name(&self, name: &str) -> Option<f64> {
        Self::index_of(name).map(|i| self.values[i])
    }

    /// Set the parameter called `name` from a value of wire type `ty`; returns the stored value.
    /// On error nothing changes.
    pub fn set(&mut self, name: &str, value: f64, ty: ParamType) -> Result<f64, ParamError> {
        let i = Self::index_of(name).ok_or(ParamError::UnknownName)?;
        self.set_index(i, value, ty)
    }

    /// Set the parameter at `index`; see [`Params::set`]. An index out of range is `UnknownName`.
    pub fn set_index(
        &mut self,
        index: usize,
        value: f64,
        ty: ParamType,
    ) -> Result<f64, ParamError> {
        let def = PARAM_DEFS.get(index).ok_or(ParamError::UnknownName)?;
        let stored = def.check(value, ty)?;
        self.values[index] = stored;
        Ok(stored)
    }

    /// Set the parameter `id` with its own type (scenario files, tests); see [`Params::set`].
    pub fn set_id(&mut self, id: ParamId, value: f64) -> Result<f64, ParamError> {
        self.set_index(id as usize, value, id.def().ty)
    }

    /// Put the parameter `id` back to its default.
    pub fn reset(&mut self, id: ParamId) {
        self.values[id as usize] = id.def().stored_default();
    }

    /// Put every parameter back to its default.
    pub fn reset_all(&mut self) {
        *self = Self::new();
    }

    fn real(&self, id: ParamId) -> Real {
        self.values[id as usize] as Real
    }

    fn int(&self, id: ParamId) -> i32 {
        // Stored I32 values are integral and within i32 (checked on set and at compile time).
        self.values[id as usize] as i32
    }

    fn rad(&self, id: ParamId) -> Real {
        (self.values[id as usize] * (core::f64::consts::PI / 180.0)) as Real
    }

    /// MIS_TAKEOFF_ALT, m above home.
    pub fn mis_takeoff_alt_m(&self) -> Real {
        self.real(ParamId::MisTakeoffAlt)
    }
    /// MPC_XY_CRUISE, m/s.
    pub fn mpc_xy_cruise_m_s(&self) -> Real {
        self.real(ParamId::MpcXyCruise)
    }
    /// MPC_XY_VEL_MAX, m/s.
    pub fn mpc_xy_vel_max_m_s(&self) -> Real {
        self.real(ParamId::MpcXyVelMax)
    }
    /// MPC_VEL_MANUAL, m/s.
    pub fn mpc_vel_manual_m_s(&self) -> Real {
        self.real(ParamId::MpcVelManual)
    }
    /// MPC_Z_VEL_MAX_UP, m/s (positive = up).
    pub fn mpc_z_vel_max_up_m_s(&self) -> Real {
        self.real(ParamId::MpcZVelMaxUp)
    }
    /// MPC_Z_VEL_MAX_DN, m/s (positive = down).
    pub fn mpc_z_vel_max_dn_m_s(&self) -> Real {
        self.real(ParamId::MpcZVelMaxDn)
    }
    /// MPC_ACC_HOR, m/s^2.
    pub fn mpc_acc_hor_m_s2(&self) -> Real {
        self.real(ParamId::MpcAccHor)
    }
    /// MPC_ACC_UP_MAX, m/s^2.
    pub fn mpc_acc_up_max_m_s2(&self) -> Real {
        self.real(ParamId::MpcAccUpMax)
    }
    /// MPC_ACC_DOWN_MAX, m/s^2.
    pub fn mpc_acc_down_max_m_s2(&self) -> Real {
        self.real(ParamId::MpcAccDownMax)
    }
    /// MPC_TILTMAX_AIR converted to rad.
    pub fn mpc_tiltmax_air_rad(&self) -> Real {
        self.rad(ParamId::MpcTiltmaxAir)
    }
    /// MPC_MAN_TILT_MAX converted to rad.
    pub fn mpc_man_tilt_max_rad(&self) -> Real {
        self.rad(ParamId::MpcManTiltMax)
    }
    /// MPC_MAN_Y_MAX converted to rad/s.
    pub fn mpc_man_y_max_rad_s(&self) -> Real {
        self.rad(ParamId::MpcManYMax)
    }
    /// MPC_YAWRAUTO_MAX converted to rad/s.
    pub fn mpc_yawrauto_max_rad_s(&self) -> Real {
        self.rad(ParamId::MpcYawrautoMax)
    }
    /// MPC_HOLD_DZ, fraction of full stick.
    pub fn mpc_hold_dz(&self) -> Real {
        self.real(ParamId::MpcHoldDz)
    }
    /// MPC_LAND_SPEED, m/s (down).
    pub fn mpc_land_speed_m_s(&self) -> Real {
        self.real(ParamId::MpcLandSpeed)
    }
    /// MPC_LAND_ALT1, m above home.
    pub fn mpc_land_alt1_m(&self) -> Real {
        self.real(ParamId::MpcLandAlt1)
    }
    /// MPC_LAND_ALT2, m above home.
    pub fn mpc_land_alt2_m(&self) -> Real {
        self.real(ParamId::MpcLandAlt2)
    }
    /// MPC_TKO_SPEED, m/s (up).
    pub fn mpc_tko_speed_m_s(&self) -> Real {
        self.real(ParamId::MpcTkoSpeed)
    }
    /// COM_OF_LOSS_T, s.
    pub fn com_of_loss_t_s(&self) -> Real {
        self.real(ParamId::ComOfLossT)
    }
    /// COM_OBL_RC_ACT (see its description for the values).
    pub fn com_obl_rc_act(&self) -> i32 {
        self.int(ParamId::ComOblRcAct)
    }
    /// COM_RC_LOSS_T, s.
    pub fn com_rc_loss_t_s(&self) -> Real {
        self.real(ParamId::ComRcLossT)
    }
    /// NAV_RCL_ACT (see its description for the values).
    pub fn nav_rcl_act(&self) -> i32 {
        self.int(ParamId::NavRclAct)
    }
    /// COM_DISARM_LAND, s; <= 0 disables.
    pub fn com_disarm_land_s(&self) -> Real {
        self.real(ParamId::ComDisarmLand)
    }
    /// COM_DISARM_PRFLT, s; <= 0 disables.
    pub fn com_disarm_prflt_s(&self) -> Real {
        self.real(ParamId::ComDisarmPrflt)
    }
    /// COM_DL_LOSS_T, s.
    pub fn com_dl_loss_t_s(&self) -> Real {
        self.real(ParamId::ComDlLossT)
    }
    /// NAV_DLL_ACT (see its description for the values).
    pub fn nav_dll_act(&self) -> i32 {
        self.int(ParamId::NavDllAct)
    }
    /// COM_LOW_BAT_ACT (see its description for the values).
    pub fn com_low_bat_act(&self) -> i32 {
        self.int(ParamId::ComLowBatAct)
    }
    /// RTL_RETURN_ALT, m above home.
    pub fn rtl_return_alt_m(&self) -> Real {
        self.real(ParamId::RtlReturnAlt)
    }
    /// RTL_DESCEND_ALT, m above home.
    pub fn rtl_descend_alt_m(&self) -> Real {
        self.real(ParamId::RtlDescendAlt)
    }
    /// NAV_ACC_RAD, m.
    pub fn nav_acc_rad_m(&self) -> Real {
        self.real(ParamId::NavAccRad)
    }
    /// NAV_MC_ALT_RAD, m.
    pub fn nav_mc_alt_rad_m(&self) -> Real {
        self.real(ParamId::NavMcAltRad)
    }
    /// BAT_LOW_THR, fraction 0..1 of capacity.
    pub fn bat_low_thr(&self) -> Real {
        self.real(ParamId::BatLowThr)
    }
    /// BAT_CRIT_THR, fraction 0..1 of capacity.
    pub fn bat_crit_thr(&self) -> Real {
        self.real(ParamId::BatCritThr)
    }
    /// BAT_EMERGEN_THR, fraction 0..1 of capacity.
    pub fn bat_emergen_thr(&self) -> Real {
        self.real(ParamId::BatEmergenThr)
    }
    /// GF_ACTION (see its description for the values).
    pub fn gf_action(&self) -> i32 {
        self.int(ParamId::GfAction)
    }
    /// GF_MAX_HOR_DIST, m; 0 disables.
    pub fn gf_max_hor_dist_m(&self) -> Real {
        self.real(ParamId::GfMaxHorDist)
    }
    /// GF_MAX_VER_DIST, m; 0 disables.
    pub fn gf_max_ver_dist_m(&self) -> Real {
        self.real(ParamId::GfMaxVerDist)
    }
    /// MAV_SYS_ID, 1..=255.
    pub fn mav_sys_id(&self) -> u8 {
        self.int(ParamId::MavSysId).clamp(1, 255) as u8
    }
    /// MAV_TYPE, 0..=255.
    pub fn mav_type(&self) -> u8 {
        self.int(ParamId::MavType).clamp(0, 255) as u8
    }
    /// Position gain diag(OCT_KP_XY, OCT_KP_XY, OCT_KP_Z), N/m, NED axes.
    pub fn oct_kp(&self) -> crate::Vec3 {
        let (xy, z) = (self.real(ParamId::OctKpXy), self.real(ParamId::OctKpZ));
        crate::Vec3::new(xy, xy, z)
    }
    /// Velocity gain diag(OCT_KV_XY, OCT_KV_XY, OCT_KV_Z), N s/m, NED axes.
    pub fn oct_kv(&self) -> crate::Vec3 {
        let (xy, z) = (self.real(ParamId::OctKvXy), self.real(ParamId::OctKvZ));
        crate::Vec3::new(xy, xy, z)
    }
    /// Attitude gain diag(OCT_KR_XY, OCT_KR_XY, OCT_KR_Z), N m, FRD axes.
    pub fn oct_kr(&self) -> crate::Vec3 {
        let (xy, z) = (self.real(ParamId::OctKrXy), self.real(ParamId::OctKrZ));
        crate::Vec3::new(xy, xy, z)
    }
    /// Angular velocity gain diag(OCT_KW_XY, OCT_KW_XY, OCT_KW_Z), N m s, FRD axes.
    pub fn oct_kw(&self) -> crate::Vec3 {
        let (xy, z) = (self.real(ParamId::OctKwXy), self.real(ParamId::OctKwZ));
        crate::Vec3::new(xy, xy, z)
    }
    /// SIM_BAT_DRAIN, s: hover time that empties a full pack in the SITL; 0 = physical.
    pub fn sim_bat_drain_s(&self) -> Real {
        self.real(ParamId::SimBatDrain)
    }
}

/// Write the table as Markdown (name, type, unit, range, default, description), for `docs/`.
pub fn write_markdown<W: fmt::Write>(w: &mut W) -> fmt::Result {
    writeln!(
        w,
        "| Name | Type | Unit | Min | Max | Default | Description |"
    )?;
    writeln!(w, "|---|---|---|---|---|---|---|")?;
    for d in PARAM_DEFS.iter() {
        writeln!(
            w,
            "| `{}` | {} | {} | {} | {} | {} | {} |",
            d.name,
            d.ty.name(),
            d.unit,
            d.min,
            d.max,
            d.default,
            d.description
        )?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_are_short_unique_and_indexed() {
        for (i, d) in PARAM_DEFS.iter().enumerate() {
            assert!(!d.name.is_empty() && d.name.len() <= 16, "{}", d.name);
            assert_eq!(Params::index_of(d.name), Some(i));
            assert_eq!(ParamId::from_index(i).map(|id| id.def().name), Some(d.name));
            assert_eq!(ParamId::ALL[i] as usize, i);
            for e in &PARAM_DEFS[i + 1..] {
                assert_ne!(d.name, e.name);
            }
        }
        assert_eq!(Params::count(), PARAM_DEFS.len());
        assert_eq!(Params::index_of("NO_SUCH_PARAM"), None);
        assert_eq!(
            Params::index_of("mis_takeoff_alt"),
            None,
            "names are case-sensitive"
        );
    }

    #[test]
    fn defaults_are_in_range_and_round_trip() {
        let p = Params::new();
        for (i, d) in PARAM_DEFS.iter().enumerate() {
            let v = p.get(i).unwrap();
            assert!(v.is_finite());
            // The stored default passes its own check (what a GCS reads, it can write back).
            assert_eq!(d.check(v, d.ty), Ok(v), "{}", d.name);
            assert!(d.min < d.max, "{}", d.name);
        }
        assert_eq!(p.get(PARAM_COUNT), None);
    }

    #[test]
    fn px4_defaults() {
        let p = Params::new();
        assert_eq!(p.get_by_name("MIS_TAKEOFF_ALT"), Some(2.5));
        assert_eq!(p.get_by_name("MPC_XY_CRUISE"), Some(5.0));
        assert_eq!(p.get_by_name("RTL_RETURN_ALT"), Some(60.0));
        assert_eq!(p.get_by_name("COM_OF_LOSS_T"), Some(1.0));
        assert_eq!(p.get_by_name("MAV_SYS_ID"), Some(1.0));
        assert_eq!(p.get_by_name("MAV_TYPE"), Some(2.0));
        assert_eq!(p.get_by_name("NAV_ACC_RAD"), Some(2.0));
        assert_eq!(p.mis_takeoff_alt_m(), 2.5);
        assert_eq!(p.com_disarm_land_s(), 2.0);
        assert!((p.mpc_tiltmax_air_rad() - 45.0_f64.to_radians() as Real).abs() < 1e-6);
        assert!((p.mpc_land_speed_m_s() - 0.7).abs() < 1e-6);
        assert_eq!(p.mav_sys_id(), 1);
    }

    #[test]
    fn gains_are_positive() {
        for d in PARAM_DEFS.iter().filter(|d| d.name.starts_with("OCT_K")) {
            assert!(d.min > 0.0 && d.default > 0.0, "{}", d.name);
        }
        let p = Params::new();
        assert!(p.oct_kp().iter().chain(p.oct_kv().iter()).all(|&k| k > 0.0));
        assert!(p.oct_kr().iter().chain(p.oct_kw().iter()).all(|&k| k > 0.0));
    }

    #[test]
    fn set_accepts_in_range_and_stores_wire_precision() {
        let mut p = Params::new();
        assert_eq!(p.set("MIS_TAKEOFF_ALT", 10.0, ParamType::F32), Ok(10.0));
        assert_eq!(p.mis_takeoff_alt_m(), 10.0);
        // Stored at f32 precision, and the stored value is accepted back unchanged.
        let stored = p.set("MPC_LAND_SPEED", 0.9, ParamType::F32).unwrap();
        assert_eq!(stored, 0.9_f32 as f64);
        assert_eq!(p.set("MPC_LAND_SPEED", stored, ParamType::F32), Ok(stored));
        // Range ends are inclusive.
        assert_eq!(p.set("MIS_TAKEOFF_ALT", 80.0, ParamType::F32), Ok(80.0));
        assert_eq!(p.set("MIS_TAKEOFF_ALT", 0.0, ParamType::F32), Ok(0.0));
        assert_eq!(p.set("MAV_SYS_ID", 255.0, ParamType::I32), Ok(255.0));
        assert_eq!(p.mav_sys_id(), 255);
        assert_eq!(p.set_id(ParamId::ComDisarmLand, -1.0), Ok(-1.0));
        assert_eq!(
            p.set_index(ParamId::OctKpXy.index(), 7.5, ParamType::F32),
            Ok(7.5)
        );
        assert_eq!(p.oct_kp().x, 7.5);
        p.reset(ParamId::OctKpXy);
        assert_eq!(p.oct_kp().x, 6.0);
        p.reset_all();
        assert_eq!(p, Params::new());
    }

    #[test]
    fn refused_sets_change_nothing() {
        let mut p = Params::new();
        let before = p;
        let cases: [(&str, f64, ParamType, ParamError); 12] = [
            (
                "MIS_TAKEOFF_ALT",
                80.5,
                ParamType::F32,
                ParamError::OutOfRange,
            ),
            (
                "MIS_TAKEOFF_ALT",
                -0.1,
                ParamType::F32,
                ParamError::OutOfRange,
            ),
            (
                "MIS_TAKEOFF_ALT",
                f64::NAN,
                ParamType::F32,
                ParamError::NotFinite,
            ),
            (
                "MIS_TAKEOFF_ALT",
                f64::INFINITY,
                ParamType::F32,
                ParamError::NotFinite,
            ),
            (
                "MIS_TAKEOFF_ALT",
                5.0,
                ParamType::I32,
                ParamError::WrongType,
            ),
            ("MAV_SYS_ID", 2.0, ParamType::F32, ParamError::WrongType),
            ("MAV_SYS_ID", 0.0, ParamType::I32, ParamError::OutOfRange),
            ("MAV_SYS_ID", 256.0, ParamType::I32, ParamError::OutOfRange),
            ("MAV_SYS_ID", 2.5, ParamType::I32, ParamError::NotInteger),
            ("OCT_KP_XY", 0.0, ParamType::F32, ParamError::OutOfRange),
            (
                "MPC_Z_VEL_MAX_UP",
                1e300,
                ParamType::F32,
                ParamError::OutOfRange,
            ),
            (
                "NO_SUCH_PARAM",
                1.0,
                ParamType::F32,
                ParamError::UnknownName,
            ),
        ];
        for (name, value, ty, err) in cases {
            assert_eq!(p.set(name, value, ty), Err(err), "{name} {value}");
            assert_eq!(p, before, "{name}");
        }
        assert_eq!(
            p.set_index(PARAM_COUNT, 1.0, ParamType::F32),
            Err(ParamError::UnknownName)
        );
        assert_eq!(p, before);
    }

    #[test]
    fn markdown_lists_every_parameter() {
        struct Count(usize, usize);
        impl fmt::Write for Count {
            fn write_str(&mut self, s: &str) -> fmt::Result {
                self.0 += s.matches('\n').count();
                self.1 += s.matches("MIS_TAKEOFF_ALT").count();
                Ok(())
            }
        }
        let mut c = Count(0, 0);
        write_markdown(&mut c).unwrap();
        assert_eq!(c.0, PARAM_COUNT + 2);
        assert!(c.1 >= 1);
    }
}
