//! Grid worlds: one engine ([`engine`]), ASCII maps ([`map`]), and two games,
//! [`blind_craftsman`] and [`dungeon_quest`].
//!
//! Both games share the actions `up, right, down, left, noop, interact`, the
//! map format, the `slip` and `random_start` options, the reward convention
//! of SPEC §3 and a native tabular index (reachable cell × inventory code).
//! [`parse`] validates both variants of a file, including their maps, and
//! checks that the file's DFA agrees with the game: it must accept every
//! label word that completes the task (and none of their proper prefixes),
//! and must not accept a word that fails it.

pub mod blind_craftsman;
pub mod dungeon_quest;
pub mod engine;
pub mod map;

pub use blind_craftsman::BlindCraftsman;
pub use dungeon_quest::DungeonQuest;
pub use engine::{Game, GridEnv, Settings, ACTIONS, INTERACT, NOOP};

use crate::dfa::Dfa;
use crate::env::context::EnvContext;
use crate::env::registry::{EnvFactory, EnvKind};
use crate::env::{Env, Variant};
use crate::error::{check::Checker, ConfigError, Result};

/// Largest `max_steps` of a grid variant.
pub const MAX_STEPS: u64 = 10_000_000;

/// Parses both variants of a grid-world file.
pub fn parse(kind: EnvKind, ctx: &EnvContext) -> Result<Box<dyn EnvFactory>, ConfigError> {
    match kind {
        EnvKind::BlindCraftsman => factory(ctx, blind_craftsman::parse_variant),
        EnvKind::DungeonQuest => factory(ctx, dungeon_quest::parse_variant),
        other => Err(ConfigError::new(
            &ctx.label,
            "env.kind",
            format!("`{}` is not a grid world", other.name()),
        )),
    }
}

/// The variant settings shared by both games, range-checked.
pub(crate) fn settings(
    c: &Checker,
    max_steps: u64,
    slip: f64,
    random_start: bool,
) -> Result<Settings, ConfigError> {
    c.count("max_steps", max_steps, 1, MAX_STEPS)?;
    c.right_open("slip", slip, 0.0, 1.0)?;
    Ok(Settings {
        max_steps: max_steps as usize,
        slip,
        random_start,
    })
}

/// Both variants, validated; `build` clones them.
struct Factory<G: Game> {
    source: GridEnv<G>,
    target: GridEnv<G>,
}

impl<G: Game> EnvFactory for Factory<G> {
    fn labels(&self) -> Vec<String> {
        self.source.spec().labels.clone()
    }

    fn build(&self, variant: Variant) -> Result<Box<dyn Env>> {
        Ok(Box::new(match variant {
            Variant::Source => self.source.clone(),
            Variant::Target => self.target.clone(),
        }))
    }
}

fn factory<G: Game>(
    ctx: &EnvContext,
    parse_variant: fn(&EnvContext, Variant) -> Result<GridEnv<G>, ConfigError>,
) -> Result<Box<dyn EnvFactory>, ConfigError> {
    let source = parse_variant(ctx, Variant::Source)?;
    let target = parse_variant(ctx, Variant::Target)?;
    let labels = source.spec().labels.clone();
    let dfa = Dfa::from_spec(ctx.dfa, &labels, &ctx.label)?;
    for env in [&source, &target] {
        check_dfa(&dfa, env.game(), env.spec().variant, &ctx.label)?;
    }
    Ok(Box::new(Factory { source, target }))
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
