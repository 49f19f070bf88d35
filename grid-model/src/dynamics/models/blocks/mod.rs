//! Reusable pieces of controller models (ANDES-style blocks): first-order lag, lead-lag,
//! washout, the PSS/E quadratic exciter saturation fit, the rectifier characteristic FEX, parameter validation and the
//! layout of optional states (a block whose time constant is zero is bypassed and owns no
//! state).

pub mod ac_exciter;
pub mod dc_exciter;
pub mod dual;
pub mod exciter_io;
mod layout;
mod linear;
mod ports;
mod rectifier;
mod saturation;
pub mod st1_init;
mod validate;

pub use ac_exciter::{AcExciter, AcExciterData, Regulator};
pub use dc_exciter::{DcExciter, DcExciterData};
pub use exciter_io::widen;
pub use layout::StateLayout;
pub use linear::{clamp, lag_rate, lead_lag_out, washout_out};
pub use ports::{exciter_ports, governor_ports, init_error};
pub use rectifier::{fex, fex_and_slope, rectifier_load};
pub use saturation::QuadSat;
pub use validate::{expect_len, finite, non_negative, positive};

/// Implements [`crate::dynamics::Device`] for a model that wraps a controller core
/// (`self.core`, with the same methods); `$notes` names the core's method that returns its
/// build notes.
macro_rules! device_via_core {
    ($ty:ty, $notes:ident) => {
        impl $crate::dynamics::device::Device for $ty {
            fn model(&self) -> &'static str {
                self.core.model()
            }
            fn state_names(&self) -> &'static [&'static str] {
                self.core.state_names()
            }
            fn ports(&self) -> &$crate::dynamics::device::Ports {
                self.core.ports()
            }
            fn eval(&self, _t: f64, inputs: &[f64], outputs: &mut [f64]) {
                self.core.eval(inputs, outputs);
            }
            fn jacobian(&self, _t: f64, inputs: &[f64], jac: &mut [f64]) {
                self.core.jacobian(inputs, jac);
            }
            fn limits(&self) -> &[$crate::dynamics::device::LocalLimit] {
                self.core.limits()
            }
            fn warnings(&self) -> &[String] {
                self.core.$notes()
            }
            fn init(
                &mut self,
                vars: &mut $crate::dynamics::device::InitVars<'_>,
            ) -> Result<(), $crate::dynamics::device::InitError> {
                self.core.init(vars)
            }
        }
    };
}
pub(crate) use device_via_core;

/// The `Device` impl of a model whose struct holds `layout` (a [`StateLayout`] over the
/// module's `SLOT_NAMES`/`NAMES`), `ports`, `limits` and `notes`, evaluates through its
/// generic `residual` (Jacobian by dual numbers) and initialises with its own
/// `init_steady_state`.
macro_rules! device_via_residual {
    ($ty:ty, $name:literal) => {
        impl $crate::dynamics::device::Device for $ty {
            fn model(&self) -> &'static str {
                $name
            }
            fn state_names(&self) -> &'static [&'static str] {
                self.layout.names(&SLOT_NAMES, &NAMES)
            }
            fn ports(&self) -> &$crate::dynamics::device::Ports {
                &self.ports
            }
            fn limits(&self) -> &[$crate::dynamics::device::LocalLimit] {
                &self.limits
            }
            fn warnings(&self) -> &[String] {
                &self.notes
            }
            fn eval(&self, _t: f64, inputs: &[f64], outputs: &mut [f64]) {
                self.residual(inputs, outputs);
            }
            fn jacobian(&self, _t: f64, inputs: &[f64], jac: &mut [f64]) {
                let n_out = self.ports.outputs.len();
                $crate::dynamics::models::blocks::dual::dual_jacobian(
                    inputs,
                    n_out,
                    jac,
                    |z, out| self.residual(z, out),
                );
            }
            fn init(
                &mut self,
                vars: &mut $crate::dynamics::device::InitVars<'_>,
            ) -> Result<(), $crate::dynamics::device::InitError> {
                self.init_steady_state(vars)
            }
        }
    };
}
pub(crate) use device_via_residual;

/// The constructor and accessors of an AC exciter that wraps [`AcExciter`] (`$name` its DYR
/// name; the calling module's `Params` must have `data()`).
macro_rules! ac_exciter_wrapper {
    ($ty:ident, $name:literal) => {
        impl $ty {
            /// Builds the exciter of `machine` (GENROU/GENSAL exposing `XadIfd`), states at
            /// `place.x0..`.
            pub fn new(
                params: Params,
                machine: &$crate::dynamics::device::MachineLinks,
                place: $crate::dynamics::device::Placement,
            ) -> Result<Self, $crate::dynamics::device::ParamError> {
                Ok($ty {
                    core: $crate::dynamics::models::blocks::AcExciter::new(
                        $name,
                        params.data(),
                        machine,
                        place,
                    )?,
                })
            }
            /// Local state index of a slot (`blocks::ac_exciter::{VM, LL, VA, VE, XF}`).
            pub fn local_index(&self, slot: usize) -> Option<usize> {
                self.core.layout().get(slot)
            }
            /// Voltage reference (set by initialisation).
            pub fn vref(&self) -> f64 {
                self.core.vref()
            }
            /// Changes the voltage reference.
            pub fn set_vref(&mut self, vref: f64) {
                self.core.set_vref(vref);
            }
        }
    };
}
pub(crate) use ac_exciter_wrapper;
