//! Random stable linear DAEs against the matrix exponential of the reduced ODE.

mod common;

use common::{tight, LinearDae};
use dae_solver::{DaeState, Integrator, Options};
use nalgebra::{DMatrix, DVector};
use proptest::prelude::*;

/// `x' = A x + B y`, `0 = C x + D y + e` with a strongly stable `A`, small `B`, `C` and a
/// diagonally dominant `D`, so the reduced matrix `A − B D⁻¹ C` is stable.
fn linear_dae() -> impl Strategy<Value = (LinearDae, Vec<f64>)> {
    (1usize..4, 1usize..3).prop_flat_map(|(nx, ny)| {
        let n = nx + ny;
        (
            prop::collection::vec(-1.0f64..1.0, n * n),
            prop::collection::vec(-1.0f64..1.0, ny),
            prop::collection::vec(-1.0f64..1.0, nx),
        )
            .prop_map(move |(r, e, x0)| {
                let mut m = vec![0.0; n * n];
                for i in 0..n {
                    for j in 0..n {
                        let v = r[i * n + j];
                        m[i * n + j] = match (i < nx, j < nx) {
                            (true, true) => 0.8 * v - if i == j { 2.5 } else { 0.0 },
                            (true, false) | (false, true) => 0.5 * v,
                            (false, false) => 0.3 * v + if i == j { 3.0 } else { 0.0 },
                        };
                    }
                }
                (
                    LinearDae {
                        nx,
                        ny,
                        m,
                        e,
                        forcing_slope: 0.0,
                    },
                    x0,
                )
            })
    })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]

    #[test]
    fn matches_matrix_exponential((p, x0) in linear_dae()) {
        let (nx, ny, n) = (p.nx, p.ny, p.nx + p.ny);
        let m = DMatrix::from_row_slice(n, n, &p.m);
        let (a, b) = (m.view((0, 0), (nx, nx)), m.view((0, nx), (nx, ny)));
        let (c, d) = (m.view((nx, 0), (ny, nx)), m.view((nx, nx), (ny, ny)));
        let d_inv = d.clone_owned().try_inverse().expect("D is diagonally dominant");
        let ar = a - b * &d_inv * c;
        let br = -(b * &d_inv * DVector::from_column_slice(&p.e));
        // x(t) = e^{Ar t}(x0 − x_ss) + x_ss with x_ss = −Ar⁻¹ br.
        let x_ss = -ar.clone().try_inverse().expect("Ar is stable") * &br;
        let (t_end, h) = (1.0, 0.01);
        let exact = (&ar * t_end).exp() * (DVector::from_column_slice(&x0) - &x_ss) + &x_ss;

        let mut s = DaeState::new(0.0, x0.clone(), vec![0.0; ny]);
        let mut integ = Integrator::new(&p, tight(Options::default())).unwrap();
        integ.reinitialize(&p, &mut s).unwrap();
        integ.advance_to(&p, &mut s, t_end, h).unwrap();

        // Global trapezoidal error ≲ t·h²/12·max‖x'''‖, x''' = Ar³(x − x_ss); a factor 4
        // covers non-normal transient growth.
        let norm_ar = ar.abs().row_sum().max();
        let scale = (DVector::from_column_slice(&x0) - &x_ss).amax();
        let bound = 4.0 * t_end * h * h / 12.0 * norm_ar.powi(3) * scale + 1e-10;
        let err = (DVector::from_column_slice(&s.x) - &exact).amax();
        prop_assert!(err <= bound, "error {err} > bound {bound}");
        // y is consistent with x.
        let y_exact = -&d_inv * (c * DVector::from_column_slice(&s.x) + DVector::from_column_slice(&p.e));
        prop_assert!((DVector::from_column_slice(&s.y) - y_exact).amax() < 1e-9);
    }
}
