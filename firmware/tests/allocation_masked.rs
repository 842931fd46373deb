//! Masked allocation (failed rotors): rank loss and which axes are lost, which rotors are left,
//! yaw given up first on a quad minus one rotor, hexa-X / octo-X minus any one rotor keep every
//! axis with hover thrust and roll/pitch torque reproduced exactly.

use firmware::airframe::Airframe;
use firmware::allocation::{all_rotors_mask, Allocator, Authority};
use firmware::state::Wrench;
use firmware::{Real, Vec3, GRAVITY_M_S2};

mod common;
use common::allocation::{assert_close, full_scale};

fn octo() -> Airframe {
    Airframe::octo_x(0.25, 5.84e-6, 0.06 * 5.84e-6).expect("valid octo-x")
}

fn without(af: &Airframe, failed: &[usize]) -> Allocator {
    let mut mask = all_rotors_mask(af.rotor_count());
    for &i in failed {
        mask &= !(1 << i);
    }
    Allocator::with_mask(af, mask)
}

/// Speeds of failed rotors are 0; healthy ones within the limits.
fn assert_rotors_left(alloc: &Allocator, omega: &[Real], failed: &[usize], what: &str) {
    let af = alloc.airframe();
    for (i, w) in omega.iter().enumerate().take(af.rotor_count()) {
        if failed.contains(&i) {
            assert_eq!(*w, 0.0, "{what}: failed rotor {i} commanded {w}");
        } else {
            assert!(
                *w >= af.omega_min_rad_s && *w <= af.omega_max_rad_s,
                "{what}: rotor {i} at {w}"
            );
        }
    }
}

#[test]
fn full_mask_is_the_unmasked_allocator() {
    for af in [Airframe::quad_x(), Airframe::hexa_x(), octo()] {
        let a = Allocator::new(&af);
        let b = Allocator::with_mask(&af, u16::MAX);
        assert_eq!(a.authority(), Authority::Full);
        assert_eq!(b.mask(), all_rotors_mask(af.rotor_count()));
        let w = Wrench {
            thrust_n: 0.4 * af.max_thrust_n(),
            torque_frd_nm: Vec3::new(0.05, -0.03, 0.01),
        };
        assert_eq!(a.allocate(&w), b.allocate(&w));
    }
}

#[test]
fn rank_loss_gives_up_yaw_then_roll_pitch() {
    let quad = Airframe::quad_x();
    assert_eq!(without(&quad, &[0]).authority(), Authority::NoYaw);
    assert_eq!(without(&quad, &[0, 1]).authority(), Authority::ThrustOnly);
    assert_eq!(without(&quad, &[0, 2]).authority(), Authority::ThrustOnly);
    assert_eq!(
        without(&quad, &[0, 1, 2]).authority(),
        Authority::ThrustOnly
    );
    assert_eq!(without(&quad, &[0, 1, 2, 3]).authority(), Authority::None);
    for i in 0..6 {
        assert_eq!(
            without(&Airframe::hexa_x(), &[i]).authority(),
            Authority::Full
        );
    }
    for i in 0..8 {
        assert_eq!(without(&octo(), &[i]).authority(), Authority::Full);
    }
    // Axes as booleans.
    assert!(Authority::NoYaw.roll_pitch() && !Authority::NoYaw.yaw());
    assert!(Authority::ThrustOnly.thrust() && !Authority::ThrustOnly.roll_pitch());
    assert!(!Authority::None.thrust());
}

#[test]
fn no_healthy_rotor_refuses_everything() {
    let quad = Airframe::quad_x();
    let a = without(&quad, &[0, 1, 2, 3]);
    let out = a.allocate(&Wrench {
        thrust_n: 10.0,
        torque_frd_nm: Vec3::zeros(),
    });
    assert!(out.saturated);
    assert!(out.omega_rad_s.iter().all(|w| *w == 0.0));
    assert_eq!(out.produced.thrust_n, 0.0);
}

/// Quad minus one: thrust, roll and pitch come out as asked; yaw is whatever follows, and the
/// allocation says so (saturated, yaw unallocated).
#[test]
fn quad_minus_one_keeps_thrust_roll_pitch_gives_up_yaw() {
    let quad = Airframe::quad_x();
    for dead in 0..4 {
        let a = without(&quad, &[dead]);
        let scale = full_scale(&a);
        // Hover of a 1 kg vehicle (1.5 kg is out of reach: with zero roll/pitch torque the two
        // rotors of the healthy diagonal carry everything), a small roll/pitch torque and a yaw
        // request.
        // The roll/pitch torque of the rotor opposite the dead one (which idles at zero roll/pitch
        // torque, so only this half-plane of roll/pitch torques is reachable).
        let p = quad.rotors()[dead].position_frd_m;
        let desired = Wrench {
            thrust_n: 1.0 * GRAVITY_M_S2,
            torque_frd_nm: Vec3::new(p[1], -p[0], 0.0) * 0.1 + Vec3::new(0.0, 0.0, 0.05),
        };
        let out = a.allocate(&desired);
        assert_rotors_left(&a, &out.omega_rad_s, &[dead], "quad");
        let mut trp = out.produced;
        trp.torque_frd_nm.z = desired.torque_frd_nm.z;
        assert_close(&trp, &desired, &scale, "thrust/roll/pitch");
        assert!(out.saturated, "a lost axis is reported");
        // Yaw is not what was asked: three rotors cannot balance their drag torques.
        assert!(
            out.unallocated.torque_frd_nm.z.abs() > 1e-3,
            "rotor {dead}: yaw {:e}",
            out.unallocated.torque_frd_nm.z
        );
    }
}

/// Octo-X minus any one rotor: hover thrust plus roll/pitch/yaw torque reproduced exactly (not
/// saturated), the dead rotor at 0.
#[test]
fn octo_minus_one_keeps_every_axis() {
    let af = octo();
    for dead in 0..af.rotor_count() {
        let a = without(&af, &[dead]);
        let scale = full_scale(&a);
        let desired = Wrench {
            thrust_n: 2.5 * GRAVITY_M_S2,
            torque_frd_nm: Vec3::new(0.3, -0.3, 0.02),
        };
        let out = a.allocate(&desired);
        let what = format!("octo-x minus rotor {dead}");
        assert_rotors_left(&a, &out.omega_rad_s, &[dead], &what);
        assert!(!out.saturated, "{what}: {out:?}");
        assert_close(&out.produced, &desired, &scale, &what);
    }
}

/// Hexa-X (alternating spins) minus any one rotor keeps rank 4, but hovering needs a yaw torque
/// (the rotor opposite the dead one must stop too, so the drag torques no longer cancel;
/// Michieletto et al. 2017): thrust, roll and pitch are reproduced exactly, yaw gives way.
#[test]
fn hexa_minus_one_keeps_thrust_roll_pitch_yaw_gives_way() {
    let af = Airframe::hexa_x();
    let mut yaw_gave_way = 0;
    for dead in 0..af.rotor_count() {
        let a = without(&af, &[dead]);
        assert_eq!(a.authority(), Authority::Full);
        let scale = full_scale(&a);
        let desired = Wrench {
            thrust_n: 2.0 * GRAVITY_M_S2,
            torque_frd_nm: Vec3::new(0.03, -0.03, 0.0),
        };
        let out = a.allocate(&desired);
        let what = format!("hexa-x minus rotor {dead}");
        assert_rotors_left(&a, &out.omega_rad_s, &[dead], &what);
        let mut trp = out.produced;
        trp.torque_frd_nm.z = desired.torque_frd_nm.z;
        assert_close(&trp, &desired, &scale, &what);
        if out.saturated {
            // Only yaw gave way.
            assert!(
                out.unallocated.torque_frd_nm.z.abs() > 1e-4,
                "{what}: {out:?}"
            );
            yaw_gave_way += 1;
        }
    }
    assert!(yaw_gave_way >= 3, "yaw gave way {yaw_gave_way} times of 6");
}

/// Saturated requests with a dead rotor: thrust and roll/pitch keep priority over yaw.
#[test]
fn octo_minus_one_saturated_yaw_gives_way_first() {
    let af = octo();
    let a = without(&af, &[2]);
    let scale = full_scale(&a);
    let desired = Wrench {
        thrust_n: 2.5 * GRAVITY_M_S2,
        torque_frd_nm: Vec3::new(0.2, 0.1, 5.0),
    };
    let out = a.allocate(&desired);
    assert!(out.saturated);
    assert_rotors_left(&a, &out.omega_rad_s, &[2], "octo");
    let mut trp = out.produced;
    trp.torque_frd_nm.z = desired.torque_frd_nm.z;
    assert_close(&trp, &desired, &scale, "thrust/roll/pitch kept");
    assert!(out.produced.torque_frd_nm.z.abs() < desired.torque_frd_nm.z.abs());
}

#[test]
fn set_mask_recomputes() {
    let af = octo();
    let mut a = Allocator::new(&af);
    a.set_mask(all_rotors_mask(8) & !(1 << 3));
    assert_eq!(a, without(&af, &[3]));
    a.set_mask(all_rotors_mask(8));
    assert_eq!(a, Allocator::new(&af));
}
