//! Typed access: one accessor per parameter the firmware reads, in SI units (angles in rad; the
//! table stores PX4's degrees).

use super::{ParamId, Params};
use crate::{Real, Vec3};

impl Params {
    pub(super) fn real(&self, id: ParamId) -> Real {
        self.real_of(id)
    }

    pub(super) fn int(&self, id: ParamId) -> i32 {
        self.int_of(id)
    }

    fn rad(&self, id: ParamId) -> Real {
        self.real_of(id) * (crate::so3::PI / 180.0)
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
    /// COM_POSCTL_NAVL: 0 Altitude (Stabilized without height), 1 Land (Terminate without height).
    pub fn com_posctl_navl(&self) -> i32 {
        self.real_of(ParamId::ComPosctlNavl) as i32
    }
    /// RTL_TYPE (0 home or closest rally point; see its description).
    pub fn rtl_type(&self) -> i32 {
        self.int(ParamId::RtlType)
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
    pub fn oct_kp(&self) -> Vec3 {
        let (xy, z) = (self.real(ParamId::OctKpXy), self.real(ParamId::OctKpZ));
        Vec3::new(xy, xy, z)
    }
    /// Velocity gain diag(OCT_KV_XY, OCT_KV_XY, OCT_KV_Z), N s/m, NED axes.
    pub fn oct_kv(&self) -> Vec3 {
        let (xy, z) = (self.real(ParamId::OctKvXy), self.real(ParamId::OctKvZ));
        Vec3::new(xy, xy, z)
    }
    /// Attitude gain diag(OCT_KR_XY, OCT_KR_XY, OCT_KR_Z), N m, FRD axes.
    pub fn oct_kr(&self) -> Vec3 {
        let (xy, z) = (self.real(ParamId::OctKrXy), self.real(ParamId::OctKrZ));
        Vec3::new(xy, xy, z)
    }
    /// Angular velocity gain diag(OCT_KW_XY, OCT_KW_XY, OCT_KW_Z), N m s, FRD axes.
    pub fn oct_kw(&self) -> Vec3 {
        let (xy, z) = (self.real(ParamId::OctKwXy), self.real(ParamId::OctKwZ));
        Vec3::new(xy, xy, z)
    }
    /// SIM_BAT_DRAIN, s: hover time that empties a full pack in the SITL; 0 = physical.
    pub fn sim_bat_drain_s(&self) -> Real {
        self.real(ParamId::SimBatDrain)
    }
    /// OCT_CTRL: 0 geometric, 1 hierarchical, 2 passivity.
    pub fn oct_ctrl(&self) -> i32 {
        self.int(ParamId::OctCtrl)
    }
    /// OCT_EST_EN: the estimator runs.
    pub fn oct_est_en(&self) -> bool {
        self.int(ParamId::OctEstEn) != 0
    }
    /// OCT_EST_ORDER, 1..=8.
    pub fn oct_est_order(&self) -> usize {
        self.int(ParamId::OctEstOrder).clamp(1, 8) as usize
    }
    /// OCT_EST_POLE, rad/s, > 0.
    pub fn oct_est_pole_rad_s(&self) -> Real {
        self.real(ParamId::OctEstPole)
    }
    /// OCT_EST_COMP: feed the estimate back.
    pub fn oct_est_comp(&self) -> bool {
        self.int(ParamId::OctEstComp) != 0
    }
    /// FD_FAIL_R converted to rad.
    pub fn fd_fail_r_rad(&self) -> Real {
        self.rad(ParamId::FdFailR)
    }
    /// FD_FAIL_P converted to rad.
    pub fn fd_fail_p_rad(&self) -> Real {
        self.rad(ParamId::FdFailP)
    }
    /// FD_FAIL_R_TTRI, s.
    pub fn fd_fail_r_ttri_s(&self) -> Real {
        self.real(ParamId::FdFailRTtri)
    }
    /// FD_FAIL_P_TTRI, s.
    pub fn fd_fail_p_ttri_s(&self) -> Real {
        self.real(ParamId::FdFailPTtri)
    }
    /// CBRK_FLIGHTTERM != 121212: the failure detector may terminate the flight.
    pub fn flight_termination_allowed(&self) -> bool {
        self.int(ParamId::CbrkFlightterm) != 121_212
    }
    /// COM_SPOOLUP_TIME, s.
    pub fn com_spoolup_time_s(&self) -> Real {
        self.real(ParamId::ComSpoolupTime)
    }
    /// FD_ACT_EN: motor failure detection on.
    pub fn fd_act_en(&self) -> bool {
        self.int(ParamId::FdActEn) != 0
    }
    /// FD_ACT_MOT_THR, fraction of w_max.
    pub fn fd_act_mot_thr(&self) -> Real {
        self.real(ParamId::FdActMotThr)
    }
    /// FD_ACT_MOT_TOUT converted to s.
    pub fn fd_act_mot_tout_s(&self) -> Real {
        self.real(ParamId::FdActMotTout) * 1e-3
    }
    /// OCT_FD_MOT_ERR, fraction of the command.
    pub fn oct_fd_mot_err(&self) -> Real {
        self.real(ParamId::OctFdMotErr)
    }
    /// CA_FAILURE_MODE: 0 never remove a failed motor, 1 remove it if all four axes stay, 2 always.
    pub fn ca_failure_mode(&self) -> i32 {
        self.int(ParamId::CaFailureMode)
    }
    /// SDLOG_MODE: -1 off, 0 arming to disarming, 1 boot to disarming, 2 boot to shutdown.
    pub fn sdlog_mode(&self) -> i32 {
        self.int(ParamId::SdlogMode)
    }
    /// OCT_LOG_RATE, Hz, 1..1000: ULog rate of the fast topics.
    pub fn oct_log_rate_hz(&self) -> Real {
        self.real(ParamId::OctLogRate)
    }
    /// COM_RC_IN_MODE: 0 RC only, 1 MAVLink joystick only, 2 and 3 both, 4 none.
    pub fn com_rc_in_mode(&self) -> i32 {
        self.int(ParamId::ComRcInMode)
    }
}
