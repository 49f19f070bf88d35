//! Newton–Raphson AC power flow and DC power flow.
