//! Policy names as users write them (`noop`, `LS`, `LS(0.2)`, `LSV`, `GR`, `I`, `I2`,
//! `library`) and their construction. Each member of a parameterised family (LS at several
//! R, I at several levels) is a separate policy.

use std::sync::Arc;

use crate::error::RegistryError;
use crate::islanding::IslandingLevels;
use crate::located::{lsv_name, LocatedLoadShedding};
use crate::policy::{ls_name, Islanding, IslandingTo, LoadShedding, Noop, Policy};
use crate::rejection::GeneratorRejection;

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
    /// `LSV` (default ratio) or `LSV(R)`: located load shedding.
    LocatedLoadShedding {
        /// The ratio R.
        ratio: f64,
    },
    /// `GR`: generator rejection.
    GeneratorRejection,
    /// `I`: the next islanding level.
    Islanding,
    /// `I1`, `I2`, …: straight to islanding level k.
    IslandingTo {
        /// The level k (1-based).
        level: usize,
    },
    /// `library`: the fixed set of [`library_specs`], expanded once the number of islanding
    /// levels is known ([`expand_policy_list`]). Not a policy itself.
    Library,
}

impl PolicySpec {
    /// Parses one name (case-insensitive, spaces ignored).
    pub fn parse(name: &str) -> Result<Self, RegistryError> {
        let s: String = name.chars().filter(|c| !c.is_whitespace()).collect();
        let lower = s.to_ascii_lowercase();
        match lower.as_str() {
            "" => Err(RegistryError::Empty(name.to_string())),
            "noop" => Ok(PolicySpec::Noop),
            "i" => Ok(PolicySpec::Islanding),
            "gr" => Ok(PolicySpec::GeneratorRejection),
            "library" => Ok(PolicySpec::Library),
            "ls" => Ok(PolicySpec::LoadShedding {
                ratio: LoadShedding::DEFAULT_RATIO,
            }),
            "lsv" => Ok(PolicySpec::LocatedLoadShedding {
                ratio: LocatedLoadShedding::DEFAULT_RATIO,
            }),
            _ => parse_family(&lower, name.trim()),
        }
    }

    /// The canonical name (what [`Policy::name`] returns; `library` for the set).
    pub fn name(&self) -> String {
        match self {
            PolicySpec::Noop => "noop".into(),
            PolicySpec::LoadShedding { ratio } => ls_name(*ratio),
            PolicySpec::LocatedLoadShedding { ratio } => lsv_name(*ratio),
            PolicySpec::GeneratorRejection => "GR".into(),
            PolicySpec::Islanding => "I".into(),
            PolicySpec::IslandingTo { level } => format!("I{level}"),
            PolicySpec::Library => "library".into(),
        }
    }

    /// Builds the policy; `I` and `I<k>` need `levels` (and `k` ≤ their number);
    /// `library` is an error ([`RegistryError::NotExpanded`]): expand it first.
    pub fn build(
        &self,
        levels: Option<&Arc<IslandingLevels>>,
    ) -> Result<Box<dyn Policy>, RegistryError> {
        let bad = |e: crate::PolicyError| RegistryError::BadParameter {
            name: self.name(),
            message: e.to_string(),
        };
        let levels_or_err = || levels.ok_or(RegistryError::NoIslandingLevels);
        Ok(match *self {
            PolicySpec::Noop => Box::new(Noop),
            PolicySpec::LoadShedding { ratio } => Box::new(LoadShedding::new(ratio).map_err(bad)?),
            PolicySpec::LocatedLoadShedding { ratio } => {
                Box::new(LocatedLoadShedding::new(ratio).map_err(bad)?)
            }
            PolicySpec::GeneratorRejection => Box::new(GeneratorRejection::default()),
            PolicySpec::Islanding => Box::new(Islanding::new(Arc::clone(levels_or_err()?))),
            PolicySpec::IslandingTo { level } => {
                let levels = levels_or_err()?;
                Box::new(IslandingTo::new(Arc::clone(levels), level).map_err(|_| {
                    RegistryError::NoSuchLevel {
                        name: self.name(),
                        levels: levels.levels.len(),
                    }
                })?)
            }
            PolicySpec::Library => return Err(RegistryError::NotExpanded),
        })
    }
}

/// A parameterised name, lower-cased: `ls(R)`, `lsv(R)` or `i<k>`; `name` as written, for
/// messages.
fn parse_family(lower: &str, name: &str) -> Result<PolicySpec, RegistryError> {
    let bad = |message: String| RegistryError::BadParameter {
        name: name.to_string(),
        message,
    };
    if let Some(arg) = call_arg(lower, "ls") {
        let ratio = parse_number(arg).map_err(bad)?;
        LoadShedding::new(ratio).map_err(|e| bad(e.to_string()))?;
        Ok(PolicySpec::LoadShedding { ratio })
    } else if let Some(arg) = call_arg(lower, "lsv") {
        let ratio = parse_number(arg).map_err(bad)?;
        LocatedLoadShedding::new(ratio).map_err(|e| bad(e.to_string()))?;
        Ok(PolicySpec::LocatedLoadShedding { ratio })
    } else if let Some(digits) = level_digits(lower) {
        let level = digits.parse::<usize>().ok().filter(|&k| k >= 1);
        let level =
            level.ok_or_else(|| bad(format!("level `{digits}` must be a whole number ≥ 1")))?;
        Ok(PolicySpec::IslandingTo { level })
    } else {
        Err(RegistryError::Unknown(name.to_string()))
    }
}

/// The argument of `prefix(arg)` in `s`, if `s` has that shape.
fn call_arg<'a>(s: &'a str, prefix: &str) -> Option<&'a str> {
    s.strip_prefix(prefix)?.strip_prefix('(')?.strip_suffix(')')
}

/// The digits of `i<digits>`, if `s` has that shape.
fn level_digits(s: &str) -> Option<&str> {
    let digits = s.strip_prefix('i')?;
    (!digits.is_empty() && digits.bytes().all(|c| c.is_ascii_digit())).then_some(digits)
}

fn parse_number(arg: &str) -> Result<f64, String> {
    arg.parse().map_err(|_| format!("`{arg}` is not a number"))
}

/// The members of `library` for a case with `n_levels` islanding levels, in order:
/// `noop, LS, LS(0.05), LS(0.2), LSV, LSV(0.2), GR, I, I1, …, I<n_levels>`
/// (8 + n policies).
pub fn library_specs(n_levels: usize) -> Vec<PolicySpec> {
    let mut v = vec![
        PolicySpec::Noop,
        PolicySpec::LoadShedding {
            ratio: LoadShedding::DEFAULT_RATIO,
        },
        PolicySpec::LoadShedding { ratio: 0.05 },
        PolicySpec::LoadShedding { ratio: 0.2 },
        PolicySpec::LocatedLoadShedding {
            ratio: LocatedLoadShedding::DEFAULT_RATIO,
        },
        PolicySpec::LocatedLoadShedding { ratio: 0.2 },
        PolicySpec::GeneratorRejection,
        PolicySpec::Islanding,
    ];
    v.extend((1..=n_levels).map(|level| PolicySpec::IslandingTo { level }));
    v
}

/// Replaces `library` in a parsed list by [`library_specs`]`(n_levels)`, keeping the order.
/// A name listed besides `library` that `library` already holds is
/// [`RegistryError::InLibrary`]; any other repeat is [`RegistryError::Duplicate`].
pub fn expand_policy_list(
    specs: &[PolicySpec],
    n_levels: usize,
) -> Result<Vec<PolicySpec>, RegistryError> {
    let library: Vec<String> = library_specs(n_levels).iter().map(|s| s.name()).collect();
    let has_library = specs.contains(&PolicySpec::Library);
    let mut out: Vec<PolicySpec> = Vec::new();
    for spec in specs {
        if *spec == PolicySpec::Library {
            out.extend(library_specs(n_levels));
            continue;
        }
        let name = spec.name();
        if has_library && library.contains(&name) {
            return Err(RegistryError::InLibrary(name));
        }
        if out.iter().any(|s| s.name() == name) {
            return Err(RegistryError::Duplicate(name));
        }
        out.push(*spec);
    }
    Ok(out)
}

/// Parses a comma-separated list such as `I,LS,LS(0.2)`; rejects empty items and duplicates.
/// `library` stays one [`PolicySpec::Library`] item here: [`expand_policy_list`] (or
/// [`build_policies`]) expands it once the number of islanding levels is known.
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

/// Parses a list, expands `library` for the number of `levels` (0 without levels), and
/// builds every policy. The result has one policy per name, in list order.
pub fn build_policies(
    list: &str,
    levels: Option<&Arc<IslandingLevels>>,
) -> Result<Vec<Box<dyn Policy>>, RegistryError> {
    let n_levels = levels.map_or(0, |l| l.levels.len());
    expand_policy_list(&parse_policy_list(list)?, n_levels)?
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

    #[test]
    fn parses_the_new_families() {
        let l = parse_policy_list("LSV, lsv(0.3), gr, i1, I12, Library").unwrap();
        assert_eq!(
            l,
            vec![
                PolicySpec::LocatedLoadShedding {
                    ratio: LocatedLoadShedding::DEFAULT_RATIO
                },
                PolicySpec::LocatedLoadShedding { ratio: 0.3 },
                PolicySpec::GeneratorRejection,
                PolicySpec::IslandingTo { level: 1 },
                PolicySpec::IslandingTo { level: 12 },
                PolicySpec::Library,
            ]
        );
        let names: Vec<String> = l.iter().map(|s| s.name()).collect();
        assert_eq!(names, ["LSV", "LSV(0.3)", "GR", "I1", "I12", "library"]);
    }

    #[test]
    fn rejects_bad_new_names() {
        for bad in [
            "LSV(1)",
            "LSV(-0.1)",
            "LSV(nan)",
            "LSV()",
            "I0",
            "I99999999999999999999999",
        ] {
            assert!(
                matches!(
                    parse_policy_list(bad),
                    Err(RegistryError::BadParameter { .. })
                ),
                "{bad}"
            );
        }
        for unknown in ["Ix", "I-1", "I(2)", "LSVX", "GR(1)", "lib"] {
            assert!(
                matches!(parse_policy_list(unknown), Err(RegistryError::Unknown(_))),
                "{unknown}"
            );
        }
        assert!(matches!(
            parse_policy_list("LSV,LSV(0.1)"),
            Err(RegistryError::Duplicate(n)) if n == "LSV"
        ));
        assert!(matches!(
            parse_policy_list("library,LIBRARY"),
            Err(RegistryError::Duplicate(n)) if n == "library"
        ));
        assert!(matches!(
            PolicySpec::Library.build(None),
            Err(RegistryError::NotExpanded)
        ));
    }

    #[test]
    fn library_names_round_trip_and_are_unique() {
        for n in [0, 2, 5] {
            let lib = library_specs(n);
            assert_eq!(lib.len(), 8 + n);
            let names: Vec<String> = lib.iter().map(|s| s.name()).collect();
            for (spec, name) in lib.iter().zip(&names) {
                assert_eq!(PolicySpec::parse(name).unwrap(), *spec, "{name}");
            }
            let joined = names.join(",");
            assert_eq!(parse_policy_list(&joined).unwrap(), lib);
        }
        assert_eq!(
            library_specs(2)
                .iter()
                .map(|s| s.name())
                .collect::<Vec<_>>(),
            ["noop", "LS", "LS(0.05)", "LS(0.2)", "LSV", "LSV(0.2)", "GR", "I", "I1", "I2"]
        );
    }

    #[test]
    fn expands_library_in_place() {
        let specs = parse_policy_list("LS(0.3),library").unwrap();
        let e = expand_policy_list(&specs, 2).unwrap();
        assert_eq!(e.len(), 11);
        assert_eq!(e[0], PolicySpec::LoadShedding { ratio: 0.3 });
        assert_eq!(&e[1..], library_specs(2).as_slice());
        assert!(matches!(
            expand_policy_list(&parse_policy_list("library,LS").unwrap(), 2),
            Err(RegistryError::InLibrary(n)) if n == "LS"
        ));
        // I3 is in the library only when the case has three levels.
        let with_i3 = parse_policy_list("library,I3").unwrap();
        assert_eq!(expand_policy_list(&with_i3, 2).unwrap().len(), 11);
        assert!(matches!(
            expand_policy_list(&with_i3, 3),
            Err(RegistryError::InLibrary(n)) if n == "I3"
        ));
        // A plain list is unchanged.
        let plain = parse_policy_list("noop,I,LS").unwrap();
        assert_eq!(expand_policy_list(&plain, 2).unwrap(), plain);
    }

    #[test]
    fn builds_library_and_levels_against_the_levels_given() {
        let level = crate::Level {
            cut_branches: vec![],
            parts: vec![],
            imbalance_mw: vec![],
            cut_flow_mw: 0.0,
        };
        let two = Arc::new(IslandingLevels {
            levels: vec![level.clone(), level],
        });
        let lib = build_policies("library", Some(&two)).unwrap();
        let names: Vec<String> = lib.iter().map(|p| p.name()).collect();
        let expect: Vec<String> = library_specs(2).iter().map(|s| s.name()).collect();
        assert_eq!(names, expect);
        assert!(matches!(
            build_policies("I3", Some(&two)),
            Err(RegistryError::NoSuchLevel { levels: 2, .. })
        ));
        assert!(matches!(
            build_policies("library", None),
            Err(RegistryError::NoIslandingLevels)
        ));
        assert!(matches!(
            build_policies("I1", None),
            Err(RegistryError::NoIslandingLevels)
        ));
        // Without islanding members no levels are needed.
        assert_eq!(build_policies("noop,LSV,GR", None).unwrap().len(), 3);
    }
}
