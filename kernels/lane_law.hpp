#pragma once
// The pair law of kernels/pair_contact.hpp on vectors of lanes: the one
// definition that the explicit kernels (block_forces_avx512.hpp,
// block_forces_avx2.hpp) share, each with its vector type. V gives its
// register type Reg, a mask type Mask and these operations on all lanes:
//   add, sub, mul; rint (in the current rounding mode, as __builtin_rint);
//   touching(r2, sigma2) (r2 < sigma2 and r2 > 0, as the scalar law);
//   mul_if(mask, a, b) (a * b where mask holds, else +0.0, as the scalar
//   law's select); seed(r2) (inverse_sqrt's bit-level seed).
// H vectors go at once, statement by statement, so that their dependency
// chains interleave (bench/README.md, step 9). The operations are
// pair_contact's, in its order, with no fused multiply-adds
// (-ffp-contract=off): every lane gives the scalar law's bits.
#include "kernels/packed_particles.hpp"

namespace jamdem {

template <class V>
struct LaneConstants {  // the law's constants in every lane
  typename V::Reg half, three_halves, L, v_scale, k, gamma;
};

// Vector u: its own particles' fields own(u)[field], its neighbours' fields
// j[u][field]; gives part(u, x, y, z, overlap, f_over_r, touching), the
// pair law's parts (as pair_contact's PairContact), in u order.
template <class V, int H, class Own, class Part>
inline void lane_parts(Own own, const typename V::Reg (&j)[H][8], const LaneConstants<V>& c, Part part) {
  using R = typename V::Reg;
  R x[H], y[H], z[H], sigma[H], r2[H], half_r2[H], inv_r[H], overlap[H], f_over_r[H];
  typename V::Mask touching[H];
  for (int u = 0; u < H; ++u) {  // L minimum_image(s_i - s_j)
    x[u] = V::sub(own(u)[Record::sx], j[u][Record::sx]);
    y[u] = V::sub(own(u)[Record::sy], j[u][Record::sy]);
    z[u] = V::sub(own(u)[Record::sz], j[u][Record::sz]);
    x[u] = V::mul(c.L, V::sub(x[u], V::rint(x[u])));
    y[u] = V::mul(c.L, V::sub(y[u], V::rint(y[u])));
    z[u] = V::mul(c.L, V::sub(z[u], V::rint(z[u])));
  }
  for (int u = 0; u < H; ++u) {
    sigma[u] = V::add(V::mul(c.half, own(u)[Record::diameter]), V::mul(c.half, j[u][Record::diameter]));
    r2[u] = V::add(V::add(V::mul(x[u], x[u]), V::mul(y[u], y[u])), V::mul(z[u], z[u]));
    touching[u] = V::touching(r2[u], V::mul(sigma[u], sigma[u]));
  }
  for (int u = 0; u < H; ++u) {  // inverse_sqrt(r2)
    inv_r[u] = V::seed(r2[u]);
    half_r2[u] = V::mul(c.half, r2[u]);
  }
  for (int step = 0; step < 4; ++step)
    for (int u = 0; u < H; ++u)
      inv_r[u] = V::mul(inv_r[u], V::sub(c.three_halves, V::mul(V::mul(half_r2[u], inv_r[u]), inv_r[u])));
  for (int u = 0; u < H; ++u) {
    overlap[u] = V::sub(sigma[u], V::mul(r2[u], inv_r[u]));
    const R du = V::sub(own(u)[Record::dsx], j[u][Record::dsx]);
    const R dv = V::sub(own(u)[Record::dsy], j[u][Record::dsy]);
    const R dw = V::sub(own(u)[Record::dsz], j[u][Record::dsz]);
    const R vn_r = V::mul(c.v_scale, V::add(V::add(V::mul(du, x[u]), V::mul(dv, y[u])), V::mul(dw, z[u])));
    const R damping = V::mul(V::mul(c.gamma, vn_r), inv_r[u]);
    f_over_r[u] = V::mul_if(touching[u], V::sub(V::mul(c.k, overlap[u]), damping), inv_r[u]);
  }
  for (int u = 0; u < H; ++u) part(u, x[u], y[u], z[u], overlap[u], f_over_r[u], touching[u]);
}

// The same, giving term(u, f_over_r x, f_over_r y, f_over_r z), the
// neighbours' forces on the own particles, in u order.
template <class V, int H, class Own, class Term>
inline void lane_law(Own own, const typename V::Reg (&j)[H][8], const LaneConstants<V>& c, Term term) {
  using R = typename V::Reg;
  lane_parts<V, H>(own, j, c, [&](int u, R x, R y, R z, R, R f_over_r, typename V::Mask) {
    term(u, V::mul(f_over_r, x), V::mul(f_over_r, y), V::mul(f_over_r, z));
  });
}

// The same, adding the neighbours' forces to sum(u)[0..2], in u order.
template <class V, int H, class Own, class Sum>
inline void add_lane_law(Own own, const typename V::Reg (&j)[H][8], const LaneConstants<V>& c, Sum sum) {
  using R = typename V::Reg;
  lane_law<V, H>(own, j, c, [&](int u, R fx, R fy, R fz) {
    sum(u)[0] = V::add(sum(u)[0], fx);
    sum(u)[1] = V::add(sum(u)[1], fy);
    sum(u)[2] = V::add(sum(u)[2], fz);
  });
}

}  // namespace jamdem
