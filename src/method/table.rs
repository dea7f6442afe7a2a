//! The method table: every student method, declared once.
//!
//! A row says what a method is (its command-line name, its legend label, its
//! role in the paper's comparison), which parts of the teacher's knowledge
//! it uses, whether it has a trust gate, which `[transfer.<table>]` of an
//! environment file holds its hyperparameters, and which of them `cadent
//! tune` searches. The command line, the runner, the tuning, the default
//! experiment, the figures and the paper's claims all read this table; the
//! update rule of each method is its arm in [`crate::learn::update`].
//!
//! Every row starts from [`DEFAULT`] (`..DEFAULT`) and writes only what
//! differs from it: its name, legend, role, colour and description, and the
//! teacher terms, gate, table and search it has. A new field of
//! [`MethodInfo`] gets its usual value in `DEFAULT` and is written only in
//! the rows that differ.
//!
//! Adding a method made of the existing kinds of term (an automaton term, the
//! policy term, a use of χ, counterfactual experience, a gate): one row here
//! (the enum variant is generated from it) and its variant in one arm of the
//! `match` in `Learner::update_as` ([`crate::learn::update`]; the match is
//! exhaustive, so a missing arm does not compile).

pub use super::kinds::{Ablates, AutomatonTerm, Gate, Role, Tactics};
use serde::{Deserialize, Serialize};

/// One row of the method table.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MethodInfo {
    /// Command-line and results-directory name.
    pub name: &'static str,
    /// Legend label (the paper's name for it).
    pub display: &'static str,
    pub role: Role,
    /// Use of `Q_AD` (eqs. 4–5).
    pub automaton: AutomatonTerm,
    /// Uses the policy term `g_PD = λ_PD(π_T(a|q) − π_S(a|s))` (eq. 6).
    pub policy: bool,
    /// Use of the teacher's Q-table through the inter-task mapping χ.
    pub tactics: Tactics,
    /// Counterfactual experience (CRM): every real transition also updates
    /// every other non-terminal automaton state (as `learning.counterfactual = true`).
    pub counterfactual: bool,
    /// Q is indexed by the product state `(s, q)`; false: by `s` alone (the
    /// automaton still gives the task's reward and termination).
    pub product: bool,
    pub gate: Gate,
    /// The gate scales the student's own TD error, `ΔQ = ω·δ + (1 − ω)·(teacher)`
    /// (eq. 9), so a low ω withholds δ. False without a gate and for
    /// `cadent_additive`, whose δ always applies in full (`ΔQ = δ + (1 − ω)·(teacher)`).
    pub td_gated: bool,
    /// The `[transfer.<table>]` whose values override the shared `[transfer]`
    /// ones for this method (ablations share `cadent`'s, so an ablation
    /// differs from CADENT only in the component it removes).
    pub table: Option<&'static str>,
    /// Hyperparameters `cadent tune` searches for this method, in draw order
    /// (ranges in [`super::hyper::PARAMS`]); empty = not tuned.
    pub search: &'static [&'static str],
    /// In the default `cadent experiment` on every environment.
    pub experiment: bool,
    /// Line colour in every figure (RGB; distinct per method).
    pub color: (u8, u8, u8),
    /// One-line description for `--help` and the README.
    pub describe: &'static str,
}

impl MethodInfo {
    /// Has a trust gate and logs ω.
    pub fn is_gated(&self) -> bool {
        self.gate != Gate::None
    }

    /// Needs a trained teacher.
    pub fn needs_teacher(&self) -> bool {
        self.automaton != AutomatonTerm::None || self.policy || self.uses_mapping()
    }

    /// Reads the teacher's Q-table through the inter-task mapping χ.
    pub fn uses_mapping(&self) -> bool {
        self.tactics != Tactics::None
    }

    pub fn is_ablation(&self) -> bool {
        matches!(self.role, Role::Ablation(_))
    }

    /// A method the paper's claims are checked for: the proposed method and
    /// the extensions beside it.
    pub fn is_claim_subject(&self) -> bool {
        matches!(self.role, Role::Proposed | Role::Extension)
    }

    /// Compared with CADENT in the paper's main claims (the reference and the baselines).
    pub fn is_comparison_baseline(&self) -> bool {
        matches!(self.role, Role::Reference | Role::Baseline)
    }

    /// On the transfer side of the headline comparison: the proposed method,
    /// its extensions and the mapped transfer methods of this project.
    pub fn is_transfer_candidate(&self) -> bool {
        matches!(self.role, Role::Proposed | Role::Extension | Role::Mapped)
    }
}

/// The values a row takes unless it says otherwise: learning from scratch
/// with no teacher term, no χ, no counterfactual experience, no gate and
/// no hyperparameter table, in the default experiment. `name`, `display`,
/// `color` and `describe` are placeholders every row replaces (a test
/// checks it).
pub const DEFAULT: MethodInfo = MethodInfo {
    name: "",
    display: "",
    role: Role::Baseline,
    automaton: AutomatonTerm::None,
    policy: false,
    tactics: Tactics::None,
    counterfactual: false,
    product: true,
    gate: Gate::None,
    td_gated: false,
    table: None,
    search: &[],
    experiment: true,
    color: (255, 255, 255),
    describe: "",
};

/// Declares [`Method`], [`METHODS`] and `for_each_method!` from one list, so
/// the enum, the table and code generated per method cannot disagree.
macro_rules! method_table {
    ($( $(#[$attr:meta])* $variant:ident => $info:expr ),* $(,)?) => {
        method_table!(@emit ($) $( $(#[$attr])* $variant => $info ),*);
    };
    (@emit ($d:tt) $( $(#[$attr:meta])* $variant:ident => $info:expr ),*) => {
        /// A student learning method (its [`MethodInfo`] is `METHODS[m as usize]`).
        #[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
        pub enum Method {
            $( $(#[$attr])* $variant ),*
        }

        impl Method {
            /// Every method, in table order.
            pub const ALL: &'static [Method] = &[$(Method::$variant),*];
        }

        /// The method table, one row per [`Method`] in declaration order: the
        /// order of tables, legends and the default experiment.
        pub static METHODS: &[MethodInfo] = &[$($info),*];

        /// `for_each_method!(callback)` expands to `callback!(NoTransfer, Ad,
        /// ...)`: every [`Method`] variant, in table order (code compiled once
        /// per method, e.g. the learning loop, takes its list from here).
        macro_rules! for_each_method {
            ($d callback:ident) => {
                $d callback!($($variant),*)
            };
        }
        pub(crate) use for_each_method;
    };
}

method_table! {
    /// Q-learning from scratch (eq. 2).
    NoTransfer => MethodInfo {
        name: "no_transfer",
        display: "No Transfer",
        role: Role::Reference,
        color: (127, 127, 127),
        describe: "Q-learning from scratch (No Transfer baseline)",
        ..DEFAULT
    },
    /// Q-learning with the automaton reward (eq. 5).
    Ad => MethodInfo {
        name: "ad",
        display: "AD",
        role: Role::Baseline,
        automaton: AutomatonTerm::Reward,
        table: Some("ad"),
        search: &["lambda_ad"],
        color: (31, 119, 180),
        describe: "Q-learning with intrinsic reward λ_AD·Q_AD(q,q') on automaton progress (AD baseline)",
        ..DEFAULT
    },
    /// Original Automaton Distillation (blended target).
    AdBlend => MethodInfo {
        name: "ad_blend",
        display: "AD (blended target)",
        role: Role::Baseline,
        automaton: AutomatonTerm::Blend,
        table: Some("ad_blend"),
        search: &["w0", "rho"],
        color: (23, 190, 207),
        describe: "original Automaton Distillation: target blends Q_AD with weight w0·ρ^n",
        ..DEFAULT
    },
    /// Potential-based automaton shaping.
    AdPotential => MethodInfo {
        name: "ad_potential",
        display: "AD (potential shaping)",
        role: Role::Baseline,
        automaton: AutomatonTerm::Potential,
        table: Some("ad_potential"),
        search: &["lambda_ad"],
        color: (188, 189, 34),
        describe: "Q-learning with potential-based shaping λ_AD(γΦ(q') − Φ(q)), Φ from the teacher's greedy values (policy-invariant)",
        ..DEFAULT
    },
    /// Q-learning plus the policy term (eq. 6).
    Pd => MethodInfo {
        name: "pd",
        display: "PD",
        role: Role::Baseline,
        policy: true,
        table: Some("pd"),
        search: &["lambda_pd"],
        color: (44, 160, 44),
        describe: "Q-learning plus λ_PD(π_T(a|q) − π_S(a|s)) (Policy Distillation baseline)",
        ..DEFAULT
    },
    /// Counterfactual experience on the product MDP (CRM, Toro Icarte et al. 2022).
    Crm => MethodInfo {
        name: "crm",
        display: "CRM (counterfactual)",
        role: Role::Baseline,
        counterfactual: true,
        color: (82, 84, 163),
        describe: "no teacher: every real transition also updates Q(s, q~, a) for every other non-terminal automaton state q~ (counterfactual experiences, CRM)",
        ..DEFAULT
    },
    /// Q-learning (eq. 2) on the environment state alone, `Q(s, ·)` for every `q`: what the product state buys.
    NoAutomaton => MethodInfo {
        name: "no_automaton",
        display: "No Automaton",
        role: Role::Baseline,
        product: false,
        experiment: false,
        color: (101, 67, 33),
        describe: "Q-learning from scratch on the environment state s alone, the automaton only giving the task's reward and termination (not in the default experiment; for the task-blind variants)",
        ..DEFAULT
    },
    /// Algorithm 1 (eqs. 7–10).
    Cadent => MethodInfo {
        name: "cadent",
        display: "CADENT",
        role: Role::Proposed,
        automaton: AutomatonTerm::Reward,
        policy: true,
        gate: Gate::Volatility,
        td_gated: true,
        table: Some("cadent"),
        search: &["lambda_ad", "lambda_pd", "k", "theta", "eta", "v_init"],
        color: (214, 39, 40),
        describe: "CADENT, Algorithm 1: trust-gated mix of TD error and teacher guidance",
        ..DEFAULT
    },
    /// CADENT with the TD error always applied; the gate scales the teacher only.
    CadentAdditive => MethodInfo {
        name: "cadent_additive",
        display: "CADENT (additive gate)",
        role: Role::Extension,
        automaton: AutomatonTerm::Reward,
        policy: true,
        gate: Gate::Volatility,
        table: Some("cadent_additive"),
        search: &["lambda_ad", "lambda_pd", "k", "theta", "eta", "v_init"],
        color: (227, 119, 194),
        describe: "CADENT whose gate scales only the teacher's term: ΔQ = δ + (1−ω)(r_AD + g_PD) (cannot lock)",
        ..DEFAULT
    },
    /// Value-function transfer through the inter-task mapping.
    QReuse => MethodInfo {
        name: "q_reuse",
        display: "Q reuse (mapped)",
        role: Role::Baseline,
        tactics: Tactics::ValuePrior,
        table: Some("q_reuse"),
        search: &["beta"],
        color: (152, 223, 138),
        describe: "value-function transfer: Q starts at β·Q_T(χ(s), q, a), then Q-learning",
        ..DEFAULT
    },
    /// π-reuse through the inter-task mapping.
    PolicyReuse => MethodInfo {
        name: "policy_reuse",
        display: "π-reuse (mapped)",
        role: Role::Baseline,
        tactics: Tactics::Reuse,
        table: Some("policy_reuse"),
        search: &["psi", "upsilon"],
        color: (196, 156, 148),
        describe: "π-reuse: with probability ψ·υ^episode act greedily on Q_T(χ(s), q, ·), else ε-greedy; Q-learning",
        ..DEFAULT
    },
    /// Shaping with the teacher's state potential through the mapping.
    PotentialMapped => MethodInfo {
        name: "potential_mapped",
        display: "State potential (mapped)",
        role: Role::Baseline,
        tactics: Tactics::Potential,
        table: Some("potential_mapped"),
        search: &["lambda_phi"],
        color: (219, 219, 141),
        describe: "potential-based shaping λ_Φ(γΦ(s',q') − Φ(s,q)), Φ(s,q) = max_a Q_T(χ(s),q,a) (policy-invariant)",
        ..DEFAULT
    },
    /// The state potential gated by a trust in the teacher.
    PotentialGated => MethodInfo {
        name: "potential_gated",
        display: "State potential, teacher-gated",
        role: Role::Mapped,
        tactics: Tactics::Potential,
        gate: Gate::Teacher,
        table: Some("potential_gated"),
        search: &["lambda_phi", "k", "theta", "eta"],
        color: (0, 0, 0),
        describe: "potential-based shaping with the gated potential Φ̃(s,q) = ω_T(s,q)·Φ(s,q), ω_T = σ(−k(U − θ)), U = EMA of the teacher's Bellman residual on the student's transitions",
        ..DEFAULT
    },
    /// The state-potential shaping with its difference scaled by the trust
    /// in the teacher (not potential-based; `potential_gated` before it was
    /// made potential-based, kept under its true name).
    ShapingGated => MethodInfo {
        name: "shaping_gated",
        display: "State shaping, teacher-gated",
        role: Role::Mapped,
        tactics: Tactics::Potential,
        gate: Gate::Teacher,
        table: Some("shaping_gated"),
        search: &["lambda_phi", "k", "theta", "eta"],
        color: (90, 90, 90),
        describe: "shaping r + ω_T(s,q)·λ_Φ(γΦ(s',q') − Φ(s,q)): the teacher-gated difference (not potential-based: a loop can earn, a closed gate at the goal hides −λΦ)",
        ..DEFAULT
    },
    /// PD with the state-mapped teacher policy.
    PdMapped => MethodInfo {
        name: "pd_mapped",
        display: "PD (mapped)",
        role: Role::Baseline,
        policy: true,
        tactics: Tactics::Policy,
        table: Some("pd_mapped"),
        search: &["lambda_pd"],
        // Not in the default experiment (its time budget): the mapped policy
        // channel without a gate, which cadent_mapped and
        // cadent_additive_mapped carry gated; its search turned it off on
        // both grids (λ_PD ≈ 0.003). `--method pd_mapped` or `all` runs it.
        experiment: false,
        color: (0, 100, 0),
        describe: "pd with π_T(a | χ(s), q) = softmax(Q_T(χ(s),q,·)/τ) in place of π_T(a | q)",
        ..DEFAULT
    },
    /// Algorithm 1 with the state-mapped teacher policy.
    CadentMapped => MethodInfo {
        name: "cadent_mapped",
        display: "CADENT (mapped)",
        role: Role::Mapped,
        automaton: AutomatonTerm::Reward,
        policy: true,
        tactics: Tactics::Policy,
        gate: Gate::Volatility,
        td_gated: true,
        table: Some("cadent_mapped"),
        search: &["lambda_ad", "lambda_pd", "k", "theta", "eta", "v_init"],
        color: (140, 0, 0),
        describe: "cadent (Algorithm 1) with the state-mapped policy π_T(a | χ(s), q): the gate given advice that can be right or wrong",
        ..DEFAULT
    },
    /// cadent_additive with the state-mapped teacher policy.
    CadentAdditiveMapped => MethodInfo {
        name: "cadent_additive_mapped",
        display: "CADENT additive (mapped)",
        role: Role::Mapped,
        automaton: AutomatonTerm::Reward,
        policy: true,
        tactics: Tactics::Policy,
        gate: Gate::Volatility,
        table: Some("cadent_additive_mapped"),
        search: &["lambda_ad", "lambda_pd", "k", "theta", "eta", "v_init"],
        color: (170, 60, 140),
        describe: "cadent_additive with the state-mapped policy π_T(a | χ(s), q)",
        ..DEFAULT
    },
    /// Ablation "No Trust Gate".
    CadentFixedTrust => MethodInfo {
        name: "cadent_fixed_trust",
        display: "No Trust Gate",
        role: Role::Ablation(Ablates::Gate),
        automaton: AutomatonTerm::Reward,
        policy: true,
        gate: Gate::Fixed,
        td_gated: true,
        table: Some("cadent"),
        experiment: false,
        color: (255, 127, 14),
        describe: "ablation: CADENT with fixed trust ω = 0.5 (No Trust Gate)",
        ..DEFAULT
    },
    /// Ablation "AD Only".
    CadentAdOnly => MethodInfo {
        name: "cadent_ad_only",
        display: "AD Only",
        role: Role::Ablation(Ablates::PolicyTerm),
        automaton: AutomatonTerm::Reward,
        gate: Gate::Volatility,
        td_gated: true,
        table: Some("cadent"),
        experiment: false,
        color: (148, 103, 189),
        describe: "ablation: CADENT with λ_PD = 0 (AD Only)",
        ..DEFAULT
    },
    /// Ablation "PD Only".
    CadentPdOnly => MethodInfo {
        name: "cadent_pd_only",
        display: "PD Only",
        role: Role::Ablation(Ablates::AutomatonTerm),
        policy: true,
        gate: Gate::Volatility,
        td_gated: true,
        table: Some("cadent"),
        experiment: false,
        color: (140, 86, 75),
        describe: "ablation: CADENT with λ_AD = 0 (PD Only)",
        ..DEFAULT
    },
}

impl Method {
    /// This method's row of [`METHODS`].
    #[inline]
    pub fn info(self) -> &'static MethodInfo {
        &METHODS[self as usize]
    }

    pub fn name(self) -> &'static str {
        self.info().name
    }

    pub fn from_name(s: &str) -> Option<Method> {
        Method::ALL.iter().copied().find(|m| m.name() == s)
    }

    /// Uses the volatility tracker and trust gate.
    pub fn is_gated(self) -> bool {
        self.info().is_gated()
    }

    /// Needs a trained teacher.
    pub fn needs_teacher(self) -> bool {
        self.info().needs_teacher()
    }

    /// One-line description for `--help` and the README.
    pub fn describe(self) -> &'static str {
        self.info().describe
    }

    /// CADENT and its ablations (the paper's Figure 6).
    pub fn ablation_set() -> Vec<Method> {
        Method::ALL
            .iter()
            .copied()
            .filter(|m| m.info().role == Role::Proposed || m.info().is_ablation())
            .collect()
    }

    /// The method every gain and ratio is measured against: the table's
    /// row with [`Role::Reference`] (learning from scratch).
    pub fn reference() -> Method {
        Method::ALL
            .iter()
            .copied()
            .find(|m| m.info().role == Role::Reference)
            .expect("the method table has a reference")
    }

    /// The methods of the default experiment.
    pub fn experiment_set() -> Vec<Method> {
        Method::ALL
            .iter()
            .copied()
            .filter(|m| m.info().experiment)
            .collect()
    }

    /// The methods `cadent tune` searches (ablations use their table's values).
    pub fn tuned() -> Vec<Method> {
        Method::ALL
            .iter()
            .copied()
            .filter(|m| !m.info().search.is_empty())
            .collect()
    }
}

impl std::fmt::Display for Method {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl Serialize for Method {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(self.name())
    }
}

impl<'de> Deserialize<'de> for Method {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Method, D::Error> {
        let s = String::deserialize(d)?;
        Method::from_name(&s).ok_or_else(|| {
            serde::de::Error::custom(format!(
                "unknown method `{s}`: expected one of {}",
                names().join(", ")
            ))
        })
    }
}

/// Every method name, in table order.
pub fn names() -> Vec<&'static str> {
    METHODS.iter().map(|m| m.name).collect()
}

/// The row of a method name (`None` for a name no method has, e.g. a
/// directory of another tool's results).
pub fn info(name: &str) -> Option<&'static MethodInfo> {
    METHODS.iter().find(|m| m.name == name)
}

/// Legend label: the table's display name, else the name itself.
pub fn display_name(name: &str) -> &str {
    info(name).map_or(name, |m| m.display)
}

/// The name of the first method with `role` (the proposed method, the reference).
pub fn role_name(role: Role) -> &'static str {
    METHODS
        .iter()
        .find(|m| m.role == role)
        .map(|m| m.name)
        .expect("the method table has a proposed method and a reference")
}

/// True for a name whose row is one of CADENT's ablations.
pub fn is_ablation(name: &str) -> bool {
    info(name).is_some_and(|m| m.is_ablation())
}

/// Sort key: table order, then unknown names alphabetically.
pub fn order_key(name: &str) -> (usize, String) {
    match METHODS.iter().position(|m| m.name == name) {
        Some(i) => (i, String::new()),
        None => (METHODS.len(), name.to_string()),
    }
}

/// Sorts method names into table order (unknown names last, alphabetically).
pub fn sort_names(names: &mut [String]) {
    names.sort_by_key(|n| order_key(n));
}

/// The distinct `[transfer.<table>]` names, in table order.
pub fn tables() -> Vec<&'static str> {
    let mut out: Vec<&'static str> = Vec::new();
    for t in METHODS.iter().filter_map(|m| m.table) {
        if !out.contains(&t) {
            out.push(t);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rows_follow_the_enum() {
        for (i, &m) in Method::ALL.iter().enumerate() {
            assert_eq!(m as usize, i);
            assert_eq!(Method::from_name(m.name()), Some(m));
        }
        for m in METHODS {
            assert!(
                !m.name.is_empty() && !m.display.is_empty() && !m.describe.is_empty(),
                "{:?}: every row names, labels and describes its method",
                m.name
            );
            assert_ne!(
                m.color, DEFAULT.color,
                "{}: every row has its colour",
                m.name
            );
            assert!(
                METHODS.iter().filter(|o| o.color == m.color).count() == 1,
                "{}: colours are distinct",
                m.name
            );
        }
        let mut names = names();
        names.sort();
        names.dedup();
        assert_eq!(names.len(), METHODS.len(), "method names are unique");
        for m in METHODS {
            assert!(
                !m.td_gated || m.is_gated(),
                "{}: td_gated without a gate",
                m.name
            );
        }
        let td_gated: Vec<&str> = METHODS
            .iter()
            .filter(|m| m.td_gated)
            .map(|m| m.name)
            .collect();
        assert_eq!(
            td_gated.join(" "),
            "cadent cadent_mapped cadent_fixed_trust cadent_ad_only cadent_pd_only"
        );
        for m in METHODS {
            assert_eq!(
                m.gate == Gate::Teacher,
                ["potential_gated", "shaping_gated"].contains(&m.name),
                "{}: only potential_gated and shaping_gated have the teacher gate",
                m.name
            );
            assert!(
                m.tactics == Tactics::None || m.needs_teacher(),
                "{}: a mapped method needs the teacher",
                m.name
            );
        }
    }

    #[test]
    fn search_keys_are_hyperparameters() {
        for m in METHODS {
            for k in m.search {
                assert!(
                    super::super::hyper::param(k).is_some_and(|p| p.search.is_some()),
                    "{}: `{k}` is not a searchable hyperparameter",
                    m.name
                );
            }
            assert!(m.search.is_empty() || m.table.is_some(), "{}", m.name);
        }
    }

    #[test]
    fn unknown_names_come_last_alphabetically() {
        let mut v: Vec<String> = ["zeta", "cadent", "alpha", "no_transfer", "pd"]
            .iter()
            .map(|s| s.to_string())
            .collect();
        sort_names(&mut v);
        assert_eq!(v, ["no_transfer", "pd", "cadent", "alpha", "zeta"]);
        assert_eq!(display_name("zeta"), "zeta");
        assert_eq!(display_name("cadent_fixed_trust"), "No Trust Gate");
    }

    #[test]
    fn derived_sets() {
        use Method::*;
        let names_of = |v: &[Method]| v.iter().map(|m| m.name()).collect::<Vec<_>>();
        assert_eq!(
            names_of(&Method::tuned()).join(" "),
            "ad ad_blend ad_potential pd cadent cadent_additive q_reuse policy_reuse potential_mapped potential_gated shaping_gated pd_mapped cadent_mapped cadent_additive_mapped"
        );
        // Every tuned method has a table of its own, named after it.
        assert_eq!(tables(), names_of(&Method::tuned()));
        assert!(!Crm.needs_teacher(), "CRM learns without a teacher");
        assert_eq!(
            Method::ablation_set(),
            [Cadent, CadentFixedTrust, CadentAdOnly, CadentPdOnly]
        );
    }
}
