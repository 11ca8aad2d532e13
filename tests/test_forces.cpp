// Contact forces and contact sets against the O(N^2) reference, at random
// moments of a fast compression, across the periodic boundary and after the
// Morton reorders of neighbour rebuilds; the vector kernel against the
// scalar pair law, bit for bit; the law's division-free 1/r and overlap
// against long double; and the rebuild rule checked at every step while the
// box shrinks.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <string>

#include "kernels/dispatch.hpp"
#include "kernels/pair_contact.hpp"
#include "src/prepare.hpp"
#include "tests/support.hpp"

namespace jamdem::test {
namespace {

// A compressed, moving polydisperse packing (reduced units).
struct Packing {
  Profile profile = reduced_profile({"scene.particles=400", "scene.seed=7"});
  State st = prepare(profile);
  Engine engine{profile, st};
  Packing() {
    compress_to(engine, st, 0.62, -0.02);
    strain_from_now(st, engine.dt(), -0.01);  // keep compressing through the checks
  }
};

double largest(const std::vector<double>& a, const std::vector<double>& b, const std::vector<double>& c) {
  double m = 0;
  for (std::size_t i = 0; i < a.size(); ++i) m = std::max({m, std::abs(a[i]), std::abs(b[i]), std::abs(c[i])});
  return m;
}

TEST(ContactForces, MatchBruteForceThroughACompression) {
  Packing pk;
  int crossing_contacts = 0;
  const std::int64_t builds_before = pk.engine.neighbours().builds;
  for (int check = 0; check < 20; ++check) {
    for (int k = 0; k < 37 + 13 * check; ++k) pk.engine.advance(false);
    // The forces the next step computes are those of the state before it.
    const State before = pk.st;
    const double L = before.box_length(pk.engine.dt());
    const Reference ref = brute_force_forces(before, pk.engine.law(), L, pk.engine.dt());
    pk.engine.advance(true);
    const Particles& p = pk.st.particles;  // possibly reordered by a rebuild
    const std::vector<std::uint32_t> index = before.particles.index_of_id();
    const double scale = largest(ref.fx, ref.fy, ref.fz);
    ASSERT_GT(scale, 0);
    for (std::size_t i = 0; i < p.size(); ++i) {
      const std::uint32_t b = index[p.id[i]];
      ASSERT_NEAR(p.fx[i], ref.fx[b], 1e-10 * scale) << "particle id " << p.id[i];
      ASSERT_NEAR(p.fy[i], ref.fy[b], 1e-10 * scale) << "particle id " << p.id[i];
      ASSERT_NEAR(p.fz[i], ref.fz[b], 1e-10 * scale) << "particle id " << p.id[i];
    }
    long listed = 0;
    for (std::uint32_t c : pk.engine.contacts().contacts) listed += c;
    EXPECT_EQ(listed / 2, ref.contacts);
    // Count contacts that wrap around the box (the test must see some).
    for (std::size_t i = 0; i < p.size(); ++i)
      for (std::uint32_t e = pk.engine.neighbours().offset[i]; e < pk.engine.neighbours().offset[i + 1]; ++e) {
        const std::uint32_t j = pk.engine.neighbours().neighbour[e];
        const double ds = std::abs(before.particles.sx[index[p.id[i]]] - before.particles.sx[index[p.id[j]]]);
        crossing_contacts += pk.engine.contacts().in_contact[e] && ds > 0.5;
      }
  }
  EXPECT_GT(crossing_contacts, 0) << "no contact across the periodic boundary was checked";
  EXPECT_GT(pk.engine.neighbours().builds, builds_before + 2) << "too few Morton reorders were checked";
}

// The force kernel of every ISA path this CPU runs (kernels/dispatch.hpp:
// AVX-512, AVX2, baseline) sums exactly what the scalar pair law gives, entry by entry in list order: the same bits on every build
// and for every team, whose threads read their neighbours across the share
// boundaries from ghost copies (kernels/packed_particles.hpp), with and
// without prefetching the rows ahead, and with each pair's force computed
// once where the path has pair forces (its sign flipped for the other
// particle: exact).
// And so are an output step's pass, its forces and its measurements
// (kernels/contact_forces.cpp).
TEST(ContactForces, AreTheScalarPairLawSummedInListOrderToTheBit) {
  Packing pk;
  compress_to(pk.engine, pk.st, 0.66, -0.02);  // jammed: most entries are contacts
  const double skin = pk.engine.neighbours().skin;
  const IsaPath& chosen = active_isa();
  for (int check = 0; check < 12; ++check) {
    const int team = 1 + check % 3;  // each team every kind of pass
    const ForcePass pass{.prefetch = check / 3 % 2 == 1, .pairs = check / 6 == 1};
    for (int k = 0; k < 50; ++k) pk.engine.advance(false);
    for (const IsaPath& path : isa_paths()) {  // every path this CPU runs
      if (!missing_instructions(path).empty()) continue;
      SCOPED_TRACE(std::string(path.name) + (pass.prefetch ? ", prefetching" : "") +
                   (pass.pairs ? ", pair forces" : ""));
      use_isa(path);
      Particles p = pk.st.particles;
      const double L = pk.st.box_length(pk.engine.dt()), dt = pk.engine.dt();
      const ContactLaw& law = pk.engine.law();
      CellGrid grid;
      NeighbourList list;
      Decomposition threads;
      PackedParticles packed;
      ContactMeasurements m;  // an output step's pass, too, which takes its forces from its own parts
      AlignedVector<double> fx, fy, fz;  // the pass's, without measurements
#pragma omp parallel num_threads(team)
      {
        rebuild_neighbours(p, L, skin, grid, list, threads, pass.pairs);
        packed.resize(p, threads, 0);
        compute_contact_forces(packed, p, list, threads, law, L, dt, nullptr, pass);
#pragma omp barrier
#pragma omp single
        {
          fx = p.fx, fy = p.fy, fz = p.fz;
          m.resize(p.size(), list.entries());
        }
        compute_contact_forces(packed, p, list, threads, law, L, dt, &m, pass);
      }
      std::size_t rows_of_four = 0, pair_left = 0, odd_rows = 0, ghosts = 0;  // every path of the kernel must run
      const std::vector<std::uint32_t>& rows_at = pass.pairs ? list.half_block_offset : list.block_offset;
      for (std::size_t b = 0; b + 1 < rows_at.size(); ++b) {  // the lists the pass runs over
        const std::uint32_t rows = (rows_at[b + 1] - rows_at[b]) / NeighbourList::kLanes;
        rows_of_four += rows >= 4;
        pair_left += rows % 4 >= 2;
        odd_rows += rows % 2;
      }
      for (const auto& g : threads.ghosts) ghosts += g.size();
      ASSERT_EQ(threads.team, team);
      ASSERT_EQ(list.pairs, pass.pairs) << "the half lists are built where asked for";
      ASSERT_GT(rows_of_four, 0u);
      ASSERT_GT(pair_left, 0u);
      ASSERT_GT(odd_rows, 0u);
      if (team > 1) {
        ASSERT_GT(ghosts, 0u) << "no neighbour across a share boundary was checked";
      }
      std::size_t touching = 0;
      for (std::size_t i = 0; i < p.size(); ++i) {
        double f[3] = {0, 0, 0}, w[6] = {0, 0, 0, 0, 0, 0}, energy = 0, overlap_sum = 0, overlap_max = 0;
        std::uint32_t contacts = 0;
        for (std::uint32_t e = list.offset[i]; e < list.offset[i + 1]; ++e) {
          const std::uint32_t j = list.neighbour[e];
          const PairContact c = pair_contact(p.sx[i], p.sy[i], p.sz[i], p.dsx[i], p.dsy[i], p.dsz[i], 0.5 * p.diameter[i],
                                             p.sx[j], p.sy[j], p.sz[j], p.dsx[j], p.dsy[j], p.dsz[j], p.diameter[j], L,
                                             L / dt, law.stiffness, law.viscosity);
          touching += c.touching;
          f[0] += c.f_over_r * c.x;
          f[1] += c.f_over_r * c.y;
          f[2] += c.f_over_r * c.z;
          ASSERT_EQ(m.in_contact[e], c.touching) << "entry " << e;
          if (!c.touching) continue;
          const double h = 0.5 * c.f_over_r;
          const double terms[6] = {h * c.x * c.x, h * c.y * c.y, h * c.z * c.z,
                                   h * c.x * c.y, h * c.x * c.z, h * c.y * c.z};
          for (int k = 0; k < 6; ++k) w[k] += terms[k];
          energy += 0.25 * law.stiffness * c.overlap * c.overlap;
          overlap_sum += c.overlap;
          overlap_max = std::max(overlap_max, c.overlap);
          ++contacts;
        }
        const auto bits = [](double x) { return std::bit_cast<std::uint64_t>(x); };
        ASSERT_EQ(bits(fx[i]), bits(f[0])) << "particle " << i;
        ASSERT_EQ(bits(fy[i]), bits(f[1])) << "particle " << i;
        ASSERT_EQ(bits(fz[i]), bits(f[2])) << "particle " << i;
        ASSERT_EQ(bits(p.fx[i]), bits(f[0])) << "particle " << i << ", measuring";
        ASSERT_EQ(bits(p.fy[i]), bits(f[1])) << "particle " << i << ", measuring";
        ASSERT_EQ(bits(p.fz[i]), bits(f[2])) << "particle " << i << ", measuring";
        for (int k = 0; k < 6; ++k) ASSERT_EQ(bits(m.virial[k][i]), bits(w[k])) << "particle " << i << ", virial " << k;
        ASSERT_EQ(bits(m.energy[i]), bits(energy)) << "particle " << i;
        ASSERT_EQ(bits(m.overlap_sum[i]), bits(overlap_sum)) << "particle " << i;
        ASSERT_EQ(bits(m.overlap_max[i]), bits(overlap_max)) << "particle " << i;
        ASSERT_EQ(m.contacts[i], contacts) << "particle " << i;
      }
      EXPECT_GT(touching, 3 * p.size()) << "too few contacts checked";
    }
  }
  use_isa(chosen);
}

double ulp(double x) { return std::nextafter(std::abs(x), INFINITY) - std::abs(x); }

TEST(PairLaw, InverseSqrtIsWithinThreeUlpOverTwentyFourDecades) {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> decade(-12, 12);
  double worst = 0;
  for (int k = 0; k < 200000; ++k) {
    const double a = std::pow(10.0, decade(rng));
    const long double exact = 1.0L / std::sqrt(static_cast<long double>(a));
    const double y = inverse_sqrt(a);
    worst = std::max(worst, static_cast<double>(std::abs(y - exact)) / ulp(static_cast<double>(exact)));
  }
  EXPECT_LE(worst, 3.0);
  EXPECT_GT(worst, 0.5) << "not a division-free approximation any more? then update this test";
}

// The overlaps of a slow (XXXS) compression are 1e-7 of a diameter and less:
// what matters is the absolute error of overlap = sigma - r, which must stay
// at the rounding of sigma itself, and the force's with it.
TEST(PairLaw, TinyOverlapsAndTheirForcesAreAccurateToTheRoundingOfSigma) {
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> uniform(0, 1), log_overlap(-10, -2);
  const double L = 12.3, v_scale = L / 0.01, k = 1.0, gamma = 0.3;
  for (int t = 0; t < 100000; ++t) {
    const double di = 0.8 + 0.4 * uniform(rng), dj = 0.8 + 0.4 * uniform(rng);
    const double sigma = 0.5 * (di + dj), r = sigma - std::pow(10.0, log_overlap(rng));
    const double cz = 2 * uniform(rng) - 1, phi = 2 * M_PI * uniform(rng), sz = std::sqrt(1 - cz * cz);
    const double xi = uniform(rng), yi = uniform(rng), zi = uniform(rng);
    const double n[3] = {sz * std::cos(phi), sz * std::sin(phi), cz};
    const double xj = xi - r * n[0] / L, yj = yi - r * n[1] / L, zj = zi - r * n[2] / L;  // j near i, maybe out of [0, 1)
    const double u[3] = {1e-6 * (uniform(rng) - 0.5), 1e-6 * (uniform(rng) - 0.5), 1e-6 * (uniform(rng) - 0.5)};
    const PairContact c = pair_contact(xi, yi, zi, u[0], u[1], u[2], 0.5 * di, xj, yj, zj, 0, 0, 0, dj, L, v_scale, k, gamma);
    // the same inputs in long double
    using LD = long double;
    const LD x = L * (LD(xi) - xj), y = L * (LD(yi) - yj), z = L * (LD(zi) - zj);
    const LD rr = std::sqrt(x * x + y * y + z * z);
    const LD overlap = (LD(0.5) * di + LD(0.5) * dj) - rr;
    if (overlap <= 0) continue;  // the rounding of xj moved it out of contact
    const LD vn = v_scale * (u[0] * x + u[1] * y + u[2] * z) / rr;
    const LD f_over_r = (k * overlap - gamma * vn) / rr;
    ASSERT_TRUE(c.touching);
    ASSERT_NEAR(c.overlap, static_cast<double>(overlap), 8 * ulp(sigma)) << "r " << r;
    ASSERT_NEAR(c.f_over_r * c.x, static_cast<double>(f_over_r * x), 8 * ulp(sigma) * k + 1e-14 * std::abs(static_cast<double>(f_over_r * x)));
  }
}

TEST(NeighbourList, RebuildRuleNeverMissesAContactWhileTheBoxShrinks) {
  Packing pk;
  strain_from_now(pk.st, pk.engine.dt(), -0.005);  // phi 0.62 -> 0.71 in 1500 steps: the shrinking box eats the skin
  for (int k = 0; k < 1500; ++k) {
    const double L = pk.st.box_length(pk.engine.dt());
    const Reference ref = brute_force_forces(pk.st, pk.engine.law(), L, pk.engine.dt());
    pk.engine.advance(true);
    long listed = 0;
    for (std::uint32_t c : pk.engine.contacts().contacts) listed += c;
    ASSERT_EQ(listed / 2, ref.contacts) << "step " << k;
  }
}

TEST(NeighbourList, EveryIsaPathListsExactlyThePairsWithinRange) {
  // The build's distance test and its sort by id run on the chosen ISA path
  // (kernels/neighbour_range.cpp); the brute force is the same formula over
  // all pairs, so each particle's list must be exactly its pairs within
  // sigma_ij + skin, in id order, on every path this CPU runs. A thick
  // skin lists everything; a very thick one makes lists longer than the
  // rank sort takes (kRankSortMax, 64) and a grid too small for the cells.
  Packing pk;
  const double L = pk.st.box_length(pk.engine.dt());
  const IsaPath& chosen = active_isa();
  int paths = 0;
  for (const IsaPath& path : isa_paths()) {
    if (!missing_instructions(path).empty()) continue;
    use_isa(path);
    for (const double skin : {0.3, 2.0}) {
      Particles p = pk.st.particles;
      CellGrid grid;
      NeighbourList list;
      Decomposition threads;
      rebuild_neighbours(p, L, skin, grid, list, threads, false);
      if (skin < 1) {
        ASSERT_GE(grid.n, 3) << "the test is for the cell search";
      }
      std::size_t listed = 0, longest = 0;
      for (std::size_t i = 0; i < p.size(); ++i) {
        std::vector<std::uint32_t> expected, got;
        for (std::size_t j = 0; j < p.size(); ++j) {
          const double dx = minimum_image(p.sx[i] - p.sx[j]), dy = minimum_image(p.sy[i] - p.sy[j]),
                       dz = minimum_image(p.sz[i] - p.sz[j]);
          const double range = 0.5 * (p.diameter[i] + p.diameter[j]) + skin;
          if (j != i && L * L * (dx * dx + dy * dy + dz * dz) < range * range) expected.push_back(p.id[j]);
        }
        std::sort(expected.begin(), expected.end());
        for (std::uint32_t e = list.offset[i]; e < list.offset[i + 1]; ++e) got.push_back(p.id[list.neighbour[e]]);
        ASSERT_EQ(got, expected) << path.name << ", skin " << skin << ", particle " << p.id[i];
        listed += got.size();
        longest = std::max(longest, got.size());
      }
      EXPECT_GT(listed, 4 * p.size()) << "too few pairs in range for a test";
      if (skin > 1) {
        EXPECT_GT(longest, 64u) << "no list as long as the test is for";
      }
    }
    ++paths;
  }
  use_isa(chosen);
  EXPECT_GE(paths, 1);
}

TEST(NeighbourList, MarginIsTheWorstPairLeftOutOfTheList) {
  // Brute force over the pairs the list leaves out: the closest of each
  // sigma sits at sigma + skin along x at the build; scaled with the box,
  // the two then move head-on until they touch. The margin must be the
  // smallest such 2 D over all sigma: no larger (a contact missed), and no
  // smaller either (rebuilds wasted).
  NeighbourList list;
  list.box_at_build = 10;
  list.skin = 0.1;
  list.sigma_min = 0.5;
  list.sigma_max = 1.5;
  for (double L : {8.0, 9.9, 9.99, 10.0, 10.01, 10.1, 12.0}) {
    double worst = INFINITY;
    for (int k = 0; k <= 100; ++k) {
      const double sigma = list.sigma_min + (list.sigma_max - list.sigma_min) * k / 100;
      const double si = 0.3, sj = si + (sigma + list.skin) / list.box_at_build;  // reduced, fixed by the strain
      // Bisect the head-on displacement D of each at which they touch
      // (negative: they touch without moving, the strain ate the skin).
      double lo = -L, hi = L;
      for (int it = 0; it < 200; ++it) {
        const double D = 0.5 * (lo + hi);
        (L * (sj - si) - 2 * D < sigma ? hi : lo) = D;
      }
      worst = std::min(worst, 2 * lo);
    }
    EXPECT_NEAR(list.displacement_margin(L), worst, 1e-12) << "L " << L;
  }
}

}  // namespace
}  // namespace jamdem::test
