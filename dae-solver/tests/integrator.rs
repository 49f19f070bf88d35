//! Integrator acceptance tests: accuracy, order, events, limiter, errors, determinism.

mod common;

use common::grid::GridDae;
use common::*;
use dae_solver::*;

#[test]
fn scalar_linear_step_matches_trapezoidal_amplification() {
    for (lambda, h) in [(-2.0, 0.1), (-50.0, 0.01), (0.7, 0.05), (-1e4, 1e-2)] {
        let p = LinearDae::scalar(lambda);
        let mut s = DaeState::new(0.0, vec![1.0], vec![]);
        let opts = Options {
            policy: NewtonPolicy::Honest,
            ..tight(Options::default())
        };
        let mut integ = Integrator::new(&p, opts).unwrap();
        integ.reinitialize(&p, &mut s).unwrap();
        integ.step(&p, &mut s, h).unwrap();
        let amp = (1.0 + h * lambda / 2.0) / (1.0 - h * lambda / 2.0);
        assert!(
            (s.x[0] - amp).abs() < 1e-14,
            "λ={lambda}: {} vs {amp}",
            s.x[0]
        );
        assert_eq!(s.t, h);
    }
}

#[test]
fn backward_euler_step_matches_its_amplification() {
    let (lambda, h) = (-3.0, 0.1);
    let p = LinearDae::scalar(lambda);
    let mut s = DaeState::new(0.0, vec![1.0], vec![]);
    let opts = Options {
        method: Method::BackwardEuler,
        ..tight(Options::default())
    };
    let mut integ = Integrator::new(&p, opts).unwrap();
    integ.reinitialize(&p, &mut s).unwrap();
    integ.step(&p, &mut s, h).unwrap();
    assert!((s.x[0] - 1.0 / (1.0 - h * lambda)).abs() < 1e-14);
}

#[test]
fn smib_matches_rk4_reference_under_both_policies() {
    let p = Smib::default();
    let reference = p.reference(1.0);
    for policy in [NewtonPolicy::Honest, NewtonPolicy::VeryDishonest] {
        let s = run(
            &p,
            Options {
                policy,
                ..tight(Options::default())
            },
            p.initial_state(),
            1.0,
            1e-3,
        );
        assert_eq!(s.t, 1.0);
        assert!(
            (s.x[0] - reference[0]).abs() < 3e-5,
            "{policy:?} δ {} vs {}",
            s.x[0],
            reference[0]
        );
        assert!(
            (s.x[1] - reference[1]).abs() < 1e-6,
            "{policy:?} ω {} vs {}",
            s.x[1],
            reference[1]
        );
        let (vr, vi) = p.bus_voltage(s.x[0]);
        assert!((s.y[0] - vr).abs() < 1e-10 && (s.y[1] - vi).abs() < 1e-10);
    }
}

#[test]
fn van_der_pol_matches_rk4_reference() {
    let p = VanDerPol { mu: 2.0 };
    let reference = p.reference(3.0);
    let s = run(&p, tight(Options::default()), p.initial_state(), 3.0, 1e-3);
    for (i, (x, r)) in s.x.iter().zip(&reference).enumerate() {
        assert!((x - r).abs() < 2e-5, "x{i}: {x} vs {r}");
    }
    // The algebraic unknown is consistent with the differential ones.
    let y = p.mu * (1.0 - s.x[0] * s.x[0]) * s.x[1] - s.x[0];
    assert!((s.y[0] - y).abs() < 1e-9);
}

/// Least-squares slope of log(error) against log(h).
fn fitted_order(method: Method) -> f64 {
    let p = Smib::default();
    let t_end = 0.5;
    let reference = p.reference(t_end);
    let hs = [0.004, 0.002, 0.001, 0.0005];
    let points: Vec<(f64, f64)> = hs
        .iter()
        .map(|&h| {
            let s = run(
                &p,
                Options {
                    method,
                    ..tight(Options::default())
                },
                p.initial_state(),
                t_end,
                h,
            );
            let err = (s.x[0] - reference[0])
                .abs()
                .max((s.x[1] - reference[1]).abs());
            (h.ln(), err.ln())
        })
        .collect();
    let n = points.len() as f64;
    let (mx, my) = (
        points.iter().map(|p| p.0).sum::<f64>() / n,
        points.iter().map(|p| p.1).sum::<f64>() / n,
    );
    let sxy: f64 = points.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    let sxx: f64 = points.iter().map(|p| (p.0 - mx).powi(2)).sum();
    sxy / sxx
}

#[test]
fn trapezoidal_order_is_two() {
    let order = fitted_order(Method::Trapezoidal);
    eprintln!("fitted order {order}");
    assert!((order - 2.0).abs() < 0.1, "order {order}");
}

#[test]
fn backward_euler_order_is_one() {
    let order = fitted_order(Method::BackwardEuler);
    eprintln!("fitted order {order}");
    assert!((order - 1.0).abs() < 0.1, "order {order}");
}

/// `x' = −x + y`, `0 = y − u` with `u` switched from 1 to −2 at `t_e`:
/// `x = 1 − e^{−t}` before, `x = −2 + (x_e + 2) e^{−(t−t_e)}` after.
#[test]
fn algebraic_event_matches_analytic_solution() {
    let mut p = LinearDae {
        nx: 1,
        ny: 1,
        m: vec![-1.0, 1.0, 0.0, 1.0],
        e: vec![-1.0],
        forcing_slope: 0.0,
    };
    let (t_e, t_end, h) = (0.37, 1.0, 1e-3);
    let mut s = DaeState::new(0.0, vec![0.0], vec![0.0]);
    let mut integ = Integrator::new(&p, tight(Options::default())).unwrap();
    integ.reinitialize(&p, &mut s).unwrap();
    integ.advance_to(&p, &mut s, t_e, h).unwrap();
    assert_eq!(s.t, t_e, "stops exactly at the event");
    let x_e = 1.0 - f64::exp(-t_e);
    assert!((s.x[0] - x_e).abs() < 1e-7);
    p.e[0] = 2.0;
    let x_before = s.x[0];
    integ.reinitialize(&p, &mut s).unwrap();
    assert_eq!(s.x[0], x_before, "x held fixed");
    assert!(
        (s.y[0] + 2.0).abs() < 1e-12,
        "y jumps to the new algebraic solution"
    );
    let mut max_err = 0.0f64;
    integ
        .advance_to_with(&p, &mut s, t_end, h, |st| {
            let exact = -2.0 + (x_e + 2.0) * (-(st.t - t_e)).exp();
            max_err = max_err.max((st.x[0] - exact).abs());
            true
        })
        .unwrap();
    assert_eq!(s.t, t_end);
    assert!(max_err < 1e-7, "max error {max_err}");
}

#[test]
fn advance_to_never_crosses_and_avoids_slivers() {
    let p = LinearDae::scalar(-1.0);
    let mut s = DaeState::new(0.0, vec![1.0], vec![]);
    let mut integ = Integrator::new(&p, Options::default()).unwrap();
    integ.reinitialize(&p, &mut s).unwrap();
    let h = 0.1;
    let mut times = Vec::new();
    // 1.005 = 10 steps + a 0.005 sliver: the last two steps become 0.0525 each.
    integ
        .advance_to_with(&p, &mut s, 1.005, h, |st| {
            times.push(st.t);
            true
        })
        .unwrap();
    assert_eq!(s.t, 1.005);
    assert_eq!(times.len(), 11);
    let last = times[10] - times[9];
    let before = times[9] - times[8];
    assert!(
        (last - before).abs() < 1e-12 && (last - 0.0525).abs() < 1e-12,
        "{before} {last}"
    );
    assert!(times.iter().all(|&t| t <= 1.005));
    // A remainder below 1e-9·h counts as reached.
    let info = integ.advance_to(&p, &mut s, 1.005 + 1e-12, h).unwrap();
    assert_eq!(info.steps, 0);
    // The observer can stop the run.
    let info = integ
        .advance_to_with(&p, &mut s, 2.0, h, |st| st.t < 1.3)
        .unwrap();
    assert!(info.stopped_early && s.t < 1.4);
}

/// `T x' = u − x` with `x ≤ 1`; `u = 2` until `t_d`, then `u = 0.5` (an event).
#[test]
fn limiter_holds_at_bound_and_releases_when_input_drops() {
    let t_lag = 0.5;
    let mut p = LimitedLag::new(t_lag, 2.0, 0.0, 1.0);
    let (t_d, h) = (1.0, 1e-3);
    let t_hit = t_lag * 2f64.ln();
    let mut s = DaeState::new(0.0, vec![0.0], vec![0.0]);
    let mut integ = Integrator::new(&p, tight(Options::default())).unwrap();
    integ.reinitialize(&p, &mut s).unwrap();
    integ
        .advance_to_with(&p, &mut s, t_d, h, |st| {
            if st.t < t_hit - h {
                let exact = 2.0 * (1.0 - (-st.t / t_lag).exp());
                assert!((st.x[0] - exact).abs() < 1e-6, "t={} {}", st.t, st.x[0]);
            } else if st.t > t_hit + h {
                assert_eq!(st.x[0], 1.0, "held exactly at the bound at t = {}", st.t);
                assert_eq!(st.clamp[0], Clamp::Hi);
            }
            assert!(st.x[0] <= 1.0);
            true
        })
        .unwrap();
    p.u0 = 0.5;
    integ.reinitialize(&p, &mut s).unwrap();
    assert_eq!(s.clamp[0], Clamp::Free, "released at the event");
    let mut max_err = 0.0f64;
    integ
        .advance_to_with(&p, &mut s, 2.0, h, |st| {
            let exact = 0.5 + 0.5 * (-(st.t - t_d) / t_lag).exp();
            max_err = max_err.max((st.x[0] - exact).abs());
            true
        })
        .unwrap();
    assert!(max_err < 1e-7, "max error after release {max_err}");
}

/// `T x' = 2 − t − x`, `x ≤ 1`: clamped until the input crosses 1 at `t = 1`, then
/// `x = 2 + T − t − T e^{−(t−1)/T}`.
#[test]
fn limiter_releases_when_derivative_turns_inward() {
    let t_lag = 0.2;
    let p = LimitedLag::new(t_lag, 2.0, -1.0, 1.0);
    let h = 1e-3;
    let mut s = DaeState::new(0.0, vec![1.0], vec![2.0]);
    let mut integ = Integrator::new(&p, tight(Options::default())).unwrap();
    integ.reinitialize(&p, &mut s).unwrap();
    assert_eq!(s.clamp[0], Clamp::Hi, "starts at the bound pushing outward");
    let mut released_at = None;
    integ
        .advance_to_with(&p, &mut s, 2.0, h, |st| {
            if st.t <= 1.0 {
                assert_eq!(st.x[0], 1.0, "held at t = {}", st.t);
            } else if released_at.is_none() && st.clamp[0] == Clamp::Free {
                released_at = Some(st.t);
            }
            true
        })
        .unwrap();
    let t_rel = released_at.expect("released");
    assert!(t_rel <= 1.0 + 1.5 * h, "released at {t_rel}");
    let exact = 2.0 + t_lag - 2.0 - t_lag * (-(2.0 - 1.0) / t_lag).exp();
    assert!((s.x[0] - exact).abs() < 1e-5, "{} vs {exact}", s.x[0]);
}

#[test]
fn singular_algebraic_system_is_a_typed_error() {
    // 0 = y0 + y1 − 1 and 0 = 2 y0 + 2 y1: numerically singular.
    let p = LinearDae {
        nx: 1,
        ny: 2,
        m: vec![-1.0, 0.0, 0.0, 0.0, 1.0, 1.0, 0.0, 2.0, 2.0],
        e: vec![-1.0, 0.0],
        forcing_slope: 0.0,
    };
    let mut s = DaeState::new(0.0, vec![1.0], vec![0.0, 0.0]);
    let mut integ = Integrator::new(&p, Options::default()).unwrap();
    let r = integ.reinitialize(&p, &mut s);
    assert!(matches!(r, Err(DaeError::SingularJacobian { .. })), "{r:?}");
}

struct MissingColumn;
impl DaeProblem for MissingColumn {
    fn n_diff(&self) -> usize {
        1
    }
    fn n_alg(&self) -> usize {
        2
    }
    fn residual(&self, _t: f64, x: &[f64], y: &[f64], f: &mut [f64], g: &mut [f64]) {
        f[0] = -x[0];
        g[0] = y[0] - x[0];
        g[1] = y[0];
    }
    fn jacobian_pattern(&self, p: &mut Vec<(usize, usize)>) {
        p.extend_from_slice(&[(0, 0), (1, 0), (1, 1), (2, 1)]);
    }
    fn jacobian_values(&self, _t: f64, _x: &[f64], _y: &[f64], v: &mut [f64]) {
        v.copy_from_slice(&[-1.0, -1.0, 1.0, 1.0]);
    }
}

#[test]
fn structurally_singular_system_names_the_column() {
    let mut s = DaeState::new(0.0, vec![1.0], vec![0.0, 0.0]);
    let mut integ = Integrator::new(&MissingColumn, Options::default()).unwrap();
    let r = integ.reinitialize(&MissingColumn, &mut s);
    assert_eq!(r, Err(DaeError::SingularJacobian { index: 2 }));
}

/// `x' = −sqrt(x)`: the iterate leaves the domain once x nears 0.
struct SqrtDecay;
impl DaeProblem for SqrtDecay {
    fn n_diff(&self) -> usize {
        1
    }
    fn n_alg(&self) -> usize {
        0
    }
    fn residual(&self, t: f64, x: &[f64], _y: &[f64], f: &mut [f64], _g: &mut [f64]) {
        f[0] = if t > 0.5 { f64::NAN } else { -x[0].sqrt() };
    }
    fn jacobian_pattern(&self, p: &mut Vec<(usize, usize)>) {
        p.push((0, 0));
    }
    fn jacobian_values(&self, _t: f64, x: &[f64], _y: &[f64], v: &mut [f64]) {
        v[0] = -0.5 / x[0].sqrt();
    }
}

#[test]
fn nan_residual_is_a_typed_error() {
    let mut s = DaeState::new(0.0, vec![1.0], vec![]);
    let mut integ = Integrator::new(&SqrtDecay, Options::default()).unwrap();
    integ.reinitialize(&SqrtDecay, &mut s).unwrap();
    let r = integ.advance_to(&SqrtDecay, &mut s, 1.0, 0.1);
    assert!(
        matches!(r, Err(DaeError::NonFinite { index: 0, .. })),
        "{r:?}"
    );
    assert!(
        s.t <= 0.5 + 1e-12 && s.x[0].is_finite(),
        "state keeps the last good step"
    );
    assert!(integ.stats().rejected_steps > 0, "halving was tried");
}

#[test]
fn dimension_mismatch_and_bad_steps_are_errors() {
    let p = Smib::default();
    let mut integ = Integrator::new(&p, Options::default()).unwrap();
    let mut wrong = DaeState::new(0.0, vec![0.0], vec![1.0, 0.0]);
    assert!(matches!(
        integ.reinitialize(&p, &mut wrong),
        Err(DaeError::DimensionMismatch { .. })
    ));
    let mut s = p.initial_state();
    integ.reinitialize(&p, &mut s).unwrap();
    assert!(matches!(
        integ.step(&p, &mut s, -1.0),
        Err(DaeError::StepTooSmall { .. })
    ));
    assert!(matches!(
        integ.step(&p, &mut s, f64::NAN),
        Err(DaeError::StepTooSmall { .. })
    ));
    let bad = Options {
        atol: 0.0,
        ..Options::default()
    };
    assert!(matches!(
        Integrator::new(&p, bad),
        Err(DaeError::InvalidOption { name: "atol", .. })
    ));
}

#[test]
fn cloned_snapshots_give_bit_identical_runs() {
    let mut p = GridDae::new(30, 5);
    let mut s = p.equilibrium_guess();
    let mut integ = Integrator::new(&p, Options::default()).unwrap();
    integ.reinitialize(&p, &mut s).unwrap();
    p.balance_pm(&s);
    GridDae::kick(&mut s, 0.01);
    integ.reinitialize(&p, &mut s).unwrap();
    integ.advance_to(&p, &mut s, 0.2, 1.0 / 120.0).unwrap();
    let snapshot = s.clone();

    let mut a = snapshot.clone();
    integ.invalidate_jacobian();
    integ.advance_to(&p, &mut a, 0.6, 1.0 / 120.0).unwrap();

    // Disturb the cached factorisation with other work, then rerun from the snapshot.
    let mut other = snapshot.clone();
    integ.advance_to(&p, &mut other, 0.5, 1.0 / 60.0).unwrap();
    let mut b = snapshot.clone();
    integ.invalidate_jacobian();
    integ.advance_to(&p, &mut b, 0.6, 1.0 / 120.0).unwrap();
    assert_eq!(a, b);
    assert!(a
        .x
        .iter()
        .zip(&b.x)
        .all(|(u, v)| u.to_bits() == v.to_bits()));

    // A fresh integrator agrees too.
    let mut fresh = Integrator::new(&p, Options::default()).unwrap();
    let mut c = snapshot.clone();
    fresh.advance_to(&p, &mut c, 0.6, 1.0 / 120.0).unwrap();
    assert_eq!(a, c);
}

#[test]
fn very_dishonest_newton_reuses_the_factorisation() {
    let mut p = GridDae::new(40, 4);
    let mut s = p.equilibrium_guess();
    let mut integ = Integrator::new(&p, Options::default()).unwrap();
    integ.reinitialize(&p, &mut s).unwrap();
    p.balance_pm(&s);
    GridDae::kick(&mut s, 0.005);
    integ.reinitialize(&p, &mut s).unwrap();
    integ.reset_stats();
    integ.advance_to(&p, &mut s, 1.0, 1.0 / 120.0).unwrap();
    let st = integ.stats();
    assert_eq!(st.steps, 120);
    assert!(st.factorizations < 20, "{st:?}");
    assert_eq!(st.linear_solves, st.newton_iterations);
    let honest = Options {
        policy: NewtonPolicy::Honest,
        ..Options::default()
    };
    let mut h = Integrator::new(&p, honest).unwrap();
    let mut s2 = s.clone();
    h.advance_to(&p, &mut s2, 1.1, 1.0 / 120.0).unwrap();
    assert_eq!(h.stats().factorizations, h.stats().newton_iterations);
}

#[test]
fn damping_steps_use_backward_euler_after_reinitialize() {
    let p = LinearDae::scalar(-2.0);
    let opts = Options {
        damping_steps: 2,
        ..tight(Options::default())
    };
    let mut integ = Integrator::new(&p, opts).unwrap();
    let mut s = DaeState::new(0.0, vec![1.0], vec![]);
    integ.reinitialize(&p, &mut s).unwrap();
    assert_eq!(s.damping_steps, 2);
    let methods: Vec<Method> = (0..3)
        .map(|_| integ.step(&p, &mut s, 0.1).unwrap().method)
        .collect();
    assert_eq!(
        methods,
        [
            Method::BackwardEuler,
            Method::BackwardEuler,
            Method::Trapezoidal
        ]
    );
    let be = 1.0 / (1.0 + 0.2);
    let tr = (1.0 - 0.1) / (1.0 + 0.1);
    assert!((s.x[0] - be * be * tr).abs() < 1e-13);
}

/// The benchmark grid (100 buses, 25 machines) 2 s after a 0.01 pu speed kick.
fn grid_swing(options: Options, h: f64) -> DaeState {
    let mut p = GridDae::new(100, 4);
    let mut s = p.equilibrium_guess();
    let mut integ = Integrator::new(&p, options).unwrap();
    integ.reinitialize(&p, &mut s).unwrap();
    p.balance_pm(&s);
    GridDae::kick(&mut s, 0.01);
    integ.reinitialize(&p, &mut s).unwrap();
    integ.advance_to(&p, &mut s, 2.0, h).unwrap();
    s
}

fn max_state_gap(a: &DaeState, b: &DaeState) -> f64 {
    a.x.iter()
        .zip(&b.x)
        .fold(0.0, |m, (u, v)| f64::max(m, (u - v).abs()))
}

#[test]
fn default_newton_tolerances_stay_well_below_the_discretisation_error() {
    // A large swing (0.01 pu speed kick) at h = 1/120 s: the error the default tolerances
    // leave (very dishonest Newton against exact Newton on the same step) must be a small
    // fraction of what the step itself costs (h against h/2).
    let h = 1.0 / 120.0;
    let exact = grid_swing(
        Options {
            policy: NewtonPolicy::Honest,
            ..tight(Options::default())
        },
        h,
    );
    let halved = grid_swing(tight(Options::default()), h / 2.0);
    let default = grid_swing(Options::default(), h);
    let newton = max_state_gap(&default, &exact);
    let discretisation = max_state_gap(&halved, &exact);
    eprintln!("Newton error {newton:.2e}, discretisation error {discretisation:.2e}");
    assert!(
        newton < 0.02 * discretisation,
        "{newton} vs {discretisation}"
    );
}

/// `x' = −x`, `0 = atan(y − x)`: undamped Newton on atan diverges from |y − x| > 1.39
/// (each step overshoots further), as a re-initialisation does when the network jumps far.
struct AtanOutput;
impl DaeProblem for AtanOutput {
    fn n_diff(&self) -> usize {
        1
    }
    fn n_alg(&self) -> usize {
        1
    }
    fn residual(&self, _t: f64, x: &[f64], y: &[f64], f: &mut [f64], g: &mut [f64]) {
        f[0] = -x[0];
        g[0] = (y[0] - x[0]).atan();
    }
    fn jacobian_pattern(&self, p: &mut Vec<(usize, usize)>) {
        p.extend_from_slice(&[(0, 0), (1, 0), (1, 1)]);
    }
    fn jacobian_values(&self, _t: f64, x: &[f64], y: &[f64], v: &mut [f64]) {
        let d = 1.0 / (1.0 + (y[0] - x[0]).powi(2));
        v.copy_from_slice(&[-1.0, -d, d]);
    }
}

#[test]
fn reinitialization_from_far_away_converges_by_damped_newton() {
    // Undamped: 3 → −9.5 → 124 → …; the damped iteration reaches y = x.
    let mut s = DaeState::new(0.0, vec![1.0], vec![4.0]);
    let mut integ = Integrator::new(&AtanOutput, Options::default()).unwrap();
    integ.reinitialize(&AtanOutput, &mut s).unwrap();
    assert!((s.y[0] - 1.0).abs() < 1e-8, "y = {}", s.y[0]);
    assert_eq!(s.x[0], 1.0, "x held");
}
