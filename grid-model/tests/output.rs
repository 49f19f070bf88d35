//! Streamed output on IEEE 39: the default channels equal the recorded trajectory, CSV
//! reads back exactly, strides keep event instants, and the electrical channels agree
//! with the model at the initial point.

use std::path::{Path, PathBuf};

use grid_model::case::Case;
use grid_model::dynamics::build::{build, DynamicOptions};
use grid_model::dynamics::event::EventSpec;
use grid_model::dynamics::output::{
    parse_spec, resolve, ChannelError, CsvSink, Sink, Streamer, Stride, DEFAULT_CHANNELS,
};
use grid_model::dynamics::sim::{SimOptions, Simulation};
use grid_model::dynamics::trajectory::Trajectory;
use grid_model::io::dyr::read_dyr;
use grid_model::io::psse_raw::read_raw;
use grid_model::powerflow::{solve_ac, PfOptions};

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn sim(events: &[&str]) -> (Case, Simulation) {
    let dir = repo().join("cases/ieee39");
    let case = read_raw(&dir.join("ieee39.raw")).unwrap();
    let dyn_data = read_dyr(&dir.join("ieee39_ref.dyr"), &case).unwrap();
    let pf = solve_ac(&case, &PfOptions::default()).unwrap();
    let built = build(&case, &dyn_data, &pf, &DynamicOptions::default()).unwrap();
    let mut sim =
        Simulation::new(built.dae, built.x0, built.y0, 0.0, SimOptions::default()).unwrap();
    for e in events {
        let spec: EventSpec = e.parse().unwrap();
        sim.schedule(spec.resolve(&case).unwrap());
    }
    (case, sim)
}

/// Streams `spec` at `stride` into an in-memory trajectory and a CSV buffer.
fn stream(events: &[&str], tf: f64, spec: &str, stride: Stride) -> (Trajectory, Trajectory) {
    let (case, mut sim) = sim(events);
    let set = resolve(&parse_spec(spec).unwrap(), &case, &sim).unwrap();
    let mut mem = Trajectory::default();
    let mut csv = CsvSink::new(Vec::new());
    {
        let sinks: Vec<Box<dyn Sink + '_>> = vec![Box::new(&mut mem), Box::new(&mut csv)];
        let mut st = Streamer::new(set, stride, sinks).unwrap();
        st.observe(&sim);
        sim.run_until(tf, |s| st.observe(s)).unwrap();
        st.finish().unwrap();
    }
    let text = String::from_utf8(csv.into_inner()).unwrap();
    let back = Trajectory::parse_csv(&text, Path::new("mem.csv")).unwrap();
    (mem, back)
}

#[test]
fn default_channels_stream_the_recorded_trajectory_and_csv_reads_back_exactly() {
    let events = ["fault:16:0.5:0.6"];
    let mut s = sim(&events).1;
    let mut recorded = Trajectory::default();
    s.run_recording(1.5, &mut recorded).unwrap();
    let (mem, back) = stream(&events, 1.5, DEFAULT_CHANNELS, Stride::default());
    assert_eq!(mem.names, recorded.names);
    assert_eq!(mem.t.len(), recorded.t.len());
    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    assert_eq!(bits(&mem.t), bits(&recorded.t));
    assert_eq!(bits(&mem.values), bits(&recorded.values));
    assert_eq!(back.names, mem.names);
    assert_eq!(bits(&back.t), bits(&mem.t));
    assert_eq!(bits(&back.values), bits(&mem.values));
}

#[test]
fn strides_keep_event_instants_and_the_last_instant() {
    let events = ["fault:16:0.5:0.6", "trip:16-17:0.55"];
    let (full, _) = stream(&events, 1.0, "omega:30,V:16", Stride::default());
    let (thin, _) = stream(&events, 1.0, "omega:30,V:16", Stride { every: 7 });
    for te in [0.5, 0.55, 0.6] {
        let n = thin.t.iter().filter(|&&t| t == te).count();
        assert_eq!(n, 2, "event instant {te} must appear before and after");
    }
    assert_eq!(thin.t.last(), full.t.last());
    assert_eq!(thin.t[0], 0.0);
    assert!(
        thin.len() < full.len() / 4,
        "{} of {}",
        thin.len(),
        full.len()
    );
    // Every written row equals the full run's row at the same position in time.
    for (r, t) in thin.t.iter().enumerate() {
        let k = full.t.iter().position(|x| x == t).unwrap();
        let k = if r > 0 && thin.t[r - 1] == *t {
            k + 1
        } else {
            k
        };
        assert_eq!(
            &thin.values[2 * r..2 * r + 2],
            &full.values[2 * k..2 * k + 2]
        );
    }
}

#[test]
fn electrical_channels_match_the_initial_point() {
    let (case, sim) = sim(&[]);
    let spec = "pe,qe,pm,theta,f,V:39,p_branch:16-19,q_branch:16-19,i_branch:16-19";
    let set = resolve(&parse_spec(spec).unwrap(), &case, &sim).unwrap();
    let mut row = vec![0.0; set.names.len()];
    let mut sampler = grid_model::dynamics::output::Sampler::new(set.clone());
    sampler.observe(&sim);
    sampler.sample(&sim, &mut row);
    let col = |n: &str| {
        row[set
            .names
            .iter()
            .position(|x| x == n)
            .unwrap_or_else(|| panic!("{n}"))]
    };
    // Steady state: electrical power equals mechanical power less stator losses.
    for m in 30..=39 {
        let (pe, pm) = (col(&format!("pe_{m}")), col(&format!("pm_{m}")));
        assert!(
            (pe - pm).abs() < 2e-3 * pm.abs().max(1.0),
            "bus {m}: pe {pe} pm {pm}"
        );
    }
    // The terminal P, Q equal the power-flow injection of generator 39 (system base).
    let pf = solve_ac(&case, &PfOptions::default()).unwrap();
    let g = case
        .generators
        .iter()
        .position(|g| case.buses[g.bus].number == 39)
        .unwrap();
    let (p, q) = (pf.pg[g], pf.qg[g]);
    assert!((col("pe_39") - p).abs() < 1e-4, "{} vs {p}", col("pe_39"));
    assert!((col("qe_39") - q).abs() < 1e-4, "{} vs {q}", col("qe_39"));
    assert!((col("f_1") - 60.0).abs() < 1e-12);
    let th = col("theta_39");
    assert!(th.is_finite() && th.abs() < std::f64::consts::PI);
    let (pb, qb, ib) = (
        col("p_branch_16_19_1"),
        col("q_branch_16_19_1"),
        col("i_branch_16_19_1"),
    );
    let v16 = sim.bus_vm(case.buses.iter().position(|b| b.number == 16).unwrap());
    assert!((pb.hypot(qb) - v16 * ib).abs() < 1e-9);
    assert!(pb.abs() > 1.0, "16-19 carries several hundred MW: {pb}");
}

#[test]
fn unknown_buses_and_branches_are_errors() {
    let (case, sim) = sim(&[]);
    let err = |spec: &str| resolve(&parse_spec(spec).unwrap(), &case, &sim).unwrap_err();
    assert!(matches!(err("V:99"), ChannelError::NoBus { bus: 99, .. }));
    assert_eq!(
        err("V:99").to_string(),
        "channel `V`: no bus 99 in the case"
    );
    assert_eq!(
        err("omega:1").to_string(),
        "channel `omega`: no machine at bus 1"
    );
    assert_eq!(
        err("p_branch:1-30").to_string(),
        "channel `p_branch`: no branch 1-30 in the case"
    );
    assert!(matches!(err("V:1000-2000"), ChannelError::Empty(_)));
}

/// Values of `spec`'s columns on `sim` now.
fn sample_now(case: &Case, sim: &Simulation, spec: &str) -> (Vec<String>, Vec<f64>) {
    let set = resolve(&parse_spec(spec).unwrap(), case, sim).unwrap();
    let mut row = vec![0.0; set.names.len()];
    let mut sampler = grid_model::dynamics::output::Sampler::new(set.clone());
    sampler.observe(sim);
    sampler.sample(sim, &mut row);
    (set.names, row)
}

#[test]
fn load_channels_give_each_loads_demand() {
    // At the initial point every load draws its case demand (system base), under constant
    // impedance and under a CONL split into constant current and constant power.
    let conl = grid_model::dynamics::models::load::LoadConversion {
        p_current: 0.5,
        p_admittance: 0.0,
        q_current: 0.0,
        q_admittance: 0.5,
        ..Default::default()
    };
    let dir = repo().join("cases/ieee39");
    let case = read_raw(&dir.join("ieee39.raw")).unwrap();
    let dyn_data = read_dyr(&dir.join("ieee39_ref.dyr"), &case).unwrap();
    let pf = solve_ac(&case, &PfOptions::default()).unwrap();
    for loads in [
        grid_model::dynamics::build::LoadModel::ConstantImpedance,
        grid_model::dynamics::build::LoadModel::Conl(conl),
    ] {
        let opts = DynamicOptions {
            loads,
            ..Default::default()
        };
        let built = build(&case, &dyn_data, &pf, &opts).unwrap();
        let sim =
            Simulation::new(built.dae, built.x0, built.y0, 0.0, SimOptions::default()).unwrap();
        let (names, row) = sample_now(&case, &sim, "load_p,load_q");
        let n_in = case.loads.iter().filter(|l| l.in_service).count();
        assert_eq!(names.len(), 2 * n_in);
        for l in case.loads.iter().filter(|l| l.in_service) {
            let number = case.buses[l.bus].number;
            let k = names
                .iter()
                .position(|n| *n == format!("load_p_{number}"))
                .unwrap_or_else(|| panic!("load_p_{number} in {names:?}"));
            let vm = pf.vm[l.bus];
            assert!(
                (row[k] - l.p_at(vm)).abs() < 1e-6,
                "P at {number}: {} vs {}",
                row[k],
                l.p_at(vm)
            );
            assert!(
                (row[n_in + k] - l.q_at(vm)).abs() < 1e-6,
                "Q at {number}: {} vs {}",
                row[n_in + k],
                l.q_at(vm)
            );
        }
    }
    // Halving the load at bus 4 halves its column; a bus without a load is an error.
    let (case, mut sim) = sim(&["load:4:0.1:0.5"]);
    let before = sample_now(&case, &sim, "load_p:4").1[0];
    sim.run_until(0.2, |_| true).unwrap();
    let after = sample_now(&case, &sim, "load_p:4").1[0];
    let v = |s: &Simulation| s.bus_vm(case.buses.iter().position(|b| b.number == 4).unwrap());
    let v0 = {
        let (c, s) = self::sim(&[]);
        sample_now(&c, &s, "V:4").1[0]
    };
    let expect = 0.5 * before * (v(&sim) / v0).powi(2);
    assert!((after - expect).abs() < 1e-9, "{after} vs {expect}");
    let err = resolve(&parse_spec("load_q:30").unwrap(), &case, &sim).unwrap_err();
    assert_eq!(
        err.to_string(),
        "channel `load_q`: no in-service load at bus 30"
    );
}
