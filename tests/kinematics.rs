//! Inverse → forward round trips, cold starts over the workspace, and the analytic Jacobian
//! against finite differences.

mod common;

use hexacal::measurement::rng::Rng;
use hexacal::model::kinematics::jacobian;
use hexacal::model::{ForwardOptions, KinematicsError, Machine, Pose, forward, inverse};
use nalgebra::Vector3;

fn random_pose(rng: &mut Rng, machine: &Machine, tilt_deg: f64) -> Pose {
    let ws = &machine.workspace;
    let r = ws.radius_mm * rng.uniform().sqrt();
    let phi = std::f64::consts::TAU * rng.uniform();
    let z = ws.z_min_mm + (ws.z_max_mm - ws.z_min_mm) * rng.uniform();
    let a = tilt_deg * (2.0 * rng.uniform() - 1.0);
    let b = tilt_deg * (2.0 * rng.uniform() - 1.0);
    let c = 10.0 * (2.0 * rng.uniform() - 1.0);
    Pose::from_array([r * phi.cos(), r * phi.sin(), z, a, b, c])
}

#[test]
fn round_trip_ten_thousand_reachable_poses_from_a_cold_start() {
    let machine = Machine::builtin();
    let g = machine.geometry(machine.workspace.reference_tool_mm);
    let mut rng = Rng::new(1, 1);
    let mut tested = 0;
    let mut worst = 0.0f64;
    let mut tilted = 0;
    while tested < 10_000 {
        let pose = random_pose(&mut rng, &machine, 25.0);
        if machine.check_reachable(&g, &pose).is_err() {
            continue;
        }
        let t = pose.to_array();
        if t[3].abs() > 20.0 || t[4].abs() > 20.0 {
            tilted += 1;
        }
        let lengths = inverse(&g, &pose);
        let sol = forward(&g, &lengths, &machine.home, &ForwardOptions::default())
            .unwrap_or_else(|e| panic!("pose {t:?}: {e}"));
        let (dp, dr) = sol.pose.distance_to(&pose);
        // A rotation error seen at the platform joints (~300 mm away).
        worst = worst.max(dp).max(dr * 300.0);
        tested += 1;
    }
    assert!(worst < 1e-9, "worst round-trip error {worst:e} mm");
    assert!(tilted > 1000, "only {tilted} poses tilted beyond 20°");
}

#[test]
fn warm_start_along_a_path_takes_few_iterations() {
    let machine = Machine::builtin();
    let g = machine.geometry(100.0);
    let mut warm = Pose::from_array([150.0, 0.0, 150.0, 10.0, -10.0, 0.0]);
    let mut most = 0;
    for k in 1..=360 {
        let th = (k as f64).to_radians();
        let target =
            Pose::from_array([150.0 * th.cos(), 150.0 * th.sin(), 150.0, 10.0, -10.0, 0.0]);
        let sol = forward(&g, &inverse(&g, &target), &warm, &ForwardOptions::default())
            .expect("converges");
        assert!(
            sol.residual_mm <= 1e-12 || sol.residual_mm < 1e-10,
            "residual {}",
            sol.residual_mm
        );
        most = most.max(sol.iterations);
        warm = sol.pose;
    }
    assert!(most <= 4, "a warm solve took {most} iterations");
}

#[test]
fn cold_start_converges_everywhere_in_the_workspace_or_says_why() {
    // Over the whole commandable region of other machines too: every reachable pose converges
    // from home; unreachable ones are reported by the reachability check with a typed error.
    for variant in 0..4 {
        let machine = common::other_machine(variant);
        let g = machine.geometry(100.0);
        let mut rng = Rng::new(variant, 3);
        let mut reached = 0;
        for _ in 0..2000 {
            let pose = random_pose(&mut rng, &machine, 25.0);
            match machine.check_reachable(&g, &pose) {
                Ok(lengths) => {
                    let sol = forward(&g, &lengths, &machine.home, &ForwardOptions::default())
                        .unwrap_or_else(|e| {
                            panic!("machine {variant}, pose {:?}: {e}", pose.to_array())
                        });
                    assert!(sol.pose.distance_to(&pose).0 < 1e-9);
                    reached += 1;
                }
                Err(KinematicsError::OutOfStroke { .. } | KinematicsError::JointLimit { .. }) => {}
                Err(e) => panic!("unexpected error {e}"),
            }
        }
        assert!(
            reached > 1000,
            "machine {variant}: only {reached} reachable poses"
        );
    }
}

#[test]
fn lengths_out_of_reach_fail_with_a_typed_error() {
    let machine = Machine::builtin();
    let g = machine.geometry(100.0);
    let err = forward(&g, &[10.0; 6], &machine.home, &ForwardOptions::default()).unwrap_err();
    assert!(
        matches!(
            err,
            KinematicsError::NotConverged { .. } | KinematicsError::Singular
        ),
        "{err}"
    );
    let err = forward(
        &g,
        &[f64::NAN; 6],
        &machine.home,
        &ForwardOptions::default(),
    )
    .unwrap_err();
    assert!(matches!(err, KinematicsError::NotFinite(_)));
}

#[test]
fn analytic_jacobian_matches_central_differences() {
    let machine = Machine::builtin();
    let g = machine.geometry(100.0);
    let pose = Pose::from_array([80.0, -60.0, 180.0, 12.0, -8.0, 4.0]);
    let (j, _, _) = jacobian(&g, &pose);
    let h = 1e-6;
    for col in 0..6 {
        let mut v = Vector3::zeros();
        let mut w = Vector3::zeros();
        if col < 3 {
            v[col] = h
        } else {
            w[col - 3] = h
        }
        let mut plus = pose;
        plus.apply_twist(&v, &w);
        let mut minus = pose;
        minus.apply_twist(&(-v), &(-w));
        let lp = inverse(&g, &plus);
        let lm = inverse(&g, &minus);
        for row in 0..6 {
            let fd = (lp[row] - lm[row]) / (2.0 * h);
            assert!(
                (fd - j[(row, col)]).abs() < 1e-6,
                "J[{row},{col}] = {} vs {fd}",
                j[(row, col)]
            );
        }
    }
}

#[test]
fn a_factorisation_from_a_nearby_pose_gives_the_exact_solution_and_adjoint() {
    use hexacal::model::kinematics::{SolvedState, forward_with_state};
    use hexacal::model::lu6::Inverse6;
    use nalgebra::Vector6;
    let machine = Machine::builtin();
    let g = machine.geometry(100.0);
    let mut rng = Rng::new(11, 3);
    let mut replaced = 0;
    for k in 0..200 {
        let target = random_pose(&mut rng, &machine, 20.0);
        let lengths = inverse(&g, &target);
        // A start and a factorisation from up to ~1 mm away, as a previous pass leaves them.
        let offset = 10f64.powi(-(k % 4));
        let mut near = target;
        near.apply_twist(
            &Vector3::new(offset, -0.5 * offset, 0.3 * offset),
            &Vector3::new(1e-4 * offset, 0.0, -2e-4 * offset),
        );
        let (j_near, _, _) = jacobian(&g, &near);
        let mut slot = Inverse6::new(&j_near);
        let mut state = SolvedState::ZERO;
        let sol = forward_with_state(
            &g,
            &lengths,
            &near,
            &mut slot,
            &mut state,
            &ForwardOptions::default(),
        )
        .expect("converges");
        let (dp, dr) = sol.pose.distance_to(&target);
        assert!(dp < 1e-9 && dr < 1e-12, "pose off by {dp:e} mm, {dr:e} rad");
        let b = Vector6::new(0.6, -0.8, 0.0, 0.0, 0.0, 0.0);
        let left = slot.expect("factorised").solve_transpose(&b);
        let w = state
            .solve_transpose(slot.as_mut().expect("factorised"), &b)
            .expect("regular");
        let (j, _, _) = jacobian(&g, &sol.pose);
        let exact = j.transpose().lu().solve(&b).expect("regular");
        let err = (w - exact).amax() / exact.amax();
        assert!(
            err < 1e-12,
            "adjoint off by {err:e} (relative) at offset {offset} mm"
        );
        // The slot holds either the factorisation the solve left, refined against, or one
        // made at the solution, which then solves exactly by itself (the next pass starts
        // from it).
        let bare = slot.expect("factorised").solve_transpose(&b);
        let at_solution = (bare - exact).amax() / exact.amax() < 1e-12;
        assert!(
            at_solution || bare == left,
            "the slot holds neither factorisation at offset {offset} mm"
        );
        if bare != left {
            replaced += 1;
        }
    }
    // From the farther starts refining does not pay: the solution's own factorisation is kept.
    assert!(replaced > 0, "no factorisation was replaced");
}
