//! `Serialize`/`Deserialize` for the models' parameters, the BRDFs and the
//! lights (the `serde` feature).
//!
//! Every type is written as its constructor's parameters (never its
//! derived constants, such as a BRDF's normalization) and **read back
//! through its constructor**: a file with an invalid parameter is an error
//! carrying the constructor's own [`Error`] message, never an invalid
//! model. The formats, as JSON:
//!
//! | type | fields (`?`: optional, with its default) |
//! |---|---|
//! | `Lambert` | `k_d`, `k_a?` (1) |
//! | `Phong`, `BlinnPhong` | `k_d`, `k_s`, `shininess`, `k_a?` (1) |
//! | `Light` | `direction` (`[x, y, z]`, unit), `diffuse?` (1), `specular?` (1) |
//! | `ColoredLight` | `light` (a `Light`), `color` (`[r, g, b]`) |
//! | `SurfaceColor` | `ambient`, `diffuse`, `specular` (each `[r, g, b]`) |
//! | `LambertBrdf` | `k_d`, `energy_policy?` (`"reject"`) |
//! | `ModifiedPhongBrdf` | `k_d`, `k_s`, `exponent`, `energy_policy?` (`"reject"`) |
//! | `BlinnPhongBrdf` | `k_d`, `k_s`, `exponent`, `normalization?` (`"exact"`), `energy_policy?` (`"reject"`) |
//!
//! Unknown fields are errors. A BRDF made with
//! [`EnergyPolicy::Allow`](crate::EnergyPolicy::Allow) whose albedo bound
//! exceeds 1 is written with `"energy_policy": "allow"`, so that it reads
//! back; a rescaled one is written with its rescaled coefficients. A
//! light's direction must be unit: [`Light::new`] only checks that with
//! `debug_assert!`, a file is checked always (`| |L|² − 1 | ≤ 10⁻³`, the
//! assertion's tolerance), and a failure is an
//! [`Error::InvalidParameter`] naming `direction` with its length.
//!
//! Bad input is the constructors' (see the [crate docs](crate#bad-input)):
//! the error message names the parameter. JSON has no NaN or `±∞`; a
//! number beyond the scalar type's range reads as `±∞` and is rejected as
//! such.

use serde::de::Error as _;
use serde::{Deserialize, Deserializer, Serialize, Serializer};

use crate::blinn_phong::BlinnPhong;
use crate::brdf::{
    BlinnPhongBrdf, BlinnPhongNormalization, Brdf, EnergyPolicy, LambertBrdf, ModifiedPhongBrdf,
};
use crate::error::Error;
use crate::lambert::Lambert;
use crate::light::{ColoredLight, Light, SurfaceColor};
use crate::model::ShadingModel;
use crate::phong::Phong;
use crate::real::Real;
use crate::vector::Vector3;

/// The default of `k_a` and of a light's powers.
fn one<T: Real>() -> T {
    T::ONE
}

// --- Lambert ----------------------------------------------------------------

#[derive(Serialize, Deserialize)]
#[serde(rename = "Lambert", deny_unknown_fields)]
#[serde(bound(deserialize = "T: Real + Deserialize<'de>"))]
struct LambertParams<T> {
    k_d: T,
    #[serde(default = "one")]
    k_a: T,
}

#[cfg_attr(docsrs, doc(cfg(feature = "serde")))]
impl<T: Real + Serialize> Serialize for Lambert<T> {
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        LambertParams {
            k_d: self.k_d(),
            k_a: self.ambient_coefficient(),
        }
        .serialize(serializer)
    }
}

/// Fields `k_d`, `k_a` (optional, 1), validated by [`Lambert::new`] and
/// [`Lambert::with_ambient`]: an invalid value is an error with their message.
#[cfg_attr(docsrs, doc(cfg(feature = "serde")))]
impl<'de, T: Real + Deserialize<'de>> Deserialize<'de> for Lambert<T> {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        let p = LambertParams::<T>::deserialize(deserializer)?;
        Lambert::new(p.k_d)
            .and_then(|m| m.with_ambient(p.k_a))
            .map_err(D::Error::custom)
    }
}

// --- Phong, Blinn-Phong -----------------------------------------------------

macro_rules! glossy_serde {
    ($model:ident, $params:ident, $name:literal) => {
        #[derive(Serialize, Deserialize)]
        #[serde(rename = $name, deny_unknown_fields)]
        #[serde(bound(deserialize = "T: Real + Deserialize<'de>"))]
        struct $params<T> {
            k_d: T,
            k_s: T,
            shininess: T,
            #[serde(default = "one")]
            k_a: T,
        }

        #[cfg_attr(docsrs, doc(cfg(feature = "serde")))]
        impl<T: Real + Serialize> Serialize for $model<T> {
            fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
                $params {
                    k_d: self.k_d(),
                    k_s: self.k_s(),
                    shininess: self.shininess(),
                    k_a: self.ambient_coefficient(),
                }
                .serialize(serializer)
            }
        }

        /// Fields `k_d`, `k_s`, `shininess`, `k_a` (optional, 1), validated by the
        /// constructors: an invalid value is an error with their message.
        #[cfg_attr(docsrs, doc(cfg(feature = "serde")))]
        impl<'de, T: Real + Deserialize<'de>> Deserialize<'de> for $model<T> {
            fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
                let p = $params::<T>::deserialize(deserializer)?;
                $model::new(p.k_d, p.k_s, p.shininess)
                    .and_then(|m| m.with_ambient(p.k_a))
                    .map_err(D::Error::custom)
            }
        }
    };
}

glossy_serde!(Phong, PhongParams, "Phong");
glossy_serde!(BlinnPhong, BlinnPhongParams, "BlinnPhong");

// --- Lights and colours -----------------------------------------------------

#[derive(Serialize, Deserialize)]
#[serde(rename = "Light", deny_unknown_fields)]
#[serde(bound(deserialize = "T: Real + Deserialize<'de>"))]
struct LightParams<T> {
    direction: [T; 3],
    #[serde(default = "one")]
    diffuse: T,
    #[serde(default = "one")]
    specular: T,
}

/// The tolerance of the unit check, as `debug_assert_unit`'s.
const UNIT_TOLERANCE: f64 = 1e-3;

/// `direction` as a vector if it is unit, else the error naming it.
fn unit_direction<T: Real>(direction: [T; 3]) -> Result<T::Vec3, Error> {
    let [x, y, z] = direction;
    let v = <T::Vec3 as Vector3>::new(x, y, z);
    let len2 = v.dot(v).to_f64();
    if len2.is_finite() && (len2 - 1.0).abs() <= UNIT_TOLERANCE {
        Ok(v)
    } else {
        Err(Error::InvalidParameter {
            name: "direction",
            value: <f64 as Real>::sqrt_real(len2),
            requirement: "must be a unit vector (its length is given)",
        })
    }
}

#[cfg_attr(docsrs, doc(cfg(feature = "serde")))]
impl<T: Real + Serialize> Serialize for Light<T> {
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        LightParams {
            direction: self.direction().to_array(),
            diffuse: self.diffuse(),
            specular: self.specular(),
        }
        .serialize(serializer)
    }
}

/// Fields `direction` (`[x, y, z]`), `diffuse` and `specular` (optional,
/// 1), validated by [`Light::with_powers`]; the direction must be unit
/// (`| |L|² − 1 | ≤ 10⁻³`, checked always, not only in debug builds), else
/// the error names `direction` with its length.
#[cfg_attr(docsrs, doc(cfg(feature = "serde")))]
impl<'de, T: Real + Deserialize<'de>> Deserialize<'de> for Light<T> {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        let p = LightParams::<T>::deserialize(deserializer)?;
        unit_direction::<T>(p.direction)
            .and_then(|direction| Light::with_powers(direction, p.diffuse, p.specular))
            .map_err(D::Error::custom)
    }
}

#[derive(Serialize, Deserialize)]
#[serde(rename = "ColoredLight", deny_unknown_fields)]
#[serde(bound(
    serialize = "T: Real + Serialize",
    deserialize = "T: Real + Deserialize<'de>"
))]
struct ColoredLightParams<T: Real> {
    light: Light<T>,
    color: [T; 3],
}

#[cfg_attr(docsrs, doc(cfg(feature = "serde")))]
impl<T: Real + Serialize> Serialize for ColoredLight<T> {
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        ColoredLightParams {
            light: self.light,
            color: self.color.to_array(),
        }
        .serialize(serializer)
    }
}

/// Fields `light` (a [`Light`], validated) and `color` (`[r, g, b]`).
#[cfg_attr(docsrs, doc(cfg(feature = "serde")))]
impl<'de, T: Real + Deserialize<'de>> Deserialize<'de> for ColoredLight<T> {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        let p = ColoredLightParams::<T>::deserialize(deserializer)?;
        let [r, g, b] = p.color;
        Ok(ColoredLight {
            light: p.light,
            color: <T::Vec3 as Vector3>::new(r, g, b),
        })
    }
}

#[derive(Serialize, Deserialize)]
#[serde(rename = "SurfaceColor", deny_unknown_fields)]
struct SurfaceColorParams<S> {
    ambient: [S; 3],
    diffuse: [S; 3],
    specular: [S; 3],
}

#[cfg_attr(docsrs, doc(cfg(feature = "serde")))]
impl<V: Vector3> Serialize for SurfaceColor<V>
where
    V::Scalar: Serialize,
{
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        SurfaceColorParams {
            ambient: self.ambient.to_array(),
            diffuse: self.diffuse.to_array(),
            specular: self.specular.to_array(),
        }
        .serialize(serializer)
    }
}

/// Fields `ambient`, `diffuse`, `specular`, each `[r, g, b]`.
#[cfg_attr(docsrs, doc(cfg(feature = "serde")))]
impl<'de, V: Vector3> Deserialize<'de> for SurfaceColor<V>
where
    V::Scalar: Deserialize<'de>,
{
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        let p = SurfaceColorParams::<V::Scalar>::deserialize(deserializer)?;
        let vector = |[x, y, z]: [V::Scalar; 3]| V::new(x, y, z);
        Ok(SurfaceColor {
            ambient: vector(p.ambient),
            diffuse: vector(p.diffuse),
            specular: vector(p.specular),
        })
    }
}

// --- BRDFs ------------------------------------------------------------------

/// The policy to write for a BRDF: `Allow` if it gains energy (it could
/// only have been made so), else nothing (`Reject`, the default).
fn written_policy<T: Real>(brdf: &impl Brdf<T>) -> Option<EnergyPolicy> {
    (brdf.albedo_bound() > T::ONE).then_some(EnergyPolicy::Allow)
}

#[derive(Serialize, Deserialize)]
#[serde(rename = "LambertBrdf", deny_unknown_fields)]
struct LambertBrdfParams<T> {
    k_d: T,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    energy_policy: Option<EnergyPolicy>,
}

#[cfg_attr(docsrs, doc(cfg(feature = "serde")))]
impl<T: Real + Serialize> Serialize for LambertBrdf<T> {
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        LambertBrdfParams {
            k_d: self.k_d(),
            energy_policy: written_policy(self),
        }
        .serialize(serializer)
    }
}

/// Fields `k_d` and `energy_policy` (optional, `"reject"`), through
/// [`LambertBrdf::with_policy`]: an invalid value or an energy gain under
/// `"reject"` is an error with its message.
#[cfg_attr(docsrs, doc(cfg(feature = "serde")))]
impl<'de, T: Real + Deserialize<'de>> Deserialize<'de> for LambertBrdf<T> {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        let p = LambertBrdfParams::<T>::deserialize(deserializer)?;
        LambertBrdf::with_policy(p.k_d, p.energy_policy.unwrap_or_default())
            .map_err(D::Error::custom)
    }
}

#[derive(Serialize, Deserialize)]
#[serde(rename = "ModifiedPhongBrdf", deny_unknown_fields)]
struct ModifiedPhongBrdfParams<T> {
    k_d: T,
    k_s: T,
    exponent: T,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    energy_policy: Option<EnergyPolicy>,
}

#[cfg_attr(docsrs, doc(cfg(feature = "serde")))]
impl<T: Real + Serialize> Serialize for ModifiedPhongBrdf<T> {
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        ModifiedPhongBrdfParams {
            k_d: self.k_d(),
            k_s: self.k_s(),
            exponent: self.exponent(),
            energy_policy: written_policy(self),
        }
        .serialize(serializer)
    }
}

/// Fields `k_d`, `k_s`, `exponent` and `energy_policy` (optional,
/// `"reject"`), through [`ModifiedPhongBrdf::with_policy`]: an invalid
/// value or an energy gain under `"reject"` is an error with its message.
#[cfg_attr(docsrs, doc(cfg(feature = "serde")))]
impl<'de, T: Real + Deserialize<'de>> Deserialize<'de> for ModifiedPhongBrdf<T> {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        let p = ModifiedPhongBrdfParams::<T>::deserialize(deserializer)?;
        ModifiedPhongBrdf::with_policy(
            p.k_d,
            p.k_s,
            p.exponent,
            p.energy_policy.unwrap_or_default(),
        )
        .map_err(D::Error::custom)
    }
}

#[derive(Serialize, Deserialize)]
#[serde(rename = "BlinnPhongBrdf", deny_unknown_fields)]
struct BlinnPhongBrdfParams<T> {
    k_d: T,
    k_s: T,
    exponent: T,
    #[serde(default)]
    normalization: BlinnPhongNormalization,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    energy_policy: Option<EnergyPolicy>,
}

#[cfg_attr(docsrs, doc(cfg(feature = "serde")))]
impl<T: Real + Serialize> Serialize for BlinnPhongBrdf<T> {
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        BlinnPhongBrdfParams {
            k_d: self.k_d(),
            k_s: self.k_s(),
            exponent: self.exponent(),
            normalization: self.normalization(),
            energy_policy: written_policy(self),
        }
        .serialize(serializer)
    }
}

/// Fields `k_d`, `k_s`, `exponent`, `normalization` (optional, `"exact"`)
/// and `energy_policy` (optional, `"reject"`), through
/// [`BlinnPhongBrdf::with_policy`]: an invalid value or an energy gain
/// under `"reject"` is an error with its message.
#[cfg_attr(docsrs, doc(cfg(feature = "serde")))]
impl<'de, T: Real + Deserialize<'de>> Deserialize<'de> for BlinnPhongBrdf<T> {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        let p = BlinnPhongBrdfParams::<T>::deserialize(deserializer)?;
        BlinnPhongBrdf::with_policy(
            p.k_d,
            p.k_s,
            p.exponent,
            p.normalization,
            p.energy_policy.unwrap_or_default(),
        )
        .map_err(D::Error::custom)
    }
}
