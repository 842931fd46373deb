//! Mission items and their validation: the link's [`ItemInput`] (local NED), the validated
//! [`MissionItem`] ([`MissionItem::parse`]) and why an item was refused ([`ItemError`]).

use super::camera::CameraCommand;
use super::{cmd, MISSION_CAPACITY};
use crate::so3;
use crate::Real;
use nalgebra::ComplexField;

/// How an item's coordinates are given (after the link's conversion of the wire frame).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum ItemFrame {
    /// No coordinates (MAV_FRAME_MISSION 2): DO commands, Return, delay.
    Mission,
    /// North/east in the local frame, m; `z` is local NED down, m (MAV_FRAME_LOCAL_NED 1, and
    /// the AMSL global frames 0/5 once the link has converted the altitude).
    Local,
    /// North/east in the local frame, m; `z` is the altitude above home, up, m
    /// (MAV_FRAME_GLOBAL_RELATIVE_ALT 3 / _INT 6): resolved against home when flown.
    AboveHome,
}

/// One item as the link hands it over, coordinates already local.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ItemInput {
    /// MAV_CMD id.
    pub command: u16,
    /// Frame of `ne_m` and `z`.
    pub frame: ItemFrame,
    /// param1..param4 as received (NaN where MAVLink allows "not set").
    pub params: [Real; 4],
    /// North, east, m, in the local frame; `None` when the item has no horizontal position
    /// (lat = lon = 0 in a global frame: "here" for takeoff, land and loiter). For `Mission`
    /// frame items: param5 and param6 as received.
    pub ne_m: Option<[Real; 2]>,
    /// param7: altitude as `frame` says (NaN allowed only where the command does not need it).
    pub z: Real,
    /// Continue with the next item once this one is done.
    pub autocontinue: bool,
}

/// Altitude of a mission position.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Altitude {
    /// Local NED z (down), m.
    Ned(Real),
    /// Above home (up), m; resolved when the item is flown.
    AboveHome(Real),
}

/// What DO_CHANGE_SPEED does.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum SpeedChange {
    /// Horizontal speed from now on, m/s, > 0.
    Set(Real),
    /// Back to MPC_XY_CRUISE (p2 = -2).
    Default,
    /// Nothing (p2 = -1, or a climb/descent speed type).
    Unchanged,
}

/// A validated mission item.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum MissionItem {
    /// NAV_WAYPOINT.
    Waypoint {
        /// North, east, m.
        ne_m: [Real; 2],
        /// Altitude.
        alt: Altitude,
        /// Time to stay once reached, s, >= 0.
        hold_s: Real,
        /// Acceptance radius, m (`None`: NAV_ACC_RAD).
        accept_radius_m: Option<Real>,
        /// Heading at the waypoint, rad (`None`: keep).
        yaw_rad: Option<Real>,
    },
    /// NAV_TAKEOFF.
    Takeoff {
        /// North, east, m (`None`: where the vehicle is).
        ne_m: Option<[Real; 2]>,
        /// Altitude.
        alt: Altitude,
        /// Heading, rad (`None`: keep).
        yaw_rad: Option<Real>,
    },
    /// NAV_LAND.
    Land {
        /// North, east, m (`None`: where the vehicle is).
        ne_m: Option<[Real; 2]>,
        /// Heading, rad (`None`: keep).
        yaw_rad: Option<Real>,
    },
    /// NAV_LOITER_TIME.
    LoiterTime {
        /// North, east, m (`None`: where the vehicle is).
        ne_m: Option<[Real; 2]>,
        /// Altitude (`None`: the current one).
        alt: Option<Altitude>,
        /// Time to loiter once there, s, >= 0.
        time_s: Real,
    },
    /// NAV_DELAY: hold here.
    Delay {
        /// Delay, s, >= 0.
        time_s: Real,
    },
    /// NAV_LOITER_UNLIM: fly to the position and hold there until the mission is moved on
    /// (MISSION_SET_CURRENT, a mode change).
    LoiterUnlimited {
        /// North, east, m (`None`: where the vehicle is).
        ne_m: Option<[Real; 2]>,
        /// Altitude (`None`: the current one).
        alt: Option<Altitude>,
        /// Heading, rad (`None`: keep).
        yaw_rad: Option<Real>,
    },
    /// NAV_LOITER_TO_ALT (multicopter): fly to the position at the altitude; done once there.
    LoiterToAlt {
        /// North, east, m (`None`: where the vehicle is).
        ne_m: Option<[Real; 2]>,
        /// Altitude.
        alt: Altitude,
    },
    /// CONDITION_DELAY: the mission waits this long before the next item, the vehicle holding
    /// its last target.
    ConditionDelay {
        /// Delay, s, >= 0.
        time_s: Real,
    },
    /// DO_LAND_START: marks the start of the landing sequence (RTL_TYPE 1); nothing to do.
    LandStart,
    /// DO_SET_HOME: home at the position (`None`: where the vehicle is, p1 = 1).
    SetHome {
        /// North, east, m, and the altitude.
        pos: Option<([Real; 2], Altitude)>,
    },
    /// DO_SET_ROI_LOCATION, DO_SET_ROI (MAV_ROI_LOCATION): heading toward the point;
    /// DO_SET_ROI_NONE, DO_SET_ROI (MAV_ROI_NONE): `None`, clear.
    Roi {
        /// North, east, m, and the altitude of the region of interest.
        pos: Option<([Real; 2], Altitude)>,
    },
    /// Camera triggering (DO_SET_CAM_TRIGG_DIST, IMAGE_START/STOP_CAPTURE).
    Camera(CameraCommand),
    /// NAV_RETURN_TO_LAUNCH.
    ReturnToLaunch,
    /// DO_CHANGE_SPEED.
    ChangeSpeed(SpeedChange),
    /// A payload command ([`cmd::PAYLOAD`]): no effect in the SITL, done at once.
    Payload {
        /// MAV_CMD id.
        command: u16,
    },
    /// DO_JUMP.
    Jump {
        /// Target item index.
        target: u16,
        /// Jumps to make (`None`: forever).
        repeat: Option<u16>,
    },
}

/// Why an item or a mission was refused (MAV_MISSION_RESULT, encoded in `sitl::mavlink::px4`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum ItemError {
    /// Generic error (MAV_MISSION_ERROR 1).
    Error,
    /// The frame is not supported for this command (MAV_MISSION_UNSUPPORTED_FRAME 2).
    UnsupportedFrame,
    /// The command is not supported (MAV_MISSION_UNSUPPORTED 3).
    Unsupported,
    /// More than [`MISSION_CAPACITY`] items (MAV_MISSION_NO_SPACE 4).
    NoSpace,
    /// param1..param7 invalid (MAV_MISSION_INVALID_PARAM1..7, 6..12); the value is 1..=7.
    InvalidParam(u8),
    /// Item out of sequence (MAV_MISSION_INVALID_SEQUENCE 13).
    InvalidSequence,
    /// The transfer was cancelled or timed out (MAV_MISSION_OPERATION_CANCELLED 15).
    Cancelled,
}

impl ItemError {
    /// Short text for STATUSTEXT (at most 40 characters; the link prefixes the item number).
    pub fn reason(self) -> &'static str {
        match self {
            ItemError::Error => "error",
            ItemError::UnsupportedFrame => "unsupported frame",
            ItemError::Unsupported => "unsupported command",
            ItemError::NoSpace => "too many items",
            ItemError::InvalidParam(1) => "invalid param1",
            ItemError::InvalidParam(2) => "invalid param2",
            ItemError::InvalidParam(3) => "invalid param3",
            ItemError::InvalidParam(4) => "invalid param4",
            ItemError::InvalidParam(5) => "invalid latitude / x",
            ItemError::InvalidParam(6) => "invalid longitude / y",
            ItemError::InvalidParam(_) => "invalid altitude / z",
            ItemError::InvalidSequence => "item out of sequence",
            ItemError::Cancelled => "transfer cancelled",
        }
    }
}

fn opt_yaw(deg: Real) -> Option<Real> {
    deg.is_finite().then(|| so3::wrap_pi(deg * so3::PI / 180.0))
}

fn nonneg_time(t: Real, param: u8) -> Result<Real, ItemError> {
    if t.is_nan() {
        Ok(0.0)
    } else if t.is_finite() && t >= 0.0 {
        Ok(t)
    } else {
        Err(ItemError::InvalidParam(param))
    }
}

fn finite_alt(z: Real, frame: ItemFrame) -> Result<Altitude, ItemError> {
    if !z.is_finite() {
        return Err(ItemError::InvalidParam(7));
    }
    Ok(match frame {
        ItemFrame::AboveHome => Altitude::AboveHome(z),
        _ => Altitude::Ned(z),
    })
}

impl MissionItem {
    /// Validate an item. Checks: a frame with coordinates for the navigation commands that need
    /// a position (UNSUPPORTED_FRAME otherwise), finite coordinates (NaN/inf x: PARAM5_X, y:
    /// PARAM6_Y, z: PARAM7) and a horizontal position for waypoints (lat = lon = 0: PARAM5_X),
    /// sane parameters (negative or infinite times, radii, speeds: PARAM1..4), integer jump
    /// targets and repeat counts; unknown commands: UNSUPPORTED. Jump targets are checked against
    /// the whole mission by [`MissionPlan::validate`].
    pub fn parse(i: &ItemInput) -> Result<MissionItem, ItemError> {
        let [p1, p2, _p3, p4] = i.params;
        let positional = cmd::has_coordinates(i.command, p1) && i.command != cmd::DO_SET_HOME;
        let known = positional
            || matches!(
                i.command,
                cmd::NAV_DELAY
                    | cmd::NAV_RETURN_TO_LAUNCH
                    | cmd::DO_CHANGE_SPEED
                    | cmd::DO_JUMP
                    | cmd::CONDITION_DELAY
                    | cmd::DO_LAND_START
                    | cmd::DO_SET_HOME
                    | cmd::DO_SET_ROI_NONE
                    | cmd::DO_SET_ROI
            )
            || CameraCommand::is_camera(i.command)
            || cmd::PAYLOAD.contains(&i.command);
        if !known {
            return Err(ItemError::Unsupported);
        }
        if positional && i.frame == ItemFrame::Mission {
            return Err(ItemError::UnsupportedFrame);
        }
        let ne = |required: bool| -> Result<Option<[Real; 2]>, ItemError> {
            match i.ne_m {
                Some([n, e]) => {
                    if !n.is_finite() {
                        Err(ItemError::InvalidParam(5))
                    } else if !e.is_finite() {
                        Err(ItemError::InvalidParam(6))
                    } else {
                        Ok(Some([n, e]))
                    }
                }
                None if required => Err(ItemError::InvalidParam(5)),
                None => Ok(None),
            }
        };
        let alt = |z: Real| finite_alt(z, i.frame);
        // An ROI's altitude only matters to a gimbal: NaN is the home altitude (PX4 accepts it).
        let roi_alt = |z: Real| {
            if z.is_nan() {
                Ok(Altitude::AboveHome(0.0))
            } else {
                alt(z)
            }
        };
        Ok(match i.command {
            cmd::NAV_WAYPOINT => {
                let accept = if p2.is_nan() || p2 == 0.0 {
                    None
                } else if p2.is_finite() && p2 > 0.0 {
                    Some(p2)
                } else {
                    return Err(ItemError::InvalidParam(2));
                };
                MissionItem::Waypoint {
                    ne_m: ne(true)?.unwrap_or([0.0, 0.0]),
                    alt: alt(i.z)?,
                    hold_s: nonneg_time(p1, 1)?,
                    accept_radius_m: accept,
                    yaw_rad: opt_yaw(p4),
                }
            }
            cmd::NAV_TAKEOFF => MissionItem::Takeoff {
                ne_m: ne(false)?,
                alt: alt(i.z)?,
                yaw_rad: opt_yaw(p4),
            },
            cmd::NAV_LAND => MissionItem::Land {
                ne_m: ne(false)?,
                yaw_rad: opt_yaw(p4),
            },
            cmd::NAV_LOITER_TIME => MissionItem::LoiterTime {
                ne_m: ne(false)?,
                alt: if i.z.is_nan() { None } else { Some(alt(i.z)?) },
                time_s: nonneg_time(p1, 1)?,
            },
            cmd::NAV_DELAY => {
                if !(p1.is_finite() && p1 >= 0.0) {
                    // p1 = -1 means "use time of day in p2..p4", which a SITL has no use for.
                    return Err(ItemError::InvalidParam(1));
                }
                MissionItem::Delay { time_s: p1 }
            }
            cmd::NAV_LOITER_UNLIM => MissionItem::LoiterUnlimited {
                ne_m: ne(false)?,
                alt: if i.z.is_nan() { None } else { Some(alt(i.z)?) },
                yaw_rad: opt_yaw(p4),
            },
            cmd::NAV_LOITER_TO_ALT => MissionItem::LoiterToAlt {
                ne_m: ne(false)?,
                alt: alt(i.z)?,
            },
            cmd::CONDITION_DELAY => {
                if !(p1.is_finite() && p1 >= 0.0) {
                    return Err(ItemError::InvalidParam(1));
                }
                MissionItem::ConditionDelay { time_s: p1 }
            }
            cmd::DO_LAND_START => MissionItem::LandStart,
            cmd::DO_SET_HOME => {
                if p1 == 1.0 {
                    MissionItem::SetHome { pos: None }
                } else {
                    let n = ne(true)?.unwrap_or([0.0, 0.0]);
                    MissionItem::SetHome {
                        pos: Some((n, alt(i.z)?)),
                    }
                }
            }
            cmd::DO_SET_ROI_LOCATION => MissionItem::Roi {
                pos: Some((ne(true)?.unwrap_or([0.0, 0.0]), roi_alt(i.z)?)),
            },
            cmd::DO_SET_ROI_NONE => MissionItem::Roi { pos: None },
            cmd::DO_SET_ROI => match p1 {
                // MAV_ROI_LOCATION (positional, above) is handled with the coordinates.
                r if r == cmd::ROI_LOCATION => MissionItem::Roi {
                    pos: Some((ne(true)?.unwrap_or([0.0, 0.0]), roi_alt(i.z)?)),
                },
                r if r == cmd::ROI_NONE => MissionItem::Roi { pos: None },
                // MAV_ROI_WPNEXT / WPINDEX: accepted as PX4 does; a multicopter ignores them.
                r if r == 1.0 || r == 2.0 => MissionItem::Payload { command: i.command },
                _ => return Err(ItemError::InvalidParam(1)),
            },
            c if CameraCommand::is_camera(c) => {
                MissionItem::Camera(CameraCommand::parse(c, i.params)?)
            }
            cmd::NAV_RETURN_TO_LAUNCH => MissionItem::ReturnToLaunch,
            cmd::DO_CHANGE_SPEED => {
                let kind = if p1.is_nan() { 1.0 } else { p1 };
                if !(kind.is_finite() && (0.0..=3.0).contains(&kind)) {
                    return Err(ItemError::InvalidParam(1));
                }
                let change = if p2 == -1.0 {
                    SpeedChange::Unchanged
                } else if p2 == -2.0 {
                    SpeedChange::Default
                } else if p2.is_finite() && p2 > 0.0 {
                    if kind >= 2.0 {
                        SpeedChange::Unchanged
                    } else {
                        SpeedChange::Set(p2)
                    }
                } else {
                    return Err(ItemError::InvalidParam(2));
                };
                MissionItem::ChangeSpeed(change)
            }
            cmd::DO_JUMP => {
                let integer = |x: Real| x.is_finite() && ComplexField::floor(x) == x;
                if !(integer(p1) && p1 >= 0.0 && p1 < MISSION_CAPACITY as Real) {
                    return Err(ItemError::InvalidParam(1));
                }
                if !(integer(p2) && p2 >= -1.0 && p2 <= u16::MAX as Real) {
                    return Err(ItemError::InvalidParam(2));
                }
                MissionItem::Jump {
                    target: p1 as u16,
                    repeat: if p2 < 0.0 { None } else { Some(p2 as u16) },
                }
            }
            c if cmd::PAYLOAD.contains(&c) => MissionItem::Payload { command: c },
            _ => return Err(ItemError::Unsupported),
        })
    }

    /// A navigation item (something the vehicle flies), as opposed to a DO command or a jump.
    pub fn is_nav(&self) -> bool {
        !matches!(
            self,
            MissionItem::ChangeSpeed(_)
                | MissionItem::Jump { .. }
                | MissionItem::Payload { .. }
                | MissionItem::LandStart
                | MissionItem::SetHome { .. }
                | MissionItem::Roi { .. }
                | MissionItem::Camera(_)
        )
    }
}
