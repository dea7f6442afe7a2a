//! `--trace`: one JSON line per Q update, with every term of the update rule.

use crate::learn::update::{Transition, UpdateInfo};
use crate::method::Method;
use serde::{Deserialize, Serialize};
use std::io::Write;

/// One line of `--trace` (one per Q update), enough to check Algorithm 1 line by line.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TraceRecord {
    pub method: Method,
    pub seed: u64,
    pub episode: u64,
    pub t: u64,
    pub s: usize,
    pub q: usize,
    pub a: usize,
    pub r: f64,
    pub s_next: usize,
    pub q_next: usize,
    pub terminated: bool,
    pub td_error: f64,
    pub max_next_q: f64,
    /// After this update's tracker step (`null` for methods without a gate).
    pub volatility: Option<f64>,
    /// The ω this update used (1 for methods without a gate).
    pub trust: f64,
    pub r_ad: f64,
    pub g_pd: f64,
    /// `ad_blend` weight `w0·ρ^n` (`null` otherwise).
    pub blend_w: Option<f64>,
    pub delta_q: f64,
    pub q_before: f64,
    pub q_after: f64,
    /// χ(s) (mapped methods).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub chi: Option<u32>,
    /// `q_reuse`: `β·Q_T(χ(s), q, a)`, the value the entry started at.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub prior: Option<f64>,
    /// `policy_reuse`: the action was the teacher's.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reused: Option<bool>,
    /// Potential methods: `Φ(s, q)` and `Φ(s', q')` as the shaping used them.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub phi: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub phi_next: Option<f64>,
    /// `potential_gated`, `shaping_gated`: `U(s, q)` after this update's step.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub teacher_residual: Option<f64>,
    /// `potential_gated`: `ω_T(s', q')` after this update (0 after a terminating step).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub trust_next: Option<f64>,
    /// Mapped policy methods: `π_T(a | χ(s), q)`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pi_t: Option<f64>,
    /// A counterfactual update (CRM).
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub counterfactual: bool,
}

impl TraceRecord {
    pub fn new(
        method: Method,
        seed: u64,
        episode: u64,
        t: u64,
        tr: &Transition,
        u: &UpdateInfo,
    ) -> Self {
        TraceRecord {
            method,
            seed,
            episode,
            t,
            s: tr.s,
            q: tr.q,
            a: tr.a,
            r: tr.r,
            s_next: tr.s_next,
            q_next: tr.q_next,
            terminated: tr.terminated,
            td_error: u.td_error,
            max_next_q: u.max_next_q,
            volatility: u.volatility,
            trust: u.trust,
            r_ad: u.r_ad,
            g_pd: u.g_pd,
            blend_w: u.blend_w,
            delta_q: u.delta_q,
            q_before: u.q_before,
            q_after: u.q_after,
            chi: u.chi,
            prior: u.prior,
            reused: u.reused,
            phi: u.phi,
            phi_next: u.phi_next,
            teacher_residual: u.teacher_residual,
            trust_next: u.trust_next,
            pi_t: u.pi_t,
            counterfactual: u.counterfactual,
        }
    }
}

/// Writes trace records as JSON lines, keeping the first write error.
pub(crate) struct Tracer<'a> {
    pub(crate) out: Option<&'a mut dyn Write>,
    pub(crate) error: Option<std::io::Error>,
}

impl Tracer<'_> {
    /// Writes the record `rec()` builds (built only when tracing).
    #[inline]
    pub(crate) fn record(&mut self, rec: impl FnOnce() -> TraceRecord) {
        let (Some(w), None) = (self.out.as_deref_mut(), &self.error) else {
            return;
        };
        let r = serde_json::to_writer(&mut *w, &rec())
            .map_err(std::io::Error::other)
            .and_then(|_| w.write_all(b"\n"));
        if let Err(e) = r {
            self.error = Some(e);
        }
    }
}
