#pragma once
// The contact law of one neighbour-list entry, in scalar form: the definition
// every force kernel reproduces to the bit (the AVX-512 kernel in
// kernels/contact_forces.cpp performs these very operations in this order,
// and tests/test_forces.cpp checks that they agree bitwise).
#include <bit>
#include <cstdint>

#include "kernels/particles.hpp"

namespace jamdem {

// One list entry: the pair geometry and the force magnitude over distance.
struct PairContact {
  double x, y, z;   // r_ij = x_i - x_j (minimum image)
  double overlap;   // sigma_ij - r
  double f_over_r;  // |F| / r, zero when not touching
  bool touching;
};

// 1 / sqrt(a) for a > 0, to within a few ulp (tests/test_forces.cpp), with
// no division or square root: at 512 bits those were half of the force
// loop's time (bench/README.md, step 9). A bit-level seed good to 3.4% (the exponent halved and negated by
// one integer subtraction), then four Newton steps: relative error 1.8e-3,
// 4.6e-6, 3.2e-11, then 2.2 ulp at most (the rounding of the last step). Integer
// shifts and IEEE multiplies and subtractions only: a vector lane, a scalar
// loop and any machine give the same bits.
inline double inverse_sqrt(double a) {
  double y = std::bit_cast<double>(std::uint64_t{0x5fe6eb50c7b537a9} - (std::bit_cast<std::uint64_t>(a) >> 1));
  const double half_a = 0.5 * a;
  for (int step = 0; step < 4; ++step) y = y * (1.5 - half_a * y * y);
  return y;
}

// (xi, yi, zi) and (sxj, syj, szj): reduced positions; (ui, vi, wi) and
// (uj, vj, wj): reduced displacements over the last step; ri the radius of i
// and dj the diameter of j; v_scale = L / dt.
inline PairContact pair_contact(double xi, double yi, double zi, double ui, double vi, double wi,
                                double ri, double sxj, double syj, double szj, double uj,
                                double vj, double wj, double dj, double L, double v_scale,
                                double k, double gamma) {
  PairContact c;
  c.x = L * minimum_image(xi - sxj);
  c.y = L * minimum_image(yi - syj);
  c.z = L * minimum_image(zi - szj);
  const double sigma = ri + 0.5 * dj;
  const double r2 = c.x * c.x + c.y * c.y + c.z * c.z;
  c.touching = r2 < sigma * sigma && r2 > 0;  // r2 = 0: a padding entry (j = i)
  const double inv_r = inverse_sqrt(r2);
  c.overlap = sigma - r2 * inv_r;
  // normal relative velocity times r: (v_i - v_j) . (x_i - x_j)
  const double vn_r = v_scale * ((ui - uj) * c.x + (vi - vj) * c.y + (wi - wj) * c.z);
  c.f_over_r = c.touching ? (k * c.overlap - gamma * vn_r * inv_r) * inv_r : 0.0;
  return c;
}

}  // namespace jamdem
