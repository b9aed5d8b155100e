#!/usr/bin/env python3
"""The polynomial coefficients of the control core's sin, cos and atan (cpp/src/control/math.cpp).

With z = r^2: sin(r) = r + r z P(z) and cos(r) = 1 - z/2 + z^2 Q(z) on |r| <= pi/4, and
atan(u) = u + u z R(z) on |u| <= 1/10. The leading coefficients of P, Q and R are held at the
doubles nearest -1/6, 1/24 and -1/3; the rest is a Chebyshev fit (near minimax) of what remains,
at 200 bits. Prints each array with the largest error of the rounded polynomial's contribution
(relative to r, 1 and u). Needs mpmath.
"""
import mpmath as mp

mp.mp.prec = 200


def sin_part(z):  # P(z) = (sin(r)/r - 1)/z
    r = mp.sqrt(z)
    return (mp.sin(r) / r - 1) / z


def cos_part(z):  # Q(z) = (cos(r) - 1 + z/2)/z^2
    r = mp.sqrt(z)
    return (mp.cos(r) - 1 + z / 2) / z**2


def atan_part(z):  # R(z) = (atan(u)/u - 1)/z
    u = mp.sqrt(z)
    return (mp.atan(u) / u - 1) / z


def fit(f, lead, terms, end, weight):
    lead = mp.mpf(float(lead))
    rest = mp.chebyfit(lambda z: (f(z) - lead) / z, [mp.mpf(10) ** -30, end], terms - 1)
    coeffs = [float(lead)] + [float(c) for c in reversed(rest)]
    worst = max(abs((mp.polyval([mp.mpf(c) for c in reversed(coeffs)], z) - f(z)) * weight(z))
                for z in (end * k / 4000 for k in range(1, 4001)))
    return coeffs, worst


for name, f, lead, terms, end, weight in [
        ("kSin", sin_part, mp.mpf(-1) / 6, 7, (mp.pi / 4) ** 2, lambda z: z),
        ("kCos", cos_part, mp.mpf(1) / 24, 6, (mp.pi / 4) ** 2, lambda z: z * z),
        ("kAtan", atan_part, mp.mpf(-1) / 3, 6, mp.mpf(1) / 100, lambda z: z)]:
    coeffs, worst = fit(f, lead, terms, end, weight)
    print(f"constexpr double {name}[] = {{{', '.join(c.hex() for c in coeffs)}}};  // error {mp.nstr(worst, 3)}")
