//! The parameter table: one row per parameter (name, wire type, unit, range, default,
//! description), the typed handle [`ParamId`], and the compile-time checks of the table.

use super::def::{bytes_eq, ParamDef, ParamType};

// The rows are normalised first (`@rows`, four or one at a time: the recursion stays far below
// the default limit): each row gets its group's `cfg` (`#[cfg(feature = "x")] { rows }`: the
// parameters of a part a board may leave out, docs/embedded.md) or `cfg(all())` (always), then
// `@emit` writes the enum, the count and the table with each row's `cfg`.
macro_rules! param_table {
    (@rows [$($acc:tt)*]) => { param_table!(@emit $($acc)*); };
    (@rows [$($acc:tt)*] #[$m:meta] { $( $id:ident = $name:literal, $ty:ident, $unit:literal,
        [$min:expr, $max:expr], $default:expr, $desc:literal; )* } $($rest:tt)*) => {
        param_table!(@rows [$($acc)* $( [$m] $id = $name, $ty, $unit, [$min, $max], $default,
            $desc; )*] $($rest)*);
    };
    (@rows [$($acc:tt)*]
        $w:ident = $wn:literal, $wt:ident, $wu:literal, [$wlo:expr, $whi:expr],
        $wd:expr, $ws:literal;
        $x:ident = $xn:literal, $xt:ident, $xu:literal, [$xlo:expr, $xhi:expr],
        $xd:expr, $xs:literal;
        $y:ident = $yn:literal, $yt:ident, $yu:literal, [$ylo:expr, $yhi:expr],
        $yd:expr, $ys:literal;
        $z:ident = $zn:literal, $zt:ident, $zu:literal, [$zlo:expr, $zhi:expr],
        $zd:expr, $zs:literal;
        $($rest:tt)*) => {
        param_table!(@rows [$($acc)*
            [cfg(all())] $w = $wn, $wt, $wu, [$wlo, $whi], $wd, $ws;
            [cfg(all())] $x = $xn, $xt, $xu, [$xlo, $xhi], $xd, $xs;
            [cfg(all())] $y = $yn, $yt, $yu, [$ylo, $yhi], $yd, $ys;
            [cfg(all())] $z = $zn, $zt, $zu, [$zlo, $zhi], $zd, $zs;
        ] $($rest)*);
    };
    (@rows [$($acc:tt)*]
        $w:ident = $wn:literal, $wt:ident, $wu:literal, [$wlo:expr, $whi:expr],
        $wd:expr, $ws:literal; $($rest:tt)*) => {
        param_table!(@rows [$($acc)* [cfg(all())] $w = $wn, $wt, $wu, [$wlo, $whi], $wd, $ws;]
            $($rest)*);
    };
    (@emit $( [$m:meta] $id:ident = $name:literal, $ty:ident, $unit:literal, [$min:expr, $max:expr],
        $default:expr, $desc:literal; )*) => {
        /// Typed handle of a parameter; `id as usize` is its index in [`PARAM_DEFS`].
        #[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
        #[repr(u8)]
        pub enum ParamId {
            $( #[$m] #[doc = $name] #[doc = ": "] #[doc = $desc] $id, )*
        }

        impl ParamId {
            /// Every parameter, in table order.
            pub const ALL: [ParamId; PARAM_COUNT] = [$( #[$m] ParamId::$id ),*];
        }

        /// Number of parameters (MAVLink `param_count`).
        pub const PARAM_COUNT: usize = [$( #[$m] ParamId::$id ),*].len();

        const PARAM_TABLE: [ParamDef; PARAM_COUNT] = [$(
            #[$m]
            ParamDef::new($name, ParamType::$ty, $unit, $min, $max, $default, $desc),
        )*];
    };
    ($($rows:tt)*) => { param_table!(@rows [] $($rows)*); };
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
    #[cfg(feature = "geofence")] {
        GfAction = "GF_ACTION", I32, "", [0.0, 5.0], 2.0,
            "Geofence breach action: 0 None, 1 Warning, 2 Hold, 3 Return, 4 Terminate, 5 Land.";
        GfMaxHorDist = "GF_MAX_HOR_DIST", F32, "m", [0.0, 10000.0], 0.0,
            "Maximum horizontal distance from home; 0 disables.";
        GfMaxVerDist = "GF_MAX_VER_DIST", F32, "m", [0.0, 10000.0], 0.0,
            "Maximum altitude above home; 0 disables.";
        GfPredict = "GF_PREDICT", I32, "", [0.0, 1.0], 0.0,
            "1: test the predicted stopping point (braking distance at MPC_ACC_HOR plus 0.2 s of travel) instead of the position, so the breach triggers before the fence (PX4, experimental, default off).";
    }
    // --- MAVLink ---------------------------------------------------------------------------------
    MavSysId = "MAV_SYS_ID", I32, "", [1.0, 255.0], 1.0,
        "MAVLink system id (the SITL sets 1 + instance).";
    MavType = "MAV_TYPE", I32, "", [0.0, 255.0], 2.0,
        "MAVLink vehicle type: 2 quadrotor, 13 hexarotor, 14 octorotor.";
    // --- PX4 parameters ground stations read or write (docs/streams.md) ------------------------
    SysAutostart = "SYS_AUTOSTART", I32, "", [0.0, 9999999.0], 10016.0,
        "Airframe id ground stations read to pick the vehicle setup (10016: PX4 SITL quadrotor); informational, it changes nothing in Octolink.";
    ComRcInMode = "COM_RC_IN_MODE", I32, "", [0.0, 4.0], 3.0,
        "Manual input source: 0 RC (RC_CHANNELS_OVERRIDE) only, 1 MAVLink joystick (MANUAL_CONTROL) only, 2 and 3 both (the latest sample wins), 4 none.";
    MpcThrHover = "MPC_THR_HOVER", F32, "norm", [0.1, 0.8], 0.5,
        "Hover thrust initial guess; as PX4 with its hover-thrust estimator on, the flight stack uses the hover thrust it knows (the model's), so this is informational.";
    RtlType = "RTL_TYPE", I32, "", [0.0, 3.0], 0.0,
        "Return type (PX4: 0 home or the closest rally point, 1 mission landing, 2 mission path, 3 closest safe point); Octolink flies 0 (straight to the closest of home and the rally points, then land) for every value (docs/geofence.md).";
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
    // --- Octolink controller choice and wrench estimator (docs/failure-detection.md, docs/control.md)
    OctCtrl = "OCT_CTRL", I32, "", [0.0, 2.0], 0.0,
        "Position controller: 0 geometric SE(3), 1 hierarchical RPY, 2 passivity-based RPY. Only on the ground (landed or disarmed).";
    OctEstEn = "OCT_EST_EN", I32, "", [0.0, 1.0], 0.0,
        "Momentum-based wrench estimator (seed eq. 28-36) in the loop: 0 off, 1 on (runs while airborne).";
    OctEstOrder = "OCT_EST_ORDER", I32, "", [1.0, 8.0], 1.0,
        "Estimator order r, 1..8; a change in flight restarts the estimator from its current estimate.";
    OctEstPole = "OCT_EST_POLE", F32, "rad/s", [0.1, 90.0], 10.0,
        "Estimator pole p: all r poles at -p (unit static gain); a change in flight restarts the estimator from its current estimate.";
    OctEstComp = "OCT_EST_COMP", I32, "", [0.0, 1.0], 0.0,
        "Feed the estimated wrench back into the controller (needs OCT_EST_EN = 1); ramps in and out over 1 s.";
    // --- Failure detector (PX4 names; docs/failure-detection.md) ---------------------------------
    FdFailR = "FD_FAIL_R", I32, "deg", [60.0, 180.0], 60.0,
        "Roll angle beyond which the failure detector reports an attitude failure (after FD_FAIL_R_TTRI).";
    FdFailP = "FD_FAIL_P", I32, "deg", [60.0, 180.0], 60.0,
        "Pitch angle beyond which the failure detector reports an attitude failure (after FD_FAIL_P_TTRI).";
    FdFailRTtri = "FD_FAIL_R_TTRI", F32, "s", [0.02, 5.0], 0.3,
        "Time roll must stay beyond FD_FAIL_R to trigger.";
    FdFailPTtri = "FD_FAIL_P_TTRI", F32, "s", [0.02, 5.0], 0.3,
        "Time pitch must stay beyond FD_FAIL_P to trigger.";
    CbrkFlightterm = "CBRK_FLIGHTTERM", I32, "", [0.0, 121212.0], 121212.0,
        "Circuit breaker for flight termination: 121212 disables it (attitude failure only warns), any other value lets the failure detector terminate.";
    ComSpoolupTime = "COM_SPOOLUP_TIME", F32, "s", [0.0, 5.0], 1.0,
        "After arming: a critical failure within this time disarms instead of terminating.";
    FdActEn = "FD_ACT_EN", I32, "", [0.0, 1.0], 1.0,
        "Motor failure detection from ESC telemetry (measured speed against command): 0 off, 1 on.";
    FdActMotThr = "FD_ACT_MOT_THR", F32, "norm", [0.0, 1.0], 0.2,
        "Motor failure check only while the rotor's command is above this fraction of w_max.";
    FdActMotTout = "FD_ACT_MOT_TOUT", I32, "ms", [10.0, 10000.0], 100.0,
        "Time a rotor's speed must stay off its command before it is declared failed.";
    OctFdMotErr = "OCT_FD_MOT_ERR", F32, "norm", [0.05, 1.0], 0.3,
        "Motor failure: measured speed below (1 - this) times the command, or frozen while the command moves this much.";
    CaFailureMode = "CA_FAILURE_MODE", I32, "", [0.0, 2.0], 1.0,
        "On a detected motor failure: 0 keep allocating to it (PX4 default), 1 remove it when the other rotors keep thrust, roll, pitch and yaw (hexa, octo), 2 remove it always (a quad gives up yaw).";
    // --- Onboard estimator (PX4 EKF2 names; docs/estimation.md) ----------------------------------
    #[cfg(feature = "ekf")] {
        Ekf2En = "EKF2_EN", I32, "", [0.0, 1.0], 0.0,
            "Onboard estimator: 0 fly on the true state (ideal sensors), 1 fly on the EKF estimate built from the raw sensor samples.";
        Ekf2GyrNoise = "EKF2_GYR_NOISE", F32, "rad/s", [0.0001, 0.1], 0.015,
            "Rate gyro noise for covariance prediction.";
        Ekf2AccNoise = "EKF2_ACC_NOISE", F32, "m/s^2", [0.01, 1.0], 0.35,
            "Accelerometer noise for covariance prediction.";
        Ekf2GyrBNoise = "EKF2_GYR_B_NOISE", F32, "rad/s^2", [0.0, 0.01], 0.001,
            "Process noise of the gyro bias random walk.";
        Ekf2AccBNoise = "EKF2_ACC_B_NOISE", F32, "m/s^3", [0.0, 0.01], 0.003,
            "Process noise of the accelerometer bias random walk.";
        Ekf2BaroNoise = "EKF2_BARO_NOISE", F32, "m", [0.01, 15.0], 3.5,
            "Barometric height measurement noise.";
        Ekf2BaroGate = "EKF2_BARO_GATE", F32, "SD", [1.0, 10.0], 5.0,
            "Gate of the barometric height innovation consistency check.";
        Ekf2GpsPNoise = "EKF2_GPS_P_NOISE", F32, "m", [0.01, 10.0], 0.5,
            "Lower bound of the GPS position noise (the receiver's eph/epv when larger).";
        Ekf2GpsVNoise = "EKF2_GPS_V_NOISE", F32, "m/s", [0.01, 5.0], 0.3,
            "GPS velocity measurement noise.";
        Ekf2GpsPGate = "EKF2_GPS_P_GATE", F32, "SD", [1.0, 10.0], 5.0,
            "Gate of the GPS position innovation consistency check.";
        Ekf2GpsVGate = "EKF2_GPS_V_GATE", F32, "SD", [1.0, 10.0], 5.0,
            "Gate of the GPS velocity innovation consistency check.";
        Ekf2HeadNoise = "EKF2_HEAD_NOISE", F32, "rad", [0.01, 1.0], 0.3,
            "Magnetic heading measurement noise.";
        Ekf2HdgGate = "EKF2_HDG_GATE", F32, "SD", [1.0, 10.0], 2.6,
            "Gate of the magnetic heading innovation consistency check.";
        Ekf2RngNoise = "EKF2_RNG_NOISE", F32, "m", [0.01, 1.0], 0.1,
            "Rangefinder measurement noise.";
        Ekf2RngGate = "EKF2_RNG_GATE", F32, "SD", [1.0, 10.0], 5.0,
            "Gate of the rangefinder innovation consistency check.";
        Ekf2MagDecl = "EKF2_MAG_DECL", F32, "deg", [-180.0, 180.0], 0.0,
            "Magnetic declination, used until the board gives the Earth field (SensorFrame.mag_ref_ned_gauss).";
        Ekf2MagType = "EKF2_MAG_TYPE", I32, "", [0.0, 2.0], 0.0,
            "Magnetometer fusion: 0 automatic (heading on the ground, 3-axis in the air), 1 heading only, 2 3-axis always (3-axis needs the board's Earth field).";
        Ekf2MagNoise = "EKF2_MAG_NOISE", F32, "gauss", [0.001, 1.0], 0.05,
            "Magnetometer 3-axis fusion: measurement noise per axis.";
        Ekf2MagGate = "EKF2_MAG_GATE", F32, "SD", [1.0, 10.0], 3.0,
            "Gate of the magnetometer 3-axis innovation consistency check.";
        Ekf2HgtRef = "EKF2_HGT_REF", I32, "", [0.0, 1.0], 0.0,
            "Height reference: 0 barometer (GPS height when the baro fails), 1 GPS (baro when the GPS fails).";
        Ekf2ReqEph = "EKF2_REQ_EPH", F32, "m", [2.0, 100.0], 3.0,
            "GPS check: largest horizontal accuracy (eph) to start or keep using the GPS.";
        Ekf2ReqEpv = "EKF2_REQ_EPV", F32, "m", [2.0, 100.0], 5.0,
            "GPS check: largest vertical accuracy (epv) to start or keep using the GPS.";
        Ekf2ReqNsats = "EKF2_REQ_NSATS", I32, "", [4.0, 12.0], 6.0,
            "GPS check: fewest satellites to start or keep using the GPS.";
    }
    ComPosctlNavl = "COM_POSCTL_NAVL", I32, "", [0.0, 1.0], 0.0,
        "Position mode on loss of the position estimate: 0 Altitude (Stabilized without height), 1 Land (Terminate without height).";
    // --- Logging ----------------------------------------------------------------------------------
    SdlogMode = "SDLOG_MODE", I32, "", [-1.0, 2.0], 0.0,
        "ULog logging: -1 off, 0 from arming to disarming (one file per arming), 1 from boot to disarming, 2 from boot to shutdown (read at start and at each disarm).";
    OctLogRate = "OCT_LOG_RATE", F32, "Hz", [1.0, 1000.0], 100.0,
        "ULog rate of the attitude, position, setpoint, actuator and allocation topics (status, battery, land detector, failsafe flags: 10 Hz and on change).";
    // --- Sensor calibration (written by PREFLIGHT_CALIBRATION, docs/orbit-follow-calibration.md) ---
    CalGyro0Id = "CAL_GYRO0_ID", I32, "", [0.0, 2147483647.0], 0.0,
        "Device id of the calibrated gyro 0; 0 = not calibrated.";
    CalGyro0Xoff = "CAL_GYRO0_XOFF", F32, "rad/s", [-10.0, 10.0], 0.0,
        "Gyro 0 bias, body x (FRD), from the gyro calibration.";
    CalGyro0Yoff = "CAL_GYRO0_YOFF", F32, "rad/s", [-10.0, 10.0], 0.0,
        "Gyro 0 bias, body y (FRD), from the gyro calibration.";
    CalGyro0Zoff = "CAL_GYRO0_ZOFF", F32, "rad/s", [-10.0, 10.0], 0.0,
        "Gyro 0 bias, body z (FRD), from the gyro calibration.";
    CalAcc0Id = "CAL_ACC0_ID", I32, "", [0.0, 2147483647.0], 0.0,
        "Device id of the calibrated accelerometer 0; 0 = not calibrated.";
    CalMag0Id = "CAL_MAG0_ID", I32, "", [0.0, 2147483647.0], 0.0,
        "Device id of the calibrated magnetometer 0; 0 = not calibrated.";
    CalAcc0Xoff = "CAL_ACC0_XOFF", F32, "m/s^2", [-20.0, 20.0], 0.0,
        "Accelerometer 0 offset, body x (FRD): corrected = (raw - offset) * scale (PX4 calibration::Accelerometer).";
    CalAcc0Yoff = "CAL_ACC0_YOFF", F32, "m/s^2", [-20.0, 20.0], 0.0,
        "Accelerometer 0 offset, body y (FRD).";
    CalAcc0Zoff = "CAL_ACC0_ZOFF", F32, "m/s^2", [-20.0, 20.0], 0.0,
        "Accelerometer 0 offset, body z (FRD).";
    CalAcc0Xscale = "CAL_ACC0_XSCALE", F32, "", [0.1, 3.0], 1.0,
        "Accelerometer 0 scale factor, body x (FRD).";
    CalAcc0Yscale = "CAL_ACC0_YSCALE", F32, "", [0.1, 3.0], 1.0,
        "Accelerometer 0 scale factor, body y (FRD).";
    CalAcc0Zscale = "CAL_ACC0_ZSCALE", F32, "", [0.1, 3.0], 1.0,
        "Accelerometer 0 scale factor, body z (FRD).";
    CalMag0Xoff = "CAL_MAG0_XOFF", F32, "gauss", [-10.0, 10.0], 0.0,
        "Magnetometer 0 hard-iron offset, body x (FRD): corrected = raw - offset.";
    CalMag0Yoff = "CAL_MAG0_YOFF", F32, "gauss", [-10.0, 10.0], 0.0,
        "Magnetometer 0 hard-iron offset, body y (FRD).";
    CalMag0Zoff = "CAL_MAG0_ZOFF", F32, "gauss", [-10.0, 10.0], 0.0,
        "Magnetometer 0 hard-iron offset, body z (FRD).";
    SensBoardXOff = "SENS_BOARD_X_OFF", F32, "deg", [-90.0, 90.0], 0.0,
        "Board roll offset, from the level-horizon calibration.";
    SensBoardYOff = "SENS_BOARD_Y_OFF", F32, "deg", [-90.0, 90.0], 0.0,
        "Board pitch offset, from the level-horizon calibration.";
    // --- Follow Me (AUTO.FOLLOW_TARGET, PX4 FlightTaskAutoFollowTarget; MAVSDK FollowMe.set_config) -
    FlwTgtHt = "FLW_TGT_HT", F32, "m", [8.0, 100.0], 8.0,
        "Follow Me: height above home (FLW_TGT_ALT_M 0) or above the target (2).";
    FlwTgtDst = "FLW_TGT_DST", F32, "m", [1.0, 100.0], 8.0,
        "Follow Me: horizontal distance to the target.";
    FlwTgtFa = "FLW_TGT_FA", F32, "deg", [-180.0, 180.0], 180.0,
        "Follow Me: angle about the target, from its heading (180 = behind, 90 = right).";
    FlwTgtRs = "FLW_TGT_RS", F32, "norm", [0.0, 1.0], 0.1,
        "Follow Me: responsiveness to the target's motion (0 fast, 1 smooth; low-pass of the target estimate).";
    FlwTgtAltM = "FLW_TGT_ALT_M", I32, "", [0.0, 2.0], 0.0,
        "Follow Me altitude mode: 0 fixed height above home, 1 terrain (as 0 here: flat world), 2 target altitude + FLW_TGT_HT.";
    FlwTgtMaxVel = "FLW_TGT_MAX_VEL", F32, "m/s", [0.0, 20.0], 5.0,
        "Follow Me: largest speed of the vehicle about the target.";
    // --- Simulation (SITL only) --------------------------------------------------------------------
    SimBatDrain = "SIM_BAT_DRAIN", F32, "s", [0.0, 86400.0], 0.0,
        "SITL battery: a hovering vehicle empties a full pack in this time (current still follows thrust); 0 = the physical 5000 mAh pack.";
}

/// The table itself, in index order (MAVLink `param_index`).
pub static PARAM_DEFS: [ParamDef; PARAM_COUNT] = PARAM_TABLE;

// Compile-time checks of the table: a bad row does not build.
const _: () = {
    assert!(PARAM_COUNT <= u8::MAX as usize);
    let mut i = 0;
    while i < PARAM_COUNT {
        let d = &PARAM_TABLE[i];
        let bytes = d.name_bytes();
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
            d.min() <= d.stored_default() && d.stored_default() <= d.max(),
            "default out of range"
        );
        let mut j = i + 1;
        while j < PARAM_COUNT {
            assert!(
                !bytes_eq(d.name_bytes(), PARAM_TABLE[j].name_bytes()),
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
            .find(|id| id.def().name_bytes() == name.as_bytes())
    }
}
