//! Unit tests of the solve's internals (the strut state, its curvature and factorisation).

use super::*;
use crate::model::machine::Machine;

/// The curvature term is the second-order part of the strut lengths' change: what is left
/// after it shrinks eightfold when the twist halves (third order), where what is left
/// after the first-order part alone shrinks fourfold.
#[test]
fn the_curvature_correction_is_the_second_order_term() {
    let machine = Machine::builtin();
    let g = machine.geometry(100.0);
    let pose = Pose::from_array([120.0, -80.0, 150.0, 12.0, -8.0, 5.0]);
    let lengths = inverse(&g, &pose);
    let state = StrutState::at_pose(&g, &pose, &lengths);
    let direction = Vector6::new(0.7, -0.4, 0.5, 2e-3, -1e-3, 3e-3);
    let left = |h: f64| {
        let s = direction * h;
        let mut moved = pose;
        moved.apply_twist(
            &Vector3::new(s[0], s[1], s[2]),
            &Vector3::new(s[3], s[4], s[5]),
        );
        let after = inverse(&g, &moved);
        let first = state.rate(&s);
        let second = state.curvature(&s, &lengths);
        let mut both = 0.0f64;
        let mut linear = 0.0f64;
        for i in 0..STRUTS {
            let change = after[i] - lengths[i];
            linear = linear.max((change - first[i]).abs());
            both = both.max((change - first[i] - second[i]).abs());
        }
        (linear, both)
    };
    let (l1, b1) = left(0.4);
    let (l2, b2) = left(0.2);
    assert!(
        (3.5..4.5).contains(&(l1 / l2)),
        "first-order remainder ratio {}",
        l1 / l2
    );
    assert!(
        (7.0..9.0).contains(&(b1 / b2)),
        "second-order remainder ratio {}",
        b1 / b2
    );
    assert!(b1 < 1e-2 * l1, "the correction leaves {b1:e} of {l1:e}");
}

/// A factorisation made in place matches one made by value, and a singular Jacobian
/// (every strut along one line) empties the slot instead of leaving a stale one in it.
#[test]
fn a_factorisation_in_place_matches_and_a_singular_one_empties_its_slot() {
    let machine = Machine::builtin();
    let g = machine.geometry(100.0);
    let pose = Pose::from_array([120.0, -80.0, 150.0, 12.0, -8.0, 5.0]);
    let state = StrutState::at_pose(&g, &pose, &inverse(&g, &pose));
    let j = jacobian_of(&state.units, &state.rotated);
    let mut slot = Some(Inverse6::new(&Matrix6::identity()).expect("regular"));
    let b = Vector6::new(0.3, -1.0, 0.2, 0.7, 0.1, -0.4);
    let x = state.factorise_into(&mut slot).expect("regular").solve(&b);
    let by_value = Inverse6::new(&j).expect("regular").solve(&b);
    assert_eq!(x, by_value);
    let mut lu_slot = None;
    let y = state
        .factorise_into::<Lu6>(&mut lu_slot)
        .expect("regular")
        .solve(&b);
    assert_eq!(y, Lu6::new(&j).expect("regular").solve(&b));
    let mut singular = state;
    singular.units = [Vector3::new(0.0, 0.0, 1.0); STRUTS];
    singular.rotated = [Vector3::new(1.0, 0.0, 0.0); STRUTS];
    assert!(matches!(
        singular.factorise_into(&mut slot),
        Err(KinematicsError::Singular)
    ));
    assert!(slot.is_none(), "a singular Jacobian left a factorisation");
    assert!(singular.factorise_into(&mut lu_slot).is_err() && lu_slot.is_none());
}

/// A solve one 1 kHz sample back along a circle (17 µm) ends in one corrected step.
#[test]
fn a_warm_solve_one_sample_back_takes_one_step() {
    let machine = Machine::builtin();
    let g = machine.geometry(100.0);
    let at =
        |th: f64| Pose::from_array([150.0 * th.cos(), 150.0 * th.sin(), 150.0, 10.0, -10.0, 0.0]);
    let step = (1000.0 / 60.0 / 1000.0) / 150.0;
    let target = at(0.3);
    let lengths = inverse(&g, &target);
    let s = forward(&g, &lengths, &at(0.3 - step), &ForwardOptions::default()).expect("converges");
    assert_eq!(s.iterations, 1);
    assert!(s.residual_mm <= 1e-12);
    let (dp, dr) = s.pose.distance_to(&target);
    assert!(dp < 1e-9 && dr < 1e-12, "{dp:e} mm, {dr:e} rad");
}
