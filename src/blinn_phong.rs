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
    /// The lobe is computed as `b^(α/2)` with `b = max(N·H, 0)² =
    /// max(N·(L+V), 0)²/|L+V|²`, from the vector `L + V` (equal to
    /// `(N·L + N·V)²/(2 + 2 L·V)` for unit vectors, without that form's
    /// cancellation near `L = −V`): one division and no square root, which
    /// in batches was most of Blinn-Phong's cost over Phong. At matched
    /// highlights Blinn-Phong's `α` is about 4 times Phong's. Evaluate it
    /// through [`ShadingModel`], whose docs give the outcome of bad inputs.
    ///
    /// Error: the specular term is within `2 + 1` ULP of `k_s·i_s·b^(α/2)`
    /// for the computed `b`, which is within `2·c⁺·4u + (4u)² + 7u·(c⁺ +
    /// 4u)²` of `(c⁺)²` (`u = 2^−24`, `c⁺ = max(N·H, 0)`; see
    /// [`crate::batch`]'s accuracy section).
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
    kernel::n_dot_h_squared,
    kernel::blinn_phong_exponent,
    shade_blinn_phong,
    // The half vector does not use `N·L`: nothing to save.
    doubled: false, kernel::n_dot_h_squared,
    lobe_nonnegative: true
);
