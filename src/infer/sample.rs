//! From episodes to event words: what the labels and rewards of each step
//! say about the automaton, using nothing but the file's `[rewards]`
//! constants (never its `[dfa]`).
//!
//! A step's reward is `step + k·subgoal (+ completion) (+ failure)` (the
//! reward convention of [`Rewards`]); [`decode_reward`] recovers `k` and
//! whether the step completed or failed the task. The step's labels, in
//! the reported order, become events:
//!
//! - a step that paid `k` subgoals for `k` labels: each label is a
//!   **subgoal event** (a candidate transition);
//! - a step that paid nothing: each label is **unpaid**, a self-loop;
//! - the completion step: its last *terminal* label (one that occurs only
//!   on terminating steps, like `base_station`), else its last label, is
//!   the **completion event**; labels before it are subgoal events (a step
//!   may collect an item and deliver in one go), labels after it (the
//!   battery running flat on the delivery step) came after the task was
//!   over and are dropped;
//! - a failing step with a terminal label (Dungeon Quest's `dragon`): the
//!   last one is the **failure event**, leading to a rejecting sink. A
//!   failure without such a label (an empty battery) is not the
//!   automaton's doing: the episode is a negative example (its word is not
//!   accepted) and no event is made of it;
//! - a step whose reward does not account for each of its labels: labels
//!   that were never paid anywhere in the traces are taken as unpaid; if
//!   that does not settle it, the episode is cut before the step (its
//!   prefix is kept as a running word, and counted).

use super::rpni::{Class, Output, Symbol};
use crate::env::context::Rewards;

/// One step as the learner sees it: the labels in reported order and the
/// environment's reward and end flags.
#[derive(Clone, Debug, PartialEq)]
pub struct StepRecord {
    pub labels: Vec<usize>,
    pub reward: f64,
    pub terminated: bool,
    pub truncated: bool,
}

/// One episode's steps.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Episode {
    pub steps: Vec<StepRecord>,
}

/// How an episode's word ends.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum End {
    /// The completion reward was paid: a positive example.
    Completed,
    /// Failed on a terminal label: the word leads to a rejecting sink.
    Failed,
    /// Failed on a step without a terminal label: a negative example that
    /// the automaton does not reject (its word is just not accepted).
    FailedUnattributed,
    /// Still running when it was truncated.
    Running,
    /// Cut before a step whose reward could not be assigned to its labels.
    Cut,
}

/// A label event and what its step paid for it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Event {
    pub label: usize,
    /// `Unrewarded`, `Subgoal`, `Completion` or `Failure`.
    pub output: Output,
}

/// The events of one episode and how it ended.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Word {
    pub events: Vec<Event>,
    pub end: End,
}

impl Word {
    /// The word as the prefix tree takes it: unpaid events, and subgoal
    /// events of labels in `noop`, leave the state unchanged.
    pub fn symbols(&self, noop: &[bool]) -> Vec<Symbol> {
        self.events
            .iter()
            .map(|e| Symbol {
                label: e.label,
                output: e.output,
                advance: match e.output {
                    Output::Unrewarded => false,
                    Output::Subgoal => !noop[e.label],
                    _ => true,
                },
            })
            .collect()
    }

    /// The class of the whole word; every proper prefix is [`Class::Neutral`].
    pub fn class(&self) -> Class {
        match self.end {
            End::Completed => Class::Accept,
            End::Failed => Class::Reject,
            _ => Class::Neutral,
        }
    }
}

/// Counts over the decoded episodes.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct SampleStats {
    pub episodes: usize,
    pub steps: usize,
    pub completed: usize,
    pub failed: usize,
    pub failed_unattributed: usize,
    pub running: usize,
    pub cut: usize,
    /// Events whose step paid for them (subgoal, completion, failure).
    pub paid_events: usize,
    pub unpaid_events: usize,
}

/// The event words of a set of episodes.
#[derive(Clone, Debug, PartialEq)]
pub struct Sample {
    pub n_labels: usize,
    pub words: Vec<Word>,
    pub stats: SampleStats,
    /// Labels that occurred only on steps that ended their episode.
    pub terminal: Vec<bool>,
}

/// A reward decoded against the file's constants.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Paid {
    pub subgoals: u32,
    pub completion: bool,
    pub failure: bool,
}

/// Recovers `k` and the completion or failure from one step's reward:
/// `reward = step + k·subgoal (+ completion | + failure)`, the failure only
/// and always on a terminated step that did not complete. Of several
/// readings the one with the fewest subgoals wins (completion before
/// failure on a tie); `None` when no reading fits within rounding.
pub fn decode_reward(reward: f64, terminated: bool, r: &Rewards) -> Option<Paid> {
    let scale = [reward, r.step, r.subgoal, r.completion, r.failure]
        .iter()
        .fold(1.0f64, |m, x| m.max(x.abs()));
    let tol = 1e-9 * scale;
    let readings: &[(bool, bool)] = if terminated {
        &[(true, false), (false, true)]
    } else {
        &[(false, false)]
    };
    let mut best: Option<Paid> = None;
    for &(completion, failure) in readings {
        let mut rest = reward - r.step;
        if completion {
            rest -= r.completion;
        }
        if failure {
            rest -= r.failure;
        }
        let k = if r.subgoal == 0.0 {
            if rest.abs() > tol {
                continue;
            }
            0.0
        } else {
            let k = (rest / r.subgoal).round();
            if k < 0.0 || k > u32::MAX as f64 || (rest - k * r.subgoal).abs() > tol {
                continue;
            }
            k
        };
        let paid = Paid {
            subgoals: k as u32,
            completion,
            failure,
        };
        if best.is_none_or(|b| paid.subgoals < b.subgoals) {
            best = Some(paid);
        }
    }
    best
}

/// Where a step's labels end for the automaton: the event that completes
/// or fails the task (the last *terminal* label of the step, for a
/// completion the last label if none is terminal), and what it is.
/// Labels after it happened after the task was over and are dropped.
fn end_event(labels: &[usize], paid: Paid, terminal: &[bool]) -> Option<(usize, Output, End)> {
    let last_terminal = labels.iter().rposition(|&l| terminal[l]);
    if paid.completion {
        let pos = last_terminal.or(labels.len().checked_sub(1))?;
        Some((pos, Output::Completion, End::Completed))
    } else if paid.failure {
        last_terminal.map(|pos| (pos, Output::Failure, End::Failed))
    } else {
        None
    }
}

/// The labels before the end event (all of them without one).
fn body<'a>(labels: &'a [usize], paid: Paid, terminal: &[bool]) -> &'a [usize] {
    match end_event(labels, paid, terminal) {
        Some((pos, _, _)) => &labels[..pos],
        None => labels,
    }
}

/// What the labels of one step are, given what it paid; `None` when the
/// reward cannot be assigned to them.
fn step_events(
    labels: &[usize],
    paid: Paid,
    terminal: &[bool],
    ever_paid: &[bool],
) -> Option<(Vec<Event>, Option<End>)> {
    if paid.completion && labels.is_empty() {
        return None;
    }
    let end = end_event(labels, paid, terminal);
    let body = body(labels, paid, terminal);
    let k = paid.subgoals as usize;
    let outputs: Vec<Output> = if k == body.len() {
        vec![Output::Subgoal; k]
    } else if k == 0 {
        vec![Output::Unrewarded; body.len()]
    } else {
        // Labels never paid anywhere are unpaid here too; the rest must
        // then be exactly the k paid ones.
        let paid_here = body.iter().filter(|&&l| ever_paid[l]).count();
        if paid_here != k {
            return None;
        }
        body.iter()
            .map(|&l| {
                if ever_paid[l] {
                    Output::Subgoal
                } else {
                    Output::Unrewarded
                }
            })
            .collect()
    };
    let mut events: Vec<Event> = body
        .iter()
        .zip(outputs)
        .map(|(&label, output)| Event { label, output })
        .collect();
    let end = match end {
        Some((pos, output, end)) => {
            events.push(Event {
                label: labels[pos],
                output,
            });
            Some(end)
        }
        None if paid.failure => Some(End::FailedUnattributed),
        None => None,
    };
    Some((events, end))
}

/// Why a sample could not be made.
#[derive(Clone, Debug, PartialEq)]
pub struct RewardMismatch {
    pub episode: usize,
    pub step: usize,
    pub reward: f64,
}

/// Decodes episodes into event words with the file's reward constants.
pub fn decode(
    episodes: &[Episode],
    rewards: &Rewards,
    n_labels: usize,
) -> Result<Sample, RewardMismatch> {
    // Every reward decodes; which labels occur only on terminating steps.
    let mut paid_steps: Vec<Vec<Paid>> = Vec::with_capacity(episodes.len());
    let mut seen = vec![0usize; n_labels];
    let mut seen_terminal = vec![0usize; n_labels];
    for (e, ep) in episodes.iter().enumerate() {
        let mut v = Vec::with_capacity(ep.steps.len());
        for (t, st) in ep.steps.iter().enumerate() {
            let p = decode_reward(st.reward, st.terminated, rewards).ok_or(RewardMismatch {
                episode: e,
                step: t,
                reward: st.reward,
            })?;
            for &l in &st.labels {
                seen[l] += 1;
                seen_terminal[l] += st.terminated as usize;
            }
            v.push(p);
        }
        paid_steps.push(v);
    }
    let terminal: Vec<bool> = (0..n_labels)
        .map(|l| seen[l] > 0 && seen[l] == seen_terminal[l])
        .collect();
    // Labels paid in a step whose reward accounts for each of its labels.
    let mut ever_paid = vec![false; n_labels];
    for (ep, paid) in episodes.iter().zip(&paid_steps) {
        for (st, &p) in ep.steps.iter().zip(paid) {
            let b = body(&st.labels, p, &terminal);
            if p.subgoals as usize == b.len() {
                for &l in b {
                    ever_paid[l] = true;
                }
            }
        }
    }
    let mut stats = SampleStats {
        episodes: episodes.len(),
        ..Default::default()
    };
    let mut words = Vec::with_capacity(episodes.len());
    for (ep, paid) in episodes.iter().zip(&paid_steps) {
        stats.steps += ep.steps.len();
        let mut events = Vec::new();
        let mut end = End::Running;
        for (st, &p) in ep.steps.iter().zip(paid) {
            match step_events(&st.labels, p, &terminal, &ever_paid) {
                Some((ev, e)) => {
                    events.extend(ev);
                    if let Some(e) = e {
                        end = e;
                        break;
                    }
                }
                None => {
                    end = End::Cut;
                    break;
                }
            }
            if st.terminated || st.truncated {
                break;
            }
        }
        match end {
            End::Completed => stats.completed += 1,
            End::Failed => stats.failed += 1,
            End::FailedUnattributed => stats.failed_unattributed += 1,
            End::Running => stats.running += 1,
            End::Cut => stats.cut += 1,
        }
        for e in &events {
            if e.output == Output::Unrewarded {
                stats.unpaid_events += 1;
            } else {
                stats.paid_events += 1;
            }
        }
        words.push(Word { events, end });
    }
    Ok(Sample {
        n_labels,
        words,
        stats,
        terminal,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    const R: Rewards = Rewards {
        step: -0.1,
        subgoal: 1.0,
        completion: 100.0,
        failure: 0.0,
    };

    fn step(labels: &[usize], reward: f64, terminated: bool) -> StepRecord {
        StepRecord {
            labels: labels.to_vec(),
            reward,
            terminated,
            truncated: false,
        }
    }

    #[test]
    fn rewards_decode_into_subgoals_completion_and_failure() {
        let d = |r, t| decode_reward(r, t, &R);
        let p = |subgoals, completion, failure| {
            Some(Paid {
                subgoals,
                completion,
                failure,
            })
        };
        assert_eq!(d(-0.1, false), p(0, false, false));
        assert_eq!(d(1.9, false), p(2, false, false));
        assert_eq!(d(100.9, true), p(1, true, false));
        // A terminated step paying only the step reward failed.
        assert_eq!(d(-0.1, true), p(0, false, true));
        // Not of the file's form.
        assert_eq!(d(0.4, false), None);
        assert_eq!(d(-1.1, false), None);
    }

    #[test]
    fn labels_become_paid_unpaid_completion_and_failure_events() {
        // Labels: 0 paid twice in one step, 1 unpaid, 2 completes; 3 fails.
        let episodes = vec![
            Episode {
                steps: vec![
                    step(&[0, 0], 1.9, false),
                    step(&[1], -0.1, false),
                    step(&[2], 99.9, true),
                ],
            },
            Episode {
                steps: vec![step(&[1], -0.1, false), step(&[3], -0.1, true)],
            },
            // Empty battery: a failure with an ordinary label.
            Episode {
                steps: vec![step(&[1], -0.1, true)],
            },
        ];
        let s = decode(&episodes, &R, 4).unwrap();
        let ev = |label, output| Event { label, output };
        assert_eq!(
            s.words[0].events,
            vec![
                ev(0, Output::Subgoal),
                ev(0, Output::Subgoal),
                ev(1, Output::Unrewarded),
                ev(2, Output::Completion)
            ]
        );
        assert_eq!(s.words[0].end, End::Completed);
        assert_eq!(s.words[1].end, End::Failed);
        assert_eq!(s.words[1].events[1], ev(3, Output::Failure));
        assert_eq!(s.words[2].end, End::FailedUnattributed);
        assert_eq!(s.words[2].events, vec![ev(1, Output::Unrewarded)]);
        assert_eq!(s.terminal, vec![false, false, true, true]);
        assert_eq!(
            (
                s.stats.completed,
                s.stats.failed,
                s.stats.failed_unattributed
            ),
            (1, 1, 1)
        );
        assert_eq!((s.stats.paid_events, s.stats.unpaid_events), (4, 3));
    }

    #[test]
    fn the_completing_label_is_the_terminal_one_and_later_labels_are_dropped() {
        // Label 2 completes; label 1 (an empty battery) occurs on ordinary
        // steps too and is reported after it on the delivery step.
        let episodes = vec![
            Episode {
                steps: vec![step(&[1], -0.1, false), step(&[0, 2, 1], 100.9, true)],
            },
            Episode {
                steps: vec![step(&[0], 0.9, false), step(&[2], 99.9, true)],
            },
        ];
        let s = decode(&episodes, &R, 3).unwrap();
        let ev = |label, output| Event { label, output };
        assert_eq!(
            s.words[0].events,
            vec![
                ev(1, Output::Unrewarded),
                ev(0, Output::Subgoal),
                ev(2, Output::Completion)
            ]
        );
        assert_eq!(s.words[0].end, End::Completed);
        assert_eq!(s.terminal, vec![false, false, true]);
    }

    #[test]
    fn a_step_paying_fewer_subgoals_than_labels_is_settled_or_cut() {
        // Label 1 is never paid: in a step with one subgoal and labels
        // [0, 1], label 0 is the paid one.
        let episodes = vec![
            Episode {
                steps: vec![step(&[0], 0.9, false), step(&[1], -0.1, false)],
            },
            Episode {
                steps: vec![step(&[0, 1], 0.9, false), step(&[2], 99.9, true)],
            },
            // Both labels have been paid somewhere: no way to tell.
            Episode {
                steps: vec![
                    step(&[2], 0.9, false),
                    step(&[0, 2], 0.9, false),
                    step(&[2], 99.9, true),
                ],
            },
        ];
        let s = decode(&episodes, &R, 3).unwrap();
        assert_eq!(s.words[1].end, End::Completed);
        assert_eq!(s.words[1].events[1].output, Output::Unrewarded);
        assert_eq!(s.words[2].end, End::Cut);
        assert_eq!(s.words[2].events.len(), 1);
    }

    #[test]
    fn an_undecodable_reward_names_episode_and_step() {
        let episodes = vec![Episode {
            steps: vec![step(&[], -0.1, false), step(&[0], 0.5, false)],
        }];
        let e = decode(&episodes, &R, 1).unwrap_err();
        assert_eq!((e.episode, e.step), (0, 1));
    }
}
