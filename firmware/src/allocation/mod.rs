//! Control allocation: desired wrench [u_T, tau_x, tau_y, tau_z] -> rotor speeds within
//! [w_min, w_max].
//!
//! The problem is linear in u = w^2 (one entry per rotor, (rad/s)^2): `G u = wrench` with the
//! airframe's 4 x n effectiveness matrix G (seed eq. 2, 11-12), subject to the box
//! `u_min = w_min^2 <= u_i <= w_max^2 = u_max`.
//!
//! # Algorithm
//! Built once in [`Allocator::new`]: the minimum-norm right inverse `G^+ = G^T (G G^T)^-1`
//! (n x 4; `G G^T` is 4 x 4 and invertible because airframes have rank 4). It is computed with the
//! rows of G scaled to unit norm, `G^+ = (D G)^+ D`, because the thrust row (~c_T) and the yaw row
//! (~c_Q) differ by orders of magnitude. Its columns are the per-axis directions in rotor space:
//! `m_T = G^+ e_T` (collective: changes thrust only), `m_RP = G^+ [0, tau_x, tau_y, 0]`,
//! `m_Y = G^+ [0, 0, 0, tau_z]`. Because `G G^+ = I`, moving u along one of them changes only its
//! own wrench component.
//!
//! [`Allocator::allocate`] then:
//! 0. **Feasible case**: `u = G^+ w_des`. If every `u_i` is within the box (to a few ulps) this is
//!    the answer: `G u = w_des` exactly (for n > 4 it is the minimum-norm solution; other exact
//!    solutions that the min-norm one misses are not searched for) and `saturated = false`.
//! 1. Otherwise, in the priority order of PX4's `ControlAllocationSequentialDesaturation`
//!    (`src/modules/control_allocator/ControlAllocation/`, thrust and roll/pitch before yaw):
//!    **thrust only**: clamp `u_T` into the range `[T_lo, T_hi]` for which `u_T m_T` is inside the
//!    box (precomputed; all rotors at w_max for a symmetric airframe).
//! 2. **Roll/pitch**: add `alpha m_RP` with the largest `alpha` in [0, 1] for which some collective
//!    shift `s m_T` brings every rotor back into the box; of the admissible shifts take the one
//!    closest to zero (thrust changes only as much as roll/pitch need, as PX4's "airmode" does).
//!    The feasible (alpha, s) set is a convex polygon containing (0, 0), so feasibility is monotone
//!    in alpha: alpha = 1 is tried first, then bisection (one step per mantissa bit). Roll and
//!    pitch are scaled together, so the direction of the requested roll/pitch torque is kept.
//! 3. **Yaw**: thrust keeps priority over yaw, but yaw may give back thrust that roll/pitch took.
//!    Of the shifts between 0 and the roll/pitch shift of step 2, take the one closest to zero for
//!    which some `beta` in [0, 1] keeps every rotor in the box (yaw may reduce the spread that
//!    roll/pitch alone needed; bisection again, the fitting shifts form an interval), then add
//!    `beta m_Y` with the largest such `beta` (a ratio test per rotor). Thrust never moves further
//!    from the request than after step 2, and roll/pitch is untouched: yaw is what gives way.
//!    Because of this, a request whose roll/pitch alone fits with some shift and whose min-norm
//!    solution is feasible comes out exactly as in step 0, so the result is continuous across the
//!    feasibility boundary there (always the case for quad-X and octo-X, whose extreme roll/pitch
//!    rotors spin the same way). For hexa-X, yaw can make room for roll/pitch (opposite rotors
//!    spin oppositely); step 2 ignores that, like PX4's mix without yaw, so roll/pitch may be cut
//!    although some yaw would have let it through.
//! 4. Clamp `u` into the box (only rounding is left to remove), `w = sqrt(u)`, and report
//!    `produced = G w^2` of exactly the returned speeds and `unallocated = desired - produced`,
//!    with `saturated = true`.
//!
//! Differences from PX4: PX4 works in normalised actuator space [0, 1] and desaturates with a
//! two-pass gain heuristic (`computeDesaturationGain`); here the scales are the exact largest ones
//! in physical units. PX4 with airmode off only ever lowers thrust to desaturate and gives yaw a
//! 15 % margin above full throttle; here the roll/pitch shift may raise or lower thrust, yaw gets
//! no extra margin, and yaw may only move thrust back towards the request.
//!
//! A non-finite desired wrench (NaN or infinite component) is refused: all rotors at w_min,
//! `saturated = true`, and the non-finite components of `unallocated` are reported as 0 so that
//! nothing downstream sees a NaN.
//!
//! # Failed rotors
//! [`Allocator::with_mask`] (or [`Allocator::set_mask`]) takes a mask of healthy rotors. The
//! inverse is then that of the healthy columns (module `masked`): failed rotors get speed 0 and
//! are left out of every box test; when the healthy rotors have lost rank 4, yaw is given up first
//! (thrust, roll and pitch are allocated, yaw is what follows), then roll and pitch
//! ([`Authority`], [`Allocator::authority`]). A hexa-X or octo-X minus one rotor keeps rank 4, so
//! keeps every axis (with less yaw and roll/pitch margin); a quad minus one keeps thrust, roll and
//! pitch only.
//!
//! Cost: a rotor_count x 4 product and rotor_count square roots on the feasible path (about 0.1 us on a desktop
//! CPU in f64). When saturated there are at most two bisections of `Real::MANTISSA_DIGITS` steps,
//! each step a ratio test over the rotors (at most about 5 us measured on a desktop CPU in f64).
//! No heap, no panics.

use crate::airframe::{Airframe, Effectiveness, MAX_ROTORS};
use crate::state::Wrench;
use crate::Real;
use nalgebra::{SMatrix, SVector, Vector4};

mod kernels;
mod masked;
mod saturated;
pub(crate) use masked::RANK_TOL;

use kernels::pinv_rows;
pub use kernels::{wrench_of_reported_speeds, wrench_of_speeds};
pub use masked::Authority;

/// Right inverse G^+ of the effectiveness matrix: wrench -> u = w^2 ((rad/s)^2), one row per
/// rotor slot (rows at and beyond the rotor count, and of failed rotors, are zero).
pub type PseudoInverse = SMatrix<Real, MAX_ROTORS, 4>;

/// One value per rotor slot.
type RotorVec = SVector<Real, MAX_ROTORS>;

/// Column `k` (0..4) of `m`, one entry per rotor. Copied in place: `column(k).into_owned()`
/// goes through an iterator whose length check survives in the LTO embedded build (a panic path,
/// docs/embedded.md). A `k` out of range gives zeros (no caller passes one).
fn rotor_column(m: &PseudoInverse, k: usize) -> RotorVec {
    let mut v = RotorVec::zeros();
    if k < m.ncols() {
        v.copy_from(&m.column(k));
    }
    v
}

/// Tolerance on the box, relative to u_max, for rounding in `G^+ G u`.
const BOX_TOL_REL: Real = 64.0 * Real::EPSILON;

/// Wrench-to-rotor-speed allocator for one airframe; everything the 1 kHz path needs is
/// precomputed here.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Allocator {
    airframe: Airframe,
    /// Effectiveness G, w^2 -> [u_T N, tau N m] (copy of the airframe's).
    g: Effectiveness,
    /// G^+ = G^T (G G^T)^-1, wrench -> w^2 (of the healthy columns).
    g_pinv: PseudoInverse,
    /// Desaturation directions (columns: thrust, roll, pitch, yaw); `g_pinv` with every rotor
    /// healthy, else see `masked::masked_pseudo_inverse`.
    desat: PseudoInverse,
    /// Failed rotors with rank 4 left: the thrust/roll/pitch directions may produce yaw, and the
    /// yaw step corrects what they produced (yaw gives way first).
    yaw_last: bool,
    /// Collective direction m_T = G^+ e_T: (rad/s)^2 per N of thrust, torque-free.
    m_thrust: RotorVec,
    rotor_count: usize,
    /// w_min^2, (rad/s)^2.
    u_min: Real,
    /// w_max^2, (rad/s)^2.
    u_max: Real,
    /// Thrusts u_T, N, for which u_T m_T is within the box (empty when lo > hi).
    thrust_lo_n: Real,
    thrust_hi_n: Real,
    /// False if no healthy rotor can give even thrust (or G is broken: an airframe whose
    /// coefficients were changed after validation); then every request is refused like a
    /// non-finite one.
    full_rank: bool,
    /// Bit i set = rotor i healthy (used); failed rotors get speed 0.
    mask: u16,
    /// Axes the healthy rotors still command.
    authority: Authority,
}

/// Mask with a bit for each of the first `n` rotors (all healthy).
pub fn all_rotors_mask(n: usize) -> u16 {
    if n >= 16 {
        u16::MAX
    } else {
        (1u16 << n) - 1
    }
}

/// Result of one allocation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Allocation {
    /// Rotor speeds in motor order, rad/s, within [w_min, w_max]; slots at and beyond the rotor
    /// count are 0.
    pub omega_rad_s: [Real; MAX_ROTORS],
    /// Wrench the returned speeds give, G w^2 (exactly [`Allocator::wrench_of`] of them).
    pub produced: Wrench,
    /// `desired - produced` (0 in components where the request was not finite).
    pub unallocated: Wrench,
    /// True when a speed limit was active, the request was infeasible / not finite, or an axis is
    /// lost to failed rotors ([`Allocator::authority`] not `Full`).
    pub saturated: bool,
}

impl Allocator {
    /// The allocator of [`Airframe::UNCONFIGURED`] (no rotors): it refuses every request
    /// (`full_rank` false), so it commands 0 rad/s. A `const`, for `Vehicle::empty`.
    pub const UNCONFIGURED: Self = Self {
        airframe: Airframe::UNCONFIGURED,
        g: crate::const_zeros(),
        g_pinv: crate::const_zeros(),
        desat: crate::const_zeros(),
        yaw_last: false,
        m_thrust: crate::const_zeros(),
        rotor_count: 0,
        u_min: 0.0,
        u_max: 0.0,
        thrust_lo_n: 0.0,
        thrust_hi_n: 0.0,
        full_rank: false,
        mask: 0,
        authority: Authority::None,
    };

    /// Precompute G, G^+ and the limits of `airframe`, every rotor healthy.
    pub fn new(airframe: &Airframe) -> Self {
        Self::with_mask(airframe, all_rotors_mask(airframe.rotor_count()))
    }

    /// As [`Self::new`] with only the rotors whose bit is set in `healthy_mask` (bit i = rotor i,
    /// motor order) in use; see the module documentation.
    pub fn with_mask(airframe: &Airframe, healthy_mask: u16) -> Self {
        let g = airframe.effectiveness();
        let rotor_count = airframe.rotor_count();
        let mask = healthy_mask & all_rotors_mask(rotor_count);
        // Airframe's limit fields are public; sanitise rather than trust them. The box
        // [w_lo^2, w_hi^2] is finite (a square that overflows is refused like a non-finite
        // limit), which `finish` relies on (`fastmath::sqrt_of_finite`).
        let w_lo = airframe.omega_min_rad_s;
        let w_lo = if w_lo.is_finite() && w_lo > 0.0 && (w_lo * w_lo).is_finite() {
            w_lo
        } else {
            0.0
        };
        let w_hi = airframe.omega_max_rad_s;
        let w_hi = if w_hi.is_finite() && w_hi > w_lo && (w_hi * w_hi).is_finite() {
            w_hi
        } else {
            w_lo
        };

        let mut a = Self {
            airframe: *airframe,
            g,
            g_pinv: PseudoInverse::zeros(),
            desat: PseudoInverse::zeros(),
            yaw_last: false,
            m_thrust: RotorVec::zeros(),
            rotor_count,
            u_min: w_lo * w_lo,
            u_max: w_hi * w_hi,
            thrust_lo_n: 0.0,
            thrust_hi_n: 0.0,
            full_rank: false,
            mask,
            authority: Authority::None,
        };
        let authority =
            masked::masked_pseudo_inverse(&g, mask, rotor_count, &mut a.g_pinv, &mut a.desat);
        // Every rotor healthy: the min-norm inverse's own columns (torque-free collective).
        let all = mask == all_rotors_mask(rotor_count);
        if all {
            a.desat = a.g_pinv;
        }
        a.yaw_last = !all && authority == Authority::Full;
        a.m_thrust = rotor_column(&a.desat, 0);
        a.full_rank = authority != Authority::None;
        a.authority = authority;
        let m_thrust = a.m_thrust;
        let (lo, hi) = a.line_interval(&RotorVec::zeros(), &m_thrust);
        a.thrust_lo_n = lo;
        a.thrust_hi_n = hi;
        a
    }

    /// Re-compute for a new healthy-rotor mask (bit i = rotor i); no-op if unchanged.
    pub fn set_mask(&mut self, healthy_mask: u16) {
        let mask = healthy_mask & all_rotors_mask(self.rotor_count);
        if mask != self.mask {
            *self = Self::with_mask(&self.airframe, mask);
        }
    }

    /// The healthy-rotor mask in use (bit i = rotor i).
    pub fn mask(&self) -> u16 {
        self.mask
    }

    /// Which axes the healthy rotors still command (yaw is given up first).
    pub fn authority(&self) -> Authority {
        self.authority
    }

    fn healthy(&self, i: usize) -> bool {
        i < 16 && self.mask & (1 << i) != 0
    }

    /// The airframe this allocator was built for.
    pub fn airframe(&self) -> &Airframe {
        &self.airframe
    }

    /// Effectiveness matrix G used (w^2 (rad/s)^2 -> [u_T N, tau_x, tau_y, tau_z N m]).
    pub fn effectiveness(&self) -> &Effectiveness {
        &self.g
    }

    /// The precomputed minimum-norm right inverse G^+ (wrench -> w^2).
    pub fn pseudo_inverse(&self) -> &PseudoInverse {
        &self.g_pinv
    }

    /// Desired wrench -> rotor speeds within [w_min, w_max]; see the module documentation.
    pub fn allocate(&self, desired: &Wrench) -> Allocation {
        let w = desired.as_vector();
        if !self.full_rank || !w.iter().all(|v| v.is_finite()) {
            return self.refuse(desired);
        }

        // 0. Feasible: the min-norm solution is inside the box.
        let u = self.pinv_times(&w);
        if self.in_box(&u) {
            // With an axis lost (failed rotors), the request is not what comes out.
            return self.finish(desired, &u, self.authority != Authority::Full);
        }

        // 1.-3. Thrust, roll/pitch, yaw in priority order (module `saturated`).
        let u = self.desaturate(&w);

        // 4. Clamp, sqrt, report.
        self.finish(desired, &u, true)
    }

    /// [`Self::wrench_of`] of reported speeds: non-finite or negative entries count as 0.
    pub fn wrench_of_reported(&self, omega_rad_s: &[Real; MAX_ROTORS]) -> Wrench {
        wrench_of_reported_speeds(&self.g, self.rotor_count, omega_rad_s)
    }

    /// What rotor speeds (rad/s, motor order) really give: G w^2. Slots beyond the rotor count
    /// are ignored.
    pub fn wrench_of(&self, omega_rad_s: &[Real; MAX_ROTORS]) -> Wrench {
        wrench_of_speeds(&self.g, self.rotor_count, omega_rad_s)
    }

    /// u = G^+ w over the first `rotor_count` rows (the rows of absent rotors are zero in G^+, so
    /// their u_i stay 0). Each row sums its four terms in the order of nalgebra's `g_pinv * w`
    /// (column by column), so u is the full product's, at a third of the work on a quad.
    fn pinv_times(&self, w: &Vector4<Real>) -> RotorVec {
        // A constant row count for quad and octo: the loop unrolls (a run-time count costs more
        // in loop overhead than the skipped rows save).
        match self.rotor_count {
            4 => pinv_rows(4, &self.g_pinv, w),
            8 => pinv_rows(8, &self.g_pinv, w),
            n => pinv_rows(n, &self.g_pinv, w),
        }
    }

    /// The interval [s_lo, s_hi] of s for which `base + s dir` is within the box (widened by a
    /// rounding tolerance) for every rotor; empty (s_lo > s_hi) if there is none or a value is not
    /// finite. Out of line: it runs on the saturated path and at configure only, never on a
    /// feasible tick, and inlined it was five copies (docs/embedded.md, "Flash (H14l)").
    #[inline(never)]
    fn line_interval(&self, base: &RotorVec, dir: &RotorVec) -> (Real, Real) {
        const EMPTY: (Real, Real) = (Real::INFINITY, Real::NEG_INFINITY);
        let tol = BOX_TOL_REL * self.u_max;
        let (u_lo, u_hi) = (self.u_min - tol, self.u_max + tol);
        let (mut s_lo, mut s_hi) = (Real::NEG_INFINITY, Real::INFINITY);
        let pairs = base.as_slice().iter().zip(dir.as_slice()).enumerate();
        let pairs = pairs.take(self.rotor_count);
        for (_, (&b, &d)) in pairs.filter(|&(i, _)| self.healthy(i)) {
            if !(b.is_finite() && d.is_finite()) {
                return EMPTY;
            }
            let (to_lo, to_hi) = (u_lo - b, u_hi - b);
            let (lo, hi) = if d > 0.0 {
                (to_lo / d, to_hi / d)
            } else if d < 0.0 {
                (to_hi / d, to_lo / d)
            } else if to_lo <= 0.0 && to_hi >= 0.0 {
                continue;
            } else {
                return EMPTY;
            };
            if lo > s_lo {
                s_lo = lo;
            }
            if hi < s_hi {
                s_hi = hi;
            }
        }
        (s_lo, s_hi)
    }

    /// A request that cannot be served: all rotors at w_min. Out of line (a non-finite request
    /// or no healthy rotor: never a flying tick).
    #[inline(never)]
    fn refuse(&self, desired: &Wrench) -> Allocation {
        let mut omega_rad_s = [0.0; MAX_ROTORS];
        let w_min = crate::fastmath::sqrt(self.u_min);
        for (i, omega) in omega_rad_s.iter_mut().enumerate().take(self.rotor_count) {
            if self.healthy(i) {
                *omega = w_min;
            }
        }
        self.report(desired, omega_rad_s, true)
    }

    fn report(
        &self,
        desired: &Wrench,
        omega_rad_s: [Real; MAX_ROTORS],
        saturated: bool,
    ) -> Allocation {
        let produced = self.wrench_of(&omega_rad_s);
        let d = desired.as_vector();
        let p = produced.as_vector();
        let diff = Vector4::from_fn(|k, _| if d[k].is_finite() { d[k] - p[k] } else { 0.0 });
        Allocation {
            omega_rad_s,
            produced,
            unallocated: Wrench::from_vector(&diff),
            saturated,
        }
    }
}
