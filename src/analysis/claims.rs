//! The paper's claims (§5 Key Findings, Steps per Episode, Ablation Study;
//! `docs/METHODS.md` §7) checked against the measured comparisons of one
//! environment. Which methods a claim compares the proposed method with is
//! decided by the method table's roles (Reference, Baseline, Ablation), never
//! by a list of names.
//!
//! Each claim gets a [`Verdict`] from the bootstrap interval of its metric
//! ([`Verdict::judge`]) and notes on what limits it: censoring, flagged
//! Q-tables (a method with a Q-table out of range is named in every claim
//! that involves it), too few seeds, or why it is not measurable.

use super::aggregate::{MethodSummary, Protocol};
use super::compare::Comparison;
use super::stats::Interval;
use crate::method::table::{self as methods, MethodInfo, Role, METHODS};
use crate::method::Ablates;
use serde::{Deserialize, Serialize};

/// The outcome of checking a claim.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Verdict {
    /// The interval lies above the claimed range.
    SupportedLarger,
    /// The interval overlaps the claimed range (or is above 0 for a
    /// directional claim) and excludes no effect.
    Supported,
    /// A clear effect in the claimed direction, but smaller than claimed.
    Smaller,
    /// The interval includes no effect and overlaps the claimed range.
    Inconclusive,
    /// The interval includes no effect and lies below the claimed range.
    NotSupported,
    /// A clear effect in the opposite direction.
    Contradicted,
    /// The metric could not be computed (see the note).
    NotMeasurable,
}

impl Verdict {
    /// Plain words for tables.
    pub fn text(self) -> &'static str {
        match self {
            Verdict::SupportedLarger => "supported (larger than claimed)",
            Verdict::Supported => "supported",
            Verdict::Smaller => "partly: a real effect, smaller than claimed",
            Verdict::Inconclusive => "inconclusive: the interval includes no effect",
            Verdict::NotSupported => "not supported: no clear effect",
            Verdict::Contradicted => "contradicted: the opposite holds",
            Verdict::NotMeasurable => "not measurable",
        }
    }

    /// The verdict for a measured interval against a claimed range
    /// `[lo, hi]` of a quantity that is positive when the claim's direction
    /// holds, or against "> 0" when `claimed` is `None`.
    pub fn judge(measured: &Interval, claimed: Option<(f64, f64)>) -> Verdict {
        let (l, h) = (measured.low, measured.high);
        if h < 0.0 {
            return Verdict::Contradicted;
        }
        match claimed {
            None => {
                if l > 0.0 {
                    Verdict::Supported
                } else {
                    Verdict::Inconclusive
                }
            }
            Some((clo, chi)) => {
                if l > chi {
                    Verdict::SupportedLarger
                } else if h >= clo {
                    if l > 0.0 {
                        Verdict::Supported
                    } else {
                        Verdict::Inconclusive
                    }
                } else if l > 0.0 {
                    Verdict::Smaller
                } else {
                    Verdict::NotSupported
                }
            }
        }
    }
}

/// Unit of a claim's metric.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ClaimUnit {
    /// A share (0.4 = 40%).
    Share,
    /// Return units of the environment.
    Return,
}

/// One claim of the paper beside the measured value.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ClaimCheck {
    /// The claim in the paper's words.
    pub claim: String,
    /// Where it is made.
    pub source: String,
    pub method: String,
    pub baseline: String,
    /// What is measured (positive = the claim's direction).
    pub metric: String,
    /// Unit of `claimed` and `measured`.
    pub unit: ClaimUnit,
    /// Claimed range of the metric, if the claim gives one.
    pub claimed: Option<(f64, f64)>,
    pub measured: Option<Interval>,
    pub verdict: Verdict,
    /// Censoring, flagged Q-tables, too few seeds, or why it is not measurable.
    pub notes: Vec<String>,
}

/// What a claim measures.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Metric {
    FewerSamples,
    StepsReduction,
    AsymptoticGain,
}

impl Metric {
    fn unit(self) -> ClaimUnit {
        match self {
            Metric::AsymptoticGain => ClaimUnit::Return,
            _ => ClaimUnit::Share,
        }
    }
}

struct ClaimSpec {
    claim: &'static str,
    source: &'static str,
    metric: Metric,
    claimed: Option<(f64, f64)>,
    /// Which methods the claim compares the subject against.
    against: fn(&MethodInfo) -> bool,
    /// About CADENT's own ablations: checked for the proposed method only.
    ablation: bool,
    /// Also against the methods outside the method table (an external
    /// method, recorded with `cadent.Recorder`, counts as a baseline).
    outside: bool,
}

/// The claims checked in every environment (the paper's abstract and §5).
const CLAIMS: [ClaimSpec; 4] = [
    ClaimSpec {
        claim: "40–60% fewer samples",
        source: "paper §5, Key Findings (1)",
        metric: Metric::FewerSamples,
        claimed: Some((0.4, 0.6)),
        against: MethodInfo::is_comparison_baseline,
        ablation: false,
        outside: true,
    },
    ClaimSpec {
        claim: "20–40% fewer steps per episode than No Transfer",
        source: "paper §5, Steps per Episode",
        metric: Metric::StepsReduction,
        claimed: Some((0.2, 0.4)),
        against: |m| m.role == Role::Reference,
        ablation: false,
        outside: false,
    },
    ClaimSpec {
        claim: "superior asymptotic performance",
        source: "paper abstract and §5, Key Findings (2)",
        metric: Metric::AsymptoticGain,
        claimed: None,
        against: MethodInfo::is_comparison_baseline,
        ablation: false,
        outside: true,
    },
    ClaimSpec {
        claim: "AD Only and PD Only learn slower than full CADENT",
        source: "paper §5, Ablation Study",
        metric: Metric::FewerSamples,
        claimed: None,
        against: |m| {
            matches!(
                m.role,
                Role::Ablation(Ablates::AutomatonTerm | Ablates::PolicyTerm)
            )
        },
        ablation: true,
        outside: false,
    },
];

/// "No Trust Gate ... suboptimal final performance" (paper §5, Ablation).
const FIXED_TRUST_CLAIM: ClaimSpec = ClaimSpec {
    claim: "No Trust Gate reaches a lower final performance than CADENT",
    source: "paper §5, Ablation Study",
    metric: Metric::AsymptoticGain,
    claimed: None,
    against: |m| m.role == Role::Ablation(Ablates::Gate),
    ablation: true,
    outside: false,
};

/// Every claim against every method of the environment it applies to, for
/// each method the claims are about (the proposed method and its extensions,
/// side by side): in claim order, then method-table order of the baseline,
/// then of the subject. Ablation claims are about the proposed method only.
pub(super) fn check_claims(
    methods: &[MethodSummary],
    comparisons: &[Comparison],
    protocol: &Protocol,
) -> Vec<ClaimCheck> {
    let subjects: Vec<&MethodSummary> = METHODS
        .iter()
        .filter(|m| m.is_claim_subject())
        .filter_map(|m| methods.iter().find(|s| s.method == m.name))
        .collect();
    let mut out = Vec::new();
    for spec in CLAIMS.iter().chain(std::iter::once(&FIXED_TRUST_CLAIM)) {
        let outside = methods
            .iter()
            .filter(|m| spec.outside && methods::info(&m.method).is_none())
            .map(|m| m.method.as_str());
        let table = METHODS.iter().filter(|m| (spec.against)(m)).map(|m| m.name);
        for base in table.chain(outside) {
            let Some(bm) = methods.iter().find(|m| m.method == base) else {
                continue;
            };
            for &subject in &subjects {
                let proposed =
                    methods::info(&subject.method).is_some_and(|m| m.role == Role::Proposed);
                if spec.ablation && !proposed {
                    continue;
                }
                let cmp = comparisons
                    .iter()
                    .find(|c| c.method == subject.method && c.baseline == base)
                    .expect("a claim subject is compared with every method");
                out.push(check(spec, subject, bm, cmp, protocol));
            }
        }
    }
    out
}

/// One claim of the proposed method `cadent` against `bm`.
fn check(
    spec: &ClaimSpec,
    cadent: &MethodSummary,
    bm: &MethodSummary,
    cmp: &Comparison,
    protocol: &Protocol,
) -> ClaimCheck {
    let mut notes = Vec::new();
    let (metric, measured) = match spec.metric {
        Metric::FewerSamples => {
            fewer_samples_notes(cadent, bm, cmp, protocol, &mut notes);
            (
                "fewer samples: 1 − RMST(cadent)/RMST(baseline), the restricted mean steps below the threshold to the horizon",
                cmp.fewer_samples,
            )
        }
        Metric::StepsReduction => {
            let (sc, sb) = (cadent.final_success.mean, bm.final_success.mean);
            if (sc - sb).abs() > 0.1 {
                notes.push(format!(
                    "final success differs ({} {:.0}%, {} {:.0}%): episodes that end in failure or at the step limit also change the step count",
                    cadent.display,
                    sc * 100.0,
                    bm.display,
                    sb * 100.0
                ));
            }
            (
                "1 − final_steps(cadent)/final_steps(baseline), final = last 10% of episodes",
                cmp.steps_per_episode_reduction,
            )
        }
        Metric::AsymptoticGain => (
            "asymptotic gain: final_return(cadent) − final_return(baseline)",
            cmp.asymptotic_gain,
        ),
    };
    common_notes(cadent, bm, &mut notes);
    let verdict = match &measured {
        Some(iv) => Verdict::judge(iv, spec.claimed),
        None => Verdict::NotMeasurable,
    };
    ClaimCheck {
        claim: spec.claim.to_string(),
        source: spec.source.to_string(),
        method: cadent.method.clone(),
        baseline: bm.method.clone(),
        metric: metric.to_string(),
        unit: spec.metric.unit(),
        claimed: spec.claimed,
        measured,
        verdict,
        notes,
    }
}

/// Why the RMST ratio is undefined, and how many seeds reached the threshold.
fn fewer_samples_notes(
    subject: &MethodSummary,
    bm: &MethodSummary,
    cmp: &Comparison,
    protocol: &Protocol,
    notes: &mut Vec<String>,
) {
    if protocol.threshold.is_none() {
        notes.push("no threshold: steps to threshold is not measured".to_string());
        return;
    }
    let ((a, n), (b, m)) = (cmp.method_reached, cmp.baseline_reached);
    notes.push(format!(
        "reached the threshold: {} {a}/{n}, {} {b}/{m}",
        subject.display, bm.display
    ));
    if let Some(r) = &cmp.median_ratio {
        notes.push(format!(
            "Kaplan–Meier median ratio {:.2} [{:.2}, {:.2}] (the RMST is truncated at the horizon H = {} steps)",
            r.estimate, r.low, r.high, protocol.horizon
        ));
    }
    if a == 0 && b == 0 {
        notes.push(format!(
            "neither reached the threshold: both RMSTs are the horizon ({} steps)",
            protocol.horizon
        ));
    }
}

/// Flagged Q-tables of either method, and too few seeds.
fn common_notes(cadent: &MethodSummary, bm: &MethodSummary, notes: &mut Vec<String>) {
    for m in [cadent, bm] {
        if !m.q_out_of_range_seeds.is_empty() {
            notes.push(format!(
                "{}: Q out of range in {}/{} seeds",
                m.display,
                m.q_out_of_range_seeds.len(),
                m.seeds.len()
            ));
        }
    }
    if cadent.seeds.len() < 2 || bm.seeds.len() < 2 {
        notes.push("fewer than 2 seeds: the interval is degenerate".to_string());
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn iv(low: f64, high: f64) -> Interval {
        Interval {
            estimate: (low + high) / 2.0,
            low,
            high,
            level: 0.95,
            resamples: 10,
            defined: 10,
        }
    }

    #[test]
    fn verdicts_against_a_range() {
        let r = Some((0.4, 0.6));
        assert_eq!(Verdict::judge(&iv(0.65, 0.8), r), Verdict::SupportedLarger);
        assert_eq!(Verdict::judge(&iv(0.3, 0.5), r), Verdict::Supported);
        assert_eq!(Verdict::judge(&iv(0.1, 0.3), r), Verdict::Smaller);
        assert_eq!(Verdict::judge(&iv(-0.1, 0.5), r), Verdict::Inconclusive);
        assert_eq!(Verdict::judge(&iv(-0.1, 0.2), r), Verdict::NotSupported);
        assert_eq!(Verdict::judge(&iv(-0.3, -0.1), r), Verdict::Contradicted);
        assert_eq!(Verdict::judge(&iv(0.1, 0.2), None), Verdict::Supported);
        assert_eq!(Verdict::judge(&iv(-0.1, 0.2), None), Verdict::Inconclusive);
    }
}
