// Quasi-static compression (src/quasistatic.hpp) and its FIRE minimiser
// (src/minimiser.hpp): analytic equilibria (a compressed FCC lattice, a
// compressed simple cubic one, two overlapping spheres), an elastic strain
// step and back, the step refinement's rules, events only where energy was
// lost, bitwise identity on 1, 2 and 3 threads, unconverged minimisations
// flagged or stopping the run, and every bad input refused.
#include <gtest/gtest.h>
#include <omp.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <cstdio>
#include <random>

#include "src/contact_set.hpp"
#include "src/minimiser.hpp"
#include "src/prepare.hpp"
#include "src/quasistatic.hpp"
#include "src/run.hpp"
#include "tests/support.hpp"

namespace jamdem::test {
namespace {

namespace fs = std::filesystem;

Profile fire_profile(double tolerance = 1e-12) {
  char value[32];
  std::snprintf(value, sizeof value, "%g", tolerance);
  return reduced_profile({"protocol.driving=quasistatic", std::string("quasistatic.force_tolerance=") + value});
}

// Sums of the measurements of the minimised state.
struct Totals {
  double energy = 0, virial_trace = 0, force_max = 0;
  long contacts = 0;
};
Totals totals(const State& st, const Minimiser& m) {
  Totals t;
  const ContactMeasurements& c = m.contacts();
  for (std::size_t i = 0; i < st.particles.size(); ++i) {
    t.energy += c.energy[i];
    t.virial_trace += c.virial[0][i] + c.virial[1][i] + c.virial[2][i];
    t.contacts += c.contacts[i];
    const Particles& p = st.particles;
    t.force_max = std::max(t.force_max, std::sqrt(p.fx[i] * p.fx[i] + p.fy[i] * p.fy[i] + p.fz[i] * p.fz[i]));
  }
  t.contacts /= 2;
  return t;
}

// An FCC lattice of n^3 cubic cells of side c (nearest neighbours c / sqrt 2
// apart), each particle moved at random by up to `jitter` of the cell.
State fcc(int n, double diameter, double c, double jitter, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-jitter, jitter);
  const double basis[4][3] = {{0, 0, 0}, {0.5, 0.5, 0}, {0.5, 0, 0.5}, {0, 0.5, 0.5}};
  std::vector<double> positions, diameters;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      for (int k = 0; k < n; ++k)
        for (const auto& b : basis) {
          const int cell[3] = {i, j, k};
          for (int a = 0; a < 3; ++a) positions.push_back((cell[a] + b[a] + 0.25 + u(rng)) / n);
          diameters.push_back(diameter);
        }
  return hand_built(diameters, positions, n * c, 1.0);
}

TEST(Minimiser, BringsAPerturbedCompressedFccLatticeToItsAnalyticEquilibrium) {
  const double d = 1.0, overlap = 0.01, c = std::sqrt(2.0) * (d - overlap);
  State st = fcc(4, d, c, 0.03, 7);  // 256 particles, moved by up to 0.03 c
  const Profile p = fire_profile();
  Minimiser m(p, st);
  m.start();
  Totals before;
  m.measure();
  before = totals(st, m);
  const Minimiser::Outcome o = m.run(200000);
  ASSERT_TRUE(o.converged) << "residual " << o.residual;
  m.measure();
  const Totals t = totals(st, m);
  const double n = 256, k = p.scene.material.stiffness;
  // Twelve contacts a particle, each shared: 6 N contacts of overlap 0.01.
  EXPECT_EQ(t.contacts, 6 * 256);
  const std::vector<double> pairs = contact_pairs(st.particles, m.neighbours(), m.contacts());
  EXPECT_EQ(pairs.size(), 6u * 256);
  EXPECT_TRUE(std::adjacent_find(pairs.begin(), pairs.end(), std::greater_equal<>()) == pairs.end())
      << "each contact once, ascending";
  EXPECT_NEAR(t.energy, 6 * n * 0.5 * k * overlap * overlap, 1e-9 * t.energy);
  EXPECT_GT(before.energy, 1.5 * t.energy) << "the jitter must have raised the energy for this to test anything";
  // Virial: each contact contributes f r = k overlap (d - overlap).
  EXPECT_NEAR(t.virial_trace, 6 * n * k * overlap * (d - overlap), 1e-9 * t.virial_trace);
  EXPECT_LE(t.force_max, m.force_tolerance());
  EXPECT_LT(o.residual, 1e-12);
  EXPECT_GT(st.step, 10) << "it took iterations";
}

TEST(Minimiser, KeepsACompressedSimpleCubicLatticeWhereItIs) {
  // Simple cubic is a saddle under compression (its compressed springs buckle
  // sideways), so the test starts on it: the measured state is the analytic
  // one, and the minimiser, finding no force, moves nothing.
  const int n = 5;
  const double d = 1.0, a = 0.98;
  std::vector<double> positions, diameters;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      for (int k = 0; k < n; ++k) {
        for (int x : {i, j, k}) positions.push_back((x + 0.5) / n);
        diameters.push_back(d);
      }
  State st = hand_built(diameters, positions, n * a, 1.0);
  Minimiser m(fire_profile(), st);
  m.start();
  const Minimiser::Outcome o = m.run(1000);
  EXPECT_TRUE(o.converged);
  EXPECT_EQ(st.step, 0);
  m.measure();
  const Totals t = totals(st, m);
  EXPECT_EQ(t.contacts, 3 * n * n * n);
  EXPECT_NEAR(t.energy, 3 * 125 * 0.5 * 0.02 * 0.02, 1e-12);
  EXPECT_NEAR(t.virial_trace, 3 * 125 * 0.02 * a, 1e-12);
}

TEST(Minimiser, TwoOverlappingSpheresSeparateToContact) {
  // Unequal spheres, overlapping by a fifth of the smaller: at the minimum
  // they just touch (E_p = 0), and no further apart than the tolerance allows.
  const double L = 5, d1 = 1.0, d2 = 1.4, sigma = 0.5 * (d1 + d2);
  State st = hand_built({d1, d2}, {0.5, 0.5, 0.5, 0.5 + (sigma - 0.2) / L, 0.5, 0.5}, L, 1.0);
  const Profile p = fire_profile(1e-12);
  Minimiser m(p, st);
  m.start();
  const Minimiser::Outcome o = m.run(100000);
  ASSERT_TRUE(o.converged);
  const Particles& q = st.particles;
  const std::size_t a = q.id[0] == 0 ? 0 : 1, b = 1 - a;
  const double r = L * std::abs(minimum_image(q.sx[b] - q.sx[a]));
  EXPECT_GE(r, sigma - m.force_tolerance() / p.scene.material.stiffness);
  EXPECT_LT(r, sigma + 0.05) << "they stop near contact, not far apart";
  EXPECT_NEAR(L * minimum_image(q.sy[b] - q.sy[a]), 0, 1e-12) << "along the line of centres";
}

// A jammed packing of 300, prepared dynamically and minimised.
State jammed_packing(const Profile& p) {
  State st = prepare(p);
  Engine engine(p, st);
  compress_to(engine, st, 0.70, 10 * p.protocol.prepare_rate);
  strain_from_now(st, engine.dt(), 0);
  return st;
}

TEST(Minimiser, AnElasticStrainStepAndBackReturnsToTheSameState) {
  const Profile p = parse_profile("[scene]\nparticles = 300\nseed = 3\n[protocol]\nmix_time = 10.0\n"
                                  "relax_time = 10.0\nphi_start = 0.65\ndriving = \"quasistatic\"\n"
                                  "[quasistatic]\nforce_tolerance = 1e-13\n",
                                  "<elastic>");
  State st = jammed_packing(p);
  Minimiser m(p, st);
  m.start();
  ASSERT_TRUE(m.run(1000000).converged);
  m.measure();
  const Totals start = totals(st, m);
  const std::vector<std::uint32_t> index = st.particles.index_of_id();
  std::vector<double> x0(st.particles.size());
  for (std::size_t id = 0; id < x0.size(); ++id) x0[id] = st.particles.sx[index[id]] + st.particles.imx[index[id]];
  const double L0 = st.phase_start_box;
  for (double L : {L0 * (1 - 1e-7), L0}) {  // a strain step of 3e-7 in volume, and back
    st.phase_start_box = L;
    m.start();
    ASSERT_TRUE(m.run(1000000).converged);
  }
  m.measure();
  const Totals back = totals(st, m);
  EXPECT_EQ(back.contacts, start.contacts);
  EXPECT_NEAR(back.energy, start.energy, 1e-8 * start.energy);
  const std::vector<std::uint32_t> again = st.particles.index_of_id();
  double moved = 0;
  for (std::size_t id = 0; id < x0.size(); ++id)
    moved = std::max(moved, L0 * std::abs(st.particles.sx[again[id]] + st.particles.imx[again[id]] - x0[id]));
  EXPECT_LT(moved, 1e-6 * p.scene.mean_diameter);
}

TEST(Quasistatic, StepsAreHalvedAroundAnEventAndGrowBackAfterIt) {
  Quasistatic q;
  q.step_phi = 1e-3;
  q.refine = 2;  // down to 2.5e-4
  QuasistaticMemory m;
  m.step_phi = q.step_phi;
  EXPECT_EQ(judge_step(m, true, q), StepVerdict::Undo);
  EXPECT_EQ(m.step_phi, 5e-4);
  EXPECT_EQ(judge_step(m, false, q), StepVerdict::Accept);
  EXPECT_EQ(m.step_phi, 5e-4) << "homing in: a quiet half does not lengthen the step";
  EXPECT_EQ(judge_step(m, true, q), StepVerdict::Undo);
  EXPECT_EQ(m.step_phi, 2.5e-4);
  EXPECT_EQ(judge_step(m, true, q), StepVerdict::Accept) << "at the smallest step the event is accepted";
  EXPECT_EQ(judge_step(m, false, q), StepVerdict::Accept);
  EXPECT_EQ(m.step_phi, 5e-4);
  EXPECT_EQ(judge_step(m, false, q), StepVerdict::Accept);
  EXPECT_EQ(judge_step(m, false, q), StepVerdict::Accept);
  EXPECT_EQ(m.step_phi, 1e-3) << "never beyond quasistatic.dphi";
  EXPECT_EQ(next_trial_phi(0.6995, 0.70, 1e-3), 0.70) << "the last step lands on the target";
  EXPECT_EQ(next_trial_phi(0.65, 0.62, 1e-3), 0.649) << "unloading steps down";
}

TEST(Quasistatic, AnElasticStepDissipatesNothingAndALossIsAnEvent) {
  // p linear in V (an elastic branch): the trapezoid of -p dV is the exact
  // gain in E_p.
  const double p0 = 2.0, K = 50.0, V0 = 100.0, V1 = 99.0;
  auto p = [&](double V) { return p0 - K * (V - V0) / V0; };
  const double E0 = 10.0, E1 = E0 + (p0 * (V0 - V1) + 0.5 * K * (V0 - V1) * (V0 - V1) / V0);
  const double elastic = step_dissipation(p(V0), V0, E0, p(V1), V1, E1);
  EXPECT_NEAR(elastic, 0, 1e-12);
  EXPECT_FALSE(is_quasistatic_event(elastic, E0, E1, 1e-6));
  const double lost = step_dissipation(p(V0), V0, E0, p(V1), V1, E1 - 0.01);  // 0.01 of the work not stored
  EXPECT_NEAR(lost, 0.01, 1e-12);
  EXPECT_TRUE(is_quasistatic_event(lost, E0, E1 - 0.01, 1e-6));
}

const char* kQuasistatic = R"(
[scene]
particles = 300
seed = 4
[protocol]
mix_time = 10.0
relax_time = 20.0
phi_start = 0.655
phi_end = 0.665
driving = "quasistatic"
[quasistatic]
dphi = 1e-3
refine = 3
[output]
progress_every_s = 1000.0
[snapshots]
every_phi = 0
)";

struct QuasistaticRun : ::testing::Test {
  static inline const fs::path dir = fs::temp_directory_path() / ("jamdem-aqs-" + std::to_string(::getpid()));
  static void TearDownTestSuite() { fs::remove_all(dir); }
  static std::map<std::string, std::vector<char>> run(const std::string& name, int threads,
                                                      const std::vector<std::string>& set = {},
                                                      const char* group = "series") {
    const int before = omp_get_max_threads();
    omp_set_num_threads(threads);
    start_run(parse_profile(kQuasistatic, "<aqs>", set), dir / name, true);
    omp_set_num_threads(before);
    return read_datasets(dir / name / "series.h5", group);
  }
};

TEST_F(QuasistaticRun, IsBitwiseIdenticalOnOneTwoAndThreeThreads) {
  // Short and loosely minimised: FIRE meets two barriers an iteration, and
  // three threads on a loaded two-core machine make each one a wait.
  const std::vector<std::string> set = {"protocol.phi_end=0.661", "quasistatic.force_tolerance=1e-8"};
  const auto one = run("one", 1, set), two = run("two", 2, set), three = run("three", 3, set);
  expect_identical_datasets(one, two, "1 and 2 threads");
  expect_identical_datasets(one, three, "1 and 3 threads");
  expect_identical_datasets(read_datasets(dir / "one" / "series.h5", "events"),
                            read_datasets(dir / "three" / "series.h5", "events"), "events, 1 and 3 threads");
  // Every row a converged minimum, on the phi grid of the steps, ending on the target.
  const auto phi = doubles(one.at("phi")), residual = doubles(one.at("minimisation_residual"));
  const auto converged = integers(one.at("minimisation_converged")), iterations = integers(one.at("minimisation_iterations"));
  ASSERT_GE(phi.size(), 7u);
  for (std::size_t i = 0; i < phi.size(); ++i) {
    EXPECT_EQ(converged[i], 1);
    EXPECT_LE(residual[i], 1e-8);
    if (i == 0) continue;
    EXPECT_GT(phi[i], phi[i - 1]);
    EXPECT_LE(phi[i] - phi[i - 1], 1e-3 * (1 + 1e-9));
  }
  EXPECT_NEAR(phi.back(), 0.661, 1e-12);
  EXPECT_GT(iterations[phi.size() / 2], 10);
  EXPECT_TRUE(std::isnan(doubles(one.at("energy_ratio"))[1])) << "no K at rest";
}

TEST_F(QuasistaticRun, EventsLoseEnergyAreResolvedToTheSmallestStepAndNeverPrecedeJamming) {
  run("events", 2, {"protocol.phi_start=0.66", "protocol.phi_end=0.70"});
  const auto series = read_datasets(dir / "events" / "series.h5");
  const auto events = read_datasets(dir / "events" / "series.h5", "events");
  const auto released = doubles(events.at("energy_released")), start = doubles(events.at("phi_start")),
             end = doubles(events.at("phi_end")), c_before = doubles(events.at("coordination_before"));
  ASSERT_GE(released.size(), 3u) << "a 300-particle packing compressed by 0.04 rearranges";
  const auto broken = integers(events.at("contacts_broken")), made = integers(events.at("contacts_made")),
             participants = integers(events.at("participants"));
  bool some_moved = false;
  for (std::size_t e = 0; e < released.size(); ++e) {
    EXPECT_GT(released[e], 0);
    // a rearrangement changes the contact network: at least one contact broken or made
    EXPECT_GT(broken[e] + made[e], 0) << "event " << e;
    some_moved = some_moved || participants[e] > 0;
    EXPECT_LE(end[e] - start[e], 1e-3 / 8 * 1.001) << "event " << e << " resolved to dphi / 2^3";
    EXPECT_GE(c_before[e], 6.0);
  }
  EXPECT_TRUE(some_moved) << "some event moves a particle by events.displacement";
  // Between consecutive rows without an event, the work -p dV went into E_p.
  const auto p = doubles(series.at("pressure")), E = doubles(series.at("potential_energy")),
             L = doubles(series.at("box_length")), B = doubles(series.at("bulk_modulus"));
  std::size_t elastic = 0;
  for (std::size_t i = 1; i < p.size(); ++i) {
    if (std::isnan(B[i])) continue;
    const double V0 = std::pow(L[i - 1], 3), V1 = std::pow(L[i], 3);
    EXPECT_LE(step_dissipation(p[i - 1], V0, E[i - 1], p[i], V1, E[i]), 1e-6 * E[i]) << "row " << i;
    EXPECT_GT(B[i], 0);
    ++elastic;
  }
  EXPECT_GT(elastic, p.size() / 2);
}

TEST_F(QuasistaticRun, AMinimisationThatReachesTheCapIsFlaggedOrStopsTheRun) {
  const auto flagged = run("flagged", 1, {"quasistatic.max_iterations=30", "quasistatic.unconverged=continue",
                                          "protocol.phi_end=0.658"});
  const auto converged = integers(flagged.at("minimisation_converged"));
  EXPECT_EQ(std::count(converged.begin(), converged.end(), 0), static_cast<long>(converged.size()));
  EXPECT_GT(doubles(flagged.at("minimisation_residual"))[0], 1e-10);
  try {
    run("stopped", 1, {"quasistatic.max_iterations=30"});
    ADD_FAILURE() << "an unconverged minimisation stopped nothing";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("did not converge within 30 iterations"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("quasistatic.unconverged"), std::string::npos) << e.what();
  }
  const auto kept = read_datasets(dir / "stopped" / "series.h5");
  EXPECT_EQ(integers(kept.at("minimisation_converged")), std::vector<std::int64_t>{0}) << "its row is written, flagged";
}

std::string refusal(const std::vector<std::string>& set, const std::string& extra = "") {
  try {
    parse_profile(std::string(kQuasistatic) + extra, "<aqs>", set);
  } catch (const ProfileError& e) {
    return e.what();
  }
  return "accepted";
}

TEST(Quasistatic, BadSettingsAreRefusedBeforeAnythingIsWritten) {
  const std::pair<std::vector<std::string>, std::string> cases[] = {
      {{"quasistatic.dphi=0"}, "'quasistatic.dphi' must be positive"},
      {{"quasistatic.dphi=-1e-4"}, "'quasistatic.dphi' must be positive"},
      {{"quasistatic.force_tolerance=0"}, "'quasistatic.force_tolerance' must be positive"},
      {{"quasistatic.force_tolerance=1e-16"}, "below what double positions resolve"},
      {{"quasistatic.max_iterations=0"}, "'quasistatic.max_iterations' must be at least 1"},
      {{"quasistatic.unconverged=\"ignore\""}, "must be \"stop\" or \"continue\""},
      {{"quasistatic.refine=-1"}, "'quasistatic.refine' must lie between 0 and 30"},
      {{"quasistatic.dissipation=0"}, "'quasistatic.dissipation' must be positive"},
      {{"protocol.driving=\"static\""}, "must be \"strain\", \"growth\" or \"quasistatic\""},
  };
  for (const auto& [set, message] : cases) EXPECT_NE(refusal(set).find(message), std::string::npos) << refusal(set);
  std::string legs = kQuasistatic;
  legs.replace(legs.find("phi_end = 0.665\n"), 16, "");
  try {
    parse_profile(legs + "[[protocol.legs]]\nphi = 0.7\n[[protocol.legs]]\nhold = 10\n", "<aqs>");
    ADD_FAILURE() << "a hold in a quasi-static protocol was accepted";
  } catch (const ProfileError& e) {
    EXPECT_NE(std::string(e.what()).find("protocol.legs[1].hold' has no meaning in a quasi-static protocol"),
              std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace jamdem::test
