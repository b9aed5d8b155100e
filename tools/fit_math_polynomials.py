#!/usr/bin/env python3
"""The polynomial coefficients of the control core's sin, cos and atan (cpp/src/control/math.cpp).

With z = r^2: sin(r) = r + r z P(z) and cos(r) = 1 - z/2 + z^2 Q(z) on |r| <= pi/4, and
atan(u) = u + u z R(z) on |u| <= 1/10. The leading coefficients of P, Q and R are held at the
doubles nearest -1/6, 1/24 and -1/3; the rest is a Chebyshev fit (near minimax) of what remains,
at 200 bits. Prints each array with the largest error of the rounded polynomial's contribution
(relative to r, 1 and u). With --check FILE, says whether FILE (cpp/src/control/math.cpp) holds
these arrays, and exits 1 if not. Needs mpmath.
"""
import argparse
import re
import sys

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


FITS = [("kSin", sin_part, mp.mpf(-1) / 6, 7, (mp.pi / 4) ** 2, lambda z: z),
        ("kCos", cos_part, mp.mpf(1) / 24, 6, (mp.pi / 4) ** 2, lambda z: z * z),
        ("kAtan", atan_part, mp.mpf(-1) / 3, 6, mp.mpf(1) / 100, lambda z: z)]


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--check", metavar="FILE", help="compare with the arrays in FILE")
    args = parser.parse_args()
    source = open(args.check).read() if args.check else None
    ok = True
    for name, f, lead, terms, end, weight in FITS:
        coeffs, worst = fit(f, lead, terms, end, weight)
        print(f"constexpr double {name}[] = {{{', '.join(c.hex() for c in coeffs)}}};  // error {mp.nstr(worst, 3)}")
        if source is not None:
            found = re.search(r"constexpr double " + name + r"\[\] = \{([^}]*)\};", source)
            held = [float.fromhex(v) for v in found.group(1).replace("\n", " ").split(",")] if found else None
            if held != coeffs:
                print(f"{args.check}: {name} is not the fit" + ("" if found else " (not found)"))
                ok = False
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
