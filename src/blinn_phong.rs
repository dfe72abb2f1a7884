//! Blinn-Phong's glossy model: `I = k_a·I_a + k_d·i_d·max(N·L, 0) + k_s·i_s·max(N·H, 0)^α`.

use crate::glossy::glossy_model;
use crate::kernel;
#[cfg(doc)]
use crate::{Phong, ShadingModel};

glossy_model!(
    /// Blinn-Phong's model: Phong with `N·H` in place of `R·V`:
    ///
    /// `I = k_a·I_a + k_d·i_d·max(N·L, 0) + k_s·i_s·max(N·H, 0)^α`, with
    /// `H = normalize(L + V)` and the specular term `0` where `N·L ≤ 0` or
    /// `L = −V`.
    ///
    /// `N·H` is computed as `N·(L+V)/|L+V|` from the vector `L + V` (equal
    /// to `(N·L + N·V)/sqrt(2 + 2 L·V)` for unit vectors, without that
    /// form's cancellation near `L = −V`). At matched highlights
    /// Blinn-Phong's `α` is about 4 times Phong's. Evaluate it through
    /// [`ShadingModel`], whose docs give the outcome of bad inputs.
    ///
    /// Error: as [`Phong`], with `c = N·H` (≤ 5 ULP absolute).
    ///
    /// ```
    /// use shading::{BlinnPhong, Light, ShadingModel, Vec3};
    /// let blinn: BlinnPhong = BlinnPhong::new(0.5, 0.4, 40.0)?;
    /// let l = Vec3::new(0.0, 0.6, 0.8);
    /// let v = Vec3::new(0.0, -0.6, 0.8); // H = N
    /// let t = blinn.terms(0.0, Vec3::Z, v, &Light::new(l));
    /// assert!((t.specular - 0.4).abs() < 1e-5);
    /// # Ok::<(), shading::Error>(())
    /// ```
    BlinnPhong,
    kernel::n_dot_h
);
