//! `bytemuck::Pod`/`Zeroable` (the `bytemuck` feature): cast buffers of
//! the wide types to and from bytes or scalars, zero them without `unsafe`.
//!
//! | type | `Zeroable` | `Pod` | why |
//! |---|---|---|---|
//! | [`F32x4`], [`F32x8`], [`F32x16`], [`F64x2`], [`F64x4`], [`F64x8`] | yes | yes | `repr(C, align(16))` around one float array whose size is a multiple of 16 bytes: no padding (checked at compile time), and every bit pattern is some float |
//! | [`SoaVec3<L>`](SoaVec3) | if `L` is | if `L` is | `repr(C)`, three fields of one type: no padding |
//! | [`MaskN`] | yes | no | all-`false` is valid; a `bool` byte other than 0 or 1 is not |
//! | [`Terms<T>`](crate::Terms) | if `T` is | no | all-zero terms are valid; not `repr(C)` |
//!
//! The models, lights and BRDFs are **neither**: their fields are
//! validated when they are made (finite, `≥ 0`, unit directions, a BRDF's
//! normalization derived from its exponent), so a value cast from arbitrary
//! bytes could be an invalid model (a NaN shininess, a negative `k_s`), and
//! they are not `repr(C)`. Read them from bytes through their constructors,
//! or with the `serde` feature.

use bytemuck::{Pod, Zeroable};

use crate::light::Terms;
use crate::soa::SoaVec3;
use crate::wide::{F32x16, F32x4, F32x8, F64x2, F64x4, F64x8, MaskN};

macro_rules! pod_lanes {
    ($($lane:ident: [$t:ty; $n:literal]),* $(,)?) => {$(
        // No padding: the struct is exactly its array.
        const _: () = assert!(core::mem::size_of::<$lane>() == core::mem::size_of::<[$t; $n]>());

        // SAFETY: the all-zero bit pattern is `[0.0; N]`, a valid value.
        #[cfg_attr(docsrs, doc(cfg(feature = "bytemuck")))]
        unsafe impl Zeroable for $lane {}

        /// Every bit pattern is some float in every lane; no padding.
        // SAFETY: `repr(C, align(16))` around a single `[float; N]` field
        // with no padding (the assertion above), `Copy` and `'static`, with
        // no invariant: every bit pattern is a valid float in every lane.
        #[cfg_attr(docsrs, doc(cfg(feature = "bytemuck")))]
        unsafe impl Pod for $lane {}
    )*};
}

pod_lanes!(
    F32x4: [f32; 4],
    F32x8: [f32; 8],
    F32x16: [f32; 16],
    F64x2: [f64; 2],
    F64x4: [f64; 4],
    F64x8: [f64; 8],
);

// SAFETY: three fields of type `L`; all-zero bits are valid for each if
// they are for `L`, and `SoaVec3` has no invariant.
#[cfg_attr(docsrs, doc(cfg(feature = "bytemuck")))]
unsafe impl<L: Zeroable> Zeroable for SoaVec3<L> {}

/// Three `L`s (`x`, `y`, `z`), `repr(C)`, no padding.
// SAFETY: `SoaVec3` is `repr(C)` with three fields of the one type `L`, so
// they sit at offsets 0, `size_of::<L>()` and `2·size_of::<L>()` (a size is
// a multiple of its alignment) with no padding between or after them; every
// bit pattern is valid because it is for `L: Pod`, and there is no
// invariant. `L: Pod` implies `Copy + 'static`, so `SoaVec3<L>` is both.
#[cfg_attr(docsrs, doc(cfg(feature = "bytemuck")))]
unsafe impl<L: Pod> Pod for SoaVec3<L> {}

/// All lanes `false`. Not `Pod`: a `bool` byte must be 0 or 1.
// SAFETY: all-zero bytes are `[false; N]`, a valid value.
#[cfg_attr(docsrs, doc(cfg(feature = "bytemuck")))]
unsafe impl<const N: usize> Zeroable for MaskN<N> {}

/// All terms zero. Not `Pod`: not `repr(C)`.
// SAFETY: three fields of type `T`; all-zero bits are valid for each if
// they are for `T`, and `Terms` has no invariant.
#[cfg_attr(docsrs, doc(cfg(feature = "bytemuck")))]
unsafe impl<T: Zeroable> Zeroable for Terms<T> {}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::wide::Vec3x8;

    #[test]
    fn lanes_cast_to_and_from_scalars() {
        let lanes = [F32x4([1.0, 2.0, 3.0, 4.0]), F32x4([5.0, 6.0, 7.0, 8.0])];
        let scalars: &[f32] = bytemuck::cast_slice(&lanes);
        assert_eq!(scalars, &[1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0]);
        let back: F64x2 = bytemuck::cast([0.5f64, -0.25]);
        assert_eq!(back.to_array(), [0.5, -0.25]);
        assert_eq!(F32x16::zeroed().to_array(), [0.0; 16]);
    }

    #[test]
    fn soa_is_three_lanes() {
        let v: Vec3x8 = bytemuck::cast([[1.0f32; 8], [2.0; 8], [3.0; 8]]);
        assert_eq!((v.x.0, v.y.0, v.z.0), ([1.0; 8], [2.0; 8], [3.0; 8]));
        assert_eq!(core::mem::size_of::<SoaVec3<F64x8>>(), 3 * 64);
        let z: SoaVec3<F64x4> = Zeroable::zeroed();
        assert_eq!(z, SoaVec3::default());
        assert_eq!(MaskN::<4>::zeroed(), MaskN([false; 4]));
        assert_eq!(Terms::<f32>::zeroed(), Terms::default());
    }
}
