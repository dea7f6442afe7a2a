//! `cadent envs`: what the environments are.

use super::options::EnvArgs;
use crate::config::EnvConfig;
use crate::env::{observation, EnvKind, Variant};
use crate::method::table;
use anyhow::Result;
use clap::Args;

#[derive(Args, Debug)]
pub struct EnvsArgs {
    /// Show the observation, action and label tables of this environment.
    #[arg(value_name = "ENV")]
    pub env: Option<String>,
    /// Overrides for ENV (as in `run`).
    #[arg(long = "set", value_name = "KEY=VALUE", requires = "env")]
    pub set: Vec<String>,
    /// Print ENV's inter-task state mapping χ (target state → source state)
    /// as a table: each source dimension and the expression that gives it.
    #[arg(long, requires = "env")]
    pub mapping: bool,
}

pub fn envs(a: EnvsArgs) -> Result<()> {
    match a.env {
        Some(env) if a.mapping => mapping(&EnvArgs {
            env,
            set: a.set,
            dfa: None,
            ltlf: None,
        }),
        Some(env) => detail(&EnvArgs {
            env,
            set: a.set,
            dfa: None,
            ltlf: None,
        }),
        None => list(),
    }
}

/// `cadent envs ENV --mapping`: the inter-task mapping, one source
/// dimension per row, and how it covers the source's states.
fn mapping(a: &EnvArgs) -> Result<()> {
    let cfg = a.load(&[])?;
    let m = cfg.mapping()?;
    let chi = cfg.mapping_table()?;
    println!(
        "{}: inter-task state mapping χ (target state → source state){}",
        cfg.name(),
        if cfg.file.mapping.is_empty() {
            " — no [mapping] table: every source dimension reads its namesake"
        } else {
            ""
        }
    );
    let rows = m.describe();
    let w = rows.iter().map(|(n, _)| n.len()).max().unwrap_or(0).max(16);
    println!("{:<w$}   TARGET EXPRESSION", "SOURCE DIMENSION");
    for (name, expr) in &rows {
        println!("{name:<w$} ← {expr}");
    }
    let source_states = cfg
        .state_space(Variant::Source)
        .map(|s| s.n_states())
        .unwrap_or(0);
    let mut hit = vec![false; source_states];
    for &c in &chi {
        hit[c as usize] = true;
    }
    println!(
        "{} target states map onto {} of the source's {} states (each target state is mapped at its representative point, its bins' centres or its grid cell and inventory, to the nearest source state).",
        chi.len(),
        hit.iter().filter(|&&h| h).count(),
        source_states
    );
    Ok(())
}

/// A bound or limit as a reader wants it: integers as integers, other
/// values to 4 significant digits (`10.32`, `-10.01`, `0.07`).
pub fn num(v: f64) -> String {
    if !v.is_finite() || (v == v.trunc() && v.abs() < 1e15) {
        return format!("{v}");
    }
    let digits = (3 - v.abs().log10().floor() as i32).max(0) as usize;
    let s = format!("{v:.digits$}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" {
        "0".to_string()
    } else {
        s.to_string()
    }
}

fn list() -> Result<()> {
    let header = [
        "ENV",
        "VARIANT",
        "SIZE",
        "ACTIONS",
        "OBS",
        "STATES",
        "|Q|",
        "STATES×|Q|",
        "MAX_STEPS",
    ];
    let mut rows: Vec<[String; 9]> = Vec::new();
    for name in crate::env::registry::env_names() {
        let cfg = EnvConfig::load(name, &[])?;
        for v in Variant::ALL {
            let env = cfg.build(v)?;
            let s = env.spec();
            rows.push([
                name.to_string(),
                v.name().to_string(),
                s.size.clone(),
                s.n_actions().to_string(),
                s.obs.len().to_string(),
                s.n_states.to_string(),
                cfg.dfa.n_states().to_string(),
                (s.n_states * cfg.dfa.n_states()).to_string(),
                s.max_steps.to_string(),
            ]);
        }
    }
    let width: Vec<usize> = (0..9)
        .map(|i| {
            rows.iter()
                .map(|r| r[i].chars().count())
                .chain([header[i].chars().count()])
                .max()
                .unwrap_or(0)
        })
        .collect();
    let line = |cells: &[&str]| {
        let parts: Vec<String> = cells
            .iter()
            .enumerate()
            .map(|(i, c)| {
                if i < 3 {
                    format!("{c:<w$}", w = width[i])
                } else {
                    format!("{c:>w$}", w = width[i])
                }
            })
            .collect();
        println!("{}", parts.join("  ").trim_end());
    };
    line(&header);
    for r in &rows {
        line(&r.iter().map(String::as_str).collect::<Vec<_>>());
    }
    println!();
    println!("kinds: {}", EnvKind::ALL.map(|k| k.name()).join(", "));
    println!("methods: {}", table::names().join(", "));
    Ok(())
}

/// Markdown tables of one environment's variants.
fn detail(a: &EnvArgs) -> Result<()> {
    let cfg = a.load(&[])?;
    // The same file with both variants task-blind (docs/ENVIRONMENTS.md,
    // "Task-blind variants"); environments without the key have none.
    let blind = a
        .load(&[
            format!("source.{}=task_blind", observation::KEY),
            format!("target.{}=task_blind", observation::KEY),
        ])
        .ok();
    println!("# {}\n\n{}\n", cfg.name(), cfg.file.env.description);
    for v in Variant::ALL {
        let env = cfg.build(v)?;
        let s = env.spec();
        println!("## {v}: {}\n", s.size);
        println!(
            "{} tabular states × {} automaton states × {} actions; step limit {}; return bounds [{}, {}]\n",
            s.n_states,
            cfg.dfa.n_states(),
            s.n_actions(),
            s.max_steps,
            num(s.return_bounds.0),
            num(s.return_bounds.1)
        );
        if let Some(b) = &blind {
            let n = b.build(v)?.spec().n_states;
            println!(
                "task-blind (`--set source.observation=task_blind --set target.observation=task_blind`): {n} tabular states × {} automaton states = {} product states\n",
                b.dfa.n_states(),
                n * b.dfa.n_states()
            );
        }
        println!("| index | observation | min | max | unit |\n|---|---|---|---|---|");
        for (i, d) in s.obs.iter().enumerate() {
            println!(
                "| {i} | {} | {} | {} | {} |",
                d.name,
                num(d.low),
                num(d.high),
                d.unit
            );
        }
        println!("\n| action | name |\n|---|---|");
        for (i, n) in s.actions.iter().enumerate() {
            println!("| {i} | {n} |");
        }
        println!("\nlabels (in reporting order): {}\n", s.labels.join(", "));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::num;

    #[test]
    fn numbers_at_reading_precision() {
        assert_eq!(num(10.31663838763766), "10.32");
        assert_eq!(num(-10.009999999999998), "-10.01");
        assert_eq!(num(18.439088914585774), "18.44");
        assert_eq!(num(0.07), "0.07");
        assert_eq!(num(-1.2), "-1.2");
        assert_eq!(num(24.0), "24");
        assert_eq!(num(-100.0), "-100");
        assert_eq!(num(0.0), "0");
        assert_eq!(num(1234.5678), "1235");
    }
}
