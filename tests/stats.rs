//! Statistics on hand-made curves (standard error, smoothing, threshold
//! crossing, bootstrap with a fixed seed, IQM, jumpstart, per-seed
//! Kaplan–Meier medians and RMST with censoring, normalized scores and the
//! probability of improvement) and the summary of a synthetic results tree
//! (claims, Q-out-of-range flags, byte-identical output).

use cadent::analysis::results::{load_results, RunData, RunManifest};
use cadent::analysis::stats::{self, StepCurve};
use cadent::analysis::summary::{summarize_env, StatsConfig, Verdict};
use cadent::analysis::synthetic::{write_env, SyntheticEnv, SyntheticMethod};
use cadent::analysis::EnvResults;
use cadent::learn::student::{csv_text, EpisodeRow, EvalRow, RunDiagnostics};
use cadent::orchestrate::report::{write_report_with, ReportOptions};
use cadent::Method;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use std::collections::BTreeMap;

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() < 1e-12 * b.abs().max(1.0)
}

#[test]
fn standard_error_uses_the_sample_standard_deviation() {
    let xs = [2.0, 4.0, 4.0, 4.0, 5.0, 5.0, 7.0, 9.0];
    // Sum of squares 32, n − 1 = 7.
    assert!(close(stats::sample_std(&xs), (32.0f64 / 7.0).sqrt()));
    assert!(close(
        stats::standard_error(&xs),
        (32.0f64 / 7.0).sqrt() / 8f64.sqrt()
    ));
    assert_eq!(stats::standard_error(&[3.0]), 0.0);
    let (m, se) = stats::mean_se_curve(&[&[1.0, 10.0][..], &[3.0, 10.0][..]]);
    assert_eq!(m, [2.0, 10.0]);
    assert!(close(se[0], 1.0) && se[1] == 0.0);
}

#[test]
fn moving_average_is_trailing() {
    assert_eq!(
        stats::moving_average(&[1.0, 2.0, 3.0, 4.0], 2),
        [1.0, 1.5, 2.5, 3.5]
    );
    // A step up is not seen before it happens.
    let sm = stats::moving_average(&[0.0, 0.0, 0.0, 10.0, 10.0], 3);
    assert_eq!(sm[2], 0.0);
    assert!(close(sm[3], 10.0 / 3.0));
    assert_eq!(stats::window_for(500, 0.1), 50);
    assert_eq!(stats::window_for(9, 0.1), 1);
    assert_eq!(stats::window_for(0, 0.1), 1);
}

#[test]
fn initial_and_final_segments() {
    let xs: Vec<f64> = (0..20).map(f64::from).collect();
    // 10% of 20 episodes = 2.
    assert_eq!(stats::initial_mean(&xs, 0.1), 0.5);
    assert_eq!(stats::final_mean(&xs, 0.1), 18.5);
    assert_eq!(stats::final_mean(&[4.0], 0.1), 4.0);
}

#[test]
fn interquartile_mean_trims_a_quarter_from_each_end() {
    assert_eq!(stats::interquartile_mean(&[100.0, 2.0, 1.0, 4.0, 3.0]), 3.0);
    // 8 values: drop 2 from each end.
    assert_eq!(
        stats::interquartile_mean(&[-50.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 90.0]),
        3.5
    );
    // Fewer than 4: nothing trimmed.
    assert_eq!(stats::interquartile_mean(&[1.0, 2.0, 9.0]), 4.0);
}

#[test]
fn quantiles_interpolate_linearly() {
    let v = [1.0, 2.0, 3.0, 4.0];
    assert_eq!(stats::quantile_sorted(&v, 0.5), Some(2.5));
    assert_eq!(stats::quantile_sorted(&v, 0.25), Some(1.75));
    assert_eq!(stats::quantile_sorted(&v, 1.0), Some(4.0));
    assert_eq!(stats::quantile_sorted(&[], 0.5), None);
}

#[test]
fn threshold_crossing_of_a_run() {
    let a = StepCurve::new(vec![10, 20, 30], vec![0.0, 5.0, 10.0]);
    assert_eq!(a.crossing(5.0), Some(20));
    assert_eq!(a.crossing(11.0), None);
    assert_eq!(a.end(), 30);
    assert_eq!(a.value_at(9), None);
    assert_eq!(a.value_at(29), Some(5.0));
}

#[test]
fn bootstrap_is_reproducible_and_covers_the_mean() {
    let a = [1.0, 2.0, 3.0, 4.0, 5.0];
    let run = |seed| {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        stats::bootstrap_two_sample(5, 1, 2000, 0.95, &mut rng, |ia, _| {
            Some(ia.iter().map(|&i| a[i]).sum::<f64>() / ia.len() as f64)
        })
        .unwrap()
    };
    let x = run(7);
    assert_eq!(x, run(7), "same seed, same interval");
    // The resamples themselves follow the seed.
    let idx = |seed| stats::bootstrap_indices(5, 3, 50, &mut ChaCha8Rng::seed_from_u64(seed));
    assert_eq!(idx(7), idx(7));
    assert_ne!(idx(7), idx(8));
    assert!(idx(9)
        .iter()
        .all(|(a, b)| a.len() == 5 && b.len() == 3 && a.iter().all(|&i| i < 5)));
    assert_eq!(x.estimate, 3.0);
    assert_eq!((x.resamples, x.defined), (2000, 2000));
    // Bootstrap SE of the mean is √(2/5) ≈ 0.63: the interval is about ±1.24.
    assert!(x.low > 1.6 && x.low < 2.2, "{x:?}");
    assert!(x.high > 3.8 && x.high < 4.4, "{x:?}");

    // Constant samples give a degenerate interval at the exact value.
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let d = stats::bootstrap_two_sample(4, 3, 500, 0.95, &mut rng, |_, _| Some(2.0)).unwrap();
    assert_eq!((d.low, d.high), (2.0, 2.0));

    // Undefined resamples are counted and left out.
    let mut rng = ChaCha8Rng::seed_from_u64(2);
    let u = stats::bootstrap_two_sample(3, 3, 400, 0.95, &mut rng, |ia, _| {
        (!ia.iter().all(|&i| i == 0)).then_some(1.0)
    })
    .unwrap();
    assert!(u.defined < 400 && u.defined > 350, "{u:?}");
}

/// A run whose returns and steps per episode are given.
fn run(method: &str, seed: u64, returns: &[f64], steps: &[u64]) -> RunData {
    let mut cum = 0;
    let cumulative_steps = steps
        .iter()
        .map(|s| {
            cum += s;
            cum
        })
        .collect();
    RunData {
        method: method.into(),
        seed,
        returns: returns.to_vec(),
        steps: steps.to_vec(),
        cumulative_steps,
        success: returns.iter().map(|&r| r > 50.0).collect(),
        final_dfa_state: vec!["q".into(); returns.len()],
        intrinsic_return: vec![0.0; returns.len()],
        mean_trust: vec![None; returns.len()],
        manifest: None,
        eval: None,
    }
}

fn env_of(runs: Vec<RunData>) -> EnvResults {
    let mut methods: BTreeMap<String, Vec<RunData>> = BTreeMap::new();
    for r in runs {
        methods.entry(r.method.clone()).or_default().push(r);
    }
    EnvResults {
        env: "hand".into(),
        methods,
        teacher: None,
        dfa_dot: None,
    }
}

/// Diagnostics of a run whose Q-table is in range unless `out_of_range`.
fn diagnostics(out_of_range: bool, q_max: f64, share: f64) -> RunDiagnostics {
    RunDiagnostics {
        updates: 100,
        q_max_abs: q_max,
        q_min: -3.0,
        q_max,
        q_allowed: (-30.0, 103.0),
        q_out_of_range: out_of_range,
        teacher_dominated_share: share,
        mean_trust: None,
        first_success_episode: None,
        first_success_steps: None,
        final_success_rate: 0.0,
        final_mean_return: 0.0,
        gate: None,
        counterfactual_updates: 0,
    }
}

/// A manifest of the store's type, as `cadent run` writes it beside `csv`.
fn manifest(env: &str, method: &str, seed: u64, csv: &str, d: RunDiagnostics) -> RunManifest {
    RunManifest {
        format: "cadent-run/1".into(),
        crate_version: env!("CARGO_PKG_VERSION").into(),
        env: env.into(),
        method: Method::from_name(method).unwrap().name().to_string(),
        seed,
        episodes: csv.lines().count().saturating_sub(1) as u64,
        run_hash: "test".into(),
        config_hash: "test".into(),
        teacher: None,
        csv_sha256: cadent::store::sha256_hex(csv.as_bytes()),
        eval_csv_sha256: None,
        wall_time_s: 0.0,
        diagnostics: d,
        config: cadent::EnvConfig::load("dungeon_quest", &[]).unwrap().file,
        external: None,
    }
}

/// No smoothing (window 1), 10-episode segments of 1 episode, few resamples.
fn cfg() -> StatsConfig {
    StatsConfig {
        smoothing_fraction: 0.1,
        bootstrap_resamples: 200,
        ..StatsConfig::default()
    }
}

#[test]
fn jumpstart_asymptotic_gain_and_steps_reduction() {
    // 10 episodes: segments are 1 episode, window is 1 episode.
    let nt = |seed, start: f64| {
        let mut r = vec![start; 10];
        r[9] = 80.0;
        run("no_transfer", seed, &r, &[100; 10])
    };
    let ca = |seed, start: f64| {
        let mut r = vec![start; 10];
        r[9] = 90.0;
        let mut s = vec![100; 10];
        s[9] = 60;
        run("cadent", seed, &r, &s)
    };
    let env = env_of(vec![nt(0, -10.0), nt(1, -20.0), ca(0, 5.0), ca(1, 15.0)]);
    let s = summarize_env(&env, &cfg()).unwrap();
    let c = s.comparison("cadent", "no_transfer").unwrap();
    // initial: cadent 10, no_transfer −15.
    assert_eq!(c.jumpstart.unwrap().estimate, 25.0);
    assert_eq!(c.asymptotic_gain.unwrap().estimate, 10.0);
    // Final steps 60 vs 100.
    assert!(close(c.steps_per_episode_reduction.unwrap().estimate, 0.4));
    let m = s.method("cadent").unwrap();
    assert_eq!(m.initial_return.mean, 10.0);
    assert_eq!(m.initial_return.se, 5.0);
    assert_eq!(m.final_return.mean, 90.0);
    // Bootstrap interval of the jumpstart: cadent ∈ {5, 10, 15}, nt ∈ {−10, −15, −20}.
    let j = c.jumpstart.unwrap();
    assert!(j.low >= 15.0 && j.high <= 35.0 && j.low < j.high, "{j:?}");
}

/// Statistics options with a declared threshold and return range (the
/// hand-made environment has no file to declare them).
fn cfg_declared(threshold: f64) -> StatsConfig {
    StatsConfig {
        threshold: Some(threshold),
        return_range: Some((0.0, 100.0)),
        ..cfg()
    }
}

/// Ten episodes of `len` steps: return 0, then 100 from the episode that
/// ends at cumulative step `crossing` on (never, with `None`).
fn rise(method: &str, seed: u64, crossing: Option<u64>, len: u64) -> RunData {
    let returns: Vec<f64> = (0..10)
        .map(|e| match crossing {
            Some(c) if (e + 1) * len >= c => 100.0,
            _ => 0.0,
        })
        .collect();
    run(method, seed, &returns, &[len; 10])
}

/// Per-seed crossings, censoring, the Kaplan–Meier median, the RMST to the
/// horizon, normalized scores and the probability of improvement, all
/// computed by hand:
///
/// - cadent: crossings at 30, 50, 70 and one seed that never reaches
///   (censored at its end, 100). KM: S = 3/4 from 30, 1/2 from 50, 1/4
///   from 70; median 50.
/// - no_transfer: a crossing at 40, a seed whose ten episodes take 6 steps
///   each and never reach (censored at 60), a crossing at 80. KM: S = 2/3 from
///   40; at 80 one seed is at risk and it reaches: S = 0; median 80.
/// - Horizon H = 60 (the short seed). RMST: cadent 30 + 20·3/4 + 10·1/2 =
///   50; no_transfer 40 + 20·2/3 = 53⅓; ratio 0.9375. Median ratio 50/80.
/// - Scores to H (area of the normalized return over steps, / H): a seed
///   whose 100s start with the episode ending at c scores (60 − c + 10)/60:
///   cadent {2/3, 1/3, 0, 0}, no_transfer {1/2, 0, 0}; P(cadent > nt) =
///   (3 + 2 + 1 + 1)/12 = 7/12.
#[test]
fn kaplan_meier_rmst_and_probability_of_improvement_on_hand_made_runs() {
    let env = env_of(vec![
        rise("cadent", 0, Some(30), 10),
        rise("cadent", 1, Some(50), 10),
        rise("cadent", 2, Some(70), 10),
        rise("cadent", 3, None, 10),
        rise("no_transfer", 0, Some(40), 10),
        rise("no_transfer", 1, None, 6),
        rise("no_transfer", 2, Some(80), 10),
    ]);
    let s = summarize_env(&env, &cfg_declared(80.0)).unwrap();
    assert_eq!(s.protocol.threshold, Some(80.0));
    assert_eq!(s.protocol.horizon, 60);
    let ca = s.method("cadent").unwrap();
    let times: Vec<(u64, bool)> = ca
        .time_to_threshold
        .iter()
        .map(|o| (o.time, o.reached))
        .collect();
    assert_eq!(times, [(30, true), (50, true), (70, true), (100, false)]);
    let sv = ca.survival.as_ref().unwrap();
    assert_eq!((sv.reached, sv.runs, sv.median), (3, 4, Some(50)));
    assert!(close(sv.rmst.estimate, 50.0), "{:?}", sv.rmst);
    let survival: Vec<(u64, f64)> = sv.km.iter().map(|k| (k.time, k.survival)).collect();
    assert_eq!(survival, [(30, 0.75), (50, 0.5), (70, 0.25)]);
    let nt = s.method("no_transfer").unwrap();
    let sv = nt.survival.as_ref().unwrap();
    assert_eq!((sv.reached, sv.runs, sv.median), (2, 3, Some(80)));
    assert!(close(sv.rmst.estimate, 160.0 / 3.0), "{:?}", sv.rmst);
    let scores = &ca.score.as_ref().unwrap().per_seed;
    for (x, want) in scores.iter().zip([2.0 / 3.0, 1.0 / 3.0, 0.0, 0.0]) {
        assert!(close(*x, want), "{scores:?}");
    }
    let scores = &nt.score.as_ref().unwrap().per_seed;
    for (x, want) in scores.iter().zip([0.5, 0.0, 0.0]) {
        assert!(close(*x, want), "{scores:?}");
    }
    let c = s.comparison("cadent", "no_transfer").unwrap();
    assert!(close(c.rmst_ratio.unwrap().estimate, 0.9375));
    assert!(close(c.fewer_samples.unwrap().estimate, 0.0625));
    assert!(close(c.median_ratio.unwrap().estimate, 0.625));
    assert_eq!((c.method_reached, c.baseline_reached), ((3, 4), (2, 3)));
    assert_eq!(c.reached_text(), "3/4 vs 2/3");
    assert!(close(
        c.probability_of_improvement.unwrap().estimate,
        7.0 / 12.0
    ));
    // Every resample refits both curves: the interval holds the estimate.
    let r = c.rmst_ratio.unwrap();
    assert!(
        r.low <= r.estimate && r.estimate <= r.high && r.low < r.high,
        "{r:?}"
    );
}

/// Identical seeds give a degenerate interval; all seeds reaching the
/// threshold is never reported as a bound.
#[test]
fn every_seed_reaching_gives_observed_medians() {
    let env = env_of(vec![
        rise("cadent", 0, Some(60), 10),
        rise("cadent", 1, Some(60), 10),
        rise("no_transfer", 0, Some(100), 10),
        rise("no_transfer", 1, Some(100), 10),
    ]);
    let s = summarize_env(&env, &cfg_declared(80.0)).unwrap();
    let sv = s.method("no_transfer").unwrap().survival.clone().unwrap();
    assert_eq!((sv.reached, sv.median), (2, Some(100)));
    let c = s.comparison("cadent", "no_transfer").unwrap();
    let r = c.rmst_ratio.unwrap();
    assert!(close(r.estimate, 0.6));
    assert_eq!((r.low, r.high), (r.estimate, r.estimate), "identical seeds");
    assert!(close(c.median_ratio.unwrap().estimate, 0.6));
    let claim = s
        .claims
        .iter()
        .find(|c| c.claim.contains("fewer samples") && c.baseline == "no_transfer")
        .unwrap();
    assert!(claim
        .notes
        .iter()
        .any(|n| n.contains("reached the threshold: CADENT 2/2, No Transfer 2/2")));
    let md = cadent::analysis::report::markdown(&[s], None, &[None], false);
    assert!(!md.contains("not reached by half ("), "{md}");
}

#[test]
fn a_curve_that_never_crosses_is_censored_at_its_end() {
    let up: Vec<f64> = (0..10).map(|e| if e < 3 { 0.0 } else { 100.0 }).collect();
    let flat = vec![0.0; 10];
    let env = env_of(vec![
        run("cadent", 0, &up, &[10; 10]),
        run("cadent", 1, &up, &[10; 10]),
        run("no_transfer", 0, &flat, &[30; 10]),
        run("no_transfer", 1, &flat, &[30; 10]),
    ]);
    let s = summarize_env(&env, &cfg_declared(80.0)).unwrap();
    let nt = s.method("no_transfer").unwrap();
    assert!(nt
        .time_to_threshold
        .iter()
        .all(|o| o.time == 300 && !o.reached));
    assert_eq!(nt.survival.as_ref().unwrap().median, None);
    let c = s.comparison("cadent", "no_transfer").unwrap();
    assert_eq!((c.method_reached, c.baseline_reached), ((2, 2), (0, 2)));
    // H = 100; cadent reaches at 40, no_transfer is below throughout: 40/100.
    assert!(close(c.rmst_ratio.unwrap().estimate, 0.4));
    assert_eq!(c.median_ratio, None);
    // Success 100% vs 0%: the steps claim says the step counts are not comparable.
    let steps_claim = s
        .claims
        .iter()
        .find(|c| c.claim.contains("steps per episode"))
        .unwrap();
    assert!(
        steps_claim
            .notes
            .iter()
            .any(|n| n.contains("final success differs")),
        "{:?}",
        steps_claim.notes
    );
}

/// When a claim's subject never reaches the threshold its RMST is the
/// horizon and the claim is contradicted; claims are checked for `cadent`
/// and `cadent_additive` side by side, ablation claims for `cadent` only.
#[test]
fn a_subject_that_never_reaches_the_threshold_is_contradicted() {
    let up: Vec<f64> = (0..10).map(|e| if e < 3 { 0.0 } else { 100.0 }).collect();
    let flat = vec![0.0; 10];
    let env = env_of(vec![
        run("cadent", 0, &flat, &[30; 10]),
        run("cadent", 1, &flat, &[30; 10]),
        run("cadent_additive", 0, &up, &[10; 10]),
        run("cadent_additive", 1, &up, &[10; 10]),
        run("no_transfer", 0, &up, &[20; 10]),
        run("no_transfer", 1, &up, &[20; 10]),
        run("cadent_ad_only", 0, &up, &[20; 10]),
        run("cadent_ad_only", 1, &up, &[20; 10]),
    ]);
    let s = summarize_env(&env, &cfg_declared(80.0)).unwrap();
    assert_eq!(s.protocol.horizon, 100);
    let c = s.comparison("cadent", "no_transfer").unwrap();
    // cadent: below the threshold to H = 100; no_transfer reaches at 80.
    assert!(close(c.rmst_ratio.unwrap().estimate, 100.0 / 80.0));
    let fewer = |m: &str, b: &str| {
        s.claims
            .iter()
            .find(|c| c.claim.contains("fewer samples") && c.method == m && c.baseline == b)
            .unwrap_or_else(|| panic!("{m} vs {b}"))
    };
    let claim = fewer("cadent", "no_transfer");
    assert!(
        claim
            .notes
            .iter()
            .any(|n| n.contains("reached the threshold: CADENT 0/2, No Transfer 2/2")),
        "{:?}",
        claim.notes
    );
    assert_eq!(
        claim.verdict,
        cadent::analysis::claims::Verdict::Contradicted
    );
    // cadent_additive reaches it at 40 steps: half of no_transfer's 80.
    let add = fewer("cadent_additive", "no_transfer");
    assert!(close(add.measured.unwrap().estimate, 0.5));
    // Side by side, in claim order: cadent's row right before cadent_additive's.
    let rows: Vec<&str> = s
        .claims
        .iter()
        .filter(|c| c.baseline == "no_transfer" && c.claim.contains("fewer samples"))
        .map(|c| c.method.as_str())
        .collect();
    assert_eq!(rows, ["cadent", "cadent_additive"]);
    // The ablation claim is about cadent's own ablations only.
    assert!(s
        .claims
        .iter()
        .filter(|c| c.baseline == "cadent_ad_only")
        .all(|c| c.method == "cadent"));
    assert!(s.comparison("cadent_additive", "cadent").is_some());
}

#[test]
fn without_a_declared_threshold_steps_to_threshold_is_not_measured() {
    let flat = vec![1.0; 10];
    let env = env_of(vec![
        run("cadent", 0, &flat, &[10; 10]),
        run("no_transfer", 0, &flat, &[10; 10]),
    ]);
    let s = summarize_env(&env, &cfg()).unwrap();
    assert_eq!(s.protocol.threshold, None);
    assert!(s.warnings.iter().any(|w| w.contains("no threshold")));
    let c = s.comparison("cadent", "no_transfer").unwrap();
    assert_eq!(c.rmst_ratio, None);
    assert_eq!(c.probability_of_improvement, None, "no return range either");
    let claim = s
        .claims
        .iter()
        .find(|c| c.claim.contains("fewer samples"))
        .unwrap();
    assert_eq!(claim.verdict, Verdict::NotMeasurable);
}

#[test]
fn seeds_of_different_length_are_truncated_with_a_warning() {
    let env = env_of(vec![
        run("no_transfer", 0, &[0.0; 12], &[5; 12]),
        run("no_transfer", 1, &[0.0; 10], &[5; 10]),
    ]);
    let s = summarize_env(&env, &cfg()).unwrap();
    assert_eq!(s.method("no_transfer").unwrap().episodes, 10);
    assert!(s.warnings.iter().any(|w| w.contains("first 10")));
}

#[test]
fn q_out_of_range_is_reported_not_hidden() {
    let mut bad = run("cadent", 1, &[0.0, 100.0], &[5, 5]);
    bad.manifest = Some(manifest(
        "hand",
        "cadent",
        1,
        "",
        diagnostics(true, 2000.0, 0.1),
    ));
    let env = env_of(vec![
        run("cadent", 0, &[0.0, 100.0], &[5, 5]),
        bad,
        run("no_transfer", 0, &[0.0, 50.0], &[5, 5]),
    ]);
    let s = summarize_env(&env, &cfg()).unwrap();
    let m = s.method("cadent").unwrap();
    assert_eq!(m.q_out_of_range_seeds, [1]);
    assert_eq!(m.q_max_abs, Some(2000.0));
    assert!(m.legend_label().contains("Q out of range: 1/2"));
    assert!(s
        .warnings
        .iter()
        .any(|w| w.contains("Q-table left the range")));
    assert!(s
        .claims
        .iter()
        .all(|c| c.notes.iter().any(|n| n.contains("Q out of range"))));
}

#[test]
fn invalid_options_are_rejected_by_name() {
    let bad = StatsConfig {
        threshold: Some(f64::NAN),
        ..StatsConfig::default()
    };
    let e = bad.validate().unwrap_err();
    assert!(e.is_input() && e.to_string().contains("`threshold`"), "{e}");
    let bad = StatsConfig {
        return_range: Some((1.0, f64::INFINITY)),
        ..StatsConfig::default()
    };
    assert!(bad
        .validate()
        .unwrap_err()
        .to_string()
        .contains("return_range"));
    let bad = StatsConfig {
        bootstrap_resamples: 0,
        ..StatsConfig::default()
    };
    assert!(bad
        .validate()
        .unwrap_err()
        .to_string()
        .contains("bootstrap_resamples"));
}

fn synthetic(dir: &std::path::Path) {
    let mut cadent = SyntheticMethod::new("cadent", 0.2);
    cadent.final_steps = 30.0;
    cadent.q_out_of_range_seeds = vec![2];
    let spec = SyntheticEnv {
        env: "synthetic_quest".into(),
        episodes: 200,
        seeds: vec![0, 1, 2],
        seed_jitter: 0.03,
        methods: vec![
            SyntheticMethod::new("no_transfer", 0.5),
            SyntheticMethod::new("ad", 0.35),
            SyntheticMethod::new("pd", 0.4),
            cadent,
            SyntheticMethod::new("cadent_ad_only", 0.3),
        ],
        seed: 11,
    };
    write_env(dir, &spec).unwrap();
}

fn summary_only() -> ReportOptions {
    ReportOptions {
        stats: StatsConfig {
            bootstrap_resamples: 300,
            threshold: Some(40.0),
            return_range: Some((-20.0, 100.0)),
            ..StatsConfig::default()
        },
        figures: false,
    }
}

#[test]
fn synthetic_tree_summary_and_claims() {
    let dir = tempfile::tempdir().unwrap();
    synthetic(dir.path());
    let tree = load_results(dir.path()).unwrap();
    assert_eq!(tree.envs.len(), 1);
    assert_eq!(tree.envs[0].methods.len(), 5);
    let report = write_report_with(dir.path(), &summary_only()).unwrap();
    let s = &report.summaries[0];
    assert_eq!(s.smoothing_window, 20);
    let nt = s.method("no_transfer").unwrap();
    let ca = s.method("cadent").unwrap();
    assert!((nt.final_return.mean - 100.0).abs() < 2.0);
    // Learns half-way at 20% of the episodes instead of 50%: every seed of
    // both reaches the threshold, cadent far sooner.
    let (mc, mn) = (
        ca.survival.as_ref().unwrap().median.unwrap(),
        nt.survival.as_ref().unwrap().median.unwrap(),
    );
    assert!(mc * 2 < mn, "{mc} vs {mn}");
    assert_eq!(ca.survival.as_ref().unwrap().reached, 3);
    let c = s.comparison("cadent", "no_transfer").unwrap();
    // The RMST is truncated at the horizon (the shortest run), so its
    // ratio is less extreme than the ratio of medians; both exclude "equal".
    let fewer = c.fewer_samples.unwrap();
    assert!(fewer.low > 0.2 && fewer.estimate < 0.9, "{fewer:?}");
    let median = c.median_ratio.unwrap();
    assert!(median.high < 0.6, "{median:?}");
    let steps = c.steps_per_episode_reduction.unwrap();
    // Final steps per episode 30 vs 50.
    assert!((steps.estimate - 0.4).abs() < 0.03, "{steps:?}");
    // Every comparison against no_transfer exists, and cadent against all.
    for b in ["no_transfer", "ad", "pd", "cadent_ad_only"] {
        assert!(s.comparison("cadent", b).is_some(), "{b}");
    }
    assert!(s.comparison("ad", "no_transfer").is_some());

    let md = std::fs::read_to_string(dir.path().join("summary.md")).unwrap();
    for needle in [
        "\"40–60% fewer samples\"",
        "\"20–40% fewer steps per episode than No Transfer\"",
        "Q-tables out of range",
        "synthetic_quest / cadent: 1/3 seeds (seed 2)",
        "Smoothing window: 20 episodes",
    ] {
        assert!(md.contains(needle), "summary.md lacks {needle}:\n{md}");
    }
    let json: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(dir.path().join("synthetic_quest/summary.json")).unwrap(),
    )
    .unwrap();
    assert_eq!(json["env"], "synthetic_quest");
    assert_eq!(json["methods"][0]["method"], "no_transfer");
    assert_eq!(
        json["methods"][0]["curves"]["return_mean"]
            .as_array()
            .unwrap()
            .len(),
        200
    );
}

#[test]
fn same_inputs_give_byte_identical_summaries() {
    let a = tempfile::tempdir().unwrap();
    let b = tempfile::tempdir().unwrap();
    synthetic(a.path());
    synthetic(b.path());
    write_report_with(a.path(), &summary_only()).unwrap();
    write_report_with(b.path(), &summary_only()).unwrap();
    for f in ["summary.md", "synthetic_quest/summary.json"] {
        let x = std::fs::read(a.path().join(f)).unwrap();
        let y = std::fs::read(b.path().join(f)).unwrap();
        assert!(x == y, "{f} differs between identical inputs");
    }
    // Re-running on the same directory reproduces the same bytes too.
    let before = std::fs::read(a.path().join("summary.md")).unwrap();
    write_report_with(a.path(), &summary_only()).unwrap();
    assert_eq!(before, std::fs::read(a.path().join("summary.md")).unwrap());
}

#[test]
fn corrupted_and_missing_results_are_input_errors() {
    let dir = tempfile::tempdir().unwrap();
    let e = write_report_with(dir.path(), &summary_only()).unwrap_err();
    assert!(
        e.is_input() && e.to_string().contains("no results found"),
        "{e}"
    );

    synthetic(dir.path());
    let csv = dir.path().join("synthetic_quest/pd/seed-1.csv");
    let text = std::fs::read_to_string(&csv).unwrap();
    std::fs::write(&csv, text.replacen("\n1,", "\n7,", 1)).unwrap();
    let e = write_report_with(dir.path(), &summary_only()).unwrap_err();
    assert!(e.is_input(), "{e}");
    let msg = e.to_string();
    assert!(
        msg.contains("seed-1.csv:3") && msg.contains("episode"),
        "{msg}"
    );
    // No summary was written for the corrupted tree.
    assert!(!dir.path().join("summary.md").exists());
}

/// Files written with the runner's own types (`EpisodeRow`, `csv_text`,
/// `RunManifest` with its `RunDiagnostics`) are read as intended: a drift in
/// the writer's format fails here.
#[test]
fn reads_what_the_runner_writes() {
    let dir = tempfile::tempdir().unwrap();
    for (method, gated, oor) in [("no_transfer", false, false), ("cadent", true, true)] {
        let mut cum = 0;
        let rows: Vec<EpisodeRow> = (0..20u64)
            .map(|e| {
                let steps = 30 - e;
                cum += steps;
                EpisodeRow {
                    episode: e,
                    ret: -0.1 * steps as f64 + if e > 10 { 101.0 } else { 0.0 },
                    steps,
                    cumulative_steps: cum,
                    success: (e > 10) as u8,
                    final_dfa_state: if e > 10 { "done" } else { "start" }.into(),
                    intrinsic_return: 0.5,
                    mean_trust: gated.then_some(0.1 + e as f64 / 40.0),
                }
            })
            .collect();
        let q_max = if oor { 2500.0 } else { 90.0 };
        let d = diagnostics(oor, q_max, if gated { 0.4 } else { 0.0 });
        let mdir = dir.path().join("runner_env").join(method);
        std::fs::create_dir_all(&mdir).unwrap();
        let csv = csv_text(&rows);
        std::fs::write(mdir.join("seed-0.csv"), &csv).unwrap();
        let m = manifest("runner_env", method, 0, &csv, d);
        let json = serde_json::to_string_pretty(&m).unwrap();
        std::fs::write(mdir.join("seed-0.json"), json).unwrap();
    }
    let tree = load_results(dir.path()).unwrap();
    let env = &tree.envs[0];
    let cadent = &env.methods["cadent"][0];
    assert_eq!(cadent.len(), 20);
    assert_eq!(cadent.mean_trust[19], Some(0.1 + 19.0 / 40.0));
    assert_eq!(env.methods["no_transfer"][0].mean_trust[0], None);
    let m = cadent.manifest.as_ref().unwrap();
    assert_eq!(m.method, "cadent");
    assert!(m.diagnostics.q_out_of_range);
    assert_eq!(m.diagnostics.q_allowed, (-30.0, 103.0));
    assert_eq!(m.diagnostics.teacher_dominated_share, 0.4);
    let s = summarize_env(env, &cfg()).unwrap();
    let c = s.method("cadent").unwrap();
    assert_eq!(c.q_out_of_range_seeds, [0]);
    assert!(c.curves.trust_smoothed_mean.is_some());
    assert_eq!(c.teacher_dominated_share.unwrap().mean, 0.4);
    // The ungated method's 0 share is not reported as a share.
    assert!(s
        .method("no_transfer")
        .unwrap()
        .teacher_dominated_share
        .is_none());
    assert!(s
        .warnings
        .iter()
        .any(|w| w.contains("Q in [-3, 2500], allowed [-30, 103]")));
}

/// A manifest that is not the store's `RunManifest`, or lies at another
/// run's path, is an input error naming the file and the field.
#[test]
fn manifests_must_be_the_runs_own() {
    let dir = tempfile::tempdir().unwrap();
    synthetic(dir.path());
    let path = dir.path().join("synthetic_quest/pd/seed-1.json");
    let good = std::fs::read_to_string(&path).unwrap();
    let mut v: serde_json::Value = serde_json::from_str(&good).unwrap();
    v["diagnostics"]["q_allowed"] = serde_json::json!([1.0]);
    std::fs::write(&path, v.to_string()).unwrap();
    let e = load_results(dir.path()).unwrap_err();
    let msg = e.to_string();
    assert!(e.is_input(), "{msg}");
    assert!(
        msg.contains("seed-1.json") && msg.contains("field `diagnostics.q_allowed`"),
        "{msg}"
    );
    v["diagnostics"]["q_allowed"] = serde_json::json!([-200.0, 110.0]);
    v["seed"] = serde_json::json!(4);
    std::fs::write(&path, v.to_string()).unwrap();
    let msg = load_results(dir.path()).unwrap_err().to_string();
    assert!(
        msg.contains("field `seed` is 4 but the file lies at seed-1"),
        "{msg}"
    );
}

/// Without manifests and teacher the summary is built from the CSVs alone;
/// the Q-range is then unknown rather than "none".
#[test]
fn manifests_are_optional() {
    let dir = tempfile::tempdir().unwrap();
    synthetic(dir.path());
    let env = dir.path().join("synthetic_quest");
    std::fs::remove_file(env.join("teacher.json")).unwrap();
    for m in std::fs::read_dir(&env).unwrap().flatten() {
        for f in std::fs::read_dir(m.path()).into_iter().flatten().flatten() {
            if f.path().extension().is_some_and(|e| e == "json") {
                std::fs::remove_file(f.path()).unwrap();
            }
        }
    }
    let report = write_report_with(dir.path(), &summary_only()).unwrap();
    let s = &report.summaries[0];
    let ca = s.method("cadent").unwrap();
    assert!(ca.q_out_of_range_seeds.is_empty() && ca.q_max_abs.is_none());
    assert_eq!(ca.seeds_without_manifest, [0, 1, 2]);
    let md = std::fs::read_to_string(dir.path().join("summary.md")).unwrap();
    assert!(md.contains("unknown (no manifests)"), "{md}");
    assert!(md.contains("no `teacher.json` in the results"), "{md}");
}

#[test]
fn an_unsolved_teacher_is_a_warning() {
    let mut env = env_of(vec![
        run("cadent", 0, &[0.0, 100.0], &[5, 5]),
        run("no_transfer", 0, &[0.0, 50.0], &[5, 5]),
    ]);
    env.teacher = Some(serde_json::json!({
        "greedy_success": 0.4, "target_success": 0.95, "solved": false, "episodes_trained": 3000
    }));
    let s = summarize_env(&env, &cfg()).unwrap();
    assert_eq!(s.teacher.as_ref().unwrap().solved, Some(false));
    assert!(s
        .warnings
        .iter()
        .any(|w| w.contains("greedy success 0.4 < target 0.95")));
    let md = cadent::analysis::report::markdown(&[s], None, &[None], false);
    assert!(md.contains("greedy success 40%, target 95%, **not solved**, 3,000 training episodes"));
}

/// The jumpstart is read from the greedy evaluations before training when
/// every seed of both methods has one (hand-computed: cadent's greedy
/// returns 5 and 7, no_transfer's 1 and 1, so +5; their training returns
/// would give another value), and from the first training episodes
/// otherwise.
#[test]
fn the_jumpstart_uses_the_greedy_evaluations_before_training() {
    let greedy = |ret: f64| {
        Some(vec![
            EvalRow {
                episode: 0,
                cumulative_steps: 0,
                ret,
                success_rate: 0.0,
                steps: 10.0,
            },
            EvalRow {
                episode: 5,
                cumulative_steps: 50,
                ret: 99.0,
                success_rate: 1.0,
                steps: 10.0,
            },
        ])
    };
    let with = |mut r: RunData, ret: f64| {
        r.eval = greedy(ret);
        r
    };
    let runs = vec![
        with(run("cadent", 0, &[-3.0; 10], &[10; 10]), 5.0),
        with(run("cadent", 1, &[-3.0; 10], &[10; 10]), 7.0),
        with(run("no_transfer", 0, &[-4.0; 10], &[10; 10]), 1.0),
        with(run("no_transfer", 1, &[-4.0; 10], &[10; 10]), 1.0),
    ];
    let s = summarize_env(&env_of(runs.clone()), &cfg()).unwrap();
    let c = s.comparison("cadent", "no_transfer").unwrap();
    assert!(c.jumpstart_greedy);
    assert_eq!(c.jumpstart.unwrap().estimate, 5.0);
    // Resamples of {5, 7} − {1, 1}: between 4 and 6.
    let j = c.jumpstart.unwrap();
    assert!(j.low >= 4.0 && j.high <= 6.0, "{j:?}");
    // One seed without an evaluation at episode 0: training returns, −3 − (−4).
    let mut runs = runs;
    runs[1].eval = None;
    let s = summarize_env(&env_of(runs), &cfg()).unwrap();
    let c = s.comparison("cadent", "no_transfer").unwrap();
    assert!(!c.jumpstart_greedy);
    assert_eq!(c.jumpstart.unwrap().estimate, 1.0);
}
