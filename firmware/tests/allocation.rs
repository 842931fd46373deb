//! Control allocation: exact round trip for feasible wrenches, limits and bookkeeping for any
//! wrench, and the priority thrust + roll/pitch before yaw when saturated.
//!
//! "Feasible" here means: the minimum-norm solution `G^+ w` is within the speed limits. For n > 4
//! (hexa, octo) a wrench can have other exact solutions inside the limits that the allocator does
//! not search for; those are not claimed to be reproduced exactly.

use firmware::allocation::Allocator;
use firmware::state::Wrench;
use firmware::{Real, Vec3};
use nalgebra::{ComplexField, Vector4};
use proptest::prelude::*;

mod common;
use common::allocation::*;

proptest! {
    // No failure persistence: a failing case is printed (and reproducible from the printed
    // input); no regression files are written into the source tree.
    #![proptest_config(ProptestConfig {
        cases: 512,
        max_global_rejects: 4096,
        failure_persistence: None,
        ..ProptestConfig::default()
    })]

    /// Feasible wrenches come back exactly: G * allocate(w)^2 == w.
    #[test]
    fn feasible_wrench_is_reproduced(index in 0..AIRFRAMES, frac in fractions()) {
        let alloc = Allocator::new(&airframe(index));
        let desired = wrench_from_fractions(&alloc, &frac);
        // For quad-X G is square and G^+ G u = u, so this never rejects; for hexa/octo it
        // rejects the wrenches whose min-norm solution leaves the box.
        prop_assume!(min_norm_inside(&alloc, &desired, 0.0));
        let out = alloc.allocate(&desired);
        assert_well_formed(&alloc, &desired, &out);
        let scale = full_scale(&alloc);
        assert_close(&out.produced, &desired, &scale, "produced");
        assert_close(&out.unallocated, &Wrench::default(), &scale, "unallocated");
    }

    /// Strictly feasible wrenches are not reported as saturated.
    #[test]
    fn strictly_feasible_is_not_saturated(index in 0..AIRFRAMES, frac in prop::array::uniform12(0.1..=0.9 as Real)) {
        let alloc = Allocator::new(&airframe(index));
        let desired = wrench_from_fractions(&alloc, &frac);
        prop_assume!(min_norm_inside(&alloc, &desired, 1e-6));
        let out = alloc.allocate(&desired);
        prop_assert!(!out.saturated);
    }

    /// Any wrench, feasible or far from it: limits hold and the bookkeeping is exact.
    #[test]
    fn any_wrench_is_well_formed(
        index in 0..AIRFRAMES,
        t in -0.5..2.0 as Real,
        tau in prop::array::uniform3(-3.0..3.0 as Real),
    ) {
        let alloc = Allocator::new(&airframe(index));
        let s = full_scale(&alloc);
        let desired = wrench(Vector4::new(t * s[0], tau[0] * s[1], tau[1] * s[2], tau[2] * s[3]));
        let out = alloc.allocate(&desired);
        assert_well_formed(&alloc, &desired, &out);
        if !out.saturated {
            assert_close(&out.produced, &desired, &s, "unsaturated produced");
        }
        // Never worse than doing nothing useful: the produced torque does not point against the
        // request in any axis.
        for k in 1..4 {
            let (d, p) = (desired.as_vector()[k], out.produced.as_vector()[k]);
            prop_assert!(d * p >= -TOL * s[k] * s[k], "axis {}: desired {:e}, produced {:e}", k, d, p);
        }
    }

    /// Feasible thrust + roll/pitch with a huge yaw demand: thrust, roll and pitch exact, yaw
    /// reduced (same sign, smaller) and as large as the limits allow (a rotor on a limit).
    #[test]
    fn yaw_gives_way_first(index in 0..AIRFRAMES, frac in fractions(), yaw in prop_oneof![-20.0..-2.0 as Real, 2.0..20.0 as Real]) {
        let alloc = Allocator::new(&airframe(index));
        let s = full_scale(&alloc);
        let base = wrench_from_fractions(&alloc, &frac);
        let mut no_yaw = base;
        no_yaw.torque_frd_nm.z = 0.0;
        prop_assume!(min_norm_inside(&alloc, &no_yaw, 0.0));
        let desired = Wrench { torque_frd_nm: Vec3::new(base.torque_frd_nm.x, base.torque_frd_nm.y, yaw * s[3]), ..base };
        let out = alloc.allocate(&desired);
        assert_well_formed(&alloc, &desired, &out);
        prop_assert!(out.saturated);
        let (d, p) = (desired.as_vector(), out.produced.as_vector());
        for k in 0..3 {
            prop_assert!((p[k] - d[k]).abs() <= TOL * s[k], "axis {} changed: {:e} -> {:e}", k, d[k], p[k]);
        }
        prop_assert!(p[3] * d[3] >= 0.0 && p[3].abs() < d[3].abs(), "yaw {:e} -> {:e}", d[3], p[3]);
        let af = alloc.airframe();
        let on_limit = out.omega_rad_s[..af.rotor_count()]
            .iter()
            .any(|w| on(*w, af.omega_min_rad_s, af) || on(*w, af.omega_max_rad_s, af));
        prop_assert!(on_limit, "yaw not maximal: {:?}", out.omega_rad_s);
    }

    /// Just beyond the feasibility boundary the result is continuous: a feasible wrench with its
    /// yaw raised to the boundary of feasibility and then 0.1 % past it keeps thrust, roll and
    /// pitch exactly and at least the boundary yaw. Quad-X and octo-X only: for hexa-X, roll/pitch
    /// may need room that only yaw makes (see the module doc).
    #[test]
    fn continuous_beyond_boundary(pick in 0..4usize, frac in fractions()) {
        let index = [0, 2, 3, 5][pick];
        let alloc = Allocator::new(&airframe(index));
        let af = alloc.airframe();
        let s = full_scale(&alloc);
        let feasible = wrench_from_fractions(&alloc, &frac);
        prop_assume!(min_norm_inside(&alloc, &feasible, 0.0));
        // Largest k >= 1 for which the min-norm solution with yaw k tau_z stays in the box.
        let f = feasible.as_vector();
        let u0 = alloc.pseudo_inverse() * Vector4::new(f[0], f[1], f[2], 0.0);
        let y = alloc.pseudo_inverse() * Vector4::new(0.0, 0.0, 0.0, f[3]);
        let (lo, hi) = (af.omega_min_rad_s * af.omega_min_rad_s, af.omega_max_rad_s * af.omega_max_rad_s);
        let (k, bind) = (0..af.rotor_count()).fold((Real::INFINITY, 0), |(k, b), i| {
            let ki = if y[i] > 0.0 { (hi - u0[i]) / y[i] } else if y[i] < 0.0 { (lo - u0[i]) / y[i] } else { Real::INFINITY };
            if ki < k { (ki, i) } else { (k, b) }
        });
        prop_assume!(k.is_finite() && k >= 1.0);
        // The allocator counts a speed^2 within 64 eps u_max of the box as inside (its rounding
        // tolerance, BOX_TOL_REL): a 0.1 % yaw excess that moves the binding rotor by less than
        // that is not saturation. Require twice it (f64: 2.8e-14 u_max, never binding; f32: 1.5e-5).
        prop_assume!(1e-3 * k * y[bind].abs() > 128.0 * Real::EPSILON * hi);
        let mut boundary = feasible;
        boundary.torque_frd_nm.z *= k;
        let mut desired = boundary;
        desired.torque_frd_nm.z *= 1.001;
        let out = alloc.allocate(&desired);
        assert_well_formed(&alloc, &desired, &out);
        prop_assert!(out.saturated);
        let (b, p) = (boundary.as_vector(), out.produced.as_vector());
        for k in 0..3 {
            prop_assert!((p[k] - b[k]).abs() <= 1e3 * TOL * s[k], "axis {}: {:e} -> {:e}", k, b[k], p[k]);
        }
        prop_assert!(p[3] * b[3] >= 0.0 && p[3].abs() >= b[3].abs() - 1e3 * TOL * s[3], "yaw {:e} -> {:e}", b[3], p[3]);
    }

    /// Roll/pitch beyond what any thrust allows: scaled down together (direction kept) to the
    /// largest feasible size (rotors on both limits), and a yaw request never reduces it.
    #[test]
    fn roll_pitch_scaled_together(index in 0..AIRFRAMES, dir in 0.0..core::f64::consts::TAU, yaw in -1.0..1.0 as Real) {
        let alloc = Allocator::new(&airframe(index));
        let af = alloc.airframe();
        let s = full_scale(&alloc);
        let dir = dir as Real;
        let (dx, dy): (Real, Real) = (5.0 * ComplexField::cos(dir), 5.0 * ComplexField::sin(dir));
        let no_yaw = wrench(Vector4::new(0.5 * s[0], dx * s[1], dy * s[2], 0.0));
        let out = alloc.allocate(&no_yaw);
        assert_well_formed(&alloc, &no_yaw, &out);
        prop_assert!(out.saturated);
        let p = out.produced.as_vector();
        // Same direction: cross product of (tau_x, tau_y), normalised by full scale, is ~0.
        let (px, py) = (p[1] / s[1], p[2] / s[2]);
        prop_assert!((px * dy - py * dx).abs() <= 1e3 * TOL, "direction changed: ({}, {}) vs ({}, {})", px, py, dx, dy);
        prop_assert!(px * dx + py * dy > 0.0, "roll/pitch lost");
        prop_assert!(p[3].abs() <= TOL * s[3], "yaw {:e} appeared", p[3]);
        // Largest feasible: one rotor on each limit (else a shift and a larger scale would fit).
        let n = af.rotor_count();
        prop_assert!(out.omega_rad_s[..n].iter().any(|w| on(*w, af.omega_min_rad_s, af)), "{:?}", out.omega_rad_s);
        prop_assert!(out.omega_rad_s[..n].iter().any(|w| on(*w, af.omega_max_rad_s, af)), "{:?}", out.omega_rad_s);

        // Adding a yaw request leaves roll and pitch as they were, and thrust no further from the
        // request than it was.
        let with_yaw = Wrench { torque_frd_nm: Vec3::new(no_yaw.torque_frd_nm.x, no_yaw.torque_frd_nm.y, yaw * s[3]), ..no_yaw };
        let out_yaw = alloc.allocate(&with_yaw);
        assert_well_formed(&alloc, &with_yaw, &out_yaw);
        let q = out_yaw.produced.as_vector();
        for k in 1..3 {
            prop_assert!((q[k] - p[k]).abs() <= TOL * s[k], "axis {} moved by yaw: {:e} -> {:e}", k, p[k], q[k]);
        }
        let d0 = no_yaw.thrust_n;
        prop_assert!((q[0] - d0).abs() <= (p[0] - d0).abs() + TOL * s[0], "thrust {:e} -> {:e} (request {:e})", p[0], q[0], d0);
        let yaw_nm = with_yaw.torque_frd_nm.z;
        prop_assert!(q[3] * yaw_nm >= -TOL * s[3] * s[3] && q[3].abs() <= yaw_nm.abs() + TOL * s[3], "yaw {:e} -> {:e}", yaw_nm, q[3]);
    }
}

/// `wrench_of_reported` is `wrench_of` with non-finite and negative speeds read as 0, and the
/// slots past the rotor count ignored whatever they hold (H14g).
#[test]
fn wrench_of_reported_zeroes_bad_speeds_and_ignores_absent_slots() {
    for airframe in [
        firmware::airframe::Airframe::quad_x(),
        firmware::airframe::Airframe::octo_x(0.25, 5.84e-6, 0.06 * 5.84e-6).expect("valid octo-x"),
    ] {
        let alloc = Allocator::new(&airframe);
        let n = airframe.rotor_count();
        let mut reported = [Real::NAN; firmware::airframe::MAX_ROTORS];
        let mut clean = [0.0; firmware::airframe::MAX_ROTORS];
        for i in 0..n {
            let w = 400.0 + 10.0 * i as Real;
            (reported[i], clean[i]) = match i % 4 {
                0 => (Real::NAN, 0.0),
                1 => (-5.0, 0.0),
                2 => (Real::INFINITY, 0.0),
                _ => (w, w),
            };
        }
        assert_eq!(alloc.wrench_of_reported(&reported), alloc.wrench_of(&clean));
        let got = alloc.wrench_of_reported(&reported);
        assert!(got.thrust_n.is_finite() && got.torque_frd_nm.iter().all(|t| t.is_finite()));
    }
}
