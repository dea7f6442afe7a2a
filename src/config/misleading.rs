//! `[misleading]`: the environment's built-in misleading-teacher study
//! (`cadent misleading ENV` without `--source-set`; docs/METHODS.md §12).
//!
//! ```toml
//! [misleading]
//! # The change of the teacher's source that makes its mapped advice wrong.
//! source = ["source.map=dungeon_quest_source_moved.txt"]
//! # The study's student side, for both teachers: a target (and χ) on which
//! # the file's own teacher, acting alone through χ, does well.
//! set = ["target.map=dungeon_quest_source.txt", "target.slip=0.1"]
//! ```
//!
//! The table changes no world of the file: the configuration hash leaves it
//! out, so files that gained it keep their hashes, results and teachers.

use crate::error::ConfigError;
use serde::{Deserialize, Serialize};

/// `[misleading]` (absent = no built-in study: `--source-set` is required).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MisleadingFile {
    /// `source.KEY=VALUE` overrides of the misleading teacher's source.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub source: Vec<String>,
    /// `target.KEY=VALUE` and `mapping.KEY=VALUE` overrides of the study's
    /// student side, applied with both teachers (empty: the file's target).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub set: Vec<String>,
}

impl MisleadingFile {
    pub fn is_empty(&self) -> bool {
        self.source.is_empty() && self.set.is_empty()
    }

    /// The shape of every entry (whether they load is checked when the
    /// study is planned, where the overrides are applied).
    pub fn validate(&self, file: &str) -> Result<(), ConfigError> {
        if !self.set.is_empty() && self.source.is_empty() {
            return Err(ConfigError::new(
                file,
                "misleading.source",
                "is empty: give the source change (`source.KEY=VALUE`) whose teacher misleads",
            ));
        }
        for s in &self.source {
            if !(s.starts_with("source.") && s.contains('=')) {
                return Err(ConfigError::new(
                    file,
                    "misleading.source",
                    format!("`{s}`: give source.KEY=VALUE (a change of the teacher's source task)"),
                ));
            }
        }
        for s in &self.set {
            if !((s.starts_with("target.") || s.starts_with("mapping.")) && s.contains('=')) {
                return Err(ConfigError::new(
                    file,
                    "misleading.set",
                    format!(
                        "`{s}`: give target.KEY=VALUE or mapping.KEY=VALUE (the study's student side; a change of the source belongs in misleading.source)"
                    ),
                ));
            }
        }
        Ok(())
    }
}
