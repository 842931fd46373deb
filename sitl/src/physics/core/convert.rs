//! Conversions between the f64 core's types (`firmware`) and the f32 core's (`firmware_f32`):
//! [`ToF32`] (rounds to the nearest f32) and [`ToF64`] (exact). Structs convert field by field
//! ([`both_ways!`]); types with no `Real` inside are matched variant by variant.

use nalgebra::SMatrix;

/// f64 core value -> f32 core value (each `f64` rounded to the nearest `f32`).
pub trait ToF32 {
    /// The f32 core's type.
    type Out;
    /// The converted value.
    fn to_f32(&self) -> Self::Out;
}

/// f32 core value -> f64 core value (exact).
pub trait ToF64 {
    /// The f64 core's type.
    type Out;
    /// The converted value.
    fn to_f64(&self) -> Self::Out;
}

impl ToF32 for f64 {
    type Out = f32;
    fn to_f32(&self) -> f32 {
        *self as f32
    }
}

impl ToF64 for f32 {
    type Out = f64;
    fn to_f64(&self) -> f64 {
        *self as f64
    }
}

/// Types that are the same in both cores.
macro_rules! same {
    ($($t:ty),*) => {$(
        impl ToF32 for $t {
            type Out = $t;
            fn to_f32(&self) -> $t {
                *self
            }
        }
        impl ToF64 for $t {
            type Out = $t;
            fn to_f64(&self) -> $t {
                *self
            }
        }
    )*};
}
same!(bool, u8, u16, u32, i8, i32, usize);

impl<const R: usize, const C: usize> ToF32 for SMatrix<f64, R, C> {
    type Out = SMatrix<f32, R, C>;
    fn to_f32(&self) -> Self::Out {
        self.cast::<f32>()
    }
}

impl<const R: usize, const C: usize> ToF64 for SMatrix<f32, R, C> {
    type Out = SMatrix<f64, R, C>;
    fn to_f64(&self) -> Self::Out {
        self.cast::<f64>()
    }
}

impl<T: ToF32, const N: usize> ToF32 for [T; N] {
    type Out = [T::Out; N];
    fn to_f32(&self) -> Self::Out {
        core::array::from_fn(|i| self[i].to_f32())
    }
}

impl<T: ToF64, const N: usize> ToF64 for [T; N] {
    type Out = [T::Out; N];
    fn to_f64(&self) -> Self::Out {
        core::array::from_fn(|i| self[i].to_f64())
    }
}

impl<T: ToF32> ToF32 for Option<T> {
    type Out = Option<T::Out>;
    fn to_f32(&self) -> Self::Out {
        self.as_ref().map(ToF32::to_f32)
    }
}

impl<T: ToF64> ToF64 for Option<T> {
    type Out = Option<T::Out>;
    fn to_f64(&self) -> Self::Out {
        self.as_ref().map(ToF64::to_f64)
    }
}

impl<A: ToF32, B: ToF32> ToF32 for (A, B) {
    type Out = (A::Out, B::Out);
    fn to_f32(&self) -> Self::Out {
        (self.0.to_f32(), self.1.to_f32())
    }
}

impl<A: ToF64, B: ToF64> ToF64 for (A, B) {
    type Out = (A::Out, B::Out);
    fn to_f64(&self) -> Self::Out {
        (self.0.to_f64(), self.1.to_f64())
    }
}

/// `ToF32` for `firmware::$path` and `ToF64` for `firmware_f32::$path`, field by field.
macro_rules! both_ways {
    ($($seg:ident)::+ { $($field:ident),* $(,)? }) => {
        impl ToF32 for firmware::$($seg)::+ {
            type Out = firmware_f32::$($seg)::+;
            fn to_f32(&self) -> Self::Out {
                Self::Out { $($field: self.$field.to_f32()),* }
            }
        }
        impl ToF64 for firmware_f32::$($seg)::+ {
            type Out = firmware::$($seg)::+;
            fn to_f64(&self) -> Self::Out {
                Self::Out { $($field: self.$field.to_f64()),* }
            }
        }
    };
}
#[allow(unused_imports)]
pub(super) use both_ways;

/// Enums with no `Real` inside, variant by variant (unit variants only).
macro_rules! enum_both_ways {
    ($($seg:ident)::+ { $($v:ident),* $(,)? }) => {
        impl ToF32 for firmware::$($seg)::+ {
            type Out = firmware_f32::$($seg)::+;
            fn to_f32(&self) -> Self::Out {
                match self { $(Self::$v => Self::Out::$v),* }
            }
        }
        impl ToF64 for firmware_f32::$($seg)::+ {
            type Out = firmware::$($seg)::+;
            fn to_f64(&self) -> Self::Out {
                match self { $(Self::$v => Self::Out::$v),* }
            }
        }
    };
}
#[allow(unused_imports)]
pub(super) use enum_both_ways;

/// Enums whose variants carry values, variant by variant: `Unit`, `Tuple(a, b)` or
/// `Struct { f, g }` (the names in the pattern bind the fields, each converted with its own
/// `ToF32` / `ToF64`).
macro_rules! enum_fields_both_ways {
    ($($seg:ident)::+ { $($v:ident $(($($t:ident),+))? $({ $($f:ident),+ })?),* $(,)? }) => {
        impl ToF32 for firmware::$($seg)::+ {
            type Out = firmware_f32::$($seg)::+;
            fn to_f32(&self) -> Self::Out {
                match self {
                    $(Self::$v $(($($t),+))? $({ $($f),+ })? =>
                        Self::Out::$v $(($($t.to_f32()),+))? $({ $($f: $f.to_f32()),+ })?),*
                }
            }
        }
        impl ToF64 for firmware_f32::$($seg)::+ {
            type Out = firmware::$($seg)::+;
            fn to_f64(&self) -> Self::Out {
                match self {
                    $(Self::$v $(($($t),+))? $({ $($f),+ })? =>
                        Self::Out::$v $(($($t.to_f64()),+))? $({ $($f: $f.to_f64()),+ })?),*
                }
            }
        }
    };
}
pub(super) use enum_fields_both_ways;

both_ways!(state::VehicleState {
    pos_ned_m,
    vel_ned_m_s,
    rot_frd_to_ned,
    rate_frd_rad_s
});
both_ways!(state::Wrench {
    thrust_n,
    torque_frd_nm
});
both_ways!(trajectory::FlatOutput {
    pos_ned_m,
    vel_ned_m_s,
    acc_ned_m_s2,
    jerk_ned_m_s3,
    snap_ned_m_s4,
    yaw_rad,
    yaw_rate_rad_s,
    yaw_acc_rad_s2,
});
both_ways!(control::ControllerParams {
    mass_kg,
    inertia_frd_kgm2,
    kp,
    kv,
    kr,
    kw,
    max_tilt_rad
});
both_ways!(control::EstimatorConfig {
    order,
    pole_rad_s,
    compensate
});
both_ways!(control::WrenchEstimate {
    force_ned_n,
    torque_rpy_nm
});
both_ways!(control::stack::ControlOutput {
    wrench,
    pos_err_ned_m,
    vel_err_ned_m_s,
    att_err,
    rate_err_frd_rad_s,
    estimate,
    attitude_desired,
});
both_ways!(allocation::Allocation {
    omega_rad_s,
    produced,
    unallocated,
    saturated
});
both_ways!(airframe::Rotor {
    position_frd_m,
    spin,
    c_t,
    c_q,
    radius_m
});
enum_both_ways!(control::ControllerKind {
    Geometric,
    Hierarchical,
    Passivity
});

impl ToF64 for firmware_f32::control::rpy::RpyError {
    type Out = firmware::control::rpy::RpyError;
    fn to_f64(&self) -> Self::Out {
        use firmware_f32::control::rpy::RpyError as E;
        match *self {
            E::Singular { pitch_rad } => Self::Out::Singular {
                pitch_rad: pitch_rad as f64,
            },
            E::NonFinite => Self::Out::NonFinite,
        }
    }
}

impl ToF64 for firmware_f32::control::stack::ControlError {
    type Out = firmware::control::stack::ControlError;
    fn to_f64(&self) -> Self::Out {
        Self::Out {
            rpy: self.rpy.to_f64(),
        }
    }
}

impl ToF64 for firmware_f32::control::estimator::EstimatorError {
    type Out = firmware::control::estimator::EstimatorError;
    fn to_f64(&self) -> Self::Out {
        use firmware_f32::control::estimator::EstimatorError as E;
        match *self {
            E::Order { order, max } => Self::Out::Order { order, max },
            E::Pole => Self::Out::Pole,
            E::SampleTime => Self::Out::SampleTime,
            E::Mass => Self::Out::Mass,
            E::Inertia => Self::Out::Inertia,
        }
    }
}

impl ToF64 for firmware_f32::airframe::AirframeError {
    type Out = firmware::airframe::AirframeError;
    fn to_f64(&self) -> Self::Out {
        use firmware_f32::airframe::AirframeError as E;
        match *self {
            E::RotorCount => Self::Out::RotorCount,
            E::BadRotor(i) => Self::Out::BadRotor(i),
            E::SpeedLimits => Self::Out::SpeedLimits,
            E::RankDeficient => Self::Out::RankDeficient,
        }
    }
}

/// The f64 airframe in the f32 core: the same rotors and limits rounded to f32, checked again
/// (an airframe that is only just full-rank in f64 may be refused in f32).
pub fn airframe_to_f32(
    a: &firmware::airframe::Airframe,
) -> Result<firmware_f32::airframe::Airframe, firmware::airframe::AirframeError> {
    let rotors: Vec<firmware_f32::airframe::Rotor> = a.rotors().iter().map(ToF32::to_f32).collect();
    firmware_f32::airframe::Airframe::new(
        &rotors,
        a.omega_min_rad_s as f32,
        a.omega_max_rad_s as f32,
    )
    .map_err(|e| e.to_f64())
}
