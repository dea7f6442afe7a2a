//! Episodes to learn from, played on the source variant: what an agent
//! sees of each step is recorded ([`StepRecord`]: labels, reward, end
//! flags), nothing else.
//!
//! Three behaviour policies:
//!
//! - [`Policy::Random`]: uniformly random actions. On the built-in worlds
//!   it rarely completes a task (0 of 20,000 episodes on the grids' source
//!   variants, 0 of 500 on Mountain Car Collection), so it sees prefixes and
//!   failures but no positive example.
//! - [`Policy::Explore`]: "first return, then explore" (Go-Explore, Ecoffet
//!   et al., Nature 2021). An archive keeps, for every *cell* reached (the
//!   paid label events so far and the tabular state), the shortest action
//!   sequence that reached it from its reset seed. Each episode picks a
//!   word of paid events, then one of its cells, each with probability
//!   ∝ 1/√(1 + times picked) (so every event prefix found is explored
//!   from, however rarely it was reached), returns to the cell by
//!   replaying that sequence (the worlds are deterministic given the reset
//!   seed and the actions), and then acts uniformly at random. The cells
//!   use only what the learner sees (labels, rewards) and the state index.
//! - [`Policy::Teacher`]: the trained teacher, ε-greedy on its Q-table,
//!   mixed with exploration: episode `i` behaves as entry `i mod 6` of
//!   [`TEACHER_BEHAVIOURS`]. The teacher's episodes give the completions
//!   (and seed the archive with deep cells); the exploring ones reach what
//!   the teacher never does, such as the other orders of the subgoals
//!   (Dungeon Quest's teacher always takes the shield before the chest) and
//!   failures at every stage. The teacher acts on the product with the
//!   environment file's automaton (that is how it was trained), so its
//!   traces are shaped by that automaton; the learner still sees only
//!   labels and rewards.

use super::sample::{decode_reward, Episode, StepRecord};
use crate::config::EnvConfig;
use crate::env::Variant;
use crate::error::{Error, Result};
use crate::learn::episode::{derive_seed, product_reset, product_step};
use crate::learn::QTable;
use crate::orchestrate::runner::{ensure_teacher, TeacherRequest};
use crate::store::Layout;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::collections::HashMap;

/// Seed streams of trace collection (distinct from the learners' streams).
const STREAM_RESET: u64 = 0x1f3e_0001;
const STREAM_POLICY: u64 = 0x1f3e_0002;

/// What one episode does.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Behaviour {
    /// ε-greedy on the teacher's Q-table.
    Teacher(f64),
    /// Return to an archived cell, then uniformly random actions.
    Explore,
}

/// The behaviours of [`Policy::Teacher`]'s episodes, used in turn.
pub const TEACHER_BEHAVIOURS: [Behaviour; 6] = [
    Behaviour::Teacher(0.0),
    Behaviour::Teacher(0.1),
    Behaviour::Teacher(0.3),
    Behaviour::Explore,
    Behaviour::Explore,
    Behaviour::Explore,
];

/// How actions are chosen.
pub enum Policy {
    /// Uniformly random actions.
    Random,
    /// Go-Explore with random exploration.
    Explore,
    /// The teacher's ε-greedy policy, mixed with Go-Explore.
    Teacher(QTable),
}

impl Policy {
    pub fn name(&self) -> &'static str {
        match self {
            Policy::Random => "random",
            Policy::Explore => "explore",
            Policy::Teacher(_) => "teacher",
        }
    }
}

/// The teacher's Q-table: the one saved in `results` for this
/// configuration, else one trained now and saved there (the teacher the
/// other commands use, through [`ensure_teacher`]).
pub fn teacher_table(cfg: &EnvConfig, results: &Layout, quiet: bool) -> Result<QTable> {
    let t = ensure_teacher(cfg, results, TeacherRequest::default(), quiet)?;
    Ok((*t.q_for(cfg)?).clone())
}

/// A cell of the archive: how to get there again.
struct Cell {
    reset_seed: u64,
    actions: Vec<u8>,
    picked: u32,
}

/// Go-Explore's archive, by word: the cells of each paid-event word, in
/// the order they were found (so picking is deterministic for a seeded
/// generator).
#[derive(Default)]
struct Archive {
    /// Paid-event words, interned; per word its cells and times picked.
    words: HashMap<Vec<usize>, u32>,
    by_word: Vec<(Vec<usize>, u32)>,
    index: HashMap<(u32, usize), usize>,
    cells: Vec<Cell>,
}

/// Index drawn with probability ∝ 1/√(1 + count).
fn draw(counts: impl Iterator<Item = u32> + Clone, rng: &mut ChaCha8Rng) -> Option<usize> {
    let weight = |c: u32| 1.0 / (1.0 + c as f64).sqrt();
    let total: f64 = counts.clone().map(weight).sum();
    let mut x = rng.random::<f64>() * total;
    let mut last = None;
    for (i, c) in counts.enumerate() {
        x -= weight(c);
        last = Some(i);
        if x < 0.0 {
            break;
        }
    }
    last
}

impl Archive {
    fn word_id(&mut self, word: &[usize]) -> u32 {
        if let Some(&w) = self.words.get(word) {
            return w;
        }
        let w = self.by_word.len() as u32;
        self.words.insert(word.to_vec(), w);
        self.by_word.push((Vec::new(), 0));
        w
    }

    /// Records that `actions` from `reset_seed` reach `(word, s)`; a
    /// shorter way replaces a longer one.
    fn visit(&mut self, word: u32, s: usize, reset_seed: u64, actions: &[u8]) {
        match self.index.get(&(word, s)) {
            Some(&c) => {
                let cell = &mut self.cells[c];
                if actions.len() < cell.actions.len() {
                    cell.reset_seed = reset_seed;
                    cell.actions = actions.to_vec();
                }
            }
            None => {
                self.index.insert((word, s), self.cells.len());
                self.by_word[word as usize].0.push(self.cells.len());
                self.cells.push(Cell {
                    reset_seed,
                    actions: actions.to_vec(),
                    picked: 0,
                });
            }
        }
    }

    /// A word drawn with probability ∝ 1/√(1 + times picked), then one of
    /// its cells likewise: every event prefix found gets explored from,
    /// however few cells it has.
    fn pick(&mut self, rng: &mut ChaCha8Rng) -> Option<usize> {
        let w = draw(self.by_word.iter().map(|(_, n)| *n), rng)?;
        self.by_word[w].1 += 1;
        let cells = &self.by_word[w].0;
        let i = draw(cells.iter().map(|&c| self.cells[c].picked), rng)?;
        let c = cells[i];
        self.cells[c].picked += 1;
        Some(c)
    }
}

/// Plays `episodes` episodes on the source variant. The same seed gives
/// the same episodes.
pub fn collect(
    cfg: &EnvConfig,
    policy: &Policy,
    episodes: u64,
    seed: u64,
    mut progress: impl FnMut(u64),
) -> Result<Vec<Episode>> {
    let mut env = cfg.build(Variant::Source)?;
    let n_actions = env.spec().n_actions();
    if n_actions > 256 {
        return Err(Error::Input(format!(
            "{}: {n_actions} actions; trace collection records at most 256",
            cfg.name()
        )));
    }
    let rewards = cfg.file.rewards;
    let mut rng = ChaCha8Rng::seed_from_u64(derive_seed(seed, STREAM_POLICY, 0));
    let mut archive = Archive::default();
    let mut out = Vec::with_capacity(episodes as usize);
    for i in 0..episodes {
        let behaviour = match policy {
            Policy::Random => Behaviour::Teacher(1.0),
            Policy::Explore => Behaviour::Explore,
            Policy::Teacher(_) => {
                TEACHER_BEHAVIOURS[(i % TEACHER_BEHAVIOURS.len() as u64) as usize]
            }
        };
        // Where to start, and which actions to replay first.
        let (reset_seed, replay) = match behaviour {
            Behaviour::Explore => match archive.pick(&mut rng) {
                Some(c) => (
                    archive.cells[c].reset_seed,
                    archive.cells[c].actions.clone(),
                ),
                None => (derive_seed(seed, STREAM_RESET, i), Vec::new()),
            },
            Behaviour::Teacher(_) => (derive_seed(seed, STREAM_RESET, i), Vec::new()),
        };
        let (_, mut s, mut q) = product_reset(&mut *env, &cfg.dfa, reset_seed)?;
        let mut ep = Episode::default();
        let mut actions: Vec<u8> = Vec::new();
        let mut word: Vec<usize> = Vec::new();
        let mut word_id = archive.word_id(&word);
        archive.visit(word_id, s, reset_seed, &actions);
        loop {
            let t = actions.len();
            let a = if t < replay.len() {
                replay[t] as usize
            } else {
                match (behaviour, policy) {
                    (Behaviour::Teacher(eps), Policy::Teacher(table)) => {
                        table.epsilon_greedy(s, q, eps, &mut rng)
                    }
                    _ => rng.random_range(0..n_actions),
                }
            };
            let (step, tr) = product_step(&mut *env, &cfg.dfa, s, q, a)?;
            (s, q) = (tr.s_next, tr.q_next);
            actions.push(a as u8);
            let labels: Vec<usize> = step.labels.iter().collect();
            // The cell: the events paid so far (as the learner reads them).
            if let Some(p) = decode_reward(step.reward, step.terminated, &rewards) {
                if p.subgoals > 0 && !step.terminated {
                    let k = (p.subgoals as usize).min(labels.len());
                    word.extend_from_slice(&labels[..k]);
                    word_id = archive.word_id(&word);
                }
            }
            ep.steps.push(StepRecord {
                labels,
                reward: step.reward,
                terminated: step.terminated,
                truncated: step.truncated,
            });
            if step.terminated || step.truncated {
                break;
            }
            archive.visit(word_id, s, reset_seed, &actions);
        }
        out.push(ep);
        progress(i);
    }
    Ok(out)
}
