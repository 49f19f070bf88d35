//! Large cases: case39 → case2383wp → case_ACTIVSg2000 → case_ACTIVSg10k, with
//! dynamics from `grid_model::synth` (built once per case, outside the timed loops).
//!
//! - `large_pf/<case>`: AC power flow (Ybus, roles, symbolic and numeric LU, iterations);
//! - `large_kernel/<case>/{residual,jacobian}`: one evaluation of the grid DAE at t = 0;
//! - `large_lu/<case>/{factor,solve}_{colamd,amd}`: the trapezoidal Newton matrix at t = 0
//!   (`[I − h/2·∂f; ∂g]`), faer's simplicial LU with the COLAMD column order dae-solver uses
//!   and, for comparison, with AMD on A + Aᵀ; the fill of each is printed once;
//! - `large_run/<case>/fault_<T>s`: from the t = 0 snapshot, a three-phase fault
//!   (x = 1e-4 pu) on 1.0–1.1 s at the case's most meshed highest-voltage bus, to T = 20 s
//!   (2 s for the 10k case, whose 20 s run is timed once by `gridswitch simulate`, see
//!   docs/BENCHMARKS.md "Large cases").
//!
//! `cargo bench -p grid-model --bench large` (about 6 minutes); filter with e.g. `-- large_lu`.

use std::hint::black_box;
use std::path::Path;
use std::time::Duration;

use criterion::{criterion_group, criterion_main, Criterion};
use dae_solver::linsolve::{CscPattern, LuKind, SparseLu};
use dae_solver::DaeProblem;
use faer::dyn_stack::{MemBuffer, MemStack};
use faer::perm::PermRef;
use faer::sparse::linalg::amd;
use faer::sparse::linalg::lu::{self as splu, simplicial, LuSymbolicParams};
use faer::sparse::linalg::SupernodalThreshold;
use faer::sparse::{SparseColMat, Triplet};
use faer::{Conj, MatMut, Par};
use grid_model::dynamics::build::{build, BuiltModel, DynamicOptions};
use grid_model::dynamics::event::EventSpec;
use grid_model::dynamics::initial_pf::solve_initial;
use grid_model::dynamics::sim::{SimOptions, Simulation};
use grid_model::io::dyr::parse_dyr;
use grid_model::io::read_case;
use grid_model::powerflow::{solve_ac, PfOptions};
use grid_model::synth::{read_genfuel, synthesize};
use grid_model::Case;

/// (case, fault bus, run length in s).
const CASES: [(&str, u32, f64); 4] = [
    ("case39", 16, 20.0),
    ("case2383wp", 18, 20.0),
    ("case_ACTIVSg2000", 7346, 20.0),
    ("case_ACTIVSg10k", 30399, 2.0),
];

fn load(name: &str) -> (Case, BuiltModel) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../cases/matpower")
        .join(format!("{name}.m"));
    let case = read_case(&path).unwrap_or_else(|e| panic!("{name}: {e}"));
    let fuels = read_genfuel(&path).unwrap_or_else(|e| panic!("{name}: {e}"));
    let synth = synthesize(&case, fuels.as_deref()).unwrap_or_else(|e| panic!("{name}: {e}"));
    let data = parse_dyr(&synth.dyr, Path::new("synth.dyr"), &case)
        .unwrap_or_else(|e| panic!("{name}: {e}"));
    let pf = solve_initial(&case, &PfOptions::default())
        .unwrap_or_else(|e| panic!("{name}: {e}"))
        .solution;
    let built = build(&case, &data, &pf, &DynamicOptions::default())
        .unwrap_or_else(|e| panic!("{name}: {e}"));
    (case, built)
}

fn power_flow(c: &mut Criterion) {
    let mut g = c.benchmark_group("large_pf");
    g.sample_size(10).warm_up_time(Duration::from_millis(500));
    for (name, _, _) in CASES {
        let path = Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../cases/matpower")
            .join(format!("{name}.m"));
        let case = read_case(&path).unwrap_or_else(|e| panic!("{name}: {e}"));
        g.bench_function(name, |b| {
            b.iter(|| black_box(solve_ac(&case, &PfOptions::default()).map(|s| s.iterations)))
        });
    }
    g.finish();
}

/// The trapezoidal Newton matrix at the initial point as a faer CSC matrix.
fn newton_matrix(built: &BuiltModel, h: f64) -> SparseColMat<usize, f64> {
    let dae = &built.dae;
    let n_x = dae.n_diff();
    let n = n_x + dae.n_alg();
    let mut pairs = Vec::new();
    dae.jacobian_pattern(&mut pairs);
    let mut jac = vec![0.0; pairs.len()];
    dae.jacobian_values(0.0, &built.x0, &built.y0, &mut jac);
    let mut t: Vec<Triplet<usize, usize, f64>> = pairs
        .iter()
        .zip(&jac)
        .map(|(&(r, c), &v)| Triplet::new(r, c, if r < n_x { -0.5 * h * v } else { v }))
        .collect();
    t.extend((0..n_x).map(|i| Triplet::new(i, i, 1.0)));
    SparseColMat::try_new_from_triplets(n, n, &t).expect("newton matrix")
}

/// Simplicial LU of `a` under column order `perm` (forward, inverse).
struct Factored {
    lu: simplicial::SimplicialLu<usize, f64>,
    row_fwd: Vec<usize>,
    row_inv: Vec<usize>,
    col_fwd: Vec<usize>,
    col_inv: Vec<usize>,
    fmem: MemBuffer,
    smem: MemBuffer,
}

impl Factored {
    fn new(a: &SparseColMat<usize, f64>, col_fwd: Vec<usize>, col_inv: Vec<usize>) -> Self {
        let n = a.nrows();
        let fmem = MemBuffer::new(simplicial::factorize_simplicial_numeric_lu_scratch::<
            usize,
            f64,
        >(n, n));
        let smem = MemBuffer::new(simplicial::solve_in_place_scratch::<usize, f64>(
            n,
            1,
            Par::Seq,
        ));
        let mut f = Factored {
            lu: simplicial::SimplicialLu::new(),
            row_fwd: vec![0; n],
            row_inv: vec![0; n],
            col_fwd,
            col_inv,
            fmem,
            smem,
        };
        f.factor(a);
        f
    }

    fn factor(&mut self, a: &SparseColMat<usize, f64>) {
        let n = a.nrows();
        let perm = PermRef::new_checked(&self.col_fwd, &self.col_inv, n);
        simplicial::factorize_simplicial_numeric_lu(
            &mut self.row_fwd,
            &mut self.row_inv,
            &mut self.lu,
            a.as_ref(),
            perm,
            MemStack::new(&mut self.fmem),
        )
        .expect("LU");
    }

    fn solve(&mut self, rhs: &mut [f64]) {
        let n = rhs.len();
        let rows = PermRef::new_checked(&self.row_fwd, &self.row_inv, n);
        let cols = PermRef::new_checked(&self.col_fwd, &self.col_inv, n);
        self.lu.solve_in_place_with_conj(
            rows,
            cols,
            Conj::No,
            MatMut::from_column_major_slice_mut(rhs, n, 1),
            Par::Seq,
            MemStack::new(&mut self.smem),
        );
    }

    fn fill(&self) -> usize {
        self.lu.l_factor_unsorted().compute_nnz() + self.lu.u_factor_unsorted().compute_nnz()
    }
}

fn colamd_order(a: &SparseColMat<usize, f64>) -> (Vec<usize>, Vec<usize>) {
    let params = LuSymbolicParams {
        supernodal_flop_ratio_threshold: SupernodalThreshold::FORCE_SIMPLICIAL,
        ..Default::default()
    };
    let sym = splu::factorize_symbolic_lu(a.symbolic(), params).expect("symbolic");
    let (fwd, inv) = sym.col_perm().arrays();
    (fwd.to_vec(), inv.to_vec())
}

fn amd_order(a: &SparseColMat<usize, f64>) -> (Vec<usize>, Vec<usize>) {
    let n = a.nrows();
    let (mut fwd, mut inv) = (vec![0; n], vec![0; n]);
    let mut mem = MemBuffer::new(amd::order_maybe_unsorted_scratch::<usize>(
        n,
        a.compute_nnz(),
    ));
    amd::order_maybe_unsorted(
        &mut fwd,
        &mut inv,
        a.symbolic(),
        amd::Control::default(),
        MemStack::new(&mut mem),
    )
    .expect("amd");
    (fwd, inv)
}

fn kernels_and_lu(c: &mut Criterion) {
    let mut g = c.benchmark_group("large_kernel");
    g.sample_size(20)
        .warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(2));
    let mut lu_group = Vec::new();
    for (name, _, _) in CASES {
        let (_, built) = load(name);
        let dae = &built.dae;
        let (mut f, mut gv) = (vec![0.0; dae.n_diff()], vec![0.0; dae.n_alg()]);
        g.bench_function(format!("{name}/residual"), |b| {
            b.iter(|| dae.residual(0.0, &built.x0, &built.y0, &mut f, &mut gv))
        });
        let mut pairs = Vec::new();
        dae.jacobian_pattern(&mut pairs);
        let mut jac = vec![0.0; pairs.len()];
        g.bench_function(format!("{name}/jacobian"), |b| {
            b.iter(|| dae.jacobian_values(0.0, &built.x0, &built.y0, &mut jac))
        });
        lu_group.push((
            name,
            newton_matrix(&built, SimOptions::default().h),
            pairs.len(),
        ));
    }
    g.finish();
    let mut g = c.benchmark_group("large_lu");
    g.sample_size(20)
        .warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(2));
    for (name, a, n_pairs) in &lu_group {
        let n = a.nrows();
        for (order, (fwd, inv)) in [("colamd", colamd_order(a)), ("amd", amd_order(a))] {
            let mut fac = Factored::new(a, fwd, inv);
            eprintln!(
                "{name}: n = {n}, Jacobian pairs {n_pairs}, nnz(A) = {}, {order}: nnz(L+U) = {} ({:.1}× A)",
                a.compute_nnz(),
                fac.fill(),
                fac.fill() as f64 / a.compute_nnz() as f64
            );
            g.bench_function(format!("{name}/factor_{order}"), |b| {
                b.iter(|| fac.factor(a))
            });
            let rhs0: Vec<f64> = (0..n).map(|i| 1.0 + (i % 7) as f64).collect();
            let mut rhs = rhs0.clone();
            g.bench_function(format!("{name}/solve_{order}"), |b| {
                b.iter(|| {
                    rhs.copy_from_slice(&rhs0);
                    fac.solve(&mut rhs)
                })
            });
        }
        // dae-solver's own wrapper, for reference (COLAMD, faer's NumericLu).
        let mut sparse = dae_lu(a);
        g.bench_function(format!("{name}/factor_dae_solver"), |b| {
            b.iter(|| sparse.factor().expect("factor"))
        });
    }
    g.finish();
}

/// dae-solver's `SparseLu` on the pattern and values of `a`.
fn dae_lu(a: &SparseColMat<usize, f64>) -> SparseLu {
    let n = a.nrows();
    let mut pairs = Vec::with_capacity(a.compute_nnz());
    let mut vals = Vec::with_capacity(a.compute_nnz());
    for j in 0..n {
        for (i, v) in a.row_idx_of_col(j).zip(a.val_of_col(j)) {
            pairs.push((i, j));
            vals.push(*v);
        }
    }
    let (pattern, slots) = CscPattern::from_pairs(n, &pairs).expect("pattern");
    let mut lu = SparseLu::new(&pattern, LuKind::Simplicial).expect("lu");
    let dst = lu.values_mut();
    for (k, v) in vals.iter().enumerate() {
        dst[slots[k]] += v;
    }
    lu.factor().expect("factor");
    lu
}

fn runs(c: &mut Criterion) {
    let mut g = c.benchmark_group("large_run");
    g.sample_size(10).warm_up_time(Duration::from_millis(100));
    for (name, bus, tf) in CASES {
        let (case, built) = load(name);
        let mut sim = Simulation::new(built.dae, built.x0, built.y0, 0.0, SimOptions::default())
            .unwrap_or_else(|e| panic!("{name}: {e}"));
        let spec: EventSpec = format!("fault:{bus}:1.0:1.1")
            .parse()
            .unwrap_or_else(|e| panic!("{e:?}"));
        sim.schedule(spec.resolve(&case).unwrap_or_else(|e| panic!("{e}")));
        let start = sim.snapshot();
        g.measurement_time(Duration::from_secs(if tf > 5.0 { 20 } else { 10 }));
        g.bench_function(format!("{name}/fault_{tf}s"), |b| {
            b.iter(|| {
                sim.restore(&start);
                black_box(
                    sim.run_until(tf, |_| true)
                        .unwrap_or_else(|e| panic!("{e}")),
                )
            })
        });
    }
    g.finish();
}

criterion_group!(benches, power_flow, kernels_and_lu, runs);
criterion_main!(benches);
