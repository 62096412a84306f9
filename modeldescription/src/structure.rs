//! `<ModelStructure>`: outputs, derivatives, initial unknowns and their dependencies.

use serde::{Deserialize, Serialize};

/// `<ModelStructure>`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct ModelStructure {
    /// Outputs.
    #[serde(rename = "Outputs", default, skip_serializing_if = "Option::is_none")]
    pub outputs: Option<Unknowns>,
    /// Derivatives.
    #[serde(
        rename = "Derivatives",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub derivatives: Option<Unknowns>,
    /// Initial unknowns.
    #[serde(
        rename = "InitialUnknowns",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub initial_unknowns: Option<Unknowns>,
}

/// A list of `<Unknown>`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Unknowns {
    /// Entries.
    #[serde(rename = "Unknown", default)]
    pub unknowns: Vec<Unknown>,
}

/// `<Unknown index=".." dependencies=".."/>`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Unknown {
    /// 1-based index into ModelVariables.
    #[serde(rename = "@index")]
    pub index: u32,
    /// Space separated 1-based indices, or absent (depends on everything).
    #[serde(
        rename = "@dependencies",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub dependencies: Option<String>,
    /// Space separated kinds.
    #[serde(
        rename = "@dependenciesKind",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub dependencies_kind: Option<String>,
}

impl Unknown {
    /// The dependency indices (1-based); `None` means "depends on all", `Some(empty)` none.
    pub fn dependency_indices(&self) -> std::result::Result<Option<Vec<u32>>, String> {
        match &self.dependencies {
            None => Ok(None),
            Some(s) => s
                .split_whitespace()
                .map(|t| {
                    t.parse::<u32>()
                        .map_err(|_| format!("`{t}` is not a variable index"))
                })
                .collect::<std::result::Result<Vec<_>, _>>()
                .map(Some),
        }
    }
}
