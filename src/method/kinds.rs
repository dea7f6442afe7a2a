//! What a method is made of: its role in the paper's comparison and the
//! kinds of term its update can have (an automaton term, a trust gate, a
//! use of the inter-task mapping χ). A row of the method table
//! ([`super::table`]) picks one of each; a new kind of term is a new variant
//! here, its rule in [`crate::learn::update`] and its bound on the Q-values
//! in [`crate::learn::student`] (README, "Adding a method").

/// What a method is in the paper's comparison (§5 "Baselines", "Ablation Study").
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Role {
    /// Learning from scratch: the reference of the transfer metrics
    /// (jumpstart, asymptotic gain, steps per episode).
    Reference,
    /// A transfer baseline CADENT is compared against.
    Baseline,
    /// The method the paper's claims are about.
    Proposed,
    /// One of CADENT's ablations: the method with one component removed.
    Ablation(Ablates),
    /// A method beyond the paper whose results the paper's claims are also
    /// checked for, beside the proposed method's.
    Extension,
    /// A transfer method of this project that reads the teacher's Q-table
    /// through the inter-task mapping χ (the teacher-gated potential and
    /// shaping, the mapped CADENT variants): on the transfer side of the
    /// headline comparison, but not a subject of the paper's claims. The
    /// classic mapped transfers (value and policy reuse, the mapped state
    /// potential, the mapped policy prior) are prior art: [`Role::Baseline`].
    Mapped,
}

/// The component an ablation removes from CADENT.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Ablates {
    /// The trust gate (ω fixed).
    Gate,
    /// The automaton reward r_AD (λ_AD = 0).
    AutomatonTerm,
    /// The policy term g_PD (λ_PD = 0).
    PolicyTerm,
}

/// How a method uses the teacher's automaton knowledge `Q_AD(q, q')`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum AutomatonTerm {
    /// Not at all.
    None,
    /// As an intrinsic reward `r_AD = λ_AD·Q_AD(q, q')` on automaton progress (eq. 5).
    Reward,
    /// Blended into the TD target with a decaying weight `w0·ρ^n` (original AD).
    Blend,
    /// As a potential `Φ(q)` for policy-invariant shaping
    /// `λ_AD(γΦ(q') − Φ(q))` (Ng, Harada & Russell 1999).
    Potential,
}

/// The trust gate of a method.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Gate {
    /// No gate: the student's TD error always applies (ω ≡ 1 in traces).
    None,
    /// `ω = σ(−k(V − θ))` from the volatility `V` of the TD errors (eqs. 7–8).
    Volatility,
    /// `ω ≡ fixed_trust` (the "No Trust Gate" ablation); `V` is still tracked.
    Fixed,
    /// A trust in the teacher, `ω_T(s,q) = σ(−k(U(s,q) − θ))`, from `U`, the
    /// running size of the teacher's own Bellman residual on the student's
    /// transitions (`potential_gated`): it measures the teacher, not the student.
    Teacher,
}

/// How a method uses the teacher's Q-table through the inter-task mapping
/// χ (target state → source state, [`crate::mapping`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Tactics {
    /// Not at all.
    None,
    /// The student's table starts at `β·Q_T(χ(s), q, a)` (value-function
    /// transfer, Taylor, Stone & Liu 2007).
    ValuePrior,
    /// With probability `ψ·υ^episode` the student takes the teacher's greedy
    /// action at `χ(s)` (π-reuse, Fernández & Veloso 2006).
    Reuse,
    /// Potential-based shaping with the state potential
    /// `Φ(s,q) = max_a Q_T(χ(s),q,a)` (Ng, Harada & Russell 1999).
    Potential,
    /// The policy term reads `π_T(a | χ(s), q) = softmax(Q_T(χ(s),q,·)/τ)`
    /// in place of `π_T(a | q)`.
    Policy,
}
