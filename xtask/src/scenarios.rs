//! The standard scenarios: cases, events, and the matching ANDES scenario strings.

/// Integration step of every standard run, s (PSS/E's half cycle; the ANDES references').
pub const STEP: f64 = 1.0 / 120.0;

/// One standard run.
#[derive(Debug, Clone, Copy)]
pub struct Scenario {
    /// Short name for tables.
    pub name: &'static str,
    /// Case file, relative to the repository root.
    pub raw: &'static str,
    /// Dynamic data, relative to the repository root.
    pub dyr: &'static str,
    /// `gridswitch simulate --event` arguments.
    pub events: &'static [&'static str],
    /// The same disturbance as an `andes_reference.py` SCENARIO.
    pub andes: &'static str,
    /// Final time, s.
    pub tf: f64,
}

const IEEE39: &str = "cases/ieee39/ieee39.raw";
const IEEE39_DYR: &str = "cases/ieee39/ieee39_ref.dyr";
const N2: &[&str] = &["trip:19-20:1", "trip:2-25:1"];
const N2_ANDES: &str = "trip:19-20:1.0;trip:2-25:1.0";

/// The benchmark scenarios.
pub const BENCH: &[Scenario] = &[
    Scenario {
        name: "IEEE 39 N-2 (19-20, 2-25), 20 s",
        raw: IEEE39,
        dyr: IEEE39_DYR,
        events: N2,
        andes: N2_ANDES,
        tf: 20.0,
    },
    Scenario {
        name: "IEEE 39 fault 16, 10 s",
        raw: IEEE39,
        dyr: IEEE39_DYR,
        events: &["fault:16:1.0:1.083"],
        andes: "fault:16:1.0:1.083",
        tf: 10.0,
    },
    Scenario {
        name: "NPCC 140 fault 105, 5 s",
        raw: "cases/npcc/npcc.raw",
        dyr: "cases/npcc/npcc_full.dyr",
        events: &["fault:105:1.0:1.1"],
        andes: "fault:105:1.0:1.1",
        tf: 5.0,
    },
    Scenario {
        name: "IEEE 39 paper data N-2, 20 s",
        raw: "cases/ieee39/ieee39_paper.raw",
        dyr: "cases/ieee39/ieee39_paper.dyr",
        events: N2,
        andes: N2_ANDES,
        tf: 20.0,
    },
];

/// One ANDES reference trajectory and how to compare with it.
#[derive(Debug, Clone, Copy)]
pub struct Reference {
    /// File in `tests/data/reference/andes`.
    pub file: &'static str,
    /// The run.
    pub scenario: Scenario,
    /// Event instants (points within 2.5 steps of them are left out).
    pub event_times: &'static [f64],
    /// Machine suffixes left out of the comparison (tripped or islanded units).
    pub skip: &'static [&'static str],
    /// Only the rotor speeds are meaningful (an island without angle reference).
    pub omega_only: bool,
}

const fn ieee39(name: &'static str, events: &'static [&'static str], tf: f64) -> Scenario {
    Scenario {
        name,
        raw: IEEE39,
        dyr: IEEE39_DYR,
        events,
        andes: "",
        tf,
    }
}

const MAIN_ISLAND_39: &[&str] = &["30", "31", "32", "33", "34", "35", "36", "37", "39"];

/// The references listed in `tests/data/reference/README.md`.
pub const REFERENCES: &[Reference] = &[
    Reference {
        file: "ieee39_fault16.csv",
        scenario: ieee39("fault 16", &["fault:16:1.0:1.083"], 10.0),
        event_times: &[1.0, 1.083],
        skip: &[],
        omega_only: false,
    },
    Reference {
        file: "ieee39_trip_19-20_2-25.csv",
        scenario: ieee39("N-2 19-20, 2-25", N2, 20.0),
        event_times: &[1.0],
        skip: &[],
        omega_only: false,
    },
    Reference {
        file: "ieee39_gentrip38.csv",
        scenario: ieee39("gen trip 38", &["gentrip:38:1.0"], 10.0),
        event_times: &[1.0],
        skip: &["38"],
        omega_only: false,
    },
    Reference {
        file: "ieee39_split_26-28_26-29.csv",
        scenario: ieee39(
            "split, main island",
            &["trip:26-28:1.0", "trip:26-29:1.0"],
            10.0,
        ),
        event_times: &[1.0],
        skip: &["38"],
        omega_only: false,
    },
    Reference {
        file: "ieee39_split_26-28_26-29.csv",
        scenario: ieee39(
            "split, island 38 (ω)",
            &["trip:26-28:1.0", "trip:26-29:1.0"],
            10.0,
        ),
        event_times: &[1.0],
        skip: MAIN_ISLAND_39,
        omega_only: true,
    },
    Reference {
        file: "ieee39_fault4.csv",
        scenario: ieee39("fault 4", &["fault:4:1.0:1.1"], 5.0),
        event_times: &[1.0, 1.1],
        skip: &[],
        omega_only: false,
    },
    Reference {
        file: "ieee39_flat.csv",
        scenario: ieee39("flat", &[], 5.0),
        event_times: &[],
        skip: &[],
        omega_only: false,
    },
    Reference {
        file: "npcc_fault.csv",
        scenario: Scenario {
            name: "NPCC fault 105",
            raw: "cases/npcc/npcc.raw",
            dyr: "cases/npcc/npcc_full.dyr",
            events: &["fault:105:1.0:1.1"],
            andes: "",
            tf: 5.0,
        },
        event_times: &[1.0, 1.1],
        skip: &[],
        omega_only: false,
    },
];
