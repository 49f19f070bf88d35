//! Dynamic device models, one per file.
pub mod blocks;
pub mod genrou;
pub mod ieeet1;
pub mod ieeex1;
pub mod sexs;
pub mod tgov1;
pub mod gencls;
pub mod gensal;
pub mod load;
pub mod ieeeg1;
pub mod ieeeg2;
#[cfg(test)]
mod jacobian_check;
