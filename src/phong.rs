//! Phong's glossy model: `I = k_a·I_a + k_d·i_d·max(N·L, 0) + k_s·i_s·max(R·V, 0)^α`.

use crate::glossy::glossy_model;
use crate::kernel;
#[cfg(doc)]
use crate::ShadingModel;

glossy_model!(
    /// Phong's model for glossy surfaces:
    ///
    /// `I = k_a·I_a + k_d·i_d·max(N·L, 0) + k_s·i_s·max(R·V, 0)^α`, with
    /// `R = 2(N·L)N − L` and the specular term `0` where `N·L ≤ 0`.
    ///
    /// With `k_a = 1` and unit light powers this is the paper's
    /// `I = I_a + k_d(N·L) + k_s(R·V)^α i_s`. `R·V` is computed as
    /// `2(N·L)(N·V) − L·V`, which equals `R·V` for unit vectors. Evaluate
    /// it through [`ShadingModel`], whose docs give the outcome of bad
    /// inputs.
    ///
    /// Error: the specular term is within `2 + 1` ULP of
    /// `k_s·i_s·c^α` for the computed `c = R·V`; the rounding of `c`
    /// (≤ 4 ULP of 1, absolute) is amplified by `α/c` in relative terms.
    ///
    /// ```
    /// use shading::{Light, Phong, ShadingModel, Vec3};
    /// let phong: Phong = Phong::new(0.5, 0.4, 10.0)?;
    /// let l = Vec3::new(0.0, 0.6, 0.8);
    /// let v = Vec3::new(0.0, -0.6, 0.8); // the mirror direction: R = V
    /// let t = phong.terms(0.0, Vec3::Z, v, &Light::new(l));
    /// assert!((t.diffuse - 0.4).abs() < 1e-6 && (t.specular - 0.4).abs() < 1e-5);
    /// # Ok::<(), shading::Error>(())
    /// ```
    Phong,
    kernel::r_dot_v_lobe,
    kernel::phong_exponent,
    shade_phong,
    doubled: true, kernel::r_dot_v_doubled_lobe,
    lobe_nonnegative: false
);
