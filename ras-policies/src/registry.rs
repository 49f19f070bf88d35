//! Policy names as users write them (`noop`, `LS`, `LS(0.2)`, `I`) and their construction.
//! Each member of a parameterised family (LS at several R) is a separate policy.

use std::sync::Arc;

use crate::error::RegistryError;
use crate::islanding::IslandingLevels;
use crate::policy::{ls_name, Islanding, LoadShedding, Noop, Policy};

/// A parsed policy name.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum PolicySpec {
    /// `noop`.
    Noop,
    /// `LS` (default ratio) or `LS(R)`.
    LoadShedding {
        /// The ratio R.
        ratio: f64,
    },
    /// `I`.
    Islanding,
}

impl PolicySpec {
    /// Parses one name (case-insensitive, spaces ignored).
    pub fn parse(name: &str) -> Result<Self, RegistryError> {
        let s: String = name.chars().filter(|c| !c.is_whitespace()).collect();
        let lower = s.to_ascii_lowercase();
        match lower.as_str() {
            "" => return Err(RegistryError::Empty(name.to_string())),
            "noop" => return Ok(PolicySpec::Noop),
            "i" => return Ok(PolicySpec::Islanding),
            "ls" => {
                return Ok(PolicySpec::LoadShedding {
                    ratio: LoadShedding::DEFAULT_RATIO,
                })
            }
            _ => {}
        }
        let Some(arg) = lower
            .strip_prefix("ls(")
            .and_then(|rest| rest.strip_suffix(')'))
        else {
            return Err(RegistryError::Unknown(name.trim().to_string()));
        };
        let bad = |message: String| RegistryError::BadParameter {
            name: name.trim().to_string(),
            message,
        };
        let ratio: f64 = arg
            .parse()
            .map_err(|_| bad(format!("`{arg}` is not a number")))?;
        LoadShedding::new(ratio).map_err(|e| bad(e.to_string()))?;
        Ok(PolicySpec::LoadShedding { ratio })
    }

    /// The canonical name (what [`Policy::name`] returns).
    pub fn name(&self) -> String {
        match self {
            PolicySpec::Noop => "noop".into(),
            PolicySpec::LoadShedding { ratio } => ls_name(*ratio),
            PolicySpec::Islanding => "I".into(),
        }
    }

    /// Builds the policy; `I` needs `levels`.
    pub fn build(
        &self,
        levels: Option<&Arc<IslandingLevels>>,
    ) -> Result<Box<dyn Policy>, RegistryError> {
        Ok(match *self {
            PolicySpec::Noop => Box::new(Noop),
            PolicySpec::LoadShedding { ratio } => Box::new(LoadShedding::new(ratio).map_err(
                |e| RegistryError::BadParameter {
                    name: self.name(),
                    message: e.to_string(),
                },
            )?),
            PolicySpec::Islanding => Box::new(Islanding::new(Arc::clone(
                levels.ok_or(RegistryError::NoIslandingLevels)?,
            ))),
        })
    }
}

/// Parses a comma-separated list such as `I,LS,LS(0.2)`; rejects empty items and duplicates.
pub fn parse_policy_list(list: &str) -> Result<Vec<PolicySpec>, RegistryError> {
    let mut out: Vec<PolicySpec> = Vec::new();
    for item in list.split(',') {
        let spec = PolicySpec::parse(item).map_err(|e| match e {
            RegistryError::Empty(_) => RegistryError::Empty(list.to_string()),
            e => e,
        })?;
        if out.iter().any(|s| s.name() == spec.name()) {
            return Err(RegistryError::Duplicate(spec.name()));
        }
        out.push(spec);
    }
    Ok(out)
}

/// Parses a list and builds every policy.
pub fn build_policies(
    list: &str,
    levels: Option<&Arc<IslandingLevels>>,
) -> Result<Vec<Box<dyn Policy>>, RegistryError> {
    parse_policy_list(list)?
        .iter()
        .map(|s| s.build(levels))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_names_and_families() {
        let l = parse_policy_list(" noop, LS ,ls(0.2), I").unwrap();
        assert_eq!(
            l,
            vec![
                PolicySpec::Noop,
                PolicySpec::LoadShedding {
                    ratio: LoadShedding::DEFAULT_RATIO
                },
                PolicySpec::LoadShedding { ratio: 0.2 },
                PolicySpec::Islanding
            ]
        );
        let names: Vec<String> = l.iter().map(|s| s.name()).collect();
        assert_eq!(names, ["noop", "LS", "LS(0.2)", "I"]);
    }

    #[test]
    fn rejects_bad_lists() {
        assert!(matches!(parse_policy_list("LS,X"), Err(RegistryError::Unknown(n)) if n == "X"));
        assert!(matches!(
            parse_policy_list("LS(abc)"),
            Err(RegistryError::BadParameter { .. })
        ));
        assert!(matches!(
            parse_policy_list("LS(1.5)"),
            Err(RegistryError::BadParameter { .. })
        ));
        assert!(matches!(
            parse_policy_list("LS(0)"),
            Err(RegistryError::BadParameter { .. })
        ));
        assert!(matches!(
            parse_policy_list("I,,LS"),
            Err(RegistryError::Empty(_))
        ));
        assert!(matches!(
            parse_policy_list("LS,LS(0.1)"),
            Err(RegistryError::Duplicate(n)) if n == "LS"
        ));
        assert!(matches!(
            build_policies("I", None),
            Err(RegistryError::NoIslandingLevels)
        ));
        let e = parse_policy_list("LS(2)").unwrap_err().to_string();
        assert!(e.contains("0 < R < 1"), "{e}");
    }
}
