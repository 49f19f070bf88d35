//! The model registry: one entry per supported DYR model (name, ICON and CON counts, what it
//! attaches to). The DYR parser reads the layouts from here and the builder the constructors.
//! Adding a model means one file in [`super::models`] and one entry here.

use super::device::{
    BranchLookup, BusLookup, ConverterLinks, Device, ElectricalLinks, MachineLinks, ParamError,
    Placement,
};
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

/// Builds an electrical control (REECA1/REECB1) from its DYR values, its converter and a bus
/// lookup for a remote regulated bus.
pub type ElectricalCtor =
    fn(&[f64], &ConverterLinks, BusLookup<'_>, Placement) -> Result<Box<dyn Device>, ParamError>;

/// Builds a plant control (REPCA1) from its DYR values, its electrical control, a bus lookup
/// for a remote regulated bus and a branch lookup for a monitored branch.
pub type PlantCtor = fn(
    &[f64],
    &ElectricalLinks,
    BusLookup<'_>,
    BranchLookup<'_>,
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
    /// A power-system stabilizer (at most one per machine); it adds its signal into the
    /// machine's `Vs` row.
    Stabilizer(ControllerCtor),
    /// A converter's electrical control (at most one per converter); it adds its current
    /// commands into the converter's `Ipcmd`, `Iqcmd` rows.
    Electrical(ElectricalCtor),
    /// A plant control (at most one per electrical control); it adds its references into the
    /// electrical control's `Pref`, `Qext` rows.
    Plant(PlantCtor),
}

/// One supported DYR model.
#[derive(Clone, Copy)]
pub struct Model {
    /// DYR name (upper case).
    pub name: &'static str,
    /// Number of ICONs (integer values before the CONs).
    pub icons: usize,
    /// Number of CONs.
    pub cons: usize,
    /// What it attaches to and how it is built.
    pub ctor: Constructor,
    /// Whether it reads the machine's [`super::device::MachineOutputs`] (Pe, terminal
    /// current, field current, Vs), which the machine then exposes.
    pub machine_outputs: bool,
}

/// A model that reads only ω, δ and the terminal voltage.
const fn plain(name: &'static str, icons: usize, cons: usize, ctor: Constructor) -> Model {
    Model {
        name,
        icons,
        cons,
        ctor,
        machine_outputs: false,
    }
}

/// A model that reads the machine's outputs.
#[allow(dead_code)]
const fn with_outputs(name: &'static str, icons: usize, cons: usize, ctor: Constructor) -> Model {
    Model {
        name,
        icons,
        cons,
        ctor,
        machine_outputs: true,
    }
}

/// The supported models, in initialisation order.
pub const MODELS: &[Model] = &[
    plain(
        "GENCLS",
        0,
        2,
        Constructor::Machine(|c, m, p| {
            Ok(Box::new(gencls::Gencls::new(
                gencls::Params::from_cons(c)?,
                m,
                p,
            )))
        }),
    ),
    plain(
        "GENROU",
        0,
        14,
        Constructor::Machine(|c, m, p| {
            Ok(Box::new(genrou::Genrou::new(
                genrou::Params::from_cons(c)?,
                m,
                p,
            )))
        }),
    ),
    plain(
        "GENSAL",
        0,
        12,
        Constructor::Machine(|c, m, p| {
            Ok(Box::new(gensal::Gensal::new(
                gensal::Params::from_cons(c)?,
                m,
                p,
            )))
        }),
    ),
    plain(
        "GENROE",
        0,
        14,
        Constructor::Machine(|c, m, p| {
            use super::models::genroe;
            Ok(Box::new(genroe::new(genroe::params_from_cons(c)?, m, p)))
        }),
    ),
    plain(
        "GENSAE",
        0,
        12,
        Constructor::Machine(|c, m, p| {
            use super::models::gensae;
            Ok(Box::new(gensae::new(gensae::params_from_cons(c)?, m, p)))
        }),
    ),
    with_outputs(
        "EXST1",
        0,
        12,
        Constructor::Exciter(|c, m, _, p| {
            use super::models::exst1::{Exst1, Params};
            Ok(Box::new(Exst1::new(Params::from_cons(c)?, m, p)?))
        }),
    ),
    with_outputs(
        "ESST1A",
        2,
        18,
        Constructor::Exciter(|c, m, _, p| {
            use super::models::esst1a::{Esst1a, Params};
            Ok(Box::new(Esst1a::new(Params::from_cons(c)?, m, p)?))
        }),
    ),
    plain(
        "GAST",
        0,
        9,
        Constructor::Governor(|c, m, _, p| {
            use super::models::gast::{Gast, Params};
            Ok(Box::new(Gast::new(Params::from_cons(c)?, m, p)))
        }),
    ),
    plain(
        "IEEET1",
        0,
        14,
        Constructor::Exciter(|c, m, _, p| {
            Ok(Box::new(ieeet1::Ieeet1::new(
                ieeet1::Params::from_cons(c)?,
                m,
                p,
            )))
        }),
    ),
    plain(
        "IEEEX1",
        0,
        16,
        Constructor::Exciter(|c, m, _, p| {
            Ok(Box::new(ieeex1::Ieeex1::new(
                ieeex1::Params::from_cons(c)?,
                m,
                p,
            )))
        }),
    ),
    plain(
        "SEXS",
        0,
        6,
        Constructor::Exciter(|c, m, _, p| {
            Ok(Box::new(sexs::Sexs::new(sexs::Params::from_cons(c)?, m, p)))
        }),
    ),
    plain(
        "TGOV1",
        0,
        7,
        Constructor::Governor(|c, m, _, p| {
            Ok(Box::new(tgov1::Tgov1::new(
                tgov1::Params::from_cons(c)?,
                m,
                p,
            )))
        }),
    ),
    plain(
        "IEEEG1",
        2,
        20,
        Constructor::Governor(|c, m, lp, p| {
            Ok(Box::new(ieeeg1::Ieeeg1::with_lp_machine(
                ieeeg1::Params::from_cons(c)?,
                m,
                lp,
                p,
            )))
        }),
    ),
    plain(
        "IEEEG2",
        0,
        7,
        Constructor::Governor(|c, m, _, p| {
            Ok(Box::new(ieeeg2::Ieeeg2::new(
                ieeeg2::Params::from_cons(c)?,
                m,
                p,
            )))
        }),
    ),
    with_outputs(
        "IEEEST",
        2,
        17,
        Constructor::Stabilizer(|c, m, _, p| {
            use super::models::ieeest::{Ieeest, Params};
            Ok(Box::new(Ieeest::new(Params::from_cons(c)?, m, p)?))
        }),
    ),
    with_outputs(
        "GGOV1",
        2,
        33,
        Constructor::Governor(|c, m, _, p| {
            use super::models::ggov1::{Ggov1, Params};
            Ok(Box::new(Ggov1::new(Params::from_cons(c)?, m, p)?))
        }),
    ),
    plain(
        "HYGOV",
        0,
        12,
        Constructor::Governor(|c, m, _, p| {
            use super::models::hygov::{Hygov, Params};
            Ok(Box::new(Hygov::new(Params::from_cons(c)?, m, p)))
        }),
    ),
    with_outputs(
        "ESST4B",
        0,
        17,
        Constructor::Exciter(|c, m, _, p| {
            use super::models::esst4b::{Esst4b, Params};
            Ok(Box::new(Esst4b::new(Params::from_cons(c)?, m, p)?))
        }),
    ),
    with_outputs(
        "EXPIC1",
        0,
        24,
        Constructor::Exciter(|c, m, _, p| {
            use super::models::expic1::{Expic1, Params};
            Ok(Box::new(Expic1::new(Params::from_cons(c)?, m, p)?))
        }),
    ),
    plain(
        "ESDC1A",
        0,
        16,
        Constructor::Exciter(|c, m, _, p| {
            use super::models::esdc1a::{Esdc1a, Params};
            Ok(Box::new(Esdc1a::new(Params::from_cons(c)?, m, p)))
        }),
    ),
    plain(
        "ESDC2A",
        0,
        16,
        Constructor::Exciter(|c, m, _, p| {
            use super::models::esdc2a::{Esdc2a, Params};
            Ok(Box::new(Esdc2a::new(Params::from_cons(c)?, m, p)))
        }),
    ),
    with_outputs(
        "SCRX",
        0,
        8,
        Constructor::Exciter(|c, m, _, p| {
            use super::models::scrx::{Params, Scrx};
            Ok(Box::new(Scrx::new(Params::from_cons(c)?, m, p)?))
        }),
    ),
    with_outputs(
        "EXAC1",
        0,
        17,
        Constructor::Exciter(|c, m, _, p| {
            use super::models::exac1::{Exac1, Params};
            Ok(Box::new(Exac1::new(Params::from_cons(c)?, m, p)?))
        }),
    ),
    with_outputs(
        "EXAC2",
        0,
        23,
        Constructor::Exciter(|c, m, _, p| {
            use super::models::exac2::{Exac2, Params};
            Ok(Box::new(Exac2::new(Params::from_cons(c)?, m, p)?))
        }),
    ),
    with_outputs(
        "ESAC1A",
        0,
        19,
        Constructor::Exciter(|c, m, _, p| {
            use super::models::esac1a::{Esac1a, Params};
            Ok(Box::new(Esac1a::new(Params::from_cons(c)?, m, p)?))
        }),
    ),
    with_outputs(
        "ESAC6A",
        0,
        23,
        Constructor::Exciter(|c, m, _, p| {
            use super::models::esac6a::{Esac6a, Params};
            Ok(Box::new(Esac6a::new(Params::from_cons(c)?, m, p)?))
        }),
    ),
    plain(
        "REGCA1",
        1,
        14,
        Constructor::Machine(|c, m, p| {
            use super::models::regca1::{Params, Regca1};
            Ok(Box::new(Regca1::new(Params::from_values(c)?, m, p)))
        }),
    ),
    with_outputs(
        "REECA1",
        6,
        45,
        Constructor::Electrical(|c, m, lookup, p| {
            use super::models::reeca1::{Params, Reec};
            Ok(Box::new(Reec::new(Params::from_values(c)?, m, lookup, p)?))
        }),
    ),
    with_outputs(
        "REECB1",
        5,
        25,
        Constructor::Electrical(|c, m, lookup, p| {
            use super::models::reeca1::Reec;
            use super::models::reecb1;
            Ok(Box::new(Reec::new(
                reecb1::params_from_values(c)?,
                m,
                lookup,
                p,
            )?))
        }),
    ),
    plain(
        "REPCA1",
        7,
        27,
        Constructor::Plant(|c, e, buses, branches, p| {
            use super::models::repca1::{Params, Repca1};
            Ok(Box::new(Repca1::new(
                Params::from_values(c)?,
                e,
                buses,
                branches,
                p,
            )?))
        }),
    ),
];

/// The registry entry of DYR model `name` (upper case), if supported.
pub fn model(name: &str) -> Option<&'static Model> {
    MODELS.iter().find(|m| m.name == name)
}

/// The constructor of DYR model `name` (upper case), if supported.
pub fn lookup(name: &str) -> Option<Constructor> {
    model(name).map(|m| m.ctor)
}

/// Position of a constructor kind in the initialisation order.
pub fn stage(c: &Constructor) -> usize {
    match c {
        Constructor::Machine(_) => 0,
        Constructor::Exciter(_) => 1,
        Constructor::Governor(_) => 2,
        Constructor::Stabilizer(_) => 3,
        Constructor::Electrical(_) => 1,
        Constructor::Plant(_) => 2,
    }
}
