#include "bipedpbc/math.hpp"

#include <cmath>

namespace bipedpbc::math {
namespace {

// a + b = s + e exactly (Knuth's two-sum: no assumption on the magnitudes).
struct Sum {
  double s, e;
};
Sum two_sum(double a, double b) noexcept {
  const double s = a + b, bb = s - a;
  return {s, (a - (s - bb)) + (b - bb)};
}

// a b = p + e exactly (Dekker's product on Veltkamp's halves; |a|, |b| well inside the range).
Sum two_product(double a, double b) noexcept {
  constexpr double kSplit = 0x1p27 + 1.0;
  const double ca = kSplit * a, ah = ca - (ca - a), al = a - ah;
  const double cb = kSplit * b, bh = cb - (cb - b), bl = b - bh;
  const double p = a * b;
  return {p, ((ah * bh - p) + ah * bl + al * bh) + al * bl};
}

constexpr double kTwoOverPi = 0x1.45f306dc9c883p-1;
constexpr double kRoundShift = 0x1.8p52;  // (v + shift) - shift rounds v to an integer, ties to even
// pi/2 in three parts: the first two have 33 significant bits, so k times them is exact for
// |k| < 2^20; together they carry ~119 bits of pi/2.
constexpr double kPio2Part1 = 0x1.921fb54400000p+0;
constexpr double kPio2Part2 = 0x1.0b4611a600000p-34;
constexpr double kPio2Part3 = 0x1.3198a2e037073p-69;

// sin(r) = r + r z P(z) and cos(r) = 1 - z/2 + z^2 Q(z), z = r^2 <= (pi/4)^2: P and Q are
// near-minimax (Chebyshev) fits on that interval with the leading coefficients -1/6 and 1/24
// held at their doubles (mpmath, 200 bits: tools/fit_math_polynomials.py). With the coefficients
// rounded (and evaluated exactly), r z P is within 6.0e-18 of its exact value relative to r and
// z^2 Q within 1.1e-18, no more than the error of rounding -1/6 and 1/24 themselves (Taylor's
// series needs eight and seven terms).
constexpr double kSin[] = {-0x1.5555555555555p-3, 0x1.1111111110ea3p-7,  -0x1.a01a019f61f60p-13,
                           0x1.71de3916eea5cp-19, -0x1.ae6263e8ce152p-26, 0x1.5fbc0d81bb008p-33,
                           -0x1.d3ea88e11c181p-42};
constexpr double kCos[] = {0x1.5555555555555p-5,   -0x1.6c16c16c16890p-10, 0x1.a01a019f3a594p-16,
                           -0x1.27e4fa1396adbp-22, 0x1.1eeb7208a373bp-29,  -0x1.908a25658b24cp-37};

template <int N>
double horner(const double (&p)[N], double z) noexcept {
  double r = p[N - 1];
  for (int i = N - 2; i >= 0; --i) r = p[i] + z * r;
  return r;
}

// sin and cos of r = hi + lo, |r| <= pi/4. sin(hi + lo) = sin(hi) + lo cos(hi) and
// cos(hi + lo) = cos(hi) - lo sin(hi) to half an ulp; cos = 1 - z/2 + ... is w = 1 - z/2 rounded
// plus what that rounding lost. Without a reduction lo is 0 and its terms are left out (adding
// them would give the same bits, at a cost).
template <bool kWithLo>
inline void reduced_sincos(double hi, double lo, double& sin_r, double& cos_r) noexcept {
  const double z = hi * hi, hz = 0.5 * z, w = 1.0 - hz;
  const double ds = hi * (z * horner(kSin, z)), dc = z * z * horner(kCos, z);
  if constexpr (kWithLo) {
    sin_r = hi + (ds + lo * (1.0 - hz));
    cos_r = w + (((1.0 - w) - hz) + (dc - hi * lo));
  } else {
    sin_r = hi + ds;
    cos_r = w + (((1.0 - w) - hz) + dc);
  }
}

// atan(i/8) for i = 0..8 as hi + lo (mpmath, 300 bits).
constexpr double kAtanHi[] = {0.0,
                              0x1.fd5ba9aac2f6ep-4,
                              0x1.f5b75f92c80ddp-3,
                              0x1.6f61941e4def1p-2,
                              0x1.dac670561bb4fp-2,
                              0x1.1e00babdefeb4p-1,
                              0x1.4978fa3269ee1p-1,
                              0x1.700a7c5784634p-1,
                              0x1.921fb54442d18p-1};
constexpr double kAtanLo[] = {0.0,
                              -0x1.cd37686760c17p-59,
                              0x1.8ab6e3cf7afbdp-57,
                              -0x1.c63aae6f6e918p-56,
                              0x1.a2b7f222f65e2p-56,
                              -0x1.928df287a668fp-58,
                              0x1.2419a87f2a458p-56,
                              -0x1.8c34d25aadef6p-56,
                              0x1.1a62633145c07p-55};
// atan(u) = u + u z R(z), z = u^2 <= 1/100, R fitted as P and Q above: within 1.1e-18 of
// atan(u) relative to u (Taylor's series needs eight terms).
constexpr double kAtan[] = {-0x1.5555555555555p-2, 0x1.9999999998ac9p-3,  -0x1.2492491fd6ef0p-3,
                            0x1.c71c5e85c639bp-4,  -0x1.744b99d75e148p-4, 0x1.33f57be22c21cp-4};
constexpr double kPiHi = 0x1.921fb54442d18p+1, kPiLo = 0x1.1a62633145c07p-53;
constexpr double kPio2Hi = 0x1.921fb54442d18p+0, kPio2Lo = 0x1.1a62633145c07p-54;

inline void sincos_one(double x, double& s, double& c) noexcept {
  if (!(std::fabs(x) <= kReductionLimit)) {
    if (std::isfinite(x)) {
      s = std::sin(x);
      c = std::cos(x);
    } else {
      s = c = x - x;  // NaN for NaN and for +-inf
    }
    return;
  }
  if (std::fabs(x) < 0x1p-27) {  // x^3/6 and x^2/2 are below half an ulp (keeps the sign of 0)
    s = x;
    c = 1.0;
    return;
  }
  if (std::fabs(x) <= 0x1.921fb54442d18p-1) {  // |x| <= pi/4 (most link angles): r = x, no reduction
    reduced_sincos<false>(x, 0.0, s, c);
    return;
  }
  // x = k pi/2 + r, |r| <= pi/4, r = hi + lo.
  const double k = (x * kTwoOverPi + kRoundShift) - kRoundShift;
  const double a = x - k * kPio2Part1;  // exact: k * part1 fits 53 bits, and Sterbenz
  const Sum r1 = two_sum(a, -(k * kPio2Part2));
  const Sum r = two_sum(r1.s, r1.e - k * kPio2Part3);
  double sin_r, cos_r;
  reduced_sincos<true>(r.s, r.e, sin_r, cos_r);
  switch (static_cast<long>(k) & 3) {
    case 0: s = sin_r; c = cos_r; break;
    case 1: s = cos_r; c = -sin_r; break;
    case 2: s = -sin_r; c = -cos_r; break;
    default: s = -cos_r; c = sin_r; break;
  }
}

}  // namespace

void sincos(double x, double& s, double& c) noexcept { sincos_one(x, s, c); }

void sincos(const double* x, double* s, double* c, int n) noexcept {
  for (int k = 0; k < n; ++k) sincos_one(x[k], s[k], c[k]);
}

double atan2(double y, double x) noexcept {
  if (std::isnan(x) || std::isnan(y)) return x + y;
  if (y == 0.0) return std::signbit(x) ? std::copysign(kPiHi, y) : y;
  if (x == 0.0) return std::copysign(kPio2Hi, y);
  if (std::isinf(x)) {
    if (std::isinf(y)) return std::copysign(x > 0 ? 0.5 * kPio2Hi : 3 * (0.5 * kPio2Hi), y);
    return x > 0 ? std::copysign(0.0, y) : std::copysign(kPiHi, y);
  }
  if (std::isinf(y)) return std::copysign(kPio2Hi, y);

  // |angle| = base + sign atan(t), t = min/max of |x|, |y| in [0, 1].
  const double ax = std::fabs(x), ay = std::fabs(y);
  const bool steep = ay > ax;
  double num = steep ? ax : ay, den = steep ? ay : ax;
  // Both scaled by a power of two (exactly) when den is near an end of the range, so that the
  // residual below neither over- nor underflows; num <= den, so num cannot overflow, and what it
  // loses underflowing is below 2^-1300 of den.
  if (den >= 0x1p900) {
    num *= 0x1p-600;
    den *= 0x1p-600;
  } else if (den <= 0x1p-300) {
    num *= 0x1p600;
    den *= 0x1p600;
  }
  // t = num/den from one reciprocal: what its two roundings lost, t_lo = (num - t den)/den, is
  // carried on (skipped where num is so small that the exact product could underflow; there t is
  // the quotient, below 2^-900, and atan(t) = t).
  double t, t_lo = 0.0;
  if (num > 0x1p-900) {
    const double inv_den = 1.0 / den;
    t = num * inv_den;
    const Sum p = two_product(t, den);
    t_lo = ((num - p.s) - p.e) * inv_den;
  } else {
    t = num / den;
  }
  // atan(t) = atan(c) + atan(u), u = (t - c) / (1 + t c), c = i/8 the nearest (c = 0 below 0.1,
  // so that |u| stays small against atan(t) in every bucket); t - c is exact (Sterbenz).
  const int i = t < 0.1 ? 0 : static_cast<int>(t * 8.0 + 0.5);
  const double cc = i * 0.125;
  // u to a fraction of an ulp: the denominator d = 1 + t c exactly (hi + lo), u from its
  // reciprocal, then u's residual, with t_lo through du/dt = (1 - u c)/d (|u| <= 1/10, so the
  // factor 1/(1 + u^2) of atan' on these small terms is below a hundredth of an ulp).
  const double du = t - cc;
  const Sum tc = two_product(t, cc);
  const double d = 1.0 + tc.s, d_lo = ((1.0 - d) + tc.s) + tc.e;
  const double inv_d = 1.0 / d;
  const double u = du * inv_d;
  const Sum ud = two_product(u, d);
  const double u_lo = ((((du - ud.s) - ud.e) - u * d_lo) + t_lo * (1.0 - u * cc)) * inv_d;
  const double atan_u = u + (u * (u * u * horner(kAtan, u * u)) + u_lo);
  double base_hi = 0.0, base_lo = 0.0, sign = 1.0;
  if (x < 0) {
    base_hi = steep ? kPio2Hi : kPiHi;
    base_lo = steep ? kPio2Lo : kPiLo;
    sign = steep ? 1.0 : -1.0;
  } else if (steep) {
    base_hi = kPio2Hi;
    base_lo = kPio2Lo;
    sign = -1.0;
  }
  const Sum head = two_sum(base_hi, sign * kAtanHi[i]);
  const double angle = head.s + (head.e + (base_lo + sign * (kAtanLo[i] + atan_u)));
  return std::copysign(angle, y);
}

}  // namespace bipedpbc::math
