//! Numerical verification (placeholder being written).
