//! Shared core of the PSS/E DC exciters IEEET1, IEEEX1, ESDC1A and ESDC2A (IEEEX1 = IEEET1 +
//! a TC/TB lead-lag; ESDC1A = IEEEX1 with `Efd ≥ 0`; ESDC2A = ESDC1A with `VR` limits scaled
//! by the terminal voltage). Equations, zero rules and initialisation follow psse-models.md
//! §4–5 (OpenIPSL `IEEET1.mo`, `IEEEX1.mo`, `ESDC1A.mo`, `ESDC2A.mo`,
//! `calculate_dc_exciter_params.mo`). When the machine exposes its outputs, the stabilizer
//! signal `Vs` enters the voltage summing junction (PSS/E `VOTHSG`).

use std::sync::OnceLock;

use super::dual::dual_jacobian;
use super::exciter_io::widen;
use super::{exciter_ports, finite, init_error, non_negative, positive, QuadSat, StateLayout};
use crate::dynamics::models::genrou::Scalar;
use crate::dynamics::{
    InitError, InitVars, LocalLimit, MachineLinks, ParamError, Placement, Ports, Var,
};

/// Slot of the voltage transducer state `Vm` (present when `TR > 0`).
pub const VM: usize = 0;
/// Slot of the lead-lag state (present when `TB > 0`, IEEEX1 only).
pub const VLL: usize = 1;
/// Slot of the regulator output `VR` (present when `TA > 0`; non-windup `[VRMIN, VRMAX]`).
pub const VR: usize = 2;
/// Slot of the exciter output `Efd` (always present, `TE > 0`).
pub const EFD: usize = 3;
/// Slot of the rate-feedback state `xf` (always present, `TF > 0`).
pub const XF: usize = 4;

static SLOT_NAMES: [&str; 5] = ["vm", "vll", "vr", "efd", "xf"];
static NAMES: OnceLock<Vec<Vec<&'static str>>> = OnceLock::new();

/// Validated DC-exciter data (pu on MBASE, seconds), after the parameter-only PSS/E rule
/// for `VRMAX = 0`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DcExciterData {
    /// Transducer time constant `TR` (s); 0 bypasses.
    pub tr: f64,
    /// Regulator gain `KA` (pu), `> 0`.
    pub ka: f64,
    /// Regulator time constant `TA` (s); 0 makes the regulator a clamped gain.
    pub ta: f64,
    /// Lead-lag lag time constant `TB` (s); 0 bypasses the lead-lag.
    pub tb: f64,
    /// Lead-lag lead time constant `TC` (s).
    pub tc: f64,
    /// Regulator upper limit `VRMAX` (pu), computed when entered as 0.
    pub vrmax: f64,
    /// Regulator lower limit `VRMIN` (pu), `−VRMAX` when `VRMAX` was computed.
    pub vrmin: f64,
    /// Exciter self-excitation constant `KE` (pu); 0 means "computed at initialisation".
    pub ke: f64,
    /// Exciter time constant `TE` (s), `> 0`.
    pub te: f64,
    /// Rate-feedback gain `KF` (pu).
    pub kf: f64,
    /// Rate-feedback time constant `TF` (s), `> 0`.
    pub tf: f64,
    /// Quadratic exciter saturation fitted through `(E1, SE(E1))`, `(E2, SE(E2))`.
    pub sat: QuadSat,
    /// `E2` (pu), used by the `VRMAX = 0` rule.
    pub e2: f64,
    /// Whether `VRMAX` was entered as 0 and computed.
    pub vrmax_computed: bool,
    /// Non-windup lower limit `Efd ≥ 0` on the exciter state (ESDC1A, ESDC2A).
    pub efd_floor: bool,
    /// `VR` limits are `Et·VRMIN`, `Et·VRMAX` with `Et` the terminal voltage (ESDC2A).
    pub vt_scaled_limits: bool,
}

impl DcExciterData {
    /// Parses the 16 CONs of the IEEE DC1-type layout shared by IEEEX1, ESDC1A and ESDC2A —
    /// `TR KA TA TB TC VRMAX VRMIN KE TE KF TF1 Switch E1 SE(E1) E2 SE(E2)` — and applies
    /// [`DcExciterData::apply_zero_rules`]. `Switch` (unused by PSS/E) is not kept.
    pub fn from_dc1_cons(model: &'static str, c: &[f64]) -> Result<DcExciterData, ParamError> {
        super::expect_len(model, c, 16)?;
        let sat = QuadSat::fit(["E1", "SE(E1)", "E2", "SE(E2)"], c[12], c[13], c[14], c[15])?;
        DcExciterData {
            tr: non_negative("TR", c[0])?,
            ka: positive("KA", c[1])?,
            ta: non_negative("TA", c[2])?,
            tb: non_negative("TB", c[3])?,
            tc: non_negative("TC", c[4])?,
            vrmax: finite("VRMAX", c[5])?,
            vrmin: finite("VRMIN", c[6])?,
            ke: finite("KE", c[7])?,
            te: positive("TE", c[8])?,
            kf: finite("KF", c[9])?,
            tf: positive("TF1", c[10])?,
            sat,
            e2: c[14],
            vrmax_computed: false,
            efd_floor: false,
            vt_scaled_limits: false,
        }
        .apply_zero_rules()
    }

    /// Applies the PSS/E `VRMAX = 0` rule (psse-models.md §4d, OpenIPSL
    /// `calculate_dc_exciter_params`): `KE ≤ 0`: `VRMAX := SE(E2)·E2`, else
    /// `VRMAX := (KE + SE(E2))·E2`; then `VRMIN := −VRMAX`. The ×E2 on the `KE > 0` branch
    /// follows the older SmarTS-Lab code (current OpenIPSL omits it) **[verify]**.
    /// Also checks `VRMIN ≤ VRMAX`.
    pub fn apply_zero_rules(mut self) -> Result<Self, ParamError> {
        if self.vrmax == 0.0 {
            let x_se2 = self.sat.x_se(self.e2);
            self.vrmax = if self.ke <= 0.0 {
                x_se2
            } else {
                self.ke * self.e2 + x_se2
            };
            self.vrmin = -self.vrmax;
            self.vrmax_computed = true;
            if self.vrmax.is_nan() || self.vrmax <= 0.0 {
                return Err(ParamError {
                    field: "VRMAX",
                    message: format!(
                        "entered as 0 but the computed value {} is not positive (saturation off?)",
                        self.vrmax
                    ),
                });
            }
        }
        if self.vrmin > self.vrmax {
            return Err(ParamError {
                field: "VRMIN",
                message: format!("VRMIN {} exceeds VRMAX {}", self.vrmin, self.vrmax),
            });
        }
        Ok(self)
    }
}

/// A DC exciter bound to one machine.
#[derive(Debug, Clone)]
pub struct DcExciter {
    model: &'static str,
    data: DcExciterData,
    machine: MachineLinks,
    layout: StateLayout<5>,
    ports: Ports,
    limits: Vec<LocalLimit>,
    /// Local input index of `Vs`, when the machine exposes it.
    vs: Option<usize>,
    /// Effective `[VRMIN, VRMAX]` (before the `Et` scaling of ESDC2A).
    vr_lim: (f64, f64),
    notes: Vec<String>,
    ke: f64,
    vref: f64,
    efd0: f64,
}

impl DcExciter {
    /// Builds the exciter of `machine` with its states at `place.x0..`. It reads the
    /// machine's `Vs` when the machine exposes its outputs.
    pub fn new(
        model: &'static str,
        data: DcExciterData,
        machine: &MachineLinks,
        place: Placement,
    ) -> Self {
        let layout = StateLayout::new([data.tr > 0.0, data.tb > 0.0, data.ta > 0.0, true, true]);
        let mut ports = exciter_ports(layout.len(), machine, place);
        let vs = machine.outputs.map(|o| {
            ports.inputs.push(o.vs);
            ports.inputs.len() - 1
        });
        let mut dev = DcExciter {
            model,
            data,
            machine: *machine,
            layout,
            ports,
            limits: Vec::new(),
            vs,
            vr_lim: (data.vrmin, data.vrmax),
            notes: Vec::new(),
            ke: data.ke,
            vref: 0.0,
            efd0: 0.0,
        };
        dev.set_limits();
        dev
    }

    /// Non-windup limits: `VR` in the effective `[VRMIN, VRMAX]` (fixed bounds only), the
    /// `Efd ≥ 0` floor.
    fn set_limits(&mut self) {
        let (l, d) = (self.layout, &self.data);
        self.limits.clear();
        if let (Some(state), false) = (l.get(VR), d.vt_scaled_limits) {
            let (lo, hi) = self.vr_lim;
            self.limits.push(LocalLimit { state, lo, hi });
        }
        if let (Some(state), true) = (l.get(EFD), d.efd_floor) {
            self.limits.push(LocalLimit {
                state,
                lo: 0.0,
                hi: f64::INFINITY,
            });
        }
    }

    /// The data.
    pub fn data(&self) -> &DcExciterData {
        &self.data
    }
    /// State layout (slots [`VM`], [`VLL`], [`VR`], [`EFD`], [`XF`]).
    pub fn layout(&self) -> StateLayout<5> {
        self.layout
    }
    /// Effective `KE` (computed at initialisation when entered as 0).
    pub fn ke(&self) -> f64 {
        self.ke
    }
    /// Voltage reference `Vref` (pu), set by initialisation.
    pub fn vref(&self) -> f64 {
        self.vref
    }
    /// Changes the voltage reference (between runs).
    pub fn set_vref(&mut self, vref: f64) {
        self.vref = vref;
    }
    /// `Efd0` read from the machine at initialisation.
    pub fn efd0(&self) -> f64 {
        self.efd0
    }
    /// The model name.
    pub fn model(&self) -> &'static str {
        self.model
    }
    /// The ports.
    pub fn ports(&self) -> &Ports {
        &self.ports
    }
    /// The non-windup limits.
    pub fn limits(&self) -> &[LocalLimit] {
        &self.limits
    }
    /// Names of the present states.
    pub fn state_names(&self) -> &'static [&'static str] {
        self.layout.names(&SLOT_NAMES, &NAMES)
    }
    /// Notes from initialisation (widened limits).
    pub fn warnings(&self) -> &[String] {
        &self.notes
    }
    /// Local input index of the stabilizer signal `Vs`, if read.
    pub fn vs_input(&self) -> Option<usize> {
        self.vs
    }

    /// Residual: own state derivatives, then `Efd − Efd0` into the machine's `Efd` row.
    pub fn eval(&self, inputs: &[f64], outputs: &mut [f64]) {
        self.residual(inputs, outputs);
    }

    /// Exact local Jacobian of [`DcExciter::eval`] (forward-mode duals), row-major
    /// `outputs × inputs`.
    pub fn jacobian(&self, inputs: &[f64], jac: &mut [f64]) {
        let n_out = self.ports.outputs.len();
        dual_jacobian(inputs, n_out, jac, |z, out| self.residual(z, out));
    }

    /// The residual over any [`Scalar`]. With `Et`-scaled limits and `TA > 0` the limited
    /// lag is realised as `TA·dVR/dt = clamp(KA·u, lo, hi) − VR`, output `clamp(VR, lo, hi)`
    /// (the bounds move with `Et`, which the fixed-bound non-windup mechanism cannot follow;
    /// docs/models/esdc2a.md).
    fn residual<T: Scalar>(&self, z: &[T], out: &mut [T]) {
        let d = &self.data;
        let l = &self.layout;
        let n = l.len();
        let ec = magnitude(z[n], z[n + 1]);
        let vs = self.vs.map_or(T::c(0.0), |k| z[k]);
        let st = |slot| l.get(slot).map(|i| z[i]);
        let vm = st(VM).unwrap_or(ec);
        let efd = st(EFD).unwrap_or(T::c(0.0));
        let xf = st(XF).unwrap_or(T::c(0.0));
        let vf = (efd - xf) * (d.kf / d.tf);
        let err = vs - vm - vf + self.vref;
        let vll = st(VLL).map_or(err, |x| x + (err - x) * (d.tc / d.tb));
        let (vrmin, vrmax) = self.vr_lim;
        let (lo, hi) = if d.vt_scaled_limits {
            (ec * vrmin, ec * vrmax)
        } else {
            (T::c(vrmin), T::c(vrmax))
        };
        let u = vll * d.ka;
        let vr = match st(VR) {
            Some(x) if d.vt_scaled_limits => clamp_to(x, lo, hi),
            Some(x) => x,
            None => clamp_to(u, lo, hi),
        };
        if let Some(i) = l.get(VM) {
            out[i] = (ec - vm) / d.tr;
        }
        if let Some(i) = l.get(VLL) {
            out[i] = (err - z[i]) / d.tb;
        }
        if let Some(i) = l.get(VR) {
            let target = if d.vt_scaled_limits {
                clamp_to(u, lo, hi)
            } else {
                u
            };
            out[i] = (target - z[i]) / d.ta;
        }
        if let Some(i) = l.get(EFD) {
            out[i] = (vr - efd * self.ke - x_se(&d.sat, efd)) / d.te;
        }
        if let Some(i) = l.get(XF) {
            out[i] = (efd - xf) / d.tf;
        }
        out[n] = efd - self.efd0;
    }

    /// Initialisation (psse-models.md §4c): `KE` rule, `xf = Efd0`,
    /// `VR0 = (KE + SE(Efd0))·Efd0`, `Vref = Ec0 − Vs0 + VR0/KA`. A `VR0` outside
    /// `[VRMIN, VRMAX]` moves the violated limit to it, with a note (PowerWorld's rule).
    pub fn init(&mut self, vars: &mut InitVars<'_>) -> Result<(), InitError> {
        let d = self.data;
        let m = self.machine;
        let model = self.model;
        let fail = |msg: String| init_error(model, &m, msg);
        let efd0 = vars.get(m.efd);
        let ec0 = vars
            .get(crate::dynamics::bus_vr(m.bus))
            .hypot(vars.get(crate::dynamics::bus_vi(m.bus)));
        let vs0 = match (self.vs, m.outputs) {
            (Some(_), Some(o)) => vars.get(o.vs),
            _ => 0.0,
        };
        if !efd0.is_finite() || !ec0.is_finite() || !vs0.is_finite() {
            return Err(fail(format!(
                "non-finite Efd0 {efd0}, Ec0 {ec0} or Vs0 {vs0}"
            )));
        }
        if d.efd_floor && efd0 < 0.0 {
            return Err(fail(format!("Efd0 = {efd0} below the exciter's floor 0")));
        }
        // PSS/E KE = 0 rule, after VRMAX: KE := VRMAX/(10·Efd0) − SE(Efd0), so VR0 = VRMAX/10.
        let ke = if d.ke == 0.0 {
            if efd0 <= 0.0 {
                return Err(fail(format!("KE = 0 needs Efd0 > 0, got {efd0}")));
            }
            d.vrmax / (10.0 * efd0) - d.sat.se(efd0)
        } else {
            d.ke
        };
        let vr0 = ke * efd0 + d.sat.x_se(efd0);
        let scale = if d.vt_scaled_limits { ec0 } else { 1.0 };
        self.notes.clear();
        self.vr_lim = (d.vrmin, d.vrmax);
        if scale > 0.0 {
            let who = format!(
                "{} at bus {} (gen#{})",
                self.model, m.bus_number, m.generator
            );
            let names = ("VRMIN", "VRMAX");
            self.vr_lim = widen(&mut self.notes, &who, names, vr0 / scale, self.vr_lim);
        }
        let (lo, hi) = (scale * self.vr_lim.0, scale * self.vr_lim.1);
        if vr0 > hi || vr0 < lo {
            return Err(fail(format!(
                "VR0 = {vr0} outside [VRMIN, VRMAX] = [{lo}, {hi}]"
            )));
        }
        self.set_limits();
        self.ke = ke;
        self.efd0 = efd0;
        self.vref = ec0 - vs0 + vr0 / d.ka;
        let x0 = match self.ports.inputs.first() {
            Some(Var::X(i)) => *i,
            _ => return Err(fail("exciter has no states".into())),
        };
        let values = [ec0, vr0 / d.ka, vr0, efd0, efd0];
        for (slot, v) in values.iter().enumerate() {
            if let Some(i) = self.layout.get(slot) {
                vars.set(Var::X(x0 + i), *v);
            }
        }
        Ok(())
    }
}

/// `|re + j·im|`, 0 (with zero derivative) at the origin.
pub fn magnitude<T: Scalar>(re: T, im: T) -> T {
    let sq = re * re + im * im;
    if sq.val() > 0.0 {
        sq.sqrt()
    } else {
        T::c(0.0)
    }
}

/// `v` clamped to bounds that may themselves depend on the inputs (`lo ≤ hi`).
pub fn clamp_to<T: Scalar>(v: T, lo: T, hi: T) -> T {
    if v.val() > hi.val() {
        hi
    } else if v.val() < lo.val() {
        lo
    } else {
        v
    }
}

/// `x·SE(x)` of a quadratic saturation over any [`Scalar`].
pub fn x_se<T: Scalar>(sat: &QuadSat, x: T) -> T {
    if sat.b != 0.0 && x.val() > sat.a {
        let e = x - sat.a;
        e * e * sat.b
    } else {
        T::c(0.0)
    }
}
