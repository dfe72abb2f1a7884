//! The crate's error type.

use core::fmt;

/// Why a parameter or an input was rejected.
///
/// Every variant names the argument and the offending value, so the
/// [`Display`](fmt::Display) text can be shown to a user as it is.
///
/// ```
/// use shading::{Error, Phong};
/// let err = Phong::<f32>::new(0.5, 0.5, f32::NAN).unwrap_err();
/// assert!(matches!(err, Error::InvalidParameter { name: "shininess", .. }));
/// assert_eq!(err.to_string(), "invalid parameter `shininess` = NaN: must be finite and ≥ 0");
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub enum Error {
    /// A parameter is NaN, infinite, or outside its range.
    InvalidParameter {
        /// The parameter's name, as in the constructor's signature.
        name: &'static str,
        /// The value given (widened to `f64` exactly; NaN for NaN).
        value: f64,
        /// What the parameter must satisfy.
        requirement: &'static str,
    },
    /// `k_d + g·k_s > 1` with [`EnergyPolicy::Reject`](crate::EnergyPolicy::Reject):
    /// the BRDF would reflect more energy than it receives.
    EnergyGain {
        /// The diffuse coefficient given.
        k_d: f64,
        /// The specular coefficient given.
        k_s: f64,
        /// The largest directional albedo the parameters reach, `k_d + g·k_s`.
        albedo: f64,
    },
    /// The requested SIMD backend is not supported by this CPU, OS or target.
    BackendUnavailable {
        /// The backend's name ([`Backend::name`](crate::simd::Backend::name)).
        backend: &'static str,
    },
    /// Two slices that must have the same length do not.
    LengthMismatch {
        /// The argument whose length differs.
        name: &'static str,
        /// Its length.
        len: usize,
        /// The length of the batch (the first output slice).
        expected: usize,
    },
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Self::InvalidParameter {
                name,
                value,
                requirement,
            } => write!(f, "invalid parameter `{name}` = {value}: {requirement}"),
            Self::EnergyGain { k_d, k_s, albedo } => write!(
                f,
                "parameters `k_d` = {k_d}, `k_s` = {k_s} gain energy: the directional albedo reaches {albedo} > 1"
            ),
            Self::BackendUnavailable { backend } => write!(
                f,
                "backend `{backend}` is not supported by this CPU, OS or target"
            ),
            Self::LengthMismatch {
                name,
                len,
                expected,
            } => write!(
                f,
                "slice `{name}` has length {len}, but the batch has length {expected}"
            ),
        }
    }
}

impl core::error::Error for Error {}

/// Checks that `value` is finite and `≥ 0`.
#[inline]
pub(crate) fn non_negative<T: crate::Real>(name: &'static str, value: T) -> Result<T, Error> {
    if value.is_finite() && value >= T::ZERO {
        Ok(value)
    } else {
        Err(Error::InvalidParameter {
            name,
            value: value.to_f64(),
            requirement: "must be finite and ≥ 0",
        })
    }
}
