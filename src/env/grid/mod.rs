//! The grid engine shared by the grid worlds ([`crate::env::blind_craftsman`],
//! [`crate::env::dungeon_quest`]): one [`GridEnv`] ([`engine`]) generic over
//! a game's rules ([`Game`]), ASCII maps ([`map`]), the variant settings every
//! grid game shares ([`Params`]) and the parser of both variants ([`parse`]).
//!
//! Every grid game has the actions `up, right, down, left, noop, interact`,
//! the map format, the `slip` and `random_start` options, the reward
//! convention of [`Rewards`](crate::env::context::Rewards) and a native
//! tabular index (reachable cell × inventory code). [`parse`] validates both
//! variants of a file, including their maps, and checks that the file's DFA
//! agrees with the game: it must accept every label word that completes the
//! task (and none of their proper prefixes), and must not accept a word that
//! fails it.

pub mod engine;
pub mod map;
pub mod space;

pub use engine::{Game, GridEnv, Params, ACTIONS, INTERACT, NOOP};

use crate::dfa::Dfa;
use crate::env::context::EnvContext;
use crate::env::variants::{BuildEnv, Variants};
use crate::env::{Env, Variant};
use crate::error::{check::Checker, ConfigError};

/// Largest `max_steps` of a grid variant.
pub const MAX_STEPS: u64 = 10_000_000;

/// The variant settings every grid game has (`max_steps`, `slip`,
/// `random_start`), range-checked.
pub fn params(
    c: &Checker,
    max_steps: u64,
    slip: f64,
    random_start: bool,
) -> Result<Params, ConfigError> {
    c.count("max_steps", max_steps, 1, MAX_STEPS)?;
    c.right_open("slip", slip, 0.0, 1.0)?;
    Ok(Params {
        max_steps: max_steps as usize,
        slip,
        random_start,
    })
}

/// Parses both variants of a grid-game file with the game's `parse_variant`
/// and checks the file's DFA against the game's rules in each of them.
pub fn parse<G: Game>(
    ctx: &EnvContext,
    parse_variant: fn(&EnvContext, Variant) -> Result<GridEnv<G>, ConfigError>,
) -> Result<Variants<GridEnv<G>>, ConfigError> {
    let envs = Variants::BOTH.try_map(|v| parse_variant(ctx, v))?;
    let labels = envs.source.spec().labels.clone();
    let task = task_dfa(&envs);
    let dfa = Dfa::from_spec(task.as_ref().unwrap_or(ctx.dfa), &labels, &ctx.label)?;
    for (v, env) in envs.iter() {
        check_dfa(&dfa, env.game(), v, &ctx.label)?;
    }
    Ok(envs)
}

/// The automaton the games of `envs` need instead of the file's `[dfa]`
/// ([`Game::task_dfa`]; the source's first).
pub fn task_dfa<G: Game>(envs: &Variants<GridEnv<G>>) -> Option<crate::dfa::DfaSpec> {
    envs.source
        .game()
        .task_dfa()
        .or_else(|| envs.target.game().task_dfa())
}

/// A validated grid variant is its own blueprint: building clones it (the
/// map and spec are shared, so this is cheap).
impl<G: Game> BuildEnv for GridEnv<G> {
    fn labels(&self) -> Vec<String> {
        self.spec().labels.clone()
    }

    fn build(&self) -> Box<dyn Env> {
        Box::new(self.clone())
    }

    fn task_dfa(&self) -> Option<crate::dfa::DfaSpec> {
        self.game().task_dfa()
    }

    fn state_space(&self) -> Option<Box<dyn crate::spaces::StateSpace>> {
        space::GridStateSpace::new(self).map(|s| Box::new(s) as Box<dyn crate::spaces::StateSpace>)
    }
}

/// The DFA must agree with the game's own completion and failure on every
/// label word an episode can produce.
fn check_dfa<G: Game>(dfa: &Dfa, game: &G, v: Variant, file: &str) -> Result<(), ConfigError> {
    let err =
        |msg: String| ConfigError::new(file, "dfa", format!("{msg} (with the `{v}` settings)"));
    let show = |w: &[&str]| format!("[{}]", w.join(", "));
    let check_prefixes = |w: &[&str]| -> Result<(), ConfigError> {
        for n in 0..w.len() {
            let q = dfa.run(&w[..n]).map_err(&err)?;
            if dfa.is_accepting(q) || dfa.is_rejecting(q) {
                return Err(err(format!(
                    "after the labels {} the task is still running, but the DFA is in the {} state `{}`",
                    show(&w[..n]),
                    if dfa.is_accepting(q) { "accepting" } else { "rejecting" },
                    dfa.state_name(q)
                )));
            }
        }
        Ok(())
    };
    for w in game.completing_words() {
        check_prefixes(&w)?;
        let q = dfa.run(&w).map_err(&err)?;
        if !dfa.is_accepting(q) {
            return Err(err(format!(
                "the labels {} complete the task, but the DFA ends in the non-accepting state `{}`",
                show(&w),
                dfa.state_name(q)
            )));
        }
    }
    let has_rejecting = (0..dfa.n_states()).any(|q| dfa.is_rejecting(q));
    for w in game.failing_words() {
        check_prefixes(&w)?;
        let q = dfa.run(&w).map_err(&err)?;
        if dfa.is_accepting(q) || (has_rejecting && !dfa.is_rejecting(q)) {
            return Err(err(format!(
                "the labels {} fail the task, but the DFA ends in `{}`, which is not a rejecting state",
                show(&w),
                dfa.state_name(q)
            )));
        }
    }
    Ok(())
}
