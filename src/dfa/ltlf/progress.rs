//! Formula progression (Bacchus & Kabanza 1998, on finite traces as in De
//! Giacomo & Vardi 2013): the formula that must hold of the rest of the
//! trace after one step, kept in a canonical disjunctive normal form so that
//! the residuals of a formula are finitely many, and each residual is one
//! state of the automaton.
//!
//! A residual is a set of clauses, a clause a set of *elements*: literals
//! (a label holds / does not hold now), `alive` (the trace has a step now),
//! `end` (it has none) and the temporal subformulas X, WX, F, G, U, R of the
//! formula in negation normal form. Clauses are simplified (a clause with two
//! different labels, a label and its negation, or `alive` and `end` is
//! false: one label per step) and absorbed (a clause that contains another
//! is dropped); the residuals are then a finite set of sets of subformulas.

use super::parse::Formula;
use std::collections::{BTreeSet, HashMap};

/// A step of a trace: `Some(label)`, or `None` for a step without a label.
pub type Letter = Option<usize>;

pub type ElemId = usize;
pub type Clause = BTreeSet<ElemId>;
/// A positive Boolean combination of elements in disjunctive normal form:
/// `{}` is false, `{{}}` is true.
pub type Dnf = BTreeSet<Clause>;

#[derive(Clone, Debug, PartialEq, Eq, Hash)]
pub enum Elem {
    /// The label holds at this step (`true`) or does not (`false`).
    Lit(usize, bool),
    Alive,
    End,
    Next(Dnf),
    WeakNext(Dnf),
    Finally(Dnf),
    Globally(Dnf),
    Until(Dnf, Dnf),
    Release(Dnf, Dnf),
}

pub fn dnf_true() -> Dnf {
    BTreeSet::from([Clause::new()])
}

pub fn dnf_false() -> Dnf {
    Dnf::new()
}

/// The elements of one formula, interned, with their progressions memoized.
#[derive(Default)]
pub struct Closure {
    elems: Vec<Elem>,
    ids: HashMap<Elem, ElemId>,
    memo: HashMap<(ElemId, Letter), Dnf>,
}

impl Closure {
    fn intern(&mut self, e: Elem) -> ElemId {
        if let Some(&i) = self.ids.get(&e) {
            return i;
        }
        let i = self.elems.len();
        self.elems.push(e.clone());
        self.ids.insert(e, i);
        i
    }

    fn single(&mut self, e: Elem) -> Dnf {
        BTreeSet::from([Clause::from([self.intern(e)])])
    }

    /// A clause that cannot hold: two labels at one step, a label and its
    /// negation, or `alive` and `end`.
    fn contradictory(&self, c: &Clause) -> bool {
        let mut pos = None;
        let mut alive = false;
        let mut end = false;
        for &e in c {
            match self.elems[e] {
                Elem::Lit(l, true) => {
                    if pos.is_some_and(|p| p != l) || c.contains(&self.lookup(Elem::Lit(l, false)))
                    {
                        return true;
                    }
                    pos = Some(l);
                }
                Elem::Alive => alive = true,
                Elem::End => end = true,
                _ => {}
            }
        }
        alive && end
    }

    fn lookup(&self, e: Elem) -> ElemId {
        self.ids.get(&e).copied().unwrap_or(usize::MAX)
    }

    /// Drops contradictory clauses and clauses that contain another.
    fn normal(&self, d: Dnf) -> Dnf {
        let cs: Vec<Clause> = d.into_iter().filter(|c| !self.contradictory(c)).collect();
        cs.iter()
            .filter(|c| !cs.iter().any(|o| o != *c && o.is_subset(c)))
            .cloned()
            .collect()
    }

    pub fn or(&self, a: Dnf, b: Dnf) -> Dnf {
        let mut a = a;
        a.extend(b);
        self.normal(a)
    }

    pub fn and(&self, a: &Dnf, b: &Dnf) -> Dnf {
        let mut out = Dnf::new();
        for x in a {
            for y in b {
                out.insert(x.union(y).copied().collect());
            }
        }
        self.normal(out)
    }

    /// The negation normal form of `f` (negated when `neg`) as a DNF over
    /// interned elements.
    pub fn dnf(&mut self, f: &Formula, neg: bool) -> Dnf {
        use Formula as F;
        match f {
            F::True | F::False => {
                if matches!(f, F::True) != neg {
                    dnf_true()
                } else {
                    dnf_false()
                }
            }
            F::Atom(l) => self.single(Elem::Lit(*l, !neg)),
            F::Not(g) => self.dnf(g, !neg),
            F::And(a, b) | F::Or(a, b) => {
                let (x, y) = (self.dnf(a, neg), self.dnf(b, neg));
                if matches!(f, F::And(..)) != neg {
                    self.and(&x, &y)
                } else {
                    self.or(x, y)
                }
            }
            F::Implies(a, b) => {
                let g = F::Or(Box::new(F::Not(a.clone())), b.clone());
                self.dnf(&g, neg)
            }
            F::Iff(a, b) => {
                let both = F::And(a.clone(), b.clone());
                let neither = F::And(Box::new(F::Not(a.clone())), Box::new(F::Not(b.clone())));
                self.dnf(&F::Or(Box::new(both), Box::new(neither)), neg)
            }
            // ¬X φ = WX ¬φ, ¬F φ = G ¬φ, ¬(φ U ψ) = ¬φ R ¬ψ, and duals.
            F::Next(g) | F::WeakNext(g) => {
                let inner = self.dnf(g, neg);
                if matches!(f, F::Next(_)) != neg {
                    self.single(Elem::Next(inner))
                } else {
                    self.single(Elem::WeakNext(inner))
                }
            }
            F::Finally(g) | F::Globally(g) => {
                let inner = self.dnf(g, neg);
                if matches!(f, F::Finally(_)) != neg {
                    self.single(Elem::Finally(inner))
                } else {
                    self.single(Elem::Globally(inner))
                }
            }
            F::Until(a, b) | F::Release(a, b) => {
                let (x, y) = (self.dnf(a, neg), self.dnf(b, neg));
                if matches!(f, F::Until(..)) != neg {
                    self.single(Elem::Until(x, y))
                } else {
                    self.single(Elem::Release(x, y))
                }
            }
        }
    }

    /// What must hold of the rest of the trace after the step `s`, for `d`
    /// to hold of the trace from this step on.
    pub fn progress(&mut self, d: &Dnf, s: Letter) -> Dnf {
        let mut out = dnf_false();
        for c in d {
            let mut acc = dnf_true();
            for &e in c {
                let p = self.progress_elem(e, s);
                acc = self.and(&acc, &p);
                if acc.is_empty() {
                    break;
                }
            }
            out = self.or(out, acc);
        }
        out
    }

    fn progress_elem(&mut self, e: ElemId, s: Letter) -> Dnf {
        if let Some(d) = self.memo.get(&(e, s)) {
            return d.clone();
        }
        let me = BTreeSet::from([Clause::from([e])]);
        let d = match self.elems[e].clone() {
            Elem::Lit(l, pos) => {
                if (s == Some(l)) == pos {
                    dnf_true()
                } else {
                    dnf_false()
                }
            }
            Elem::Alive => dnf_true(),
            Elem::End => dnf_false(),
            // X φ on σ·w: w has a step and φ holds of w.
            Elem::Next(g) => {
                let alive = self.single(Elem::Alive);
                self.and(&alive, &g)
            }
            // WX φ on σ·w: w is empty or φ holds of w.
            Elem::WeakNext(g) => {
                let end = self.single(Elem::End);
                self.or(end, g)
            }
            Elem::Finally(g) => {
                let now = self.progress(&g, s);
                self.or(now, me)
            }
            Elem::Globally(g) => {
                let now = self.progress(&g, s);
                self.and(&now, &me)
            }
            Elem::Until(a, b) => {
                let pb = self.progress(&b, s);
                let pa = self.progress(&a, s);
                let keep = self.and(&pa, &me);
                self.or(pb, keep)
            }
            Elem::Release(a, b) => {
                let pb = self.progress(&b, s);
                let pa = self.progress(&a, s);
                let keep = self.or(pa, me);
                self.and(&pb, &keep)
            }
        };
        self.memo.insert((e, s), d.clone());
        d
    }

    /// Whether `d` holds of the empty rest of a trace (the trace has ended).
    pub fn holds_at_end(&self, d: &Dnf) -> bool {
        d.iter().any(|c| {
            c.iter().all(|&e| match self.elems[e] {
                Elem::Lit(_, pos) => !pos,
                Elem::Alive | Elem::Next(_) | Elem::Finally(_) | Elem::Until(..) => false,
                Elem::End | Elem::WeakNext(_) | Elem::Globally(_) | Elem::Release(..) => true,
            })
        })
    }
}

/// The automaton of residuals: state 0 is the formula itself, `delta[q]`
/// has one successor per letter (the labels in order, then the step without
/// a label), `accepting[q]` is whether residual `q` holds of the empty trace.
pub struct Residuals {
    pub delta: Vec<Vec<usize>>,
    pub accepting: Vec<bool>,
}

/// Explores the residuals of `f` over `n_labels` labels breadth-first;
/// `Err(limit)` when there are more than `limit`.
pub fn explore(f: &Formula, n_labels: usize, limit: usize) -> Result<Residuals, usize> {
    let mut cl = Closure::default();
    let start = cl.dnf(f, false);
    let letters: Vec<Letter> = (0..n_labels).map(Some).chain([None]).collect();
    let mut ids: HashMap<Dnf, usize> = HashMap::from([(start.clone(), 0)]);
    let mut states = vec![start];
    let mut delta = Vec::new();
    let mut q = 0;
    while q < states.len() {
        let mut row = Vec::with_capacity(letters.len());
        for &s in &letters {
            let next = cl.progress(&states[q].clone(), s);
            let id = match ids.get(&next) {
                Some(&i) => i,
                None => {
                    if states.len() == limit {
                        return Err(limit);
                    }
                    ids.insert(next.clone(), states.len());
                    states.push(next);
                    states.len() - 1
                }
            };
            row.push(id);
        }
        delta.push(row);
        q += 1;
    }
    let accepting = states.iter().map(|d| cl.holds_at_end(d)).collect();
    Ok(Residuals { delta, accepting })
}
