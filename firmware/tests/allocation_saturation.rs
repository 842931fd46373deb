//! Control allocation when saturated: huge, negative, non-finite and absurd requests give
//! finite speeds within the limits, and thrust + roll/pitch keep priority over yaw.

use firmware::airframe::{Airframe, MAX_ROTORS};
use firmware::allocation::Allocator;
use firmware::state::Wrench;
use firmware::{Real, Vec3};
use nalgebra::{ComplexField, Vector4};

mod common;
use common::allocation::*;

#[test]
fn huge_thrust_saturates_at_max_thrust() {
    for index in 0..AIRFRAMES {
        let alloc = Allocator::new(&airframe(index));
        let af = alloc.airframe();
        let max = af.max_thrust_n();
        let desired = wrench(Vector4::new(10.0 * max, 0.0, 0.0, 0.0));
        let out = alloc.allocate(&desired);
        assert_well_formed(&alloc, &desired, &out);
        assert!(out.saturated);
        assert!((out.produced.thrust_n - max).abs() <= TOL * max, "{out:?}");
        assert!((out.unallocated.thrust_n - 9.0 * max).abs() <= TOL * max);
        for w in &out.omega_rad_s[..af.rotor_count()] {
            assert!(on(*w, af.omega_max_rad_s, af), "{:?}", out.omega_rad_s);
        }
    }
}

#[test]
fn negative_thrust_saturates_at_min_thrust() {
    for index in 0..AIRFRAMES {
        let alloc = Allocator::new(&airframe(index));
        let af = alloc.airframe();
        let desired = wrench(Vector4::new(-5.0, 0.0, 0.0, 0.0));
        let out = alloc.allocate(&desired);
        assert_well_formed(&alloc, &desired, &out);
        assert!(out.saturated);
        let w0 = af.omega_min_rad_s;
        let min = af.rotors().iter().map(|r| r.c_t * w0 * w0).sum::<Real>();
        assert!((out.produced.thrust_n - min).abs() <= TOL * af.max_thrust_n());
    }
}

/// Full roll at low thrust needs more thrust than requested: roll is kept exactly and thrust rises
/// by the least amount (a rotor sits on w_min).
#[test]
fn roll_at_low_thrust_raises_thrust_minimally() {
    for index in 0..AIRFRAMES {
        let alloc = Allocator::new(&airframe(index));
        let af = alloc.airframe();
        let s = full_scale(&alloc);
        // A hover-level roll torque at 5 % of max thrust: infeasible without more thrust.
        let desired = wrench(Vector4::new(0.05 * s[0], 0.1 * s[1], 0.0, 0.0));
        assert!(!min_norm_inside(&alloc, &desired, 0.0), "test premise");
        let out = alloc.allocate(&desired);
        assert_well_formed(&alloc, &desired, &out);
        assert!(out.saturated);
        let (d, p) = (desired.as_vector(), out.produced.as_vector());
        for k in 1..4 {
            assert!(
                (p[k] - d[k]).abs() <= TOL * s[k],
                "axis {k}: {:e} -> {:e}",
                d[k],
                p[k]
            );
        }
        assert!(p[0] > d[0], "thrust not raised: {p:?}");
        let lowest = out.omega_rad_s[..af.rotor_count()]
            .iter()
            .fold(Real::INFINITY, |m, w| m.min(*w));
        assert!(
            on(lowest, af.omega_min_rad_s, af),
            "thrust raised more than needed: lowest rotor {lowest}"
        );
    }
}

#[test]
fn non_finite_request_gives_finite_minimum_speeds() {
    let bad = [
        Vector4::new(Real::NAN, 0.0, 0.0, 0.0),
        Vector4::new(10.0, Real::NAN, 0.0, 0.0),
        Vector4::new(10.0, 0.0, Real::INFINITY, 0.0),
        Vector4::new(10.0, 0.0, 0.0, Real::NEG_INFINITY),
        Vector4::from_element(Real::NAN),
    ];
    for index in 0..AIRFRAMES {
        let alloc = Allocator::new(&airframe(index));
        let af = alloc.airframe();
        for v in bad {
            let desired = wrench(v);
            let out = alloc.allocate(&desired);
            assert_well_formed(&alloc, &desired, &out);
            assert!(out.saturated);
            for w in &out.omega_rad_s[..af.rotor_count()] {
                assert_eq!(*w, af.omega_min_rad_s);
            }
            for (k, d) in v.iter().enumerate() {
                if !d.is_finite() {
                    assert_eq!(out.unallocated.as_vector()[k], 0.0);
                }
            }
        }
    }
}

#[test]
fn absurdly_large_finite_request_stays_finite() {
    let alloc = Allocator::new(&airframe(2));
    for v in [
        Vector4::new(Real::MAX, Real::MAX, -Real::MAX, Real::MAX),
        Vector4::new(1.0, Real::MAX, 0.0, 0.0),
        Vector4::new(-Real::MAX, 0.0, 0.0, Real::MAX),
    ] {
        let desired = wrench(v);
        let out = alloc.allocate(&desired);
        assert_well_formed(&alloc, &desired, &out);
        assert!(out.saturated);
    }
}

/// An absurd thrust with a modest roll: thrust drops just below the maximum so that the roll is
/// still produced in full.
#[test]
fn absurd_thrust_keeps_roll() {
    for index in 0..AIRFRAMES {
        let alloc = Allocator::new(&airframe(index));
        let s = full_scale(&alloc);
        let desired = wrench(Vector4::new(Real::MAX, 0.05 * s[1], -0.02 * s[2], 0.0));
        let out = alloc.allocate(&desired);
        assert_well_formed(&alloc, &desired, &out);
        assert!(out.saturated);
        let (d, p) = (desired.as_vector(), out.produced.as_vector());
        for k in 1..4 {
            assert!(
                (p[k] - d[k]).abs() <= TOL * s[k],
                "axis {k}: {:e} -> {:e}",
                d[k],
                p[k]
            );
        }
        let max = alloc.airframe().max_thrust_n();
        assert!(
            p[0] < max && p[0] > 0.8 * max,
            "thrust {} of max {max}",
            p[0]
        );
    }
}

#[test]
fn hover_is_equal_speeds() {
    for index in 0..3 {
        let alloc = Allocator::new(&airframe(index));
        let af = alloc.airframe();
        let n = af.rotor_count();
        let thrust = 1.5 * 9.81;
        let out = alloc.allocate(&wrench(Vector4::new(thrust, 0.0, 0.0, 0.0)));
        assert!(!out.saturated);
        let w = (thrust / (n as Real * af.rotors()[0].c_t)).sqrt();
        for wi in &out.omega_rad_s[..n] {
            assert!((wi - w).abs() <= TOL * w, "{:?}", out.omega_rad_s);
        }
    }
}

#[test]
fn wrench_of_matches_hand_computation() {
    let alloc = Allocator::new(&Airframe::quad_x());
    let c_t = 5.84e-6;
    let c_q = 0.06 * c_t;
    let mut omega = [0.0; MAX_ROTORS];
    omega[..4].copy_from_slice(&[500.0, 600.0, 700.0, 800.0]);
    omega[7] = 1e6; // unused slot: ignored
    let u = [500.0 * 500.0, 600.0 * 600.0, 700.0 * 700.0, 800.0 * 800.0];
    let want = Wrench {
        thrust_n: c_t * (u[0] + u[1] + u[2] + u[3]),
        torque_frd_nm: Vec3::new(
            c_t * 0.22 * (-u[0] + u[1] + u[2] - u[3]),
            c_t * 0.13 * (u[0] - u[1] + u[2] - u[3]),
            c_q * (u[0] + u[1] - u[2] - u[3]),
        ),
    };
    let got = alloc.wrench_of(&omega);
    assert_close(&got, &want, &full_scale(&alloc), "wrench_of");
}

#[test]
fn airframe_accessor_returns_the_airframe() {
    let af = airframe(4);
    let alloc = Allocator::new(&af);
    assert_eq!(alloc.airframe(), &af);
    assert_eq!(*alloc.effectiveness(), af.effectiveness());
}

#[test]
fn pseudo_inverse_is_a_right_inverse() {
    for index in 0..3 {
        let alloc = Allocator::new(&airframe(index));
        let gg = alloc.effectiveness() * alloc.pseudo_inverse();
        let id = nalgebra::Matrix4::<Real>::identity();
        // Entry (k, j) of G G^+ is dimensionless up to the row scales; compare in scaled form.
        let s = full_scale(&alloc);
        for k in 0..4 {
            for j in 0..4 {
                let v = gg[(k, j)] * s[j] / s[k];
                let want = id[(k, j)];
                assert!((v - want).abs() <= TOL, "G G^+ [{k}][{j}] = {}", gg[(k, j)]);
            }
        }
        // Rows of G^+ beyond the rotor count are zero.
        let n = alloc.airframe().rotor_count();
        assert!(alloc
            .pseudo_inverse()
            .rows(n, MAX_ROTORS - n)
            .iter()
            .all(|v| *v == 0.0));
    }
}
