#!/usr/bin/env python3
"""Fits the polynomials of src/pow.rs (Chebyshev interpolation with mpmath,
within a small factor of minimax) and prints their coefficients and the
fit's max relative error. Run: python3 tools/fit_pow.py"""
import struct

import mpmath as mp

mp.mp.dps = 40
LO, HI = mp.sqrt(0.5) - 1, mp.sqrt(2) - 1


def log2_ratio(t):
    # log2(1+t)/t, continuous at 0
    return mp.log(1 + t, 2) / t if t != 0 else 1 / mp.log(2)


def exp2_ratio(f):
    # (2^f - 1)/f, continuous at 0: 2^f = 1 + f*Q(f) keeps 2^0 = 1 exact
    return mp.expm1(f * mp.log(2)) / f if f != 0 else mp.log(2)


def f32(x):
    """The f32 nearest x (through an f64: no double-rounding issue at the
    precision of these tables)."""
    return struct.unpack("f", struct.pack("f", float(x)))[0]


def f32_step(x, k):
    """The f32 k steps above (below for k < 0) the positive f32 x."""
    bits = struct.unpack("I", struct.pack("f", x))[0]
    return struct.unpack("f", struct.pack("I", bits + k))[0]


def gal(start, log2_of, steps=3000):
    """Gal's accurate tables: among the f32s within `steps` of `start`, the
    one whose log2_of(value) is nearest an f32. Returns (value, rounded
    log, distance)."""
    best = None
    for k in range(-steps, steps + 1):
        v = f32_step(start, k)
        l = log2_of(mp.mpf(v))
        d = abs(l - mp.mpf(f32(l)))
        if best is None or d < best[2]:
            best = (v, f32(l), d)
    return best


def fast_tables():
    """The 16 sub-intervals [1 + j/16, 1 + (j+1)/16) of the mantissa: with a
    fused multiply-add r = m*T_j - 1 (T_j chosen so that -log2 T_j is nearly
    an f32), without one r = (m - c_j)*(1/c_j) (c_j chosen so that log2 c_j
    is). T_0 = c_0 = 1 and T_15 = 1/c_15 = 1/2 keep r exact near 1 and 2."""
    recip, log2_recip = [1.0], [0.0]
    centre, centre_recip, log2_centre = [1.0], [1.0], [0.0]
    lo, hi = mp.mpf(-1) / 32, mp.mpf(1) / 16
    worst = mp.mpf(0)
    for j in range(1, 15):
        c = 1 + (mp.mpf(j) + 0.5) / 16
        t, l, d = gal(f32(1 / c), lambda v: -mp.log(v, 2))
        recip.append(t); log2_recip.append(l); worst = max(worst, d)
        for m in (1 + mp.mpf(j) / 16, 1 + mp.mpf(j + 1) / 16):
            lo, hi = min(lo, m * t - 1), max(hi, m * t - 1)
        c, l, d = gal(f32(c), lambda v: mp.log(v, 2))
        centre.append(c); centre_recip.append(f32(1 / mp.mpf(c))); log2_centre.append(l)
        worst = max(worst, d)
        for m in (1 + mp.mpf(j) / 16, 1 + mp.mpf(j + 1) / 16):
            r = (m - c) * mp.mpf(centre_recip[-1])
            lo, hi = min(lo, r), max(hi, r)
    recip.append(0.5); log2_recip.append(1.0)
    centre.append(2.0); centre_recip.append(0.5); log2_centre.append(1.0)
    print(f"// table logs within {mp.nstr(worst, 3)} of their f32; r in [{mp.nstr(lo, 6)}, {mp.nstr(hi, 6)}]")
    for name, values in [("recip", recip), ("log2_recip", log2_recip), ("centre", centre),
                         ("centre_recip", centre_recip), ("log2_centre", log2_centre),
                         ("exp2_sixteenths", [f32(mp.mpf(2) ** (mp.mpf(j) / 16)) for j in range(16)])]:
        print(f"{name}: {[repr(v) for v in values]}")
    fit("log2(1+r)/r", log2_ratio, lo, hi, 3, as_f32=True)
    fit("(2^f-1)/f", exp2_ratio, mp.mpf(-1) / 32, mp.mpf(1) / 32, 1, as_f32=True)


def accurate_tables():
    """The accurate f32 tier in f64 on the fast tier's sub-intervals and its
    T_j (f32s: m*T_j has at most 48 bits, so r = m*T_j - 1 is exact in f64
    with or without a fused multiply-add); L_j = -log2 T_j and 2^(j/16)
    rounded to f64. Prints the tables, then P and Q."""
    recip = [1.0]
    lo, hi = mp.mpf(0), mp.mpf(1) / 16
    for j in range(1, 15):
        c = 1 + (mp.mpf(j) + 0.5) / 16
        t = gal(f32(1 / c), lambda v: -mp.log(v, 2))[0]
        recip.append(t)
        for m in (1 + mp.mpf(j) / 16, 1 + mp.mpf(j + 1) / 16):
            lo, hi = min(lo, m * t - 1), max(hi, m * t - 1)
    recip.append(0.5)
    lo = min(lo, (2 - mp.mpf(1) / 16) / 2 - 1)
    print(f"// r in [{mp.nstr(lo, 8)}, {mp.nstr(hi, 8)}]")
    print("recip: the fast tier's, widened (recip above)")
    print(f"log2_recip: {[repr(float(-mp.log(mp.mpf(v), 2))) for v in recip]}")
    print(f"exp2_sixteenths: {[repr(float(mp.mpf(2) ** (mp.mpf(j) / 16))) for j in range(16)]}")
    fit("log2(1+r)/r", log2_ratio, lo, hi, 5, as_f64=True)
    fit("(2^f-1)/f", exp2_ratio, mp.mpf(-1) / 32, mp.mpf(1) / 32, 2, as_f64=True)


def fit(name, f, a, b, degree, as_f32=False, as_f64=False):
    coeffs, err = mp.chebyfit(f, [a, b], degree + 1, error=True)
    if as_f32:
        coeffs = [mp.mpf(f32(c)) for c in coeffs]
    if as_f64:
        coeffs = [mp.mpf(float(c)) for c in coeffs]
    # relative error over a dense grid
    worst = max(abs(mp.polyval(coeffs, x) / f(x) - 1) for x in mp.linspace(a, b, 4001))
    print(f"// {name}: degree {degree} on [{mp.nstr(a, 6)}, {mp.nstr(b, 6)}], max rel error {mp.nstr(worst, 3)}")
    for c in reversed(coeffs):  # lowest degree first
        print(f"    {repr(float(c)) if as_f64 else mp.nstr(c, 20)},")


print("// fast tier (f32): FAST_F32's tables and polynomials")
fast_tables()
print("// fast tier (f64 lanes): the polynomial algorithm")
fit("log2(1+t)/t", log2_ratio, LO, HI, 12)
fit("(2^f-1)/f", exp2_ratio, mp.mpf(-0.5), mp.mpf(0.5), 6)
print("// accurate tier (f32 lanes, computed in f64): ACCURATE_F64's tables and polynomials")
accurate_tables()
