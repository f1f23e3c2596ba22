//! The scene builder, without a GPU: geometry that must agree with the kinematics and the
//! magnified trajectories.

use glam::Vec3;
use hexacal::measurement::Scheme;
use hexacal::model::{StrutModel, inverse};
use hexacal::scene::{self, IterationSel, SceneError, StripKind, ViewState};
use hexacal::study::Study;

mod common;

fn study() -> &'static Study {
    common::builtin_study()
}

#[test]
fn strut_ends_are_the_joints_of_the_forward_kinematics_pose() {
    let s = study();
    for (test, angle) in [("d", 0.0f32), ("k", 123.0), ("o", 250.0)] {
        let v = ViewState {
            test: test.into(),
            scheme: Scheme::Proposed,
            angle_deg: angle,
            ..ViewState::default()
        };
        let built = scene::build(s, &v).expect("scene");
        let t = s.plan.resolve(test).expect("test");
        let real = StrutModel::real(
            &s.machine,
            t.tool_length_mm,
            &s.scenario.truth,
            &s.scenario.platform_errors,
        );
        assert_eq!(built.facts.strut_ends.len(), 6);
        // Inverse kinematics of the real machine at the drawn platform must give the drawn
        // strut lengths: the ends are a consistent pose, not six independent points.
        for (i, (q, p)) in built.facts.strut_ends.iter().enumerate() {
            let qi = real.geometry.base[i];
            assert!((*q - Vec3::new(qi.x as f32, qi.y as f32, qi.z as f32)).length() < 1e-3);
            assert!(((*p - *q).length() - built.facts.strut_lengths[i]).abs() < 1e-3);
        }
        // The pose the controller commands, realised by the real machine, puts the platform
        // joints where the scene drew them.
        let params = s
            .trace_view(Scheme::Proposed, test, v.direction, IterationSel::Last)
            .expect("trace")
            .params;
        let controller = StrutModel::new(&s.machine, t.tool_length_mm, &params);
        let commanded = t.pose_at(s.plan.radius_mm, f64::from(angle).to_radians());
        let pose = real
            .realise(&controller.command(&commanded), &commanded)
            .expect("reachable")
            .pose;
        let lengths = inverse(&real.geometry, &pose);
        for (i, length) in lengths.iter().enumerate() {
            let pi = pose.position + pose.rotation * real.geometry.platform[i];
            let drawn = built.facts.strut_ends[i].1;
            assert!((drawn - Vec3::new(pi.x as f32, pi.y as f32, pi.z as f32)).length() < 1e-3);
            assert!((*length as f32 - built.facts.strut_lengths[i]).abs() < 1e-3);
        }
    }
}

#[test]
fn the_magnified_trajectory_sits_at_r_plus_m_delta_r() {
    let s = study();
    for m in [10.0f32, 500.0, 10_000.0] {
        let v = ViewState {
            test: "f".into(),
            scheme: Scheme::Default,
            magnification: m,
            ..ViewState::default()
        };
        let built = scene::build(s, &v).expect("scene");
        let trace = s
            .trace_view(Scheme::Default, "f", v.direction, IterationSel::Last)
            .expect("trace");
        let strip = built
            .lines
            .iter()
            .find(|l| l.kind == StripKind::Trajectory)
            .expect("trajectory");
        let c = built.facts.circle_center;
        for (k, (th, d)) in trace.theta.iter().zip(&trace.measured_um).enumerate() {
            let p = strip.points[k] - c;
            // At high magnification the radius may pass through zero: compare the point.
            let expected = (150.0 + f64::from(m) * d * 1e-3) as f32;
            let at = Vec3::new(
                expected * (*th as f32).cos(),
                expected * (*th as f32).sin(),
                0.0,
            );
            assert!(
                (p - at).length() < 1e-3 * expected.abs().max(1.0),
                "{p} vs {at}"
            );
            if expected > 0.0 {
                assert!((p.truncate().length() - expected).abs() < 1e-3 * expected);
            }
            assert!(p.z.abs() < 1e-3);
        }
    }
}

#[test]
fn unknown_tests_and_bad_magnifications_are_refused() {
    let s = study();
    let bad = ViewState {
        test: "z".into(),
        ..ViewState::default()
    };
    match scene::build(s, &bad) {
        Err(SceneError::UnknownTest { name, known }) => {
            assert_eq!(name, "z");
            assert!(known.contains("a, b, c"));
        }
        other => panic!("expected an unknown test, got {other:?}"),
    }
    let bad = ViewState {
        magnification: 1e6,
        ..ViewState::default()
    };
    assert!(matches!(
        scene::build(s, &bad),
        Err(SceneError::Magnification(_))
    ));
}

#[test]
fn the_scale_bar_is_a_round_length_at_the_magnification() {
    for (m, want) in [
        (500.0f32, 100.0f32),
        (10.0, 5000.0),
        (10_000.0, 5.0),
        (50.0, 1000.0),
    ] {
        assert_eq!(scene::nice_scale_um(m, 50.0), want, "×{m}");
    }
}

#[test]
fn the_test_list_metrics_and_paired_views_agree_with_one_view_at_a_time() {
    use hexacal::measurement::Direction;
    let s = study();
    for scheme in [Scheme::Default, Scheme::ConvB, Scheme::Proposed] {
        let metrics = s.test_figures(scheme, IterationSel::Last).expect("figures");
        assert_eq!(metrics.len(), s.plan.tests.len());
        for (name, m) in metrics
            .iter()
            .filter(|(n, _)| ["a", "g", "o"].contains(&n.as_str()))
        {
            let view = s
                .trace_view(scheme, name, Direction::Ccw, IterationSel::Last)
                .expect("view");
            let trace = hexacal::measurement::Trace {
                test: name.clone(),
                direction: Direction::Ccw,
                holder: String::new(),
                tool_length_mm: 0.0,
                center_mm: [0.0; 3],
                orientation_deg: [0.0; 2],
                fixed_ball_mm: [0.0; 3],
                angles_deg: view.theta.iter().map(|a| a.to_degrees()).collect(),
                deviation_um: view.measured_um.clone(),
            };
            let one =
                hexacal::evaluation::circle_metrics(&[&trace], s.plan.radius_mm).expect("one");
            // The test's figures hold each direction's, from the traces the view shows.
            let f = m.as_ref().expect("figures of the test");
            let (_, m) = f
                .directions
                .iter()
                .find(|(d, _)| d == "ccw")
                .expect("the CCW run");
            assert!(
                (m.circularity_um - one.circularity_um).abs() < 1e-6,
                "{scheme} {name}"
            );
            assert!(
                (m.center_deviation_um - one.center_deviation_um).abs() < 1e-6,
                "{scheme} {name}"
            );
        }
        let both = s
            .trace_views(
                scheme,
                "k",
                &[Direction::Ccw, Direction::Cw],
                IterationSel::Index(1),
            )
            .expect("both");
        for (d, paired) in [Direction::Ccw, Direction::Cw].into_iter().zip(&both) {
            let alone = s
                .trace_view(scheme, "k", d, IterationSel::Index(1))
                .expect("one");
            assert_eq!(paired.work_offset_mm, alone.work_offset_mm);
            assert_eq!(paired.predicted_um, alone.predicted_um);
            let worst = paired
                .measured_um
                .iter()
                .zip(&alone.measured_um)
                .fold(0.0f64, |a, (x, y)| a.max((x - y).abs()));
            assert!(worst < 1e-9, "{scheme} {d:?}: {worst}");
        }
    }
}
