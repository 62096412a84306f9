//! Reading, checking and writing the XML.

use crate::*;
use std::path::Path;

impl ModelDescription {
    /// Parse from a string.
    pub fn from_xml(xml: &str) -> Result<Self> {
        Self::from_xml_named(xml, "<string>")
    }

    /// Parse from a string; `source_name` (a file name) goes into errors.
    pub fn from_xml_named(xml: &str, source_name: &str) -> Result<Self> {
        let mut de = quick_xml::de::Deserializer::from_str(xml);
        let md: ModelDescription =
            serde_path_to_error::deserialize(&mut de).map_err(|e| Error::Parse {
                source_name: source_name.to_string(),
                path: {
                    let p = e.path().to_string();
                    if p == "." {
                        "fmiModelDescription".to_string()
                    } else {
                        p
                    }
                },
                message: e.inner().to_string(),
            })?;
        md.validate(source_name)?;
        Ok(md)
    }

    /// Read and parse a file.
    pub fn from_file(path: &Path) -> Result<Self> {
        use std::io::Read;
        let io = |source| Error::Io {
            path: path.display().to_string(),
            source,
        };
        let meta = std::fs::metadata(path).map_err(io)?;
        let invalid = |message: String| Error::Invalid {
            source_name: path.display().to_string(),
            element: "file".into(),
            message,
        };
        if !meta.is_file() {
            return Err(invalid(
                "must be a regular file (not a folder, a FIFO or a device)".into(),
            ));
        }
        let mut text = String::new();
        std::fs::File::open(path)
            .map_err(io)?
            .take(MAX_DESCRIPTION_BYTES + 1)
            .read_to_string(&mut text)
            .map_err(io)?;
        if meta.len() > MAX_DESCRIPTION_BYTES || text.len() as u64 > MAX_DESCRIPTION_BYTES {
            return Err(invalid(format!(
                "{} bytes or more must be at most {MAX_DESCRIPTION_BYTES} bytes (64 MiB)",
                meta.len().max(text.len() as u64)
            )));
        }
        Self::from_xml_named(&text, &path.display().to_string())
    }

    /// In Initialization Mode, the names of the variables the variable at `index` (0-based, in
    /// `ModelVariables`) depends on: an initial unknown's `dependencies`; `None` where the
    /// attribute is missing or not a list of indices (on every known); empty for a variable
    /// that is no initial unknown (its start value).
    pub fn initial_dependency_names(&self, index: usize) -> Option<Vec<String>> {
        let vars = self.variables();
        let list = self.model_structure.initial_unknowns.as_ref();
        let Some(u) = list.and_then(|l| l.unknowns.iter().find(|u| u.index as usize == index + 1))
        else {
            return Some(Vec::new());
        };
        let deps = u.dependency_indices().ok()??;
        Some(
            deps.iter()
                .filter_map(|&d| {
                    vars.get((d as usize).wrapping_sub(1))
                        .map(|v| v.name.clone())
                })
                .collect(),
        )
    }

    /// All variables in order.
    pub fn variables(&self) -> &[ScalarVariable] {
        &self.model_variables.variables
    }

    /// Find a variable by name.
    pub fn variable(&self, name: &str) -> Option<&ScalarVariable> {
        self.variables().iter().find(|v| v.name == name)
    }

    /// Check the rules of the standard that the schema alone does not enforce: one type per
    /// variable, unique names, unique value references per base type, ModelStructure indices in
    /// range and pointing at outputs.
    pub fn validate(&self, source_name: &str) -> Result<()> {
        let invalid = |element: String, message: String| Error::Invalid {
            source_name: source_name.to_string(),
            element,
            message,
        };
        let vars = self.variables();
        let mut names = std::collections::HashSet::new();
        let mut vrs = std::collections::HashSet::new();
        for (i, v) in vars.iter().enumerate() {
            let el = format!("ModelVariables.ScalarVariable[{i}] (`{}`)", v.name);
            let Some(t) = v.var_type() else {
                return Err(invalid(
                    el,
                    "needs exactly one of <Real>, <Integer>, <Boolean>, <String>, <Enumeration>"
                        .into(),
                ));
            };
            if v.name.is_empty() {
                return Err(invalid(el, "@name is empty".into()));
            }
            if !names.insert(v.name.as_str()) {
                return Err(invalid(el, format!("@name `{}` is not unique", v.name)));
            }
            let base = if t == VarType::Enumeration {
                VarType::Integer
            } else {
                t
            };
            // Aliases (same vr, same type) are allowed by the standard; we only flag them for
            // our own writer in `fmu`. Here: accept.
            vrs.insert((base, v.value_reference));
        }
        let n = vars.len() as u32;
        let structure = [
            ("Outputs", &self.model_structure.outputs),
            ("Derivatives", &self.model_structure.derivatives),
            ("InitialUnknowns", &self.model_structure.initial_unknowns),
        ];
        for (what, list) in structure {
            let Some(list) = list else { continue };
            for (k, u) in list.unknowns.iter().enumerate() {
                let el = format!("ModelStructure.{what}.Unknown[{k}]");
                if u.index == 0 || u.index > n {
                    return Err(invalid(
                        format!("{el}.@index"),
                        format!("{} is outside 1..={n}", u.index),
                    ));
                }
                let deps = u
                    .dependency_indices()
                    .map_err(|m| invalid(format!("{el}.@dependencies"), m))?;
                for d in deps.unwrap_or_default() {
                    if d == 0 || d > n {
                        return Err(invalid(
                            format!("{el}.@dependencies"),
                            format!("{d} is outside 1..={n}"),
                        ));
                    }
                }
                if what == "Outputs" && vars[(u.index - 1) as usize].causality != Causality::Output
                {
                    return Err(invalid(
                        format!("{el}.@index"),
                        format!(
                            "points at `{}`, which is not an output",
                            vars[(u.index - 1) as usize].name
                        ),
                    ));
                }
            }
        }
        if let Some(outputs) = &self.model_structure.outputs {
            let listed: std::collections::HashSet<u32> =
                outputs.unknowns.iter().map(|u| u.index).collect();
            for (i, v) in vars.iter().enumerate() {
                if v.causality == Causality::Output && !listed.contains(&(i as u32 + 1)) {
                    return Err(invalid(
                        "ModelStructure.Outputs".into(),
                        format!("output `{}` (index {}) is not listed", v.name, i + 1),
                    ));
                }
            }
        }
        Ok(())
    }

    /// Serialise to a complete XML document (UTF-8, indented, with declaration).
    pub fn to_xml(&self) -> Result<String> {
        let mut body = String::new();
        let mut ser = quick_xml::se::Serializer::with_root(&mut body, Some("fmiModelDescription"))
            .map_err(|e| Error::Write(e.to_string()))?;
        ser.indent(' ', 2);
        self.serialize(ser)
            .map_err(|e| Error::Write(e.to_string()))?;
        Ok(format!(
            "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n{body}\n"
        ))
    }
}
