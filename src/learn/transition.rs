//! What one update reads and what it did: a product-MDP transition and
//! every term of its update ([`super::update`] computes them, traces and
//! telemetry record them).

/// One product-MDP transition.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Transition {
    pub s: usize,
    pub q: usize,
    pub a: usize,
    /// Extrinsic reward.
    pub r: f64,
    pub s_next: usize,
    pub q_next: usize,
    /// Task over: the target does not bootstrap.
    pub terminated: bool,
}

/// Every term of one update, for traces and telemetry.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct UpdateInfo {
    /// The TD error of the rule (for `ad`, on the shaped reward; for
    /// `ad_blend`, target minus Q).
    pub td_error: f64,
    /// `max_a' Q(s', q', a')` as used in the target (0 when terminated).
    pub max_next_q: f64,
    /// Volatility after this update's tracker step (gated methods only).
    pub volatility: Option<f64>,
    /// Trust ω used (1 for methods without a gate).
    pub trust: f64,
    /// Automaton reward r_AD (0 when q = q').
    pub r_ad: f64,
    /// Policy term `g_PD[a]`.
    pub g_pd: f64,
    /// `ad_blend` weight w (None for other methods or when q = q').
    pub blend_w: Option<f64>,
    /// The increment before α: `Q_after = Q_before + α·delta_q`.
    pub delta_q: f64,
    pub q_before: f64,
    pub q_after: f64,
    /// The teacher-guidance term of this update before gating (logged as
    /// intrinsic return): `r_AD` for `ad`, `g_PD` for `pd`, `r_AD + g_PD`
    /// for CADENT variants, `w(Q_AD − (r + γ max Q))` for `ad_blend`, the
    /// shaping `F` for the potential methods.
    pub intrinsic: f64,
    /// χ(s), the source state the teacher's advice was read at (mapped methods).
    pub chi: Option<u32>,
    /// `q_reuse`: the value the updated entry started at, `β·Q_T(χ(s), q, a)`.
    pub prior: Option<f64>,
    /// `policy_reuse`: the action was the teacher's greedy action.
    pub reused: Option<bool>,
    /// The state potentials `Φ(s, q)` and `Φ(s', q')` (0 after a terminating
    /// step) of the mapped potential methods.
    pub phi: Option<f64>,
    pub phi_next: Option<f64>,
    /// `potential_gated`, `shaping_gated`: `U(s, q)` after this update's step.
    pub teacher_residual: Option<f64>,
    /// `potential_gated`: the trust `ω_T(s', q')` of the next state after
    /// this update (0 after a terminating step); `trust` is `ω_T(s, q)` before it.
    pub trust_next: Option<f64>,
    /// Mapped policy methods: `π_T(a | χ(s), q)` (`None` without advice there).
    pub pi_t: Option<f64>,
    /// A counterfactual update (CRM): the automaton state `q` of the
    /// transition is not the one the episode was in.
    pub counterfactual: bool,
}
