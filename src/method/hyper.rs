//! The transfer hyperparameters, declared once: each with its meaning, its
//! allowed range and, when `cadent tune` searches it, its search range.
//!
//! From this one list come the validated [`Transfer`] values a learner uses,
//! the [`TransferOverride`] of a per-method `[transfer.<table>]`, the range
//! checks, and the tuning space. Adding a hyperparameter is one line in
//! `hyperparameters!` below (plus its default in each environment file's
//! `[transfer]` table, where every value is required).
//!
//! An environment file's `[transfer]` holds the shared values and optional
//! per-method tables (their names come from the method table); the values a
//! method uses are the shared ones with its table merged on top
//! ([`TransferFile::for_method`]), validated before any run.

use super::table::{self, Method};
use crate::error::{check::Checker, ConfigError};
use serde::de::{self, MapAccess, Visitor};
use serde::ser::SerializeMap;
use serde::{Deserialize, Deserializer, Serialize, Serializer};
use std::sync::LazyLock;

/// The allowed values of a hyperparameter (every check also rejects NaN and ±∞).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Check {
    Finite,
    /// `> 0`.
    Positive,
    /// `>= 0`.
    NonNegative,
    /// `(lo, hi]`.
    LeftOpen(f64, f64),
    /// `[lo, hi]`.
    Closed(f64, f64),
}

/// Where `cadent tune` draws a hyperparameter from.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct SearchRange {
    pub low: f64,
    pub high: f64,
    /// Log-uniform (where the scale is unknown) rather than uniform.
    pub log: bool,
    /// Log-uniform in `1 − v` (a per-episode decay near 1, whose time scale
    /// `1/(1 − v)` is what is unknown); `low`/`high` bound `v` itself.
    #[serde(skip_serializing_if = "std::ops::Not::not")]
    pub complement: bool,
}

impl SearchRange {
    /// The value at `u ∈ [0, 1)` of the range's scale.
    pub fn at(&self, u: f64) -> f64 {
        if self.complement {
            let (a, b) = ((1.0 - self.high).ln(), (1.0 - self.low).ln());
            1.0 - (a + u * (b - a)).exp()
        } else if self.log {
            (self.low.ln() + u * (self.high.ln() - self.low.ln())).exp()
        } else {
            self.low + u * (self.high - self.low)
        }
    }
}

/// One hyperparameter of the table.
#[derive(Clone, Copy, Debug)]
pub struct Param {
    pub name: &'static str,
    /// Its meaning, with the paper's equation.
    pub doc: &'static str,
    pub check: Check,
    /// `None`: never searched.
    pub search: Option<SearchRange>,
    /// Reads the value from a [`Transfer`].
    pub get: fn(&Transfer) -> f64,
    /// Sets the value in an override table.
    pub set: fn(&mut TransferOverride, f64),
}

impl Param {
    /// Checks `v` against [`Param::check`]; the error names `c`'s prefix and the key.
    pub fn validate(&self, v: f64, c: &Checker) -> Result<(), ConfigError> {
        match self.check {
            Check::Finite => c.finite(self.name, v),
            Check::Positive => c.positive(self.name, v),
            Check::NonNegative => c.non_negative(self.name, v),
            Check::LeftOpen(lo, hi) => c.left_open(self.name, v, lo, hi),
            Check::Closed(lo, hi) => c.closed(self.name, v, lo, hi),
        }
    }
}

const fn search(low: f64, high: f64, log: bool) -> Option<SearchRange> {
    Some(SearchRange {
        low,
        high,
        log,
        complement: false,
    })
}

/// A decay near 1 searched log-uniformly in `1 − v` ([`SearchRange::complement`]).
const fn search_decay(low: f64, high: f64) -> Option<SearchRange> {
    Some(SearchRange {
        low,
        high,
        log: false,
        complement: true,
    })
}

macro_rules! hyperparameters {
    (
        $( #[doc = $doc:literal] $name:ident : $check:expr, $search:expr; )*
        choices {
            $( #[doc = $cdoc:literal] $cname:ident : $cty:ty; )*
        }
    ) => {
        /// The transfer hyperparameters of one method (validated values).
        #[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
        #[serde(deny_unknown_fields)]
        pub struct Transfer {
            $( #[doc = $doc] pub $name: f64, )*
            $(
                #[doc = $cdoc]
                #[serde(default, skip_serializing_if = "is_default")]
                pub $cname: $cty,
            )*
        }

        /// A `[transfer.<table>]`: values that replace the shared ones.
        #[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
        #[serde(deny_unknown_fields)]
        pub struct TransferOverride {
            $(
                #[doc = $doc]
                #[serde(default, skip_serializing_if = "Option::is_none")]
                pub $name: Option<f64>,
            )*
            $(
                #[doc = $cdoc]
                #[serde(default, skip_serializing_if = "Option::is_none")]
                pub $cname: Option<$cty>,
            )*
        }

        impl TransferOverride {
            /// `base` with these values applied.
            pub fn apply(&self, base: Transfer) -> Transfer {
                Transfer {
                    $( $name: self.$name.unwrap_or(base.$name), )*
                    $( $cname: self.$cname.unwrap_or(base.$cname), )*
                }
            }

            /// The values as a [`Transfer`] when every number is set (a
            /// choice left out takes its default), else the name of the
            /// first number missing.
            pub fn complete(&self) -> Result<Transfer, &'static str> {
                Ok(Transfer {
                    $( $name: self.$name.ok_or(stringify!($name))?, )*
                    $( $cname: self.$cname.unwrap_or_default(), )*
                })
            }

            /// Reads a choice-valued key of a `[transfer]` table.
            fn set_choice<'de, A: MapAccess<'de>>(
                &mut self,
                key: &str,
                map: &mut A,
            ) -> Result<bool, A::Error> {
                $(
                    if key == stringify!($cname) {
                        self.$cname = Some(map.next_value()?);
                        return Ok(true);
                    }
                )*
                Ok(false)
            }

            /// Writes the choices that differ from their defaults.
            fn serialize_choices<M: SerializeMap>(t: &Transfer, m: &mut M) -> Result<(), M::Error> {
                $(
                    if !is_default(&t.$cname) {
                        m.serialize_entry(stringify!($cname), &t.$cname)?;
                    }
                )*
                Ok(())
            }
        }

        /// The choice-valued keys, in declaration order.
        pub static CHOICES: &[&str] = &[$( stringify!($cname) ),*];

        /// Every hyperparameter, in declaration order (the order of checks,
        /// of serialized files and of `--help`).
        pub static PARAMS: &[Param] = &[$(
            Param {
                name: stringify!($name),
                doc: $doc,
                check: $check,
                search: $search,
                get: |t| t.$name,
                set: |o, v| o.$name = Some(v),
            },
        )*];
    };
}

hyperparameters! {
    /// λ_AD, scale of the automaton reward `r_AD = λ_AD·Q_AD(q,q')` (eq. 5).
    lambda_ad: Check::Finite, search(1e-3, 1.0, true);
    /// λ_PD, scale of the policy term `g_PD = λ_PD(π_T − π_S)` (eq. 6).
    lambda_pd: Check::Finite, search(1e-3, 10.0, true);
    /// η, learning rate of the volatility tracker (eq. 7), in (0, 1].
    eta: Check::LeftOpen(0.0, 1.0), search(0.01, 0.5, true);
    /// k, sharpness of the trust gate (eq. 8), > 0.
    k: Check::Positive, search(0.05, 10.0, true);
    /// θ, confidence threshold of the trust gate in reward units (eq. 8), >= 0.
    theta: Check::NonNegative, search(0.05, 50.0, true);
    /// Initial volatility V_0 (paper: 0, i.e. the gate starts out trusting the student).
    v_init: Check::NonNegative, search(0.0, 50.0, false);
    /// τ_S, temperature of the student softmax π_S (1 = no temperature, as Algorithm 1).
    tau_s: Check::Positive, None;
    /// w0, initial blend weight of `ad_blend`, in [0, 1].
    w0: Check::Closed(0.0, 1.0), search(0.05, 1.0, false);
    /// ρ, per-visit decay of the `ad_blend` weight `w = w0·ρ^n`, in [0, 1].
    rho: Check::Closed(0.0, 1.0), search(0.9, 0.9999, false);
    /// Fixed trust ω of the `cadent_fixed_trust` ablation (paper: 0.5), in [0, 1].
    fixed_trust: Check::Closed(0.0, 1.0), None;
    /// β, scale of the reused teacher values: `q_reuse` starts at `β·Q_T(χ(s),q,a)`, >= 0.
    beta: Check::NonNegative, search(1e-3, 1.0, true);
    /// ψ, probability of acting on the teacher at episode 0 (`policy_reuse`), in [0, 1].
    psi: Check::Closed(0.0, 1.0), search(1e-3, 1.0, true);
    /// υ, per-episode decay of the reuse probability `ψ·υ^episode` (`policy_reuse`), in [0, 1].
    upsilon: Check::Closed(0.0, 1.0), search_decay(0.9, 0.9999);
    /// λ_Φ, scale of the state-potential shaping `λ_Φ(γΦ(s',q') − Φ(s,q))` (`potential_mapped`, `potential_gated`).
    lambda_phi: Check::Finite, search(1e-3, 2.0, true);
    choices {
        /// The volatility `V` the trust gate reads (eq. 7): `abs` (the paper) or `deviation`.
        volatility: Volatility;
    }
}

/// What the volatility tracker of a gated method averages (eq. 7).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Volatility {
    /// The paper's `V ← (1−η)V + η|δ|`: large wherever the TD error is large,
    /// including at a fixed point of a shaped update (`δ = −r_AD` there).
    #[default]
    Abs,
    /// `m ← (1−η)m + ηδ`, `V ← (1−η)V + η|δ − m|`: the spread of δ around its
    /// own running mean, which goes to 0 at any fixed point, so the teacher's
    /// term fades where the student's estimate has settled.
    Deviation,
}

fn is_default<T: Default + PartialEq>(v: &T) -> bool {
    *v == T::default()
}

/// The hyperparameters that scale how much of the teacher (or of the
/// automaton) a method takes in: at exactly 0 the method's transfer channel
/// is off (β of `q_reuse`, ψ of `policy_reuse`, λ_Φ, λ_PD, λ_AD, and w0 of
/// `ad_blend`). Trial 0 of every search sets them to 0 (`cadent tune`).
pub const STRENGTHS: &[&str] = &["lambda_ad", "lambda_pd", "w0", "beta", "psi", "lambda_phi"];

impl Param {
    /// One of [`STRENGTHS`].
    pub fn is_strength(&self) -> bool {
        STRENGTHS.contains(&self.name)
    }
}

/// The hyperparameter called `name`.
pub fn param(name: &str) -> Option<&'static Param> {
    PARAMS.iter().find(|p| p.name == name)
}

impl Transfer {
    /// Range checks of every value; errors name `c`'s prefix and the key.
    pub fn validate(&self, c: &Checker) -> Result<(), ConfigError> {
        PARAMS.iter().try_for_each(|p| p.validate((p.get)(self), c))
    }
}

/// `[transfer]` as written in an environment file: the shared values, then
/// the per-method tables present, in method-table order.
#[derive(Clone, Debug, PartialEq)]
pub struct TransferFile {
    pub base: Transfer,
    /// `(table name, its values)` for each `[transfer.<table>]` present.
    pub tables: Vec<(&'static str, TransferOverride)>,
}

impl TransferFile {
    /// The override table called `name`, if present.
    pub fn table(&self, name: &str) -> Option<&TransferOverride> {
        self.tables.iter().find(|(n, _)| *n == name).map(|(_, o)| o)
    }

    /// Sets (or replaces) the table called `name`, keeping method-table order.
    pub fn set_table(&mut self, name: &'static str, o: TransferOverride) {
        match self.tables.iter_mut().find(|(n, _)| *n == name) {
            Some((_, t)) => *t = o,
            None => {
                self.tables.push((name, o));
                let order = table::tables();
                self.tables
                    .sort_by_key(|(n, _)| order.iter().position(|t| t == n));
            }
        }
    }

    /// The override table that applies to `m` (`None` if it has none or it is absent).
    pub fn override_for(&self, m: Method) -> Option<&TransferOverride> {
        m.info().table.and_then(|t| self.table(t))
    }

    /// The hyperparameters `m` uses: the shared values with its table applied.
    pub fn for_method(&self, m: Method) -> Transfer {
        match self.override_for(m) {
            Some(o) => o.apply(self.base),
            None => self.base,
        }
    }

    /// Range checks of the shared values and of every table merged onto them.
    pub fn validate(&self, file: &str) -> Result<(), ConfigError> {
        self.base.validate(&Checker::new(file, "transfer"))?;
        for (name, o) in &self.tables {
            o.apply(self.base)
                .validate(&Checker::new(file, format!("transfer.{name}")))?;
        }
        Ok(())
    }
}

/// The keys a `[transfer]` table may hold: every hyperparameter, then every
/// per-method table name.
fn transfer_keys() -> &'static [&'static str] {
    static KEYS: LazyLock<Vec<&'static str>> = LazyLock::new(|| {
        PARAMS
            .iter()
            .map(|p| p.name)
            .chain(CHOICES.iter().copied())
            .chain(table::tables())
            .collect()
    });
    &KEYS
}

impl Serialize for TransferFile {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let mut m = s.serialize_map(Some(PARAMS.len() + self.tables.len()))?;
        for p in PARAMS {
            m.serialize_entry(p.name, &(p.get)(&self.base))?;
        }
        TransferOverride::serialize_choices(&self.base, &mut m)?;
        for (name, o) in &self.tables {
            m.serialize_entry(name, o)?;
        }
        m.end()
    }
}

impl<'de> Deserialize<'de> for TransferFile {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<TransferFile, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = TransferFile;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("a [transfer] table")
            }
            fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<TransferFile, A::Error> {
                let mut base = TransferOverride::default();
                let mut seen = vec![false; PARAMS.len()];
                let mut tables: Vec<(&'static str, TransferOverride)> = Vec::new();
                while let Some(key) = map.next_key::<String>()? {
                    if let Some(i) = PARAMS.iter().position(|p| p.name == key) {
                        if std::mem::replace(&mut seen[i], true) {
                            return Err(de::Error::duplicate_field(PARAMS[i].name));
                        }
                        (PARAMS[i].set)(&mut base, map.next_value()?);
                    } else if base.set_choice(&key, &mut map)? {
                        continue;
                    } else if let Some(&name) = table::tables().iter().find(|t| **t == key) {
                        if tables.iter().any(|(n, _)| *n == name) {
                            return Err(de::Error::duplicate_field(name));
                        }
                        tables.push((name, map.next_value()?));
                    } else {
                        return Err(de::Error::unknown_field(&key, transfer_keys()));
                    }
                }
                let base = base.complete().map_err(de::Error::missing_field)?;
                let order = table::tables();
                tables.sort_by_key(|(n, _)| order.iter().position(|t| t == n));
                Ok(TransferFile { base, tables })
            }
        }
        d.deserialize_map(V)
    }
}
