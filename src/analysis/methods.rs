//! The student methods as they appear in a results directory: canonical
//! order, display names (the paper's words), and their roles (baseline,
//! ablation, gated).
//!
//! A results directory names methods by their command-line names
//! (`DIR/<env>/<method>/seed-<n>.csv`, SPEC §2). Statistics and figures work on
//! whatever methods are present; this table only decides the order in which
//! they are listed, how they are labelled, and which comparisons the paper's
//! claims refer to. Unknown method names are kept, listed after the known ones
//! in alphabetical order, and labelled by their directory name.

/// The method CADENT's claims are about (paper Algorithm 1).
pub const CADENT: &str = "cadent";
/// The No Transfer baseline: the reference for jumpstart, asymptotic gain and
/// the steps-per-episode claim.
pub const NO_TRANSFER: &str = "no_transfer";

/// One known method.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct MethodInfo {
    /// Command-line and directory name.
    pub name: &'static str,
    /// Legend label (the paper's name for it).
    pub display: &'static str,
    /// A baseline of the main comparison (paper §5 "Baselines"; `ad_blend` is
    /// the original Automaton Distillation, SPEC §2).
    pub baseline: bool,
    /// One of CADENT's ablations (paper §5 "Ablation Study").
    pub ablation: bool,
    /// Has an experience gate ω and logs `mean_trust`.
    pub gated: bool,
}

/// Every method of SPEC §2, in the order used in tables and legends.
pub const METHODS: [MethodInfo; 8] = [
    MethodInfo {
        name: NO_TRANSFER,
        display: "No Transfer",
        baseline: true,
        ablation: false,
        gated: false,
    },
    MethodInfo {
        name: "ad",
        display: "AD",
        baseline: true,
        ablation: false,
        gated: false,
    },
    MethodInfo {
        name: "ad_blend",
        display: "AD (blended target)",
        baseline: true,
        ablation: false,
        gated: false,
    },
    MethodInfo {
        name: "pd",
        display: "PD",
        baseline: true,
        ablation: false,
        gated: false,
    },
    MethodInfo {
        name: CADENT,
        display: "CADENT",
        baseline: false,
        ablation: false,
        gated: true,
    },
    MethodInfo {
        name: "cadent_fixed_trust",
        display: "No Trust Gate",
        baseline: false,
        ablation: true,
        gated: true,
    },
    MethodInfo {
        name: "cadent_ad_only",
        display: "AD Only",
        baseline: false,
        ablation: true,
        gated: true,
    },
    MethodInfo {
        name: "cadent_pd_only",
        display: "PD Only",
        baseline: false,
        ablation: true,
        gated: true,
    },
];

/// The known method called `name`, if any.
pub fn info(name: &str) -> Option<&'static MethodInfo> {
    METHODS.iter().find(|m| m.name == name)
}

/// Legend label of a method: the paper's name for known methods, the
/// directory name otherwise.
pub fn display_name(name: &str) -> &str {
    info(name).map_or(name, |m| m.display)
}

/// True for the paper's baselines (`no_transfer`, `ad`, `ad_blend`, `pd`).
pub fn is_baseline(name: &str) -> bool {
    info(name).is_some_and(|m| m.baseline)
}

/// True for CADENT's three ablations.
pub fn is_ablation(name: &str) -> bool {
    info(name).is_some_and(|m| m.ablation)
}

/// Sort key: known methods in [`METHODS`] order, then unknown names
/// alphabetically.
pub fn order_key(name: &str) -> (usize, String) {
    match METHODS.iter().position(|m| m.name == name) {
        Some(i) => (i, String::new()),
        None => (METHODS.len(), name.to_string()),
    }
}

/// Sorts method names into display order.
pub fn sort_methods(names: &mut [String]) {
    names.sort_by_key(|n| order_key(n));
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unknown_methods_come_last_alphabetically() {
        let mut v: Vec<String> = ["zeta", "cadent", "alpha", "no_transfer", "pd"]
            .iter()
            .map(|s| s.to_string())
            .collect();
        sort_methods(&mut v);
        assert_eq!(v, ["no_transfer", "pd", "cadent", "alpha", "zeta"]);
        assert_eq!(display_name("zeta"), "zeta");
        assert_eq!(display_name("cadent_fixed_trust"), "No Trust Gate");
    }
}
