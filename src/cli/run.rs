//! `cadent teacher` and `cadent run`.

use super::options::{dedup, method_parser, EnvArgs, RunOpts, TeacherOpts};
use crate::config::EnvConfig;
use crate::learn::teacher::describe_knowledge;
use crate::learn::TeacherArtifact;
use crate::method::Method;
use crate::orchestrate::runner::{self, RunReport, RunRequest, TeacherRequest};
use crate::store::Layout;
use anyhow::{Context, Result};
use clap::Args;
use std::path::PathBuf;

#[derive(Args, Debug)]
pub struct TeacherArgs {
    #[command(flatten)]
    pub env: EnvArgs,
    /// Teacher seed [default: the file's teacher.seed].
    #[arg(long)]
    pub seed: Option<u64>,
    /// Training budget in episodes [default: the file's teacher.episodes].
    #[arg(long, value_parser = super::options::positive::<u64>)]
    pub episodes: Option<u64>,
    /// Results directory.
    #[arg(long, default_value = "results")]
    pub out: PathBuf,
}

#[derive(Args, Debug)]
pub struct RunArgs {
    #[command(flatten)]
    pub env: EnvArgs,
    /// Methods to run, comma-separated or repeated (`--method ad,pd` or
    /// `--method ad --method pd`) [default: all of them].
    #[arg(long = "method", value_name = "METHOD[,METHOD…]", value_delimiter = ',', value_parser = method_parser())]
    pub methods: Vec<Method>,
    #[command(flatten)]
    pub run: RunOpts,
    #[command(flatten)]
    pub teacher: TeacherOpts,
    /// Write one JSON object per line per Q update (every term of the update rule).
    #[arg(long, value_name = "FILE")]
    pub trace: Option<PathBuf>,
}

pub fn teacher(a: TeacherArgs) -> Result<()> {
    super::options::check_out_dir("--out", &a.out)?;
    let cfg = a.env.load(&[])?;
    let layout = Layout::new(&a.out);
    let t = runner::ensure_teacher(
        &cfg,
        &layout,
        TeacherRequest {
            seed: a.seed,
            episodes: a.episodes,
            retrain: true,
        },
        false,
    )?
    .artifact;
    print_teacher(&t, &layout);
    print!("{}", describe_knowledge(&t));
    Ok(())
}

pub fn print_teacher(t: &TeacherArtifact, layout: &Layout) {
    println!(
        "teacher {} (seed {}): greedy success {:.2} over {} rollouts after {} episodes ({} steps, {:.1}s){}",
        t.env,
        t.seed,
        t.greedy_success,
        t.evaluations.last().map(|_| "the evaluation").unwrap_or("the"),
        t.episodes_trained,
        t.total_steps,
        t.wall_time_s,
        if t.solved {
            String::new()
        } else {
            format!(" — WARNING: below the target success {:.2}; transfer from this teacher is weak", t.target_success)
        }
    );
    println!("  saved {}", layout.teacher(&t.env).display());
}

pub fn run(a: RunArgs) -> Result<()> {
    a.run.check_out()?;
    if let Some(t) = &a.trace {
        super::options::check_out_file("--trace", t)?;
    }
    let cfg = a.env.load(&a.run.episodes_override())?;
    let methods = if a.methods.is_empty() {
        Method::ALL.to_vec()
    } else {
        dedup(a.methods)
    };
    let layout = Layout::new(&a.run.out);
    let teacher = if methods.iter().any(|m| m.needs_teacher()) {
        let t = runner::obtain_teacher(&cfg, &layout, a.teacher.request(), false)
            .context("obtaining the teacher")?;
        let art = &t.artifact;
        if !t.is_new() {
            println!(
                "reusing teacher {} (seed {}, greedy success {:.2})",
                layout.teacher(&art.env).display(),
                art.seed,
                art.greedy_success
            );
        }
        Some(t)
    } else {
        None
    };
    let req = RunRequest {
        methods,
        trace: a.trace.clone(),
        ..a.run.request()
    };
    let start = std::time::Instant::now();
    let reports = runner::run_methods(&cfg, &layout, teacher.as_ref(), &req)?;
    if let Some(t) = teacher.as_ref().filter(|t| t.is_new()) {
        print_teacher(&t.artifact, &layout);
    }
    print_summary(&cfg, &reports);
    let computed = reports.iter().filter(|r| r.computed).count();
    println!(
        "{} runs ({} computed, {} already finished) in {:.1}s; results in {}",
        reports.len(),
        computed,
        reports.len() - computed,
        start.elapsed().as_secs_f64(),
        layout.env_dir(cfg.name()).display()
    );
    if let Some(t) = &a.trace {
        println!("trace written to {}", t.display());
    }
    if let Some(note) = a.run.shard_note() {
        println!("{note}");
    }
    Ok(())
}

/// Per-method summary over seeds.
fn print_summary(cfg: &EnvConfig, reports: &[RunReport]) {
    let mut methods: Vec<Method> = reports.iter().map(|r| r.method).collect();
    methods.dedup();
    println!(
        "\n{} (target, {} episodes per run)\n{:<20} {:>5} {:>14} {:>9} {:>16} {:>18} {:>10} {:>8}",
        cfg.name(),
        cfg.file.learning.episodes,
        "METHOD",
        "SEEDS",
        "FINAL_RETURN",
        "FINAL_SR",
        "FIRST_SUCCESS_EP",
        "FIRST_SUCCESS_STEPS",
        "ω<0.5",
        "Q_RANGE"
    );
    for m in methods {
        let rs: Vec<&RunReport> = reports.iter().filter(|r| r.method == m).collect();
        let n = rs.len() as f64;
        let mut final_ret = 0.0;
        let mut final_sr = 0.0;
        let mut firsts = Vec::new();
        let mut first_steps = Vec::new();
        let mut low = 0.0;
        let mut bad = 0;
        for r in &rs {
            let d = &r.manifest.diagnostics;
            final_sr += d.final_success_rate / n;
            low += d.teacher_dominated_share / n;
            if d.q_out_of_range {
                bad += 1;
            }
            if let (Some(e), Some(s)) = (d.first_success_episode, d.first_success_steps) {
                firsts.push(e as f64);
                first_steps.push(s as f64);
            }
            final_ret += d.final_mean_return / n;
        }
        let mean = |v: &[f64]| {
            if v.is_empty() {
                "never".to_string()
            } else {
                format!(
                    "{:.0} ({}/{})",
                    v.iter().sum::<f64>() / v.len() as f64,
                    v.len(),
                    rs.len()
                )
            }
        };
        println!(
            "{:<20} {:>5} {:>14.2} {:>9.2} {:>16} {:>18} {:>10} {:>8}",
            m.name(),
            rs.len(),
            final_ret,
            final_sr,
            mean(&firsts),
            mean(&first_steps),
            if m.is_gated() {
                format!("{:.2}", low)
            } else {
                "-".into()
            },
            if bad > 0 {
                format!("{bad} OUT")
            } else {
                "ok".into()
            }
        );
    }
    println!("FINAL_* = mean over the last 10% of episodes; FIRST_SUCCESS_* = mean over seeds that succeeded (count/seeds); Q_RANGE flags Q-tables outside what the rewards allow.");
}
