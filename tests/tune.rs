//! `cadent tune` (docs/METHODS.md §6): every tuned method gets the same
//! trials × seeds × episodes, tuning seeds never overlap evaluation seeds, a
//! disqualified trial is never selected, and the same search gives the same
//! bytes (also when resumed, and for any thread count).

mod common;

use cadent::method::Method;
use cadent::orchestrate::tune::{select_best, Trial, TuneReport, TUNE_SEED_BASE};
use std::collections::BTreeMap;
use std::path::Path;

use common::{ok, refused};

/// The protocol's invariants on the hand-made target (the cheapest search:
/// one teacher); `searches_run_on_validation_instances_only` checks the
/// default, validation instances.
const TUNE: &[&str] = &[
    "tune",
    "dungeon_quest",
    "--hand-made-target",
    "--trials",
    "3",
    "--seeds",
    "2",
    "--episodes",
    "15",
    "--out",
    "T",
];

fn tune(dir: &Path, extra: &[&str]) -> TuneReport {
    tune_with(dir, TUNE, extra)
}

fn tune_with(dir: &Path, base: &[&str], extra: &[&str]) -> TuneReport {
    let args: Vec<&str> = base.iter().chain(extra).copied().collect();
    ok(dir, &args);
    serde_json::from_slice(&std::fs::read(dir.join("T/dungeon_quest/tune.json")).unwrap()).unwrap()
}

/// Every run file under `dir`, with its bytes (manifests without wall time).
fn run_files(dir: &Path) -> BTreeMap<String, String> {
    fn walk(root: &Path, d: &Path, out: &mut BTreeMap<String, String>) {
        for e in std::fs::read_dir(d).unwrap().flatten() {
            let p = e.path();
            if p.is_dir() {
                walk(root, &p, out);
            } else if p.extension().is_some_and(|x| x == "csv" || x == "json") {
                let text = std::fs::read_to_string(&p).unwrap();
                let text: String = text
                    .lines()
                    .filter(|l| !l.contains("\"wall_time_s\""))
                    .collect::<Vec<_>>()
                    .join("\n");
                out.insert(p.strip_prefix(root).unwrap().display().to_string(), text);
            }
        }
    }
    let mut out = BTreeMap::new();
    walk(dir, dir, &mut out);
    out
}

#[test]
fn every_tuned_method_gets_the_same_budget_on_disjoint_seeds() {
    let d = tempfile::tempdir().unwrap();
    let r = tune(d.path(), &[]);
    let tuned = Method::tuned();
    assert_eq!(r.trials_per_method, 3);
    assert_eq!(r.episodes, 15);
    assert_eq!(r.seeds, [TUNE_SEED_BASE, TUNE_SEED_BASE + 1]);
    for m in &tuned {
        let ts: Vec<&Trial> = r.trials.iter().filter(|t| t.method == *m).collect();
        assert_eq!(ts.len(), 3, "{m}: trials");
        for t in &ts {
            assert_eq!(t.scores.len(), 2, "{m} trial {}: seeds", t.trial);
            assert_eq!(
                t.values.len(),
                m.info().search.len(),
                "{m}: searched values"
            );
        }
    }
    assert_eq!(r.trials.len(), 3 * tuned.len(), "no other method is tuned");
    // Trial 0 is every method switched off (its strengths at exactly 0),
    // trial 1 the file's values; every trial counts its steps.
    let cfg = cadent::EnvConfig::load("dungeon_quest", &[]).unwrap();
    for t in &r.trials {
        let current = cfg.file.transfer.for_method(t.method);
        for (k, v) in &t.values {
            let p = cadent::method::hyper::param(k).unwrap();
            match t.trial {
                0 if p.is_strength() => assert_eq!(*v, 0.0, "{} {k}", t.method),
                0 | 1 => assert_eq!(*v, (p.get)(&current), "{} {k}", t.method),
                _ => {}
            }
        }
        assert!(t
            .values
            .iter()
            .any(|(k, _)| cadent::method::hyper::param(k).unwrap().is_strength()));
        assert_eq!(t.is_off(), t.trial == 0);
        assert!(
            t.samples >= 2 * 15,
            "{} trial {}: {} steps",
            t.method,
            t.trial,
            t.samples
        );
    }
    let refs: Vec<Method> = r.references.iter().map(|t| t.method).collect();
    assert_eq!(refs, [Method::Crm], "the untuned baselines are references");
    // The runs on disk: the same episodes and seeds for every trial.
    let env = d.path().join("T/dungeon_quest/tune");
    let mut runs = 0;
    for (path, text) in run_files(&env) {
        if !path.ends_with(".json") || path.ends_with("plan.json") {
            continue;
        }
        let m: serde_json::Value = serde_json::from_str(&text).unwrap();
        assert_eq!(m["episodes"], 15, "{path}");
        let seed = m["seed"].as_u64().unwrap();
        assert!(
            seed >= TUNE_SEED_BASE,
            "{path}: tuning seed {seed} overlaps the evaluation seeds"
        );
        runs += 1;
    }
    assert_eq!(runs, (3 * tuned.len() + 2) * 2, "trials and the references");
}

#[test]
fn evaluation_seeds_cannot_reach_the_tuning_seeds() {
    let d = tempfile::tempdir().unwrap();
    for cmd in ["run", "experiment", "ablation", "sweep"] {
        let mut args = vec![cmd];
        if cmd != "experiment" {
            args.push("dungeon_quest");
        }
        if cmd == "sweep" {
            args.extend(["--param", "target.slip", "--values", "0"]);
        }
        args.extend(["--seeds", "10001"]);
        refused(d.path(), &args, &["--seeds", "10000"]);
    }
    assert!(std::fs::read_dir(d.path()).unwrap().next().is_none());
}

#[test]
fn the_same_search_gives_the_same_bytes_resumed_or_not_with_any_threads() {
    let (a, b) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
    let ra = tune(a.path(), &["--threads", "1"]);
    let rb = tune(b.path(), &["--threads", "2"]);
    assert_eq!(ra, rb);
    let json = |d: &Path| std::fs::read(d.join("T/dungeon_quest/tune.json")).unwrap();
    assert_eq!(json(a.path()), json(b.path()));
    assert_eq!(run_files(a.path()), run_files(b.path()));
    // Interrupted: delete some trials' runs; the resumed search recomputes
    // only those and ends with the same bytes.
    let before = json(a.path());
    let tune_dir = a.path().join("T/dungeon_quest/tune");
    std::fs::remove_dir_all(tune_dir.join("cadent/trial-1")).unwrap();
    std::fs::remove_file(tune_dir.join("ad/trial-2/dungeon_quest/ad/seed-10001.csv")).unwrap();
    ok(a.path(), TUNE);
    assert_eq!(json(a.path()), before);
    assert_eq!(run_files(a.path()), run_files(b.path()));
    // Another search seed draws other trials (trial 0 stays off and trial 1
    // the file's values).
    let c = tempfile::tempdir().unwrap();
    let rc = tune(c.path(), &["--search-seed", "7"]);
    let cad = |r: &TuneReport, k: usize| {
        r.trials
            .iter()
            .find(|t| t.method == Method::Cadent && t.trial == k)
            .unwrap()
            .values
            .clone()
    };
    assert_eq!(cad(&ra, 0), cad(&rc, 0));
    assert_eq!(cad(&ra, 1), cad(&rc, 1));
    assert_ne!(cad(&ra, 2), cad(&rc, 2));
}

#[test]
fn adding_a_method_to_the_search_leaves_the_others_trials_unchanged() {
    let (a, b) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
    let ra = tune(a.path(), &["--method", "cadent"]);
    let rb = tune(b.path(), &["--method", "ad,cadent"]);
    let values = |r: &TuneReport| -> Vec<Vec<(String, f64)>> {
        r.trials
            .iter()
            .filter(|t| t.method == Method::Cadent)
            .map(|t| t.values.clone())
            .collect()
    };
    assert_eq!(values(&ra), values(&rb));
}

fn trial(method: Method, k: usize, mean: f64, disqualified: bool) -> Trial {
    Trial {
        method,
        trial: k,
        values: vec![],
        scores: vec![mean],
        mean,
        standard_error: 0.0,
        disqualified,
        final_success: 0.0,
        samples: 0,
    }
}

#[test]
fn a_disqualified_trial_is_never_selected() {
    use Method::{Ad, Cadent};
    let trials = vec![
        trial(Cadent, 0, 1.0, false),
        trial(Cadent, 1, 50.0, true),
        trial(Cadent, 2, 3.0, false),
        trial(Ad, 0, 9.0, true),
        trial(Ad, 1, 2.0, false),
        trial(Ad, 2, 2.0, false),
    ];
    let best = select_best(&trials, &[Cadent, Ad]);
    assert_eq!(best, [(Cadent, 2), (Ad, 4)], "ties go to the lower trial");
    let all_out = vec![trial(Cadent, 0, 1.0, true)];
    assert!(select_best(&all_out, &[Cadent]).is_empty());
}

#[test]
fn a_real_disqualified_trial_is_flagged_and_passed_over() {
    // On a one-corridor map the automaton transitions happen every episode.
    // With λ_AD = 1 and a gate held shut (V_0 = 50, η = 0.001, θ = 0.5),
    // CADENT's Q grows by α·r_AD at every visit of those pairs without bound
    // (docs/METHODS.md §8): trial 1 (the file's values) leaves the allowed
    // range; trial 0 (off: λ_AD = λ_PD = 0) does not.
    let d = tempfile::tempdir().unwrap();
    std::fs::write(d.path().join("tiny.txt"), "#######\n#SKCPD#\n#######\n").unwrap();
    let base: Vec<&str> = TUNE
        .iter()
        .copied()
        .map(|a| if a == "15" { "100" } else { a })
        .collect();
    let r = tune_with(
        d.path(),
        &base,
        &[
            "--method",
            "cadent",
            "--set",
            "source.map=tiny.txt",
            "--set",
            "target.map=tiny.txt",
            "--set",
            "transfer.cadent.lambda_ad=1",
            "--set",
            "transfer.cadent.v_init=50",
            "--set",
            "transfer.cadent.eta=0.001",
            "--set",
            "transfer.cadent.k=10",
            "--set",
            "transfer.cadent.theta=0.5",
        ],
    );
    let t1 = r.trials.iter().find(|t| t.trial == 1).unwrap();
    assert!(t1.disqualified, "{t1:?}");
    let t0 = r.trials.iter().find(|t| t.trial == 0).unwrap();
    assert!(!t0.disqualified, "{t0:?}");
    let best = r.trials.iter().filter(|t| !t.disqualified).count();
    assert!(best > 0, "some drawn trial stays in range");
    for (m, i) in &r.best {
        assert_eq!(*m, Method::Cadent);
        assert!(!r.trials[*i].disqualified);
    }
}

/// `q_reuse` with β = 0 starts from a zero table, and `policy_reuse` with
/// ψ = 0 never draws for the teacher: both are `no_transfer` exactly, so
/// their searches' trial 0 reproduces the reference byte for byte; and the
/// printed `[selection]` lists every reference and chosen trial.
#[test]
fn the_off_trials_of_q_reuse_and_policy_reuse_are_no_transfer_and_the_selection_is_printed() {
    let d = tempfile::tempdir().unwrap();
    let args: Vec<&str> = TUNE
        .iter()
        .copied()
        .chain(["--method", "q_reuse,policy_reuse"])
        .collect();
    let out = ok(d.path(), &args).stdout;
    let t = d.path().join("T/dungeon_quest/tune");
    for m in ["q_reuse", "policy_reuse"] {
        for seed in [10000, 10001] {
            let csv = |rel: &str| std::fs::read_to_string(t.join(rel)).unwrap();
            assert_eq!(
                csv(&format!("{m}/trial-0/dungeon_quest/{m}/seed-{seed}.csv")),
                csv(&format!(
                    "no_transfer/dungeon_quest/no_transfer/seed-{seed}.csv"
                )),
                "{m} seed {seed}"
            );
        }
    }
    for needle in [
        "[selection]",
        "runs = \"tuning seeds 10000–10001 of the hand-made target, 15 episodes\"",
        "[selection.score]",
        "no_transfer = ",
        "crm = ",
        "q_reuse = ",
        "[selection.samples]",
    ] {
        assert!(out.contains(needle), "tune output lacks {needle}:\n{out}");
    }
}

/// The default search: every run is a (validation instance, tuning seed)
/// pair taught by its paired source instance's teacher; no run reads the
/// hand-made target or a test instance; the report names the instances; the
/// bytes do not depend on the thread count; and `q_reuse` switched off is
/// `no_transfer` on every instance.
#[test]
fn searches_run_on_validation_instances_only() {
    let base = [
        "tune",
        "dungeon_quest",
        "--instances",
        "2",
        "--trials",
        "2",
        "--episodes",
        "10",
        "--method",
        "q_reuse,cadent",
        "--out",
        "T",
    ];
    let (a, b) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
    let ra = tune_with(a.path(), &base, &["--threads", "1"]);
    let rb = tune_with(b.path(), &base, &["--threads", "2"]);
    assert_eq!(ra, rb);
    assert_eq!(run_files(a.path()), run_files(b.path()));
    let cfg = cadent::EnvConfig::load("dungeon_quest", &[]).unwrap();
    let validation = cfg
        .instances(cadent::env::generate::splits::Split::Validation)
        .unwrap();
    assert_eq!(ra.instances, validation[..2]);
    assert_eq!(ra.seeds, [TUNE_SEED_BASE]);
    for t in ra
        .trials
        .iter()
        .chain([&ra.no_transfer])
        .chain(&ra.references)
    {
        assert_eq!(t.scores.len(), 2, "{} trial {}", t.method, t.trial);
    }
    let env = a.path().join("T/dungeon_quest/tune");
    let mut runs = 0;
    for (path, text) in run_files(&env) {
        if !path.ends_with(".json") || path.ends_with("plan.json") {
            continue;
        }
        let m: serde_json::Value = serde_json::from_str(&text).unwrap();
        let target = m["config"]["target"]["instance"].as_u64();
        let source = m["config"]["source"]["instance"].as_u64();
        let id = target.unwrap_or_else(|| panic!("{path}: a run on the hand-made target"));
        assert!(validation.contains(&id), "{path}: instance {id}");
        assert_eq!(source, Some(id), "{path}: pairing same_id");
        assert!(path.contains(&format!("instance-{id}/")), "{path}");
        runs += 1;
    }
    assert_eq!(runs, (2 * 2 + 2) * 2, "trials and references × instances");
    for id in &ra.instances {
        let csv = |rel: String| std::fs::read_to_string(env.join(rel)).unwrap();
        assert_eq!(
            csv(format!(
                "q_reuse/trial-0/instance-{id}/dungeon_quest/q_reuse/seed-10000.csv"
            )),
            csv(format!(
                "no_transfer/instance-{id}/dungeon_quest/no_transfer/seed-10000.csv"
            )),
            "instance {id}"
        );
    }
    // More instances than the split holds, and an instance set by hand, are
    // refused; an environment without a generator needs the hand-made target.
    let d = tempfile::tempdir().unwrap();
    refused(
        d.path(),
        &["tune", "dungeon_quest", "--instances", "100000"],
        &["--instances 100000", "validation"],
    );
    refused(
        d.path(),
        &["tune", "dungeon_quest", "--set", "target.instance=7"],
        &["target.instance", "validation"],
    );
    refused(
        d.path(),
        &["tune", "mountain_car"],
        &["no generated instances", "--hand-made-target"],
    );
}
