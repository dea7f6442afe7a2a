//! Continuous actions of the physics worlds: each discrete action is exactly
//! the continuous point it stands for (bit-identical episodes), other points
//! push in between, and bad actions are errors before anything moves.

use cadent::{Env, EnvConfig, EnvError, Step, Variant};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn build(name: &str, v: Variant, overrides: &[&str]) -> Box<dyn Env> {
    let o: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
    EnvConfig::load(name, &o).unwrap().build(v).unwrap()
}

/// Plays the same random discrete actions on two environments, one through
/// `step` and one through `step_continuous` at the actions' points, over
/// several episodes; every step must be identical.
fn discrete_equals_points(name: &str, v: Variant, episodes: u64) {
    let mut a = build(name, v, &[]);
    let mut b = build(name, v, &[]);
    let n = a.spec().n_actions();
    let points: Vec<Vec<f64>> = (0..n).map(|i| a.action_point(i).unwrap()).collect();
    assert!(a.action_point(n).is_none());
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let mut steps = 0;
    for seed in 0..episodes {
        assert_eq!(a.reset(seed), b.reset(seed));
        loop {
            let act = rng.random_range(0..n);
            let sa: Step = a.step(act).unwrap();
            let sb: Step = b.step_continuous(&points[act]).unwrap();
            assert_eq!(sa, sb, "{name} {v}: seed {seed}, step {steps}");
            for (x, y) in sa.obs.as_slice().iter().zip(sb.obs.as_slice()) {
                assert_eq!(x.to_bits(), y.to_bits(), "{name}: bit-identical readouts");
            }
            steps += 1;
            if sa.terminated || sa.truncated {
                break;
            }
        }
    }
    assert!(steps > 100);
}

#[test]
fn rover_discrete_actions_are_the_points_minus_one_zero_plus_one() {
    let e = build("mountain_car_collection", Variant::Target, &[]);
    assert_eq!(e.continuous_dim(), 1);
    let pts: Vec<Vec<f64>> = (0..3).map(|i| e.action_point(i).unwrap()).collect();
    assert_eq!(pts, vec![vec![-1.0], vec![0.0], vec![1.0]]);
    for v in Variant::ALL {
        discrete_equals_points("mountain_car_collection", v, 3);
    }
}

#[test]
fn warehouse_discrete_actions_are_the_unit_directions_and_zero() {
    let e = build("warehouse_robotics", Variant::Target, &[]);
    assert_eq!(e.continuous_dim(), 2);
    let pts: Vec<Vec<f64>> = (0..5).map(|i| e.action_point(i).unwrap()).collect();
    assert_eq!(
        pts,
        vec![
            vec![0.0, 1.0],
            vec![1.0, 0.0],
            vec![0.0, -1.0],
            vec![-1.0, 0.0],
            vec![0.0, 0.0]
        ]
    );
    for v in Variant::ALL {
        discrete_equals_points("warehouse_robotics", v, 3);
    }
}

/// Horizontal velocity after one control step from the same start.
fn rover_vx(push: f64) -> f64 {
    let mut e = build("mountain_car_collection", Variant::Target, &[]);
    e.reset(1);
    e.step_continuous(&[push]).unwrap().obs[2]
}

#[test]
fn rover_push_scales_with_the_fraction_and_clamps() {
    let (l, h, f, z) = (rover_vx(-1.0), rover_vx(0.5), rover_vx(1.0), rover_vx(0.0));
    assert!(l < z && z < h && h < f, "{l} {z} {h} {f}");
    assert_eq!(rover_vx(7.0), f, "clamped to +1");
    assert_eq!(rover_vx(-3.0), l, "clamped to -1");
    assert_eq!(rover_vx(-0.0), z, "-0 is no push");
}

#[test]
fn rover_any_nonzero_push_uses_one_battery_unit() {
    let mut e = build(
        "mountain_car_collection",
        Variant::Target,
        &["target.battery.capacity=2", "target.battery.initial=1.0"],
    );
    e.reset(0);
    let s = e.step_continuous(&[0.01]).unwrap();
    assert!(s.labels.is_empty());
    assert_eq!(s.obs[5], 2.0, "one of two units left: level 2");
    let s = e.step_continuous(&[0.0]).unwrap();
    assert_eq!(s.obs[5], 2.0, "no push, no drain");
    let s = e.step_continuous(&[-0.2]).unwrap();
    assert_eq!(s.obs[5], 0.0);
    assert!(s
        .labels
        .contains(cadent::env::mountain_car_collection::BATTERY_EMPTY));
}

/// Displacement in one control step of the warehouse target from the same start.
fn robot_v(u: [f64; 2]) -> (f64, f64) {
    let mut e = build("warehouse_robotics", Variant::Target, &[]);
    let o = e.reset(2);
    let s = e.step_continuous(&u).unwrap();
    (s.obs[0] - o[0], s.obs[1] - o[1])
}

#[test]
fn warehouse_push_is_a_vector_scaled_onto_the_unit_circle() {
    let (ex, ey) = robot_v([1.0, 0.0]);
    assert!(ex > 0.5 && ey.abs() < 1e-6 * ex, "{ex} {ey}");
    let (hx, _) = robot_v([0.5, 0.0]);
    assert!(0.0 < hx && hx < ex);
    let (dx, dy) = robot_v([0.3, 0.4]);
    assert!(dx > 0.0 && dy > 0.0);
    // Longer than 1: the same as its direction at unit length.
    let s = std::f64::consts::FRAC_1_SQRT_2;
    assert_eq!(robot_v([1.0, 1.0]), robot_v([s, s]));
    assert_eq!(robot_v([3.0, 0.0]), (ex, ey));
    assert_eq!(robot_v([-0.0, 0.0]), robot_v([0.0, 0.0]));
}

#[test]
fn bad_continuous_actions_are_errors_and_change_nothing() {
    for (name, dim) in [("mountain_car_collection", 1), ("warehouse_robotics", 2)] {
        let mut e = build(name, Variant::Source, &[]);
        let ok = vec![0.25; dim];
        assert_eq!(e.step_continuous(&ok).unwrap_err(), EnvError::NotReset);
        let o = e.reset(4);
        for bad in [
            vec![],
            vec![0.0; dim + 1],
            vec![f64::NAN; dim],
            vec![f64::INFINITY; dim],
        ] {
            let err = e.step_continuous(&bad).unwrap_err();
            assert!(
                matches!(err, EnvError::InvalidContinuousAction(_)),
                "{name}: {err}"
            );
            assert!(err.to_string().starts_with("invalid continuous action: "));
        }
        // Nothing moved: the first valid step equals one from a fresh reset.
        let mut f = build(name, Variant::Source, &[]);
        assert_eq!(f.reset(4), o);
        assert_eq!(e.step_continuous(&ok), f.step_continuous(&ok));
    }
}

#[test]
fn discrete_only_environments_refuse_continuous_actions() {
    for name in ["blind_craftsman", "dungeon_quest", "mountain_car"] {
        let mut e = build(name, Variant::Target, &[]);
        assert_eq!(e.continuous_dim(), 0);
        assert!(e.action_point(0).is_none());
        e.reset(0);
        let err = e.step_continuous(&[0.0]).unwrap_err();
        assert!(
            err.to_string().contains("has discrete actions only"),
            "{err}"
        );
    }
}
