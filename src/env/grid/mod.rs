//! Grid engine shared by Blind Craftsman and Dungeon Quest (work in progress).

use crate::config::EnvContext;
use crate::env::registry::{EnvFactory, EnvKind};
use crate::error::ConfigError;

/// Parses both variants of a grid-world file.
pub fn parse(kind: EnvKind, ctx: &EnvContext) -> Result<Box<dyn EnvFactory>, ConfigError> {
    Err(ConfigError::new(
        &ctx.label,
        "env.kind",
        format!("grid kind `{}` is not implemented yet", kind.name()),
    ))
}
