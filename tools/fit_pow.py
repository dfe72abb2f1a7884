#!/usr/bin/env python3
"""Fits the polynomials of src/pow.rs (Chebyshev interpolation with mpmath,
within a small factor of minimax) and prints their coefficients and the
fit's max relative error. Run: python3 tools/fit_pow.py"""
import mpmath as mp

mp.mp.dps = 40
LO, HI = mp.sqrt(0.5) - 1, mp.sqrt(2) - 1


def log2_ratio(t):
    # log2(1+t)/t, continuous at 0
    return mp.log(1 + t, 2) / t if t != 0 else 1 / mp.log(2)


def exp2_ratio(f):
    # (2^f - 1)/f, continuous at 0: 2^f = 1 + f*Q(f) keeps 2^0 = 1 exact
    return mp.expm1(f * mp.log(2)) / f if f != 0 else mp.log(2)


def fit(name, f, a, b, degree):
    coeffs, err = mp.chebyfit(f, [a, b], degree + 1, error=True)
    # relative error over a dense grid
    worst = max(abs(mp.polyval(coeffs, x) / f(x) - 1) for x in mp.linspace(a, b, 4001))
    print(f"// {name}: degree {degree} on [{mp.nstr(a, 6)}, {mp.nstr(b, 6)}], max rel error {mp.nstr(worst, 3)}")
    for c in reversed(coeffs):  # lowest degree first
        print(f"    {mp.nstr(c, 20)},")


print("// fast tier (f32)")
fit("log2(1+t)/t", log2_ratio, LO, HI, 8)
fit("(2^f-1)/f", exp2_ratio, mp.mpf(-0.5), mp.mpf(0.5), 4)
print("// accurate tier (f64)")
fit("log2(1+t)/t", log2_ratio, LO, HI, 12)
fit("(2^f-1)/f", exp2_ratio, mp.mpf(-0.5), mp.mpf(0.5), 6)
