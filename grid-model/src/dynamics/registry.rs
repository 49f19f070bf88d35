//! The model registry: one line per supported DYR model, in initialisation order
//! (machines, then exciters, then governors). Adding a model means one file in
//! [`super::models`] and one line here.

use super::device::{Device, MachineLinks, ParamError, Placement};
use super::models::genrou::MachineInput;
use super::models::{gencls, genrou, gensal, ieeeg1, ieeeg2, ieeet1, ieeex1, sexs, tgov1};

/// Builds a machine from its CONs.
pub type MachineCtor = fn(&[f64], MachineInput, Placement) -> Result<Box<dyn Device>, ParamError>;

/// Builds a controller from its DYR values (ICONs then CONs), its machine and, for models
/// that drive a second machine (IEEEG1's low-pressure unit), that machine.
pub type ControllerCtor = fn(
    &[f64],
    &MachineLinks,
    Option<&MachineLinks>,
    Placement,
) -> Result<Box<dyn Device>, ParamError>;

/// What a model is attached to.
#[derive(Clone, Copy)]
pub enum Constructor {
    /// A machine (one per generator).
    Machine(MachineCtor),
    /// An excitation system (at most one per machine).
    Exciter(ControllerCtor),
    /// A turbine-governor (at most one per machine).
    Governor(ControllerCtor),
}

/// The supported models, in initialisation order.
pub const MODELS: &[(&str, Constructor)] = &[
    (
        "GENCLS",
        Constructor::Machine(|c, m, p| {
            Ok(Box::new(gencls::Gencls::new(
                gencls::Params::from_cons(c)?,
                m,
                p,
            )))
        }),
    ),
    (
        "GENROU",
        Constructor::Machine(|c, m, p| {
            Ok(Box::new(genrou::Genrou::new(
                genrou::Params::from_cons(c)?,
                m,
                p,
            )))
        }),
    ),
    (
        "GENSAL",
        Constructor::Machine(|c, m, p| {
            Ok(Box::new(gensal::Gensal::new(
                gensal::Params::from_cons(c)?,
                m,
                p,
            )))
        }),
    ),
    (
        "IEEET1",
        Constructor::Exciter(|c, m, _, p| {
            Ok(Box::new(ieeet1::Ieeet1::new(
                ieeet1::Params::from_cons(c)?,
                m,
                p,
            )))
        }),
    ),
    (
        "IEEEX1",
        Constructor::Exciter(|c, m, _, p| {
            Ok(Box::new(ieeex1::Ieeex1::new(
                ieeex1::Params::from_cons(c)?,
                m,
                p,
            )))
        }),
    ),
    (
        "SEXS",
        Constructor::Exciter(|c, m, _, p| {
            Ok(Box::new(sexs::Sexs::new(sexs::Params::from_cons(c)?, m, p)))
        }),
    ),
    (
        "TGOV1",
        Constructor::Governor(|c, m, _, p| {
            Ok(Box::new(tgov1::Tgov1::new(
                tgov1::Params::from_cons(c)?,
                m,
                p,
            )))
        }),
    ),
    (
        "IEEEG1",
        Constructor::Governor(|c, m, lp, p| {
            Ok(Box::new(ieeeg1::Ieeeg1::with_lp_machine(
                ieeeg1::Params::from_cons(c)?,
                m,
                lp,
                p,
            )))
        }),
    ),
    (
        "IEEEG2",
        Constructor::Governor(|c, m, _, p| {
            Ok(Box::new(ieeeg2::Ieeeg2::new(
                ieeeg2::Params::from_cons(c)?,
                m,
                p,
            )))
        }),
    ),
];

/// The constructor of DYR model `name` (upper case), if supported.
pub fn lookup(name: &str) -> Option<Constructor> {
    MODELS.iter().find(|(n, _)| *n == name).map(|&(_, c)| c)
}

/// Position of a constructor kind in the initialisation order.
pub fn stage(c: &Constructor) -> usize {
    match c {
        Constructor::Machine(_) => 0,
        Constructor::Exciter(_) => 1,
        Constructor::Governor(_) => 2,
    }
}
