//! What every synchronous machine model shares: the case and power-flow input
//! [`MachineInput`], the swing equation ([`SwingForm`], [`swing`]), the saturation curves
//! ([`QuadSat`], [`ExpSat`], [`MachineSat`]), the stator and Norton interface ([`stator`]),
//! the optional machine outputs, and the forward-mode dual number ([`Dual`], [`Scalar`]) used
//! for exact local Jacobians. GENROU, GENROE, GENSAL, GENSAE, GENCLS and REGCA1 build on it.
// `!(a > b)` on purpose: it also rejects NaN parameters.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use std::f64::consts::{FRAC_PI_2, PI};
use std::ops::{Add, Div, Mul, Neg, Sub};

use num_complex::Complex64;

use crate::case::Case;
use crate::dynamics::device::{
    bus_vi, bus_vr, InitError, InitVars, MachineLinks, MachineOutputs, ParamError, Placement,
    Ports, Var,
};

/// Form of the swing equation.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum SwingForm {
    /// PSS/E: `2H·dω/dt = (Pm − D·Δω)/ω − Te` (Pm is a power, converted to torque by ÷ω;
    /// D acts on power). OpenIPSL and STEPS use this form.
    #[default]
    Psse,
    /// ANDES: `2H·dω/dt = Pm − Te − D·Δω` (the governor output is used as a torque).
    Torque,
}

/// What a machine needs from the case and the power flow besides its DYR parameters.
#[derive(Debug, Clone, PartialEq)]
pub struct MachineInput {
    /// Index of the generator in `Case::generators`.
    pub generator: usize,
    /// Terminal bus index.
    pub bus: usize,
    /// External terminal bus number (for messages).
    pub bus_number: u32,
    /// Machine identifier.
    pub id: String,
    /// Machine base, MVA.
    pub mbase: f64,
    /// System base, MVA.
    pub sbase: f64,
    /// ZSOURCE resistance, pu on MBASE (the armature resistance Ra).
    pub r_source: f64,
    /// ZSOURCE reactance, pu on MBASE (should equal X″d; X′d for GENCLS).
    pub x_source: f64,
    /// Active output at the power-flow point, pu on the system base.
    pub p0: f64,
    /// Reactive output at the power-flow point, pu on the system base.
    pub q0: f64,
    /// Nominal frequency, Hz.
    pub f_nominal: f64,
    /// Swing-equation form.
    pub swing: SwingForm,
    /// Speed of the reference frame, pu (1 = synchronous; see `GridDae`'s frames).
    pub frame_speed: f64,
    /// Whether the machine exposes its [`MachineOutputs`] (set by the builder when a
    /// controller that reads them is attached).
    pub outputs: bool,
}

impl MachineInput {
    /// Collects the input of generator `generator` of `case`, with its power-flow output
    /// `p0 + j·q0` (pu on the system base), and the PSS/E swing form. `None` if the index is
    /// out of range.
    pub fn from_case(case: &Case, generator: usize, p0: f64, q0: f64) -> Option<Self> {
        let g = case.generators.get(generator)?;
        let bus = case.buses.get(g.bus)?;
        Some(MachineInput {
            generator,
            bus: g.bus,
            bus_number: bus.number,
            id: g.id.clone(),
            mbase: g.mbase,
            sbase: case.base_mva,
            r_source: g.r_source,
            x_source: g.x_source,
            p0,
            q0,
            f_nominal: case.freq_hz,
            swing: SwingForm::Psse,
            frame_speed: 1.0,
            outputs: false,
        })
    }

    /// The Norton admittance `1/(r + jx)` (pu on MBASE) at the terminal bus, on the system base.
    pub(crate) fn norton(&self, r: f64, x: f64) -> (usize, Complex64) {
        (
            self.bus,
            Complex64::new(r, x).inv() * (self.mbase / self.sbase),
        )
    }

    /// Base speed ωb = 2π·f_nominal, rad/s.
    pub fn omega_b(&self) -> f64 {
        2.0 * PI * self.f_nominal
    }

    /// Terminal current and voltage at the power-flow point on MBASE, or an error naming
    /// the machine. `vr`, `vi` are the bus voltage (pu).
    pub(crate) fn terminal(
        &self,
        model: &'static str,
        vr: f64,
        vi: f64,
    ) -> Result<(Complex64, Complex64), InitError> {
        if !(self.mbase > 0.0 && self.sbase > 0.0) {
            return Err(self.init_error(model, "MBASE and SBASE must be > 0".into()));
        }
        let v = Complex64::new(vr, vi);
        if !(v.norm() > 1e-6) {
            return Err(self.init_error(model, format!("terminal voltage {} pu", v.norm())));
        }
        let s = Complex64::new(self.p0, self.q0) * (self.sbase / self.mbase);
        Ok((v, (s / v).conj()))
    }

    pub(crate) fn init_error(&self, model: &'static str, message: String) -> InitError {
        InitError {
            model,
            bus: self.bus_number,
            id: self.id.clone(),
            message,
        }
    }

    /// Machine links for own variables placed at `place` (δ, ω first; Efd, Pm first in y,
    /// then the outputs `Pe, Ir, Ii, XadIfd, Vs` when exposed).
    pub(crate) fn links(&self, place: Placement) -> MachineLinks {
        let y = |k| Var::Y(place.y0 + k);
        MachineLinks {
            generator: self.generator,
            bus: self.bus,
            bus_number: self.bus_number,
            delta: Var::X(place.x0),
            omega: Var::X(place.x0 + 1),
            efd: Var::Y(place.y0),
            pm: Var::Y(place.y0 + 1),
            mbase: self.mbase,
            outputs: self.outputs.then(|| MachineOutputs {
                pe: y(2),
                ir: y(3),
                ii: y(4),
                xadifd: y(5),
                vs: y(6),
            }),
        }
    }

    /// Names of the own algebraic variables.
    pub(crate) fn algeb_names(&self) -> &'static [&'static str] {
        if self.outputs {
            &MACHINE_ALGEBS_OUT
        } else {
            &MACHINE_ALGEBS_OUT[..2]
        }
    }

    /// Ports of a machine with `n_states` own states and its own algebraics (Efd, Pm and,
    /// when exposed, the outputs).
    pub(crate) fn ports(&self, n_states: usize, place: Placement) -> Ports {
        let n_alg = self.algeb_names().len();
        let own: Vec<Var> = (0..n_states)
            .map(|i| Var::X(place.x0 + i))
            .chain((0..n_alg).map(|k| Var::Y(place.y0 + k)))
            .collect();
        let bus = [bus_vr(self.bus), bus_vi(self.bus)];
        let mut inputs = own.clone();
        inputs.extend(bus);
        let mut outputs = own;
        outputs.extend(bus);
        Ports { inputs, outputs }
    }
}

/// Own algebraic variables of a machine: Efd, Pm, then the optional outputs.
const MACHINE_ALGEBS_OUT: [&str; 7] = ["efd", "pm", "pe", "itr", "iti", "xadifd", "vs"];

/// Number of optional output variables.
pub(crate) const N_OUTPUTS: usize = 5;

/// Quantities a machine residual computes that its optional outputs report.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Extra<T> {
    /// d-axis terminal current, rotor frame, MBASE.
    pub id: T,
    /// q-axis terminal current, rotor frame, MBASE.
    pub iq: T,
    /// Field current XadIfd, pu.
    pub xadifd: T,
}

/// Residual of a machine with exposed outputs, over local inputs
/// `[states(ns), Efd, Pm, Pe, Ir, Ii, XadIfd, Vs, Vr, Vi]` (`NE = N + 5`), built from the
/// machine's core residual over `[states(ns), Efd, Pm, Vr, Vi]` (`N = ns + 4`). The output
/// rows are `0 = calc − var` (and `0 = −Vs`, to which a PSS adds its signal).
pub(crate) fn residual_with_outputs<T: Scalar, const N: usize, const NE: usize>(
    z: &[T; NE],
    out: &mut [T; NE],
    core: impl Fn(&[T; N], &mut [T; N]) -> Extra<T>,
) {
    debug_assert_eq!(NE, N + N_OUTPUTS);
    let ns = N - 4;
    let a = ns + 2; // first output
    let mut zc = [T::c(0.0); N];
    zc[..a].copy_from_slice(&z[..a]);
    zc[a] = z[NE - 2];
    zc[a + 1] = z[NE - 1];
    let mut oc = [T::c(0.0); N];
    let e = core(&zc, &mut oc);
    out[..a].copy_from_slice(&oc[..a]);
    let (delta, vr, vi) = (z[0], zc[a], zc[a + 1]);
    let (s, c) = (delta.sin(), delta.cos());
    let ir = e.id * s + e.iq * c;
    let ii = e.iq * s - e.id * c;
    out[a] = vr * ir + vi * ii - z[a];
    out[a + 1] = ir - z[a + 1];
    out[a + 2] = ii - z[a + 2];
    out[a + 3] = e.xadifd - z[a + 3];
    out[a + 4] = -z[a + 4];
    out[NE - 2] = oc[a];
    out[NE - 1] = oc[a + 1];
}

impl MachineInput {
    /// Writes the initial outputs (terminal current `i` on MBASE, field current `xadifd`)
    /// when exposed.
    pub(crate) fn init_outputs(
        &self,
        vars: &mut InitVars<'_>,
        place: Placement,
        v: Complex64,
        i: Complex64,
        xadifd: f64,
    ) {
        if let Some(o) = self.links(place).outputs {
            vars.set(o.pe, (v * i.conj()).re);
            vars.set(o.ir, i.re);
            vars.set(o.ii, i.im);
            vars.set(o.xadifd, xadifd);
            vars.set(o.vs, 0.0);
        }
    }
}

/// Speed derivative dω/dt from the swing equation (`pm`, `te` pu on MBASE).
pub(crate) fn swing<T: Scalar>(form: SwingForm, h: f64, d: f64, omega: T, pm: T, te: T) -> T {
    let dw = omega - 1.0;
    let acc = match form {
        SwingForm::Psse => (pm - dw * d) / omega - te,
        SwingForm::Torque => pm - te - dw * d,
    };
    acc / (2.0 * h)
}

/// PSS/E quadratic saturation `Se(x) = B·(x − A)²/x` for `x > A`, else 0, fitted through
/// `(1.0, S(1.0))` and `(1.2, S(1.2))`. `S(1.0) = 0` switches it off (PSS/E behaviour, see
/// notes §0).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct QuadSat {
    /// Threshold A, pu.
    pub a: f64,
    /// Gain B, 1/pu.
    pub b: f64,
}

impl QuadSat {
    /// Fits the curve; `s10_field`, `s12_field` name the fields in errors.
    pub fn fit(
        s10: f64,
        s12: f64,
        s10_field: &'static str,
        s12_field: &'static str,
    ) -> Result<Self, ParamError> {
        if s10 < 0.0 || !s10.is_finite() {
            return Err(perr(s10_field, "must be ≥ 0"));
        }
        if s10 == 0.0 {
            return Ok(QuadSat::default());
        }
        if !(s12 > s10) {
            return Err(perr(s12_field, "must be > S(1.0) when S(1.0) > 0"));
        }
        let (e1, e2) = (1.0, 1.2);
        let ratio = (s10 * e1 / (s12 * e2)).sqrt();
        let a = (ratio * e2 - e1) / (ratio - 1.0);
        let b = s10 * e1 / (e1 - a).powi(2);
        Ok(QuadSat { a, b })
    }

    /// Whether saturation is active.
    pub fn is_on(&self) -> bool {
        self.b > 0.0
    }

    /// Saturation factor `Se(x)` (so that `x·Se(x) = B·(x − A)²`).
    pub fn se<T: Scalar>(&self, x: T) -> T {
        let xv = x.val();
        if self.b == 0.0 || xv <= self.a || xv <= 1e-9 {
            T::c(0.0)
        } else {
            let dx = x - self.a;
            dx * dx * self.b / x
        }
    }
}

/// PSS/E exponential saturation (GENROE, GENSAE): `Se(x) = B·x^A` with `B = S(1.0)` and
/// `A = ln(S(1.2)/S(1.0))/ln 1.2`, so that `Se(1.0) = S(1.0)` and `Se(1.2) = S(1.2)` (OpenIPSL
/// `SE_exp`, PSID `RoundRotorExponential`). `S(1.0) = 0` switches it off, as for [`QuadSat`].
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ExpSat {
    /// Exponent A.
    pub a: f64,
    /// Gain B = S(1.0).
    pub b: f64,
}

impl ExpSat {
    /// Fits the curve; `s10_field`, `s12_field` name the fields in errors.
    pub fn fit(
        s10: f64,
        s12: f64,
        s10_field: &'static str,
        s12_field: &'static str,
    ) -> Result<Self, ParamError> {
        if s10 < 0.0 || !s10.is_finite() {
            return Err(perr(s10_field, "must be ≥ 0"));
        }
        if s10 == 0.0 {
            return Ok(ExpSat::default());
        }
        if !(s12 > 0.0 && s12.is_finite()) {
            return Err(perr(s12_field, "must be > 0 when S(1.0) > 0"));
        }
        Ok(ExpSat {
            a: (s12 / s10).ln() / 1.2f64.ln(),
            b: s10,
        })
    }

    /// Whether saturation is active.
    pub fn is_on(&self) -> bool {
        self.b > 0.0
    }

    /// Saturation factor `Se(x) = B·x^A` (0 for `x ≤ 0`), with its derivative.
    pub fn se<T: Scalar>(&self, x: T) -> T {
        let xv = x.val();
        if self.b == 0.0 || xv <= 1e-9 {
            return T::c(0.0);
        }
        let v = self.b * xv.powf(self.a);
        T::c(v) + (x - xv) * (self.a * v / xv)
    }
}

/// The saturation curve of a machine: PSS/E's quadratic (GENROU, GENSAL) or exponential
/// (GENROE, GENSAE) form.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum MachineSat {
    /// `Se(x) = B·(x − A)²/x`.
    Quadratic(QuadSat),
    /// `Se(x) = B·x^A`.
    Exponential(ExpSat),
}

impl Default for MachineSat {
    fn default() -> Self {
        MachineSat::Quadratic(QuadSat::default())
    }
}

impl MachineSat {
    /// Whether saturation is active.
    pub fn is_on(&self) -> bool {
        match self {
            MachineSat::Quadratic(s) => s.is_on(),
            MachineSat::Exponential(s) => s.is_on(),
        }
    }
    /// Saturation factor `Se(x)`.
    pub fn se<T: Scalar>(&self, x: T) -> T {
        match self {
            MachineSat::Quadratic(s) => s.se(x),
            MachineSat::Exponential(s) => s.se(x),
        }
    }
}

/// Warnings for rotor data PSS/E runs as given although they are unusual: a sub-transient
/// open-circuit time constant not below the transient one (`T″ ≥ T′`, e.g. 999 s for "no
/// damper") and `X′ = X″` (no sub-transient dynamics on that axis). `axes` holds
/// `(axis, T′, T″, X′)` per axis, `x_pp` is X″.
pub(crate) fn rotor_notes(who: &str, axes: &[(&str, f64, f64, f64)], x_pp: f64) -> Vec<String> {
    let mut notes = Vec::new();
    for &(axis, tp, tpp, xp) in axes {
        if tpp >= tp {
            notes.push(format!(
                "{who}: T''{axis}o = {tpp} ≥ T'{axis}o = {tp}: run as given (PSS/E accepts it; \
                 the damper circuit is then slower than the field circuit)"
            ));
        }
        if xp == x_pp {
            notes.push(format!(
                "{who}: X'{axis} = X''{axis} = {x_pp}: no {axis}-axis sub-transient dynamics \
                 (the {axis}-axis damper flux no longer reaches the stator)"
            ));
        }
    }
    notes
}

/// Parameter error helper.
pub(crate) fn perr(field: &'static str, message: &str) -> ParamError {
    ParamError {
        field,
        message: message.to_string(),
    }
}

/// Checks that `value` is finite and > 0.
pub(crate) fn positive(field: &'static str, value: f64) -> Result<f64, ParamError> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(perr(field, &format!("must be > 0 (got {value})")))
    }
}

/// Checks that a DYR record has `n` CONs.
pub(crate) fn expect_len(cons: &[f64], n: usize) -> Result<(), ParamError> {
    if cons.len() == n {
        Ok(())
    } else {
        Err(ParamError {
            field: "CONs",
            message: format!("expected {n} values, got {}", cons.len()),
        })
    }
}

/// Wraps an angle into (−π, π].
pub(crate) fn wrap(a: f64) -> f64 {
    let w = a.rem_euclid(2.0 * PI);
    if w > PI {
        w - 2.0 * PI
    } else {
        w
    }
}

/// Rotation into the rotor frame: `(d + j·q) = j·z·e^{−jδ}` (notes §1(c) step 3).
pub(crate) fn to_dq(z: Complex64, delta: f64) -> Complex64 {
    Complex64::i() * z * Complex64::from_polar(1.0, -delta)
}

/// Numbers the machine equations are written over: `f64` for residuals, [`Dual`] for exact
/// Jacobians.
pub trait Scalar:
    Copy
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
    + Add<f64, Output = Self>
    + Sub<f64, Output = Self>
    + Mul<f64, Output = Self>
    + Div<f64, Output = Self>
{
    /// A constant.
    fn c(v: f64) -> Self;
    /// The value part.
    fn val(self) -> f64;
    /// Square root.
    fn sqrt(self) -> Self;
    /// Sine.
    fn sin(self) -> Self;
    /// Cosine.
    fn cos(self) -> Self;
}

impl Scalar for f64 {
    fn c(v: f64) -> Self {
        v
    }
    fn val(self) -> f64 {
        self
    }
    fn sqrt(self) -> Self {
        f64::sqrt(self)
    }
    fn sin(self) -> Self {
        f64::sin(self)
    }
    fn cos(self) -> Self {
        f64::cos(self)
    }
}

/// Forward-mode dual number with `N` derivative directions.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Dual<const N: usize> {
    /// Value.
    pub v: f64,
    /// Derivatives with respect to the `N` seeded inputs.
    pub d: [f64; N],
}

impl<const N: usize> Dual<N> {
    /// The `i`-th seeded variable with value `v`.
    pub fn var(v: f64, i: usize) -> Self {
        let mut d = [0.0; N];
        d[i] = 1.0;
        Dual { v, d }
    }
    fn chain(self, v: f64, dv: f64) -> Self {
        let mut d = self.d;
        d.iter_mut().for_each(|x| *x *= dv);
        Dual { v, d }
    }
}

impl<const N: usize> Add for Dual<N> {
    type Output = Self;
    fn add(self, o: Self) -> Self {
        let mut d = self.d;
        d.iter_mut().zip(o.d).for_each(|(a, b)| *a += b);
        Dual { v: self.v + o.v, d }
    }
}
impl<const N: usize> Sub for Dual<N> {
    type Output = Self;
    fn sub(self, o: Self) -> Self {
        let mut d = self.d;
        d.iter_mut().zip(o.d).for_each(|(a, b)| *a -= b);
        Dual { v: self.v - o.v, d }
    }
}
#[allow(clippy::suspicious_arithmetic_impl)] // product rule
impl<const N: usize> Mul for Dual<N> {
    type Output = Self;
    fn mul(self, o: Self) -> Self {
        let mut d = self.d;
        d.iter_mut()
            .zip(o.d)
            .for_each(|(a, b)| *a = *a * o.v + self.v * b);
        Dual { v: self.v * o.v, d }
    }
}
impl<const N: usize> Div for Dual<N> {
    type Output = Self;
    fn div(self, o: Self) -> Self {
        let inv = 1.0 / o.v;
        let v = self.v * inv;
        let mut d = self.d;
        d.iter_mut()
            .zip(o.d)
            .for_each(|(a, b)| *a = (*a - v * b) * inv);
        Dual { v, d }
    }
}
impl<const N: usize> Neg for Dual<N> {
    type Output = Self;
    fn neg(self) -> Self {
        self.chain(-self.v, -1.0)
    }
}
impl<const N: usize> Add<f64> for Dual<N> {
    type Output = Self;
    fn add(self, o: f64) -> Self {
        Dual {
            v: self.v + o,
            d: self.d,
        }
    }
}
impl<const N: usize> Sub<f64> for Dual<N> {
    type Output = Self;
    fn sub(self, o: f64) -> Self {
        Dual {
            v: self.v - o,
            d: self.d,
        }
    }
}
impl<const N: usize> Mul<f64> for Dual<N> {
    type Output = Self;
    fn mul(self, o: f64) -> Self {
        self.chain(self.v * o, o)
    }
}
impl<const N: usize> Div<f64> for Dual<N> {
    type Output = Self;
    fn div(self, o: f64) -> Self {
        self.chain(self.v / o, 1.0 / o)
    }
}

impl<const N: usize> Scalar for Dual<N> {
    fn c(v: f64) -> Self {
        Dual { v, d: [0.0; N] }
    }
    fn val(self) -> f64 {
        self.v
    }
    fn sqrt(self) -> Self {
        let s = self.v.sqrt();
        self.chain(s, 0.5 / s)
    }
    fn sin(self) -> Self {
        self.chain(self.v.sin(), self.v.cos())
    }
    fn cos(self) -> Self {
        self.chain(self.v.cos(), -self.v.sin())
    }
}

/// Evaluates a local residual over fixed-size arrays from the slices the grid passes.
pub(crate) fn eval_fixed<const N: usize>(
    inputs: &[f64],
    outputs: &mut [f64],
    residual: impl Fn(&[f64; N], &mut [f64; N]),
) {
    let mut z = [0.0; N];
    z.copy_from_slice(&inputs[..N]);
    let mut out = [0.0; N];
    residual(&z, &mut out);
    outputs[..N].copy_from_slice(&out);
}

/// Exact local Jacobian of a residual written over [`Scalar`]: seeds `N` duals, evaluates
/// once, writes row-major `N × N`.
pub(crate) fn dual_jacobian<const N: usize>(
    inputs: &[f64],
    jac: &mut [f64],
    eval: impl Fn(&[Dual<N>; N], &mut [Dual<N>; N]),
) {
    let z: [Dual<N>; N] = std::array::from_fn(|i| Dual::var(inputs[i], i));
    let mut out = [Dual::<N>::c(0.0); N];
    eval(&z, &mut out);
    for (i, row) in out.iter().enumerate() {
        jac[i * N..(i + 1) * N].copy_from_slice(&row.d);
    }
}

/// Stator of a machine with sub-transient voltage `E″ = ψ″q + j·ψ″d` (rotor frame) behind
/// `Ra + jX″`, at rotor angle δ and bus voltage `vr + j·vi` (notes §1(b)). Returns
/// `(Id, Iq, Re I_N, Im I_N)`: terminal current on MBASE in the rotor frame and the Norton
/// current `E″/(Ra + jX″)` (network frame, MBASE) — the caller scales it to the system base.
pub(crate) fn stator<T: Scalar>(
    ra: f64,
    x: f64,
    delta: T,
    psidpp: T,
    psiqpp: T,
    vr: T,
    vi: T,
) -> (T, T, T, T) {
    let (s, c) = (delta.sin(), delta.cos());
    // V rotated into the rotor frame: (vd + j·vq) = V·e^{−j(δ − π/2)} = V·(sin δ + j·cos δ).
    let vd = vr * s - vi * c;
    let vq = vr * c + vi * s;
    let z2 = ra * ra + x * x;
    let (nr, ni) = (psiqpp - vd, psidpp - vq);
    let id = (nr * ra + ni * x) / z2;
    let iq = (ni * ra - nr * x) / z2;
    // E″ in the network frame: (ψ″q + j·ψ″d)·e^{j(δ − π/2)} = (ψ″q + j·ψ″d)·(sin δ − j·cos δ).
    let er = psiqpp * s + psidpp * c;
    let ei = psidpp * s - psiqpp * c;
    let inr = (er * ra + ei * x) / z2;
    let ini = (ei * ra - er * x) / z2;
    (id, iq, inr, ini)
}

/// Rotor angle of a machine whose q-axis steady state is `ψ″q·(1 + sq) = (Xq − X″)·Iq`
/// (`sq = γqd·Se0` for GENROU/GENROE/GENSAE, notes §1(c) step 2), from the terminal voltage
/// `v`, current `i` and `E″ = V + (Ra + jX″)·I` (MBASE). The atan branch is chosen so that
/// ψ″d > 0, checked against STEPS's rule (within 90° of arg(V + (Ra + jXq)·I)).
pub(crate) fn rotor_angle(
    v: Complex64,
    i: Complex64,
    e_pp: Complex64,
    sq: f64,
    x_pp: f64,
    xq: f64,
    ra: f64,
) -> f64 {
    let a = e_pp.norm() * (1.0 + sq);
    let b = i.norm() * (x_pp - xq);
    let phi = e_pp.arg() - i.arg();
    let (num, den) = (b * phi.cos(), b * phi.sin() - a);
    // atan(num/den) without dividing by a zero den: the principal branch.
    let u = if den == 0.0 {
        FRAC_PI_2.copysign(num)
    } else {
        (num / den).atan()
    };
    let mut delta = e_pp.arg() + u;
    let eq = v + Complex64::new(ra, xq) * i;
    if wrap(delta - eq.arg()).abs() > FRAC_PI_2 {
        delta += PI;
    }
    wrap(delta)
}
