//! Controller initial values beyond their limits (issue 14, item 2): IEEE 39 and the PSS/E
//! 4-bus system (EXST1, ESST1A) with records whose limits the power-flow operating point
//! violates. Each such limit moves to the initial value, the build warns once per record
//! (file, line, model, bus, ID, limit), and a run with no event stays flat.

use std::path::{Path, PathBuf};

use dae_solver::DaeProblem;
use grid_model::dynamics::build::{build, BuiltModel, DynamicOptions};
use grid_model::dynamics::sim::{SimOptions, Simulation};
use grid_model::dynamics::Var;
use grid_model::io::dyr::parse_dyr;
use grid_model::io::psse_raw::read_raw;
use grid_model::powerflow::{solve_ac, PfOptions};

fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// IEEE 39 with the reference DYR, where `swap` replaces the record of `(bus, model)` by the
/// given line; returns the build and the 1-based DYR line of each replaced record.
fn ieee39_with(swap: &[(u32, &str, &str)]) -> (BuiltModel, Vec<usize>) {
    let case = read_raw(&repo().join("cases/ieee39/ieee39.raw")).unwrap();
    let base = std::fs::read_to_string(repo().join("cases/ieee39/ieee39_ref.dyr")).unwrap();
    let mut lines: Vec<String> = base.lines().map(str::to_string).collect();
    let mut at = Vec::new();
    for (bus, model, new) in swap {
        let head = format!("{bus} '{model}'");
        let i = lines
            .iter()
            .position(|l| l.starts_with(&head))
            .unwrap_or_else(|| panic!("no {head} record"));
        lines[i] = new.to_string();
        at.push(i + 1);
    }
    let text = lines.join("\n") + "\n";
    let dyn_data = parse_dyr(&text, Path::new("limits.dyr"), &case).unwrap();
    let pf = solve_ac(&case, &PfOptions::default()).unwrap();
    let built = build(&case, &dyn_data, &pf, &DynamicOptions::default())
        .expect("limits beyond the operating point move; the case builds");
    (built, at)
}

/// Largest |ω − 1| over every machine during `t_end` seconds with no event.
fn flat_run(built: BuiltModel, t_end: f64) -> f64 {
    let mut sim =
        Simulation::new(built.dae, built.x0, built.y0, 0.0, SimOptions::default()).unwrap();
    let omegas: Vec<Var> = sim.machines().map(|(_, m)| m.omega).collect();
    let mut dw = 0.0f64;
    sim.run_until(t_end, |s| {
        dw = omegas
            .iter()
            .fold(dw, |m, &w| m.max((s.var(w) - 1.0).abs()));
        true
    })
    .unwrap();
    dw
}

#[test]
fn limits_beyond_the_operating_point_move_with_one_warning_per_record() {
    // IEEET1 with VRMAX = 1 (KE = 1: VR0 ≈ Efd0 > 1), SEXS with EMAX = 1, TGOV1 with
    // VMAX = 0.1 and IEEEG2 with PMAX = 0.1 (Pm0 on MBASE well above): every one of these
    // was an InitError ("VR0 = … outside [VRMIN, VRMAX]").
    let swap = [
        (
            34,
            "IEEET1",
            "34 'IEEET1' 1 0.02 20 0.05 1.0 -1.0 1.0 0.5 0.06 1.0 0 3.1 0.0 2.3 0.0 /",
        ),
        (35, "IEEET1", "35 'SEXS' 1 0.1 10.0 100.0 0.1 0.0 1.0 /"),
        (30, "TGOV1", "30 'TGOV1' 1 0.05 0.5 0.1 0.0 2.1 7.0 0.0 /"),
        (
            36,
            "TGOV1",
            "36 'IEEEG2' 1 20.0 50.0 9.99 1.0 0.1 0.0 1.0 /",
        ),
    ];
    let (built, lines) = ieee39_with(&swap);
    let expect = [
        ("IEEET1", 34, "VRMAX"),
        ("SEXS", 35, "EMAX"),
        ("TGOV1", 30, "VMAX"),
        ("IEEEG2", 36, "PMAX"),
    ];
    for ((model, bus, limit), line) in expect.iter().zip(&lines) {
        let head = format!("limits.dyr:{line}: {model} at bus {bus} id 1: ");
        let hits: Vec<&String> = built
            .warnings
            .iter()
            .filter(|w| w.starts_with(&head))
            .collect();
        assert_eq!(hits.len(), 1, "{head}: {:#?}", built.warnings);
        assert!(
            hits[0].contains(&format!("above {limit} = ")) && hits[0].contains("set to it"),
            "{}",
            hits[0]
        );
    }
    // The moved limits are the devices' limits now: each limited state sits on its bound.
    let dae = &built.dae;
    let on_bound = dae
        .devices()
        .iter()
        .filter(|d| ["IEEET1", "SEXS", "TGOV1"].contains(&d.model()))
        .flat_map(|d| d.limits().iter().map(move |l| (d, l)))
        .filter(|(d, l)| {
            let x0 = match d.ports().inputs.first() {
                Some(Var::X(i)) => *i,
                _ => return false,
            };
            (built.x0[x0 + l.state] - l.hi).abs() < 1e-12
        })
        .count();
    assert!(
        on_bound >= 3,
        "{on_bound} limited states at their moved upper limit"
    );
    let dw = flat_run(built, 5.0);
    assert!(dw < 1e-8, "max |Δω| {dw:e} in a flat run");
}

#[test]
fn a_record_within_its_limits_gives_no_warning() {
    let (built, _) = ieee39_with(&[]);
    assert!(
        built.warnings.iter().all(|w| !w.contains("set to it")),
        "{:#?}",
        built.warnings
    );
}

/// The PSS/E 4-bus system of `tests/data/psse/<folder>` with `dyr`'s exciter record (line 3)
/// edited by `edit`; builds it and checks the rule for `model`: one warning naming the record
/// and `limit`, the DAE at rest, and a 5 s run with no event flat.
fn four_bus_exciter_beyond(folder: &str, dyr: &str, model: &str, limit: &str, edit: (&str, &str)) {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data/psse")
        .join(folder);
    let case = read_raw(&dir.join("TVC_System_32.raw")).unwrap();
    let text = std::fs::read_to_string(dir.join(dyr)).unwrap();
    assert!(text.contains(edit.0), "{model}: no '{}' in {dyr}", edit.0);
    let text = text.replacen(edit.0, edit.1, 1);
    let dyn_data = parse_dyr(&text, Path::new("st1.dyr"), &case).unwrap();
    let pf = solve_ac(&case, &PfOptions::default()).unwrap();
    let built = build(&case, &dyn_data, &pf, &DynamicOptions::default())
        .unwrap_or_else(|e| panic!("{model}: {e}"));
    let head = format!("st1.dyr:3: {model} at bus 2 id 1: ");
    let hits: Vec<&String> = built
        .warnings
        .iter()
        .filter(|w| w.starts_with(&head) && w.contains("set to it"))
        .collect();
    assert_eq!(hits.len(), 1, "{head}: {:#?}", built.warnings);
    assert!(
        hits[0].contains(&format!("above {limit} = ")),
        "{}",
        hits[0]
    );
    let dae = &built.dae;
    let (mut f, mut g) = (vec![0.0; dae.n_diff()], vec![0.0; dae.n_alg()]);
    dae.residual(0.0, &built.x0, &built.y0, &mut f, &mut g);
    let fmax = f.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    assert!(fmax < 1e-8, "{model}: |f| {fmax:e} at init");
    let dw = flat_run(built, 5.0);
    assert!(dw < 1e-8, "{model}: max |Δω| {dw:e} in a flat run");
}

#[test]
fn exst1_and_esst1a_beyond_their_limits_build_with_one_warning() {
    // EXST1: VT0·VRMAX = 1.01·2 below Efd0 = 2.196 (was "Efd0 outside [VT·VRMIN − KC·IFD,
    // VT·VRMAX − KC·IFD]").
    four_bus_exciter_beyond(
        "EXST1",
        "TVC_System.dyr",
        "EXST1",
        "VRMAX",
        ("200.0   0.1   6.0", "200.0   0.1   2.0"),
    );
    // ESST1A: VAMAX = 2.15 below VA0 = Efd0 + KLR·max(IFD0 − ILR, 0) (VAMIN lowered with it).
    four_bus_exciter_beyond(
        "ESST1A",
        "TVC_System_ESST1A.dyr",
        "ESST1A",
        "VAMAX",
        ("0.1  6.3  2.1", "0.1  2.15  2.0"),
    );
}
