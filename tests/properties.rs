//! Property tests of the discretizer and of DFA validation, on random specs.

use cadent::dfa::{Dfa, DfaSpec, TransitionSpec};
use cadent::discretize::{DimSpec, Discretizer, DiscretizerSpec};
use cadent::spaces::{Labels, Obs, ObsDim, MAX_LABELS};
use proptest::prelude::*;
use std::collections::BTreeSet;

// ---------------------------------------------------------------- discretizer

#[derive(Clone, Debug)]
enum Dim {
    Bins { bins: u64, low: f64, high: f64 },
    Cat(u64),
}

impl Dim {
    fn size(&self) -> usize {
        match *self {
            Dim::Bins { bins, .. } => bins as usize,
            Dim::Cat(n) => n as usize,
        }
    }

    /// The value at the centre of bin `b`.
    fn centre(&self, b: usize) -> f64 {
        match *self {
            Dim::Bins { bins, low, high } => low + (b as f64 + 0.5) * (high - low) / bins as f64,
            Dim::Cat(_) => b as f64,
        }
    }
}

/// A random discretizer: `dims[i]` discretizes observation component
/// `comp[i]` of an observation with `n_obs` components (some unlisted).
#[derive(Clone, Debug)]
struct Setup {
    n_obs: usize,
    comp: Vec<usize>,
    dims: Vec<Dim>,
}

impl Setup {
    fn obs_dims(&self) -> Vec<ObsDim> {
        (0..self.n_obs)
            .map(|i| ObsDim::new(&format!("c{i}"), -1.0, 1.0, ""))
            .collect()
    }

    fn spec(&self) -> DiscretizerSpec {
        DiscretizerSpec {
            dims: self
                .comp
                .iter()
                .zip(&self.dims)
                .map(|(&c, d)| {
                    let name = format!("c{c}");
                    match *d {
                        Dim::Bins { bins, low, high } => DimSpec {
                            name,
                            bins: Some(bins),
                            low: Some(low),
                            high: Some(high),
                            categorical: None,
                        },
                        Dim::Cat(n) => DimSpec {
                            name,
                            bins: None,
                            low: None,
                            high: None,
                            categorical: Some(n),
                        },
                    }
                })
                .collect(),
        }
    }

    fn discretizer(&self) -> Discretizer {
        Discretizer::new(
            &self.spec(),
            &self.obs_dims(),
            "prop.toml",
            "target.discretizer",
        )
        .expect("a valid spec")
    }

    /// An observation with `values[i]` in component `comp[i]` and `fill` elsewhere.
    fn obs(&self, values: &[f64], fill: f64) -> Obs {
        let mut o = vec![fill; self.n_obs];
        for (&c, &v) in self.comp.iter().zip(values) {
            o[c] = v;
        }
        Obs::from_slice(&o)
    }

    /// Mixed radix, first dimension slowest.
    fn radix(&self, bins: &[usize]) -> usize {
        self.dims
            .iter()
            .zip(bins)
            .fold(0, |acc, (d, &b)| acc * d.size() + b)
    }

    fn n_states(&self) -> usize {
        self.dims.iter().map(Dim::size).product()
    }
}

fn dim() -> impl Strategy<Value = Dim> {
    prop_oneof![
        (1u64..=10, -1e3f64..1e3, 1e-3f64..1e3).prop_map(|(bins, low, w)| Dim::Bins {
            bins,
            low,
            high: low + w
        }),
        (1u64..=6).prop_map(Dim::Cat),
    ]
}

fn setup() -> impl Strategy<Value = Setup> {
    (1usize..=6)
        .prop_flat_map(|n_obs| {
            (
                Just(n_obs),
                Just((0..n_obs).collect::<Vec<_>>()).prop_shuffle(),
                1usize..=n_obs.min(4),
            )
        })
        .prop_flat_map(|(n_obs, perm, k)| {
            (
                Just(n_obs),
                Just(perm[..k].to_vec()),
                prop::collection::vec(dim(), k),
            )
        })
        .prop_map(|(n_obs, comp, dims)| Setup { n_obs, comp, dims })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    #[test]
    fn in_bounds_observations_map_to_a_bin_containing_them(
        s in setup(),
        us in prop::collection::vec(0.0f64..=1.0, 4),
        fill in -1e6f64..1e6,
    ) {
        let d = s.discretizer();
        prop_assert_eq!(d.n_states(), s.n_states());
        let values: Vec<f64> = s.dims.iter().zip(&us).map(|(dim, &u)| match *dim {
            Dim::Bins { low, high, .. } => low + u * (high - low),
            Dim::Cat(n) => u * (n - 1) as f64,
        }).collect();
        let obs = s.obs(&values, fill);
        let idx = d.index(&obs).unwrap();
        prop_assert!(idx < d.n_states(), "index {} of {} states", idx, d.n_states());
        let bins = d.bins_of(&obs).unwrap();
        prop_assert_eq!(s.radix(&bins), idx);
        for ((dim, &v), &b) in s.dims.iter().zip(&values).zip(&bins) {
            prop_assert!(b < dim.size());
            match *dim {
                Dim::Bins { bins: nb, low, high } => {
                    let w = (high - low) / nb as f64;
                    let tol = 1e-9 * (high - low).max(low.abs());
                    prop_assert!(
                        low + b as f64 * w - tol <= v && v <= low + (b + 1) as f64 * w + tol,
                        "{} not in bin {} of {:?}", v, b, dim
                    );
                }
                Dim::Cat(n) => prop_assert_eq!(b, (v.round() as usize).min(n as usize - 1)),
            }
        }
    }

    #[test]
    fn bin_centres_decode_to_every_index_exactly_once(s in setup()) {
        let d = s.discretizer();
        let n = d.n_states();
        let mut seen = BTreeSet::new();
        let mut tuple = vec![0usize; s.dims.len()];
        for _ in 0..n {
            let values: Vec<f64> = s.dims.iter().zip(&tuple).map(|(dim, &b)| dim.centre(b)).collect();
            let obs = s.obs(&values, 0.0);
            let idx = d.index(&obs).unwrap();
            prop_assert_eq!(idx, s.radix(&tuple), "centres {:?} of bins {:?}", values, tuple);
            prop_assert_eq!(d.bins_of(&obs).unwrap(), tuple.clone());
            prop_assert!(seen.insert(idx), "index {} twice", idx);
            // Next tuple, last dimension fastest.
            for i in (0..tuple.len()).rev() {
                tuple[i] += 1;
                if tuple[i] < s.dims[i].size() {
                    break;
                }
                tuple[i] = 0;
            }
        }
        prop_assert_eq!(seen, (0..n).collect::<BTreeSet<_>>());
    }

    #[test]
    fn out_of_range_values_clamp_to_the_edge_bins(
        s in setup(),
        which in 0usize..4,
        below in any::<bool>(),
        how_far in prop_oneof![1e-6f64..10.0, 10.0f64..1e300, Just(f64::MAX)],
        us in prop::collection::vec(0.0f64..=1.0, 4),
    ) {
        let which = which % s.dims.len();
        let d = s.discretizer();
        let mut values: Vec<f64> = s.dims.iter().zip(&us).map(|(dim, &u)| match *dim {
            Dim::Bins { low, high, .. } => low + u * (high - low),
            Dim::Cat(n) => u * (n - 1) as f64,
        }).collect();
        let inside = d.bins_of(&s.obs(&values, 0.0)).unwrap();
        let dim = &s.dims[which];
        let (lo, hi) = match *dim {
            Dim::Bins { low, high, .. } => (low, high),
            // Values beyond the last category by more than rounding.
            Dim::Cat(n) => (-0.5, (n - 1) as f64 + 0.5),
        };
        let v = if below { lo - how_far } else { hi + how_far };
        let v = if v.is_finite() { v } else if below { f64::MIN } else { f64::MAX };
        values[which] = v;
        let obs = s.obs(&values, 0.0);
        let idx = d.index(&obs).unwrap();
        prop_assert!(idx < d.n_states());
        let bins = d.bins_of(&obs).unwrap();
        let edge = if below { 0 } else { dim.size() - 1 };
        prop_assert_eq!(bins[which], edge, "{} in {:?}", v, dim);
        for i in 0..bins.len() {
            if i != which {
                prop_assert_eq!(bins[i], inside[i], "clamping one dimension moved another");
            }
        }
        // Exactly `high` is the last bin, exactly `low` the first.
        if let Dim::Bins { low, high, .. } = *dim {
            values[which] = high;
            prop_assert_eq!(d.bins_of(&s.obs(&values, 0.0)).unwrap()[which], dim.size() - 1);
            values[which] = low;
            prop_assert_eq!(d.bins_of(&s.obs(&values, 0.0)).unwrap()[which], 0);
        }
    }

    #[test]
    fn non_finite_values_are_errors_never_indices(
        s in setup(),
        which in 0usize..4,
        bad in prop_oneof![Just(f64::NAN), Just(f64::INFINITY), Just(f64::NEG_INFINITY)],
        us in prop::collection::vec(0.0f64..=1.0, 4),
    ) {
        let which = which % s.dims.len();
        let d = s.discretizer();
        let mut values: Vec<f64> = s.dims.iter().zip(&us).map(|(dim, &u)| dim.centre(((u * dim.size() as f64) as usize).min(dim.size() - 1))).collect();
        prop_assert!(d.index(&s.obs(&values, 0.0)).is_ok());
        values[which] = bad;
        let obs = s.obs(&values, 0.0);
        prop_assert!(d.index(&obs).is_err(), "{} gave index {:?}", bad, d.index(&obs));
        prop_assert!(d.bins_of(&obs).is_err());
    }
}

// ------------------------------------------------------------------------ DFA

const MAX_Q: usize = 5;
const MAX_L: usize = 4;

/// A random partial transition function over `n` states and `nl` labels.
#[derive(Clone, Debug)]
struct Table {
    n: usize,
    nl: usize,
    initial: usize,
    /// `delta[q * nl + l]`: the target, or no transition.
    delta: Vec<Option<usize>>,
    /// Sort keys giving the order in which the transitions are listed.
    order: Vec<u32>,
    accepting_pick: Vec<bool>,
    rejecting_pick: Vec<bool>,
}

fn table() -> impl Strategy<Value = Table> {
    (
        1usize..=MAX_Q,
        1usize..=MAX_L,
        0usize..MAX_Q,
        prop::collection::vec(prop::option::weighted(0.6, 0usize..MAX_Q), MAX_Q * MAX_L),
        prop::collection::vec(any::<u32>(), MAX_Q * MAX_L),
        prop::collection::vec(any::<bool>(), MAX_Q),
        prop::collection::vec(any::<bool>(), MAX_Q),
    )
        .prop_map(|(n, nl, initial, raw, order, acc, rej)| Table {
            n,
            nl,
            initial: initial % n,
            delta: raw[..n * nl].iter().map(|t| t.map(|t| t % n)).collect(),
            order: order[..n * nl].to_vec(),
            accepting_pick: acc[..n].to_vec(),
            rejecting_pick: rej[..n].to_vec(),
        })
}

fn state(q: usize) -> String {
    format!("s{q}")
}

fn label(l: usize) -> String {
    format!("l{l}")
}

impl Table {
    fn labels(&self) -> Vec<String> {
        (0..self.nl).map(label).collect()
    }

    fn next(&self, q: usize, l: usize) -> usize {
        self.delta[q * self.nl + l].unwrap_or(q)
    }

    /// `(from, label, to)` in listing order.
    fn transitions(&self) -> Vec<(usize, usize, usize)> {
        let mut v: Vec<(u32, usize, usize, usize)> = (0..self.n * self.nl)
            .filter_map(|i| self.delta[i].map(|to| (self.order[i], i / self.nl, i % self.nl, to)))
            .collect();
        v.sort();
        v.into_iter().map(|(_, f, l, t)| (f, l, t)).collect()
    }

    fn reachable(&self) -> Vec<bool> {
        let mut seen = vec![false; self.n];
        let mut stack = vec![self.initial];
        seen[self.initial] = true;
        while let Some(q) = stack.pop() {
            for l in 0..self.nl {
                let t = self.next(q, l);
                if !seen[t] {
                    seen[t] = true;
                    stack.push(t);
                }
            }
        }
        seen
    }

    /// Accepting: the picked reachable states (at least one). Rejecting: the
    /// picked non-accepting states that are sinks.
    fn valid_sets(&self) -> (Vec<usize>, Vec<usize>) {
        let reach = self.reachable();
        let mut acc: Vec<usize> = (0..self.n)
            .filter(|&q| reach[q] && self.accepting_pick[q])
            .collect();
        if acc.is_empty() {
            acc.push((0..self.n).rev().find(|&q| reach[q]).unwrap());
        }
        let rej = (0..self.n)
            .filter(|&q| {
                self.rejecting_pick[q]
                    && !acc.contains(&q)
                    && (0..self.nl).all(|l| self.next(q, l) == q)
            })
            .collect();
        (acc, rej)
    }

    fn spec(&self, transitions: &[(usize, usize, usize)], acc: &[usize], rej: &[usize]) -> DfaSpec {
        DfaSpec {
            states: (0..self.n).map(state).collect(),
            initial: state(self.initial),
            accepting: acc.iter().map(|&q| state(q)).collect(),
            rejecting: rej.iter().map(|&q| state(q)).collect(),
            transitions: transitions
                .iter()
                .map(|&(f, l, t)| TransitionSpec {
                    from: state(f),
                    label: label(l),
                    to: state(t),
                })
                .collect(),
        }
    }
}

fn labels_of(ids: &[usize]) -> Labels {
    let mut l = Labels::new();
    for &i in ids {
        l.push(i);
    }
    l
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(512))]

    #[test]
    fn deterministic_tables_with_a_reachable_accepting_state_are_accepted_and_followed(
        t in table(),
        words in prop::collection::vec(prop::collection::vec(0usize..MAX_L, 0..=MAX_LABELS), 1..6),
    ) {
        let (acc, rej) = t.valid_sets();
        let transitions = t.transitions();
        let spec = t.spec(&transitions, &acc, &rej);
        let dfa = Dfa::from_spec(&spec, &t.labels(), "prop.toml")
            .map_err(|e| TestCaseError::fail(format!("rejected: {e}")))?;
        prop_assert_eq!(dfa.n_states(), t.n);
        prop_assert_eq!(dfa.initial(), t.initial);
        prop_assert_eq!(dfa.edges(), transitions.as_slice());
        prop_assert_eq!(dfa.reachable(), t.reachable());
        for q in 0..t.n {
            prop_assert_eq!(dfa.is_accepting(q), acc.contains(&q));
            prop_assert_eq!(dfa.is_rejecting(q), rej.contains(&q));
            for l in 0..t.nl {
                prop_assert_eq!(dfa.next(q, l), t.next(q, l), "δ(s{}, l{})", q, l);
            }
        }
        // advance consumes one step's labels in order; a label without a
        // transition leaves the state unchanged.
        let mut q = t.initial;
        let mut word_names = vec![];
        for w in &words {
            let w: Vec<usize> = w.iter().map(|l| l % t.nl).collect();
            let expected = w.iter().fold(q, |q, &l| t.next(q, l));
            prop_assert_eq!(dfa.advance(q, &labels_of(&w)), expected, "from s{} on {:?}", q, w);
            q = expected;
            word_names.extend(w.iter().map(|&l| label(l)));
        }
        let names: Vec<&str> = word_names.iter().map(String::as_str).collect();
        prop_assert_eq!(dfa.run(&names).unwrap(), q);
        prop_assert_eq!(dfa.accepts(&names).unwrap(), acc.contains(&q));
    }

    #[test]
    fn two_transitions_from_one_state_on_one_label_are_rejected_naming_them(
        t in table(),
        pick in any::<prop::sample::Index>(),
        other in 1usize..MAX_Q,
        at in any::<prop::sample::Index>(),
    ) {
        prop_assume!(t.n >= 2);
        let (acc, _) = t.valid_sets();
        let mut transitions = t.transitions();
        prop_assume!(!transitions.is_empty());
        let (f, l, to) = transitions[pick.index(transitions.len())];
        let to2 = (to + other % (t.n - 1) + 1) % t.n;
        prop_assert_ne!(to2, to);
        let pos = at.index(transitions.len() + 1);
        transitions.insert(pos, (f, l, to2));
        // The later of the two is the one reported.
        let first = transitions.iter().position(|&(a, b, _)| (a, b) == (f, l)).unwrap();
        let second = first + 1 + transitions[first + 1..].iter().position(|&(a, b, _)| (a, b) == (f, l)).unwrap();
        let first_to = transitions[first].2;
        let e = Dfa::from_spec(&t.spec(&transitions, &acc, &[]), &t.labels(), "prop.toml").unwrap_err();
        prop_assert_eq!(e.file.as_str(), "prop.toml");
        prop_assert_eq!(e.key, format!("dfa.transitions[{second}]"));
        prop_assert!(e.message.contains("nondeterministic"), "{}", e.message);
        prop_assert!(e.message.contains(&format!("state `{}`", state(f))), "{}", e.message);
        prop_assert!(e.message.contains(&format!("label `{}`", label(l))), "{}", e.message);
        prop_assert!(e.message.contains(&format!("(to `{}`)", state(first_to))), "{}", e.message);
    }

    #[test]
    fn unreachable_accepting_states_are_rejected_naming_them(t in table()) {
        let reach = t.reachable();
        let unreachable: Vec<usize> = (0..t.n).filter(|&q| !reach[q]).collect();
        prop_assume!(!unreachable.is_empty());
        let (mut acc, _) = t.valid_sets();
        let u = unreachable[0];
        acc.push(u);
        let e = Dfa::from_spec(&t.spec(&t.transitions(), &acc, &[]), &t.labels(), "prop.toml").unwrap_err();
        prop_assert_eq!(e.key.as_str(), "dfa.accepting");
        prop_assert!(
            e.message.contains(&format!("accepting state `{}` is unreachable", state(u))),
            "{}", e.message
        );
    }

    #[test]
    fn rejecting_states_with_a_way_out_are_rejected_naming_the_transition(t in table()) {
        let transitions = t.transitions();
        let (acc, _) = t.valid_sets();
        // The first listed transition that leaves a non-accepting state.
        let found = transitions.iter().enumerate().find(|(_, &(f, _, to))| to != f && !acc.contains(&f));
        prop_assume!(found.is_some());
        let (i, &(f, _, to)) = found.unwrap();
        let e = Dfa::from_spec(&t.spec(&transitions, &acc, &[f]), &t.labels(), "prop.toml").unwrap_err();
        prop_assert_eq!(e.key, format!("dfa.transitions[{i}]"));
        prop_assert!(
            e.message.contains(&format!("rejecting state `{}` must be a sink, but has a transition to `{}`", state(f), state(to))),
            "{}", e.message
        );
    }

    #[test]
    fn labels_the_environment_never_emits_are_rejected(t in table(), at in any::<prop::sample::Index>()) {
        let (acc, rej) = t.valid_sets();
        let transitions = t.transitions();
        let mut spec = t.spec(&transitions, &acc, &rej);
        let i = at.index(spec.transitions.len() + 1);
        spec.transitions.insert(i, TransitionSpec { from: state(0), label: "zzz".into(), to: state(0) });
        let e = Dfa::from_spec(&spec, &t.labels(), "prop.toml").unwrap_err();
        prop_assert_eq!(e.key, format!("dfa.transitions[{i}].label"));
        prop_assert!(e.message.contains("label `zzz` is never emitted"), "{}", e.message);
        prop_assert!(e.message.contains(&t.labels().join(", ")), "{}", e.message);
    }
}
