//! Runs of methods written outside cadent's learner (in Python, with
//! `cadent.Recorder`), written in the results layout and schema of `cadent
//! run` so that `cadent plot` compares them with the built-in methods.
//!
//! An external run is `DIR/<env>/<method>/seed-<n>.csv` (the [`CSV_HEADER`]
//! schema, checked by the reader `cadent plot` uses) and its
//! [`RunManifest`], whose `external` field names the recorder and holds the
//! method's own configuration: it can never pass for a built-in run. The
//! method's name may not be a built-in one. What only cadent's learner
//! knows (the Q-table's range, the gate's telemetry) is not recorded: the
//! diagnostics hold zeros there and the report says "not recorded".

use crate::analysis::results::read_rows;
use crate::config::{hash_json, sha256_hex, EnvConfig};
use crate::error::{Error, Result};
use crate::learn::student::{csv_text, EpisodeRow, RunDiagnostics};
use crate::method::table;
use crate::store::{atomic_write, ExternalRun, Layout, RunManifest, TeacherRef};
use serde::Serialize;
use std::path::PathBuf;

/// One episode as a recorder reports it.
#[derive(Clone, Debug, PartialEq)]
pub struct ExternalEpisode {
    /// Extrinsic (environment) return.
    pub ret: f64,
    /// Environment steps of the episode.
    pub steps: u64,
    /// The task was completed (the final DFA state is accepting).
    pub success: bool,
    /// Index of the DFA state the episode ended in.
    pub final_dfa_state: usize,
    /// Sum of the method's intrinsic terms (0 without any).
    pub intrinsic_return: f64,
}

/// What an external run is, besides its episodes.
#[derive(Clone, Debug, PartialEq)]
pub struct ExternalMeta {
    /// The method's name (not a built-in one; a directory name).
    pub method: String,
    pub seed: u64,
    /// The recorder and the method's configuration.
    pub external: ExternalRun,
    /// The teacher the method read, if any.
    pub teacher: Option<TeacherRef>,
    /// Wall time of the run, in seconds.
    pub wall_time_s: f64,
}

/// Checks that `name` can name an external method: not empty, ASCII
/// letters, digits, `_`, `-` and `.` only (a directory name on every
/// system), not starting with `.`, not `figures`, and not a built-in method.
pub fn check_method_name(name: &str) -> Result<()> {
    if table::info(name).is_some() {
        return Err(Error::Input(format!(
            "method name `{name}` is a built-in method's; give the external method a name of its own (built-in methods: {})",
            table::names().join(", ")
        )));
    }
    let ok_char = |c: char| c.is_ascii_alphanumeric() || matches!(c, '_' | '-' | '.');
    if name.is_empty() || name.starts_with('.') || !name.chars().all(ok_char) || name == "figures" {
        return Err(Error::Input(format!(
            "method name {name:?} is not allowed: use ASCII letters, digits, `_`, `-` and `.` (not first), and not `figures`"
        )));
    }
    Ok(())
}

/// The CSV rows of `episodes` in `cfg`'s automaton, checked: every final
/// state exists, `success` agrees with it being accepting, returns are
/// finite, and the rows pass the reader of `cadent plot`.
pub fn rows(cfg: &EnvConfig, episodes: &[ExternalEpisode]) -> Result<Vec<EpisodeRow>> {
    if episodes.is_empty() {
        return Err(Error::Input(
            "no episodes recorded: a run has at least one".into(),
        ));
    }
    let dfa = &cfg.dfa;
    let mut cumulative = 0u64;
    let mut out = Vec::with_capacity(episodes.len());
    for (i, e) in episodes.iter().enumerate() {
        let at = |m: String| Error::Input(format!("episode {i}: {m}"));
        if e.final_dfa_state >= dfa.n_states() {
            return Err(at(format!(
                "final_dfa_state {} is not a state of the automaton (states 0..{}: {})",
                e.final_dfa_state,
                dfa.n_states(),
                dfa.state_names().join(", ")
            )));
        }
        if e.success != dfa.is_accepting(e.final_dfa_state) {
            return Err(at(format!(
                "success is {} but the final DFA state `{}` is {}accepting (success means the episode ended in an accepting state)",
                e.success,
                dfa.state_name(e.final_dfa_state),
                if e.success { "not " } else { "" }
            )));
        }
        for (what, v) in [("return", e.ret), ("intrinsic_return", e.intrinsic_return)] {
            if !v.is_finite() {
                return Err(at(format!("{what} is {v}: it must be finite")));
            }
        }
        cumulative = cumulative
            .checked_add(e.steps)
            .ok_or_else(|| at("cumulative steps overflow".into()))?;
        out.push(EpisodeRow {
            episode: i as u64,
            ret: e.ret,
            steps: e.steps,
            cumulative_steps: cumulative,
            success: e.success as u8,
            final_dfa_state: dfa.state_name(e.final_dfa_state).to_string(),
            intrinsic_return: e.intrinsic_return,
            mean_trust: None,
        });
    }
    Ok(out)
}

/// The diagnostics an external run can know (from its episodes only).
fn diagnostics(rows: &[EpisodeRow]) -> RunDiagnostics {
    let tail = (rows.len() / 10).max(1);
    let last = &rows[rows.len() - tail..];
    let first = rows.iter().find(|r| r.success == 1);
    RunDiagnostics {
        updates: 0,
        q_max_abs: 0.0,
        q_min: 0.0,
        q_max: 0.0,
        q_allowed: (0.0, 0.0),
        q_out_of_range: false,
        teacher_dominated_share: 0.0,
        mean_trust: None,
        first_success_episode: first.map(|r| r.episode),
        first_success_steps: first.map(|r| r.cumulative_steps),
        final_success_rate: last.iter().map(|r| r.success as f64).sum::<f64>() / tail as f64,
        final_mean_return: last.iter().map(|r| r.ret).sum::<f64>() / tail as f64,
        gate: None,
        counterfactual_updates: 0,
    }
}

/// Where [`write_run`] writes: `(csv, manifest)`.
pub fn run_paths(layout: &Layout, env: &str, method: &str, seed: u64) -> (PathBuf, PathBuf) {
    let dir = layout.method_dir(env, method);
    (
        dir.join(format!("seed-{seed}.csv")),
        dir.join(format!("seed-{seed}.json")),
    )
}

/// Writes the external run of `episodes` in `cfg` to `layout`, atomically
/// (the CSV, then the manifest that vouches for it). Refuses a built-in
/// method name, episodes that break the schema, and (unless `overwrite`) a
/// run already there. Returns the manifest.
pub fn write_run(
    layout: &Layout,
    cfg: &EnvConfig,
    meta: &ExternalMeta,
    episodes: &[ExternalEpisode],
    overwrite: bool,
) -> Result<RunManifest> {
    check_method_name(&meta.method)?;
    let rows = rows(cfg, episodes)?;
    let csv = csv_text(&rows);
    // The reader of `cadent plot`: what it refuses is never written.
    read_rows(csv.as_bytes(), "the recorded run")?;
    let env = cfg.name().to_string();
    let (csv_path, manifest_path) = run_paths(layout, &env, &meta.method, meta.seed);
    if !overwrite && (csv_path.exists() || manifest_path.exists()) {
        return Err(Error::Input(format!(
            "{} already exists: a finished run is not overwritten (pass overwrite=True, or record another seed)",
            csv_path.display()
        )));
    }
    #[derive(Serialize)]
    struct Key<'a> {
        config: String,
        method: &'a str,
        seed: u64,
        teacher: Option<&'a TeacherRef>,
        external: &'a ExternalRun,
    }
    let manifest = RunManifest {
        format: "cadent-run/1".into(),
        crate_version: env!("CARGO_PKG_VERSION").into(),
        env,
        method: meta.method.clone(),
        seed: meta.seed,
        episodes: rows.len() as u64,
        run_hash: hash_json(&Key {
            config: cfg.hash(),
            method: &meta.method,
            seed: meta.seed,
            teacher: meta.teacher.as_ref(),
            external: &meta.external,
        }),
        config_hash: cfg.hash(),
        teacher: meta.teacher.clone(),
        csv_sha256: sha256_hex(csv.as_bytes()),
        eval_csv_sha256: None,
        wall_time_s: if meta.wall_time_s.is_finite() {
            meta.wall_time_s.max(0.0)
        } else {
            0.0
        },
        diagnostics: diagnostics(&rows),
        config: cfg.file.clone(),
        external: Some(meta.external.clone()),
    };
    atomic_write(&csv_path, csv.as_bytes())?;
    let json = serde_json::to_string_pretty(&manifest).expect("serializable");
    atomic_write(&manifest_path, json.as_bytes())?;
    Ok(manifest)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::analysis::results::load_env;

    fn cfg() -> EnvConfig {
        EnvConfig::load("dungeon_quest", &[]).unwrap()
    }

    fn meta(method: &str) -> ExternalMeta {
        ExternalMeta {
            method: method.into(),
            seed: 3,
            external: ExternalRun {
                recorder: "test".into(),
                config: serde_json::json!({"alpha": 0.1}),
            },
            teacher: None,
            wall_time_s: 1.5,
        }
    }

    fn episodes(cfg: &EnvConfig) -> Vec<ExternalEpisode> {
        let acc = (0..cfg.dfa.n_states())
            .find(|&q| cfg.dfa.is_accepting(q))
            .unwrap();
        vec![
            ExternalEpisode {
                ret: -5.0,
                steps: 50,
                success: false,
                final_dfa_state: cfg.dfa.initial(),
                intrinsic_return: 0.0,
            },
            ExternalEpisode {
                ret: 98.5,
                steps: 20,
                success: true,
                final_dfa_state: acc,
                intrinsic_return: 1.25,
            },
        ]
    }

    #[test]
    fn a_recorded_run_loads_as_an_external_method() {
        let d = tempfile::tempdir().unwrap();
        let layout = Layout::new(d.path());
        let cfg = cfg();
        let m = write_run(&layout, &cfg, &meta("py_q"), &episodes(&cfg), false).unwrap();
        assert_eq!(m.diagnostics.first_success_steps, Some(70));
        let env = load_env(&layout.env_dir(cfg.name())).unwrap();
        let run = &env.methods["py_q"][0];
        assert_eq!(run.seed, 3);
        assert_eq!(run.returns, vec![-5.0, 98.5]);
        assert_eq!(run.cumulative_steps, vec![50, 70]);
        let x = run.manifest.as_ref().unwrap().external.as_ref().unwrap();
        assert_eq!(x.config["alpha"], 0.1);
        let again = write_run(&layout, &cfg, &meta("py_q"), &episodes(&cfg), false);
        assert!(again.unwrap_err().to_string().contains("already exists"));
        write_run(&layout, &cfg, &meta("py_q"), &episodes(&cfg), true).unwrap();
    }

    #[test]
    fn built_in_and_unusable_names_are_refused() {
        for bad in [
            "ad_potential",
            "no_transfer",
            "",
            ".x",
            "a/b",
            "figures",
            "a b",
        ] {
            assert!(check_method_name(bad).is_err(), "{bad:?}");
        }
        let e = check_method_name("cadent").unwrap_err().to_string();
        assert!(e.contains("built-in"), "{e}");
        check_method_name("ad_potential_py").unwrap();
    }

    #[test]
    fn episodes_that_break_the_schema_are_refused() {
        let cfg = cfg();
        let d = tempfile::tempdir().unwrap();
        let layout = Layout::new(d.path());
        let mut e = episodes(&cfg);
        e[0].success = true;
        let msg = write_run(&layout, &cfg, &meta("m"), &e, false)
            .unwrap_err()
            .to_string();
        assert!(
            msg.contains("episode 0") && msg.contains("accepting"),
            "{msg}"
        );
        let mut e = episodes(&cfg);
        e[1].ret = f64::NAN;
        assert!(write_run(&layout, &cfg, &meta("m"), &e, false).is_err());
        let mut e = episodes(&cfg);
        e[1].final_dfa_state = 99;
        assert!(write_run(&layout, &cfg, &meta("m"), &e, false).is_err());
        assert!(write_run(&layout, &cfg, &meta("m"), &[], false).is_err());
        assert!(
            !layout.method_dir(cfg.name(), "m").exists(),
            "nothing written"
        );
    }
}
