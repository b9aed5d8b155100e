#pragma once
// The elementary functions of the control core, written here so that every platform computes the
// same bits: the C libraries round sin, cos and atan2 differently (glibc and newlib differ by an
// ulp now and then), and a control law amplifies an ulp of its input by up to ~10^4, so firmware
// and host would otherwise disagree in the 12th digit of a torque. Only IEEE +, -, *, / on double
// (no fused multiply-add: the core is built with -ffp-contract=off), hence the same result
// wherever they are correctly rounded. Accuracy (tests/cpp/test_math.cpp, against long double):
// sin, cos (for |x| <= kReductionLimit) and atan2 within 1 ulp (measured: 0.76 and 0.74).
namespace bipedpbc::math {

/// Beyond this |x| the reduction modulo pi/2 loses bits; sincos hands such arguments to the C
/// library (no joint angle of a walking robot comes near it).
inline constexpr double kReductionLimit = 1.0e5;

/// sin(x) and cos(x) with one shared argument reduction. NaN or infinite x gives NaN twice.
void sincos(double x, double& s, double& c) noexcept;
/// The same, bit for bit, for x[0..n-1] into s[0..n-1] and c[0..n-1] (a robot's links in one
/// call).
void sincos(const double* x, double* s, double* c, int n) noexcept;

/// The angle of (x, y) in [-pi, pi], with the C standard's special cases (signed zeros,
/// infinities); NaN if either argument is NaN.
double atan2(double y, double x) noexcept;

}  // namespace bipedpbc::math
