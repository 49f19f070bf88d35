//! Network topology (islands) and the sparse bus admittance matrix.
