//! Environment files of earlier versions keep loading (issue 22, item 7).
//!
//! What broke: a file written at commit 48148c3 was refused with
//! "`transfer`: missing field `beta`": every hyperparameter a new method
//! brought was required, so a researcher's own environment file broke
//! whenever a method was added. Every key added since has a default now.
//!
//! `tests/data/v48148c3/*.toml` are the four built-in files as of 48148c3;
//! `tests/data/v48148c3/golden/<env>/<method>.csv` are the run CSVs that
//! commit's binary wrote for them with the command of [`run_args`] (seed 0,
//! a short budget). The same command today must write the same bytes.

mod common;

use common::ok;
use std::path::{Path, PathBuf};

const ENVS: [&str; 4] = [
    "blind_craftsman",
    "dungeon_quest",
    "mountain_car_collection",
    "warehouse_robotics",
];
const METHODS: [&str; 4] = ["no_transfer", "ad", "pd", "cadent"];

fn data() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/v48148c3")
}

/// The command that made the golden CSVs of `env` (with 48148c3's binary).
fn run_args(env: &str, file: &Path) -> Vec<String> {
    let (episodes, teacher) = match env {
        "blind_craftsman" | "dungeon_quest" => ("40", "1500"),
        _ => ("8", "30"),
    };
    [
        "run",
        &file.to_string_lossy(),
        "--method",
        &METHODS.join(","),
        "--seeds",
        "1",
        "--episodes",
        episodes,
        "--teacher-episodes",
        teacher,
        "--out",
        "out",
        "--threads",
        "1",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect()
}

#[test]
fn files_of_48148c3_load_and_give_that_commits_csvs() {
    let dir = tempfile::tempdir().unwrap();
    for env in ENVS {
        let file = data().join(format!("{env}.toml"));
        cadent::config::EnvConfig::load(&file.to_string_lossy(), &[])
            .unwrap_or_else(|e| panic!("{}: {e}", file.display()));
        ok(dir.path(), &run_args(env, &file));
        for m in METHODS {
            let got = std::fs::read_to_string(dir.path().join(format!("out/{env}/{m}/seed-0.csv")))
                .unwrap();
            let want =
                std::fs::read_to_string(data().join(format!("golden/{env}/{m}.csv"))).unwrap();
            assert_eq!(got, want, "{env} {m}: the CSV differs from 48148c3's");
        }
    }
}
