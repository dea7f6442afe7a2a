//! `cadent dfa`: print or draw an environment's automaton, or infer one
//! from traces (`--infer`, see [`crate::infer`]).

use super::input_error;
use super::options::{check_out_dir, check_out_file, positive, EnvArgs};
use crate::config::EnvConfig;
use crate::dfa::equivalence::{compare, Comparison};
use crate::dfa::{ltlf, show_word, Dfa};
use crate::infer::sample::{self, Sample};
use crate::infer::traces::{self, Behaviour, Policy, TEACHER_BEHAVIOURS};
use crate::infer::{self, Inference, CHECK_LENGTH};
use crate::orchestrate::runner::progress_bar;
use crate::plot::dfa::Diagram;
use crate::plot::render::ImageFormat;
use crate::store::{atomic_write, Layout};
use anyhow::Result;
use clap::{Args, ValueEnum};
use std::path::PathBuf;

#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum DfaFormat {
    /// A readable table.
    Text,
    /// Graphviz DOT.
    Dot,
    /// A drawing, SVG (to --out FILE.svg, or standard output).
    Svg,
    /// A drawing, PNG (needs --out FILE.png).
    Png,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum PolicyArg {
    /// Uniformly random actions (on the built-in worlds it rarely completes
    /// a task, and without a completed episode there is nothing to accept).
    Random,
    /// "First return, then explore" (Go-Explore): return to a cell of an
    /// archive (paid events so far × state) by replaying its actions, then
    /// act at random.
    Explore,
    /// The trained teacher (DIR/<env>/teacher.json of --results, trained
    /// there if missing), ε-greedy with ε = 0, 0.1 or 0.3, in turn with
    /// as many exploring episodes.
    Teacher,
}

#[derive(Args, Debug)]
pub struct DfaArgs {
    #[command(flatten)]
    pub env: EnvArgs,
    /// Output format of the environment's automaton.
    #[arg(long, value_enum, default_value = "text", conflicts_with = "infer")]
    pub format: DfaFormat,
    /// Learn the automaton from the labels and rewards of episodes on the
    /// source variant (never reading the file's [dfa]), write it in the
    /// [dfa] form to --out FILE (or standard output) and compare it with the
    /// file's on every label word up to length 10.
    #[arg(long, conflicts_with = "ltlf")]
    pub infer: bool,
    /// Episodes to learn from.
    #[arg(long, default_value_t = 3000, value_parser = positive::<u64>, requires = "infer")]
    pub episodes: u64,
    /// Behaviour policy of the episodes.
    #[arg(long, value_enum, default_value = "teacher", requires = "infer")]
    pub policy: PolicyArg,
    /// Seed of the episodes' starts and of the policy's choices.
    #[arg(long, default_value_t = 0, requires = "infer")]
    pub seed: u64,
    /// Results directory holding (or receiving) the teacher, for --policy teacher.
    #[arg(
        long,
        value_name = "DIR",
        default_value = "results",
        requires = "infer"
    )]
    pub results: PathBuf,
    /// Write to FILE instead of standard output (with --infer, the
    /// inferred [dfa] table; the report then goes to standard output,
    /// else to standard error).
    #[arg(long, value_name = "FILE")]
    pub out: Option<PathBuf>,
}

pub fn dfa(a: DfaArgs) -> Result<()> {
    if let Some(p) = &a.out {
        check_out_file("--out", p)?;
    }
    let cfg = a.env.load(&[])?;
    if a.infer {
        return infer_cmd(&a, &cfg);
    }
    let text = match a.format {
        DfaFormat::Dot => Some(cfg.dfa.to_dot(cfg.name())),
        DfaFormat::Text => Some(cfg.dfa.to_text()),
        DfaFormat::Svg | DfaFormat::Png => None,
    };
    match &text {
        Some(t) => emit(&a, t)?,
        None => draw(&a, &cfg)?,
    }
    if let Some(f) = &a.env.ltlf {
        // With the automaton on standard output, the report goes to
        // standard error.
        let to_stdout = a.out.is_some();
        for l in ltlf_report(&a, &cfg, f)? {
            if to_stdout {
                println!("{l}");
            } else {
                eprintln!("{l}");
            }
        }
    }
    Ok(())
}

/// `--format svg|png`: the automaton drawn by cadent.
fn draw(a: &DfaArgs, cfg: &EnvConfig) -> Result<()> {
    let diagram = Diagram::from_dfa(&cfg.dfa, cfg.name());
    let (want, ext) = match a.format {
        DfaFormat::Png => (ImageFormat::Png, "png"),
        _ => (ImageFormat::Svg, "svg"),
    };
    match &a.out {
        None if want == ImageFormat::Svg => {
            print!("{}", diagram.to_svg()?);
            Ok(())
        }
        None => Err(input_error(
            "--format png: give the file to write with --out FILE.png",
        )),
        Some(p) => {
            if ImageFormat::from_path(p).ok() != Some(want) {
                return Err(input_error(format!(
                    "--out {}: --format {ext} writes a .{ext} file; name it FILE.{ext}",
                    p.display()
                )));
            }
            diagram.write(p)?;
            println!("wrote {}", p.display());
            Ok(())
        }
    }
}

fn emit(a: &DfaArgs, text: &str) -> Result<()> {
    match &a.out {
        Some(p) => Ok(atomic_write(p, text.as_bytes())?),
        None => {
            print!("{text}");
            Ok(())
        }
    }
}

fn infer_cmd(a: &DfaArgs, cfg: &EnvConfig) -> Result<()> {
    let policy = match a.policy {
        PolicyArg::Random => Policy::Random,
        PolicyArg::Explore => Policy::Explore,
        PolicyArg::Teacher => {
            check_out_dir("--results", &a.results)?;
            Policy::Teacher(traces::teacher_table(cfg, &Layout::new(&a.results), false)?)
        }
    };
    let pb = progress_bar(a.episodes, "traces");
    let episodes = traces::collect(cfg, &policy, a.episodes, a.seed, |_| pb.inc(1))?;
    pb.finish_and_clear();
    let labels = cfg.dfa.labels().to_vec();
    let sample = sample::decode(&episodes, &cfg.file.rewards, labels.len()).map_err(|m| {
        input_error(format!(
            "episode {}, step {}: the reward {} is not the file's rewards.step plus a whole number of rewards.subgoal (plus rewards.completion or rewards.failure on a terminating step), so the rewards cannot time the automaton's transitions",
            m.episode, m.step, m.reward
        ))
    })?;
    let inference = infer::learn(&sample, &labels)?;
    let dfa = Dfa::from_spec(&inference.spec, &labels, "the inferred automaton")
        .map_err(|e| anyhow::anyhow!("bug: the inferred automaton does not validate: {e}"))?;
    let cmp = compare(&cfg.dfa, &dfa, CHECK_LENGTH);
    let refused = cfg
        .with_dfa(&inference.spec, "the inferred automaton")
        .err()
        .map(|e| e.to_string());
    let lines = report(
        a,
        cfg,
        &policy,
        &sample,
        &inference,
        &cmp,
        refused.as_deref(),
    );
    let text = infer::to_toml(&inference.spec, &lines);
    match &a.out {
        Some(p) => {
            atomic_write(p, text.as_bytes())?;
            for l in &lines {
                println!("{l}");
            }
            println!("wrote {}", p.display());
        }
        None => {
            for l in &lines {
                eprintln!("{l}");
            }
            print!("{text}");
        }
    }
    Ok(())
}

fn name_list(labels: &[String], ids: &[usize]) -> String {
    if ids.is_empty() {
        "none".into()
    } else {
        ids.iter()
            .map(|&l| labels[l].as_str())
            .collect::<Vec<_>>()
            .join(", ")
    }
}

/// The report of an inference (printed, and the header of the TOML).
fn report(
    a: &DfaArgs,
    cfg: &EnvConfig,
    policy: &Policy,
    sample: &Sample,
    inf: &Inference,
    cmp: &Comparison,
    refused: Option<&str>,
) -> Vec<String> {
    let labels = cfg.dfa.labels();
    let st = &sample.stats;
    let terminal: Vec<usize> = (0..labels.len()).filter(|&l| sample.terminal[l]).collect();
    let policy_text = match policy {
        Policy::Random => "uniformly random actions".to_string(),
        Policy::Explore => {
            "Go-Explore (return to an archived cell, then random actions)".to_string()
        }
        Policy::Teacher(_) => format!(
            "the teacher and Go-Explore, one episode each in turn: {}",
            TEACHER_BEHAVIOURS
                .iter()
                .map(|b| match b {
                    Behaviour::Teacher(e) => format!("teacher ε = {e}"),
                    Behaviour::Explore => "explore".to_string(),
                })
                .collect::<Vec<_>>()
                .join(", ")
        ),
    };
    let mut l = vec![
        format!(
            "cadent dfa {} --infer --policy {} --episodes {} --seed {} (cadent {})",
            a.env.env,
            policy.name(),
            a.episodes,
            a.seed,
            env!("CARGO_PKG_VERSION")
        ),
        format!(
            "traces: {} episodes of {} on the source variant of {} ({} steps)",
            st.episodes,
            policy_text,
            cfg.name(),
            st.steps
        ),
        format!(
            "  {} completed (positive), {} failed on a terminal label ({}), {} failed otherwise (negative, not rejected), {} running at the step limit, {} cut at a step whose reward did not fit its labels",
            st.completed,
            st.failed,
            name_list(labels, &terminal),
            st.failed_unattributed,
            st.running,
            st.cut
        ),
        format!(
            "  events: {} paid (candidate transitions), {} unpaid (self-loops); prefix tree of {} nodes; {} merges of {} tried",
            st.paid_events,
            st.unpaid_events,
            inf.pta_nodes,
            inf.learnt.merges_made,
            inf.learnt.merges_tried
        ),
        format!(
            "  paid more than once in an episode: {}; of these, self-loops everywhere (resources): {}",
            name_list(labels, &inf.repeated),
            name_list(labels, &inf.noop)
        ),
        format!(
            "  terminal labels seen failing (rejecting wherever not seen): {}; transitions so added: {}",
            name_list(labels, &inf.failing),
            inf.failures_added
        ),
        format!(
            "states: {} inferred, {} in the environment file's [dfa]",
            inf.spec.states.len(),
            cfg.dfa.n_states()
        ),
    ];
    let check = check_line(cmp, labels, "the inferred one");
    l.push(check);
    if let Some(e) = refused {
        l.push(format!("REFUSED by the environment: {e}"));
    }
    l
}

/// The verdict of the equivalence check of `theirs` against the file's [dfa].
fn check_line(cmp: &Comparison, labels: &[String], theirs: &str) -> String {
    match &cmp.counterexample {
        None => format!(
            "check against the file's [dfa]: EQUIVALENT on every label word up to length {} (and on all longer words: the {} reachable state pairs agree)",
            cmp.max_len, cmp.pairs
        ),
        Some(c) if cmp.equivalent_up_to_len() => format!(
            "check against the file's [dfa]: equivalent on every label word up to length {}, but NOT on {} (length {}): {} by the file's automaton, {} by {theirs}",
            cmp.max_len,
            show_word(labels, &c.word),
            c.word.len(),
            c.first.name(),
            c.second.name()
        ),
        Some(c) => format!(
            "check against the file's [dfa]: NOT EQUIVALENT: {} is {} by the file's automaton and {} by {theirs} (shortest such word)",
            show_word(labels, &c.word),
            c.first.name(),
            c.second.name()
        ),
    }
}

/// `--ltlf`: how the formula compiled, and the check of its automaton
/// against the file's own [dfa] (the configuration without `--ltlf`).
fn ltlf_report(a: &DfaArgs, cfg: &EnvConfig, formula: &str) -> Result<Vec<String>> {
    let file = EnvArgs {
        ltlf: None,
        ..a.env.clone()
    }
    .load(&[])?;
    let labels = cfg.dfa.labels();
    let start = std::time::Instant::now();
    let compiled = ltlf::compile(formula, labels)
        .map_err(|e| anyhow::anyhow!("bug: the formula compiled on load but not now: {e:?}"))?;
    let took = start.elapsed();
    let cmp = compare(&file.dfa, &cfg.dfa, CHECK_LENGTH);
    let same_names = cfg.dfa.state_names() == file.dfa.state_names();
    Ok(vec![
        format!(
            "compiled in {:.2} ms: {} residuals under progression, {} states after minimization ({} in the file's [dfa]); state names {}",
            took.as_secs_f64() * 1e3,
            compiled.residuals,
            compiled.n_states(),
            file.dfa.n_states(),
            if same_names {
                "and order are the file's"
            } else if cmp.equivalent() {
                "taken from the file's [dfa] (access words)"
            } else {
                "q0, q1, ... (breadth-first)"
            }
        ),
        check_line(&cmp, labels, "the formula's"),
    ])
}
