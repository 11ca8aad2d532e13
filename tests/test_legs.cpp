// Protocol legs (src/legs.hpp): loading, unloading, holds and pressure
// targets, each leg ending where the schedule says; unloading an elastic
// state retraced by the reloading within the rate's dashpot stresses; and
// every malformed list of legs refused, naming the leg and the key.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstring>

#include "src/phase_plan.hpp"
#include "src/run.hpp"
#include "tests/support.hpp"

namespace jamdem::test {
namespace {

namespace fs = std::filesystem;

const char* kScene = R"(
[scene]
particles = 300
seed = 5
[output]
every_phi = 2e-4
progress_every_s = 1000.0
[snapshots]
every_phi = 0
[protocol]
mix_time = 20.0
prepare_rate = -1e-2
relax_time = 200.0
phi_start = 0.68
rate = 1e-5
)";

// Load, unload, reload, hold, then unload to unjamming at a faster rate.
const std::string kCycle = std::string(kScene) + R"(
[[protocol.legs]]
phi = 0.684
[[protocol.legs]]
phi = 0.68
[[protocol.legs]]
phi = 0.684
[[protocol.legs]]
hold = 20
[[protocol.legs]]
pressure = 1e-6
phi_limit = 0.62
rate = 1e-4
)";

std::string refusal(const std::string& legs, const std::vector<std::string>& set = {}) {
  try {
    parse_profile(std::string(kScene) + legs, "<legs>", set);
  } catch (const ProfileError& e) {
    return e.what();
  }
  return "accepted";
}

#define EXPECT_REFUSED(legs, text) EXPECT_NE(refusal(legs).find(text), std::string::npos) << refusal(legs)

TEST(Legs, MalformedLegsAreRefusedNamingTheLegAndTheKey) {
  EXPECT_REFUSED("[[protocol.legs]]\nrate = \"XS\"\n", "protocol.legs[0]: give it a target");
  EXPECT_REFUSED("[[protocol.legs]]\nphi = 0.7\nhold = 3\n", "give one of phi, pressure or hold, not 2");
  EXPECT_REFUSED("[[protocol.legs]]\npressure = 1e-6\n", "a pressure target needs 'phi_limit'");
  EXPECT_REFUSED("[[protocol.legs]]\nhold = 10\nrate = \"XS\"\n", "a hold keeps the box; it has no 'rate'");
  EXPECT_REFUSED("[[protocol.legs]]\nhold = 0\n", "'hold' must be a positive time");
  EXPECT_REFUSED("[[protocol.legs]]\nphi = 0.7\nrate = -1e-5\n", "give its magnitude");
  EXPECT_REFUSED("[[protocol.legs]]\nphi = 0.7\nspeed = 3\n", "unknown key 'speed'; a leg's keys are phi, pressure");
  EXPECT_REFUSED("[[protocol.legs]]\nphi = 1.2\n", "'phi' must lie strictly between 0 and 1");
  EXPECT_REFUSED("[[protocol.legs]]\nphi = 0.68\n", "protocol.legs[0]: phi = 0.68 is where the leg starts");
  EXPECT_REFUSED("[[protocol.legs]]\nphi = 0.7\n[[protocol.legs]]\nphi = 0.7\n", "protocol.legs[1]: phi = 0.7 is where");
  // Repeated, the cycle must come back: 0.68 -> 0.7 twice does not move the second time.
  EXPECT_REFUSED("repeat = 2\n[[protocol.legs]]\nphi = 0.7\n", "(in repeat 2)");
  EXPECT_NE(refusal("phi_end = 0.7\n[[protocol.legs]]\nphi = 0.7\n").find("leave phi_end out"), std::string::npos);
  EXPECT_NE(refusal("", {"protocol.repeat=3"}).find("repeats [[protocol.legs]]"), std::string::npos);
  EXPECT_NE(refusal("repeat = 0\n[[protocol.legs]]\nphi = 0.7\n").find("'protocol.repeat' must be at least 1"),
            std::string::npos);
  EXPECT_NE(refusal("legs = 3\n").find("must be a list of tables"), std::string::npos);
  EXPECT_NE(refusal("[[protocol.legs]]\nphi = 0.7\nrate = \"XL\"\n").find("protocol.legs[0].rate"), std::string::npos);
}

TEST(Legs, OneLegWithoutLegsAndRepeatsExpandedAndTheResolvedTextReadsBack) {
  // Without legs: one, to phi_end, at protocol.rate (here positive: it decompresses).
  const Profile one = parse_profile(std::string(kScene) + "phi_end = 0.66\n", "<one>");
  ASSERT_EQ(one.protocol.legs.size(), 1u);
  EXPECT_EQ(one.protocol.legs[0].phi, 0.66);
  EXPECT_EQ(one.protocol.legs[0].rate, 1e-5);
  EXPECT_EQ(leg_plan(one, 0, 0.68).rate, one.protocol.rate);
  EXPECT_FALSE(one.protocol.legs_given);
  const Profile cycles = parse_profile(std::string(kScene) + "repeat = 3\n[[protocol.legs]]\nphi = 0.7\n"
                                                             "[[protocol.legs]]\nphi = 0.68\nrate = \"XS\"\n",
                                       "<cycles>");
  ASSERT_EQ(cycles.protocol.legs.size(), 6u);
  EXPECT_EQ(cycles.protocol.legs[5].phi, 0.68);
  EXPECT_EQ(cycles.protocol.legs[5].rate, -rate_from_label("XS", time_unit(cycles.scene.material, 2.0)));
  EXPECT_EQ(cycles.protocol.phi_end, 0.68);
  // A resume parses the resolved text again: it must give the same legs.
  const Profile again = parse_profile(cycles.resolved, "<resolved>");
  EXPECT_EQ(again.resolved, cycles.resolved);
  EXPECT_EQ(describe_legs(again.protocol.legs), describe_legs(cycles.protocol.legs));
}

struct Column {
  std::vector<double> v;
  double operator[](std::size_t i) const { return v[i]; }
};
Column column(const std::map<std::string, std::vector<char>>& d, const std::string& name, bool integer = false) {
  const std::vector<char>& raw = d.at(name);
  Column c;
  c.v.resize(raw.size() / 8);
  for (std::size_t i = 0; i < c.v.size(); ++i) {
    if (integer) {
      std::int64_t x;
      std::memcpy(&x, raw.data() + 8 * i, 8);
      c.v[i] = static_cast<double>(x);
    } else {
      std::memcpy(&c.v[i], raw.data() + 8 * i, 8);
    }
  }
  return c;
}

struct CycleRun : ::testing::Test {
  static inline const fs::path dir = fs::temp_directory_path() / ("jamdem-legs-" + std::to_string(::getpid()));
  static inline std::map<std::string, std::vector<char>> series;
  static void SetUpTestSuite() {
    start_run(parse_profile(kCycle, "<cycle>"), dir, false);
    series = read_datasets(dir / "series.h5");
  }
  static void TearDownTestSuite() { fs::remove_all(dir); }
  // The rows of leg k: [first, last].
  static std::pair<std::size_t, std::size_t> rows_of(std::int64_t k) {
    const Column leg = column(series, "leg", true);
    std::size_t first = leg.v.size(), last = 0;
    for (std::size_t i = 0; i < leg.v.size(); ++i)
      if (leg[i] == static_cast<double>(k)) first = std::min(first, i), last = i;
    return {first, last};
  }
};

TEST_F(CycleRun, LegsEndWhereTheScheduleSays) {
  const Profile p = parse_profile(kCycle, "<cycle>");
  const Column step = column(series, "step", true), phi = column(series, "phi"), L = column(series, "box_length"),
               pressure = column(series, "pressure");
  ASSERT_EQ(rows_of(4).second + 1, step.v.size()) << "every leg has rows";
  std::int64_t start = static_cast<std::int64_t>(step[0]);
  double first_total = 0;
  for (std::int64_t k = 0; k < 4; ++k) {
    const auto [first, last] = rows_of(k);
    // A leg begins at the step after the last one's end, at the volume
    // fraction it reached, and lasts the steps its plan gives from there;
    // the first is planned from phi_start (the preparation may have passed
    // it by one of its own steps).
    const double from = k == 0 ? p.protocol.phi_start : phi[first];
    const PhasePlan plan = leg_plan(p, k, from);
    EXPECT_EQ(step[first], static_cast<double>(start)) << "leg " << k;
    EXPECT_EQ(step[last], static_cast<double>(start + plan.steps - 1)) << "leg " << k;
    // The progress line's total, as each leg begins, stays what it was at
    // the first, to within what the preparation's overshoot of phi_start
    // moves the later legs' plans (each is planned from the phi the last
    // one reached; here 269 steps), and near the estimate made before the
    // preparation. Leaving out a later leg would miss by thousands.
    State at_leg;
    at_leg.phase = Phase::Compression;
    at_leg.leg = k;
    at_leg.phase_start_step = start;
    at_leg.phase_steps = plan.steps;
    const auto total = static_cast<double>(planned_steps(p, at_leg, phi[first]));
    if (k == 0) first_total = total;
    EXPECT_NEAR(total, first_total, 0.005 * total) << "leg " << k;
    EXPECT_NEAR(total, static_cast<double>(protocol_steps(p)), 0.01 * total) << "leg " << k;
    if (p.protocol.legs[k].kind == Leg::Kind::Phi) {
      // It strains the box by ln(target / from), to within one step.
      const double one_step = std::abs(plan.rate) * p.dt();
      const double strain = std::log(phi[last] / phi[first]) - plan.rate * p.dt();
      EXPECT_LT(std::abs(strain - std::log(p.protocol.legs[k].phi / from)), one_step) << "leg " << k;
    } else {
      for (std::size_t i = first; i <= last; ++i) EXPECT_EQ(L[i], L[first]) << "a hold keeps the box";
      EXPECT_GT(last - first, 20u) << "a hold has rows spaced in log(time)";
    }
    start += plan.steps;
  }
  // The pressure leg: ends at its first row below the target, well above phi_limit.
  const auto [first, last] = rows_of(4);
  for (std::size_t i = first; i < last; ++i) EXPECT_GT(pressure[i], 1e-6);
  EXPECT_LE(pressure[last], 1e-6);
  EXPECT_GT(phi[last], 0.63);
  EXPECT_LT(phi[last], 0.67);
}

// Reloading an unloaded elastic state retraces the unloading: the same C*
// (within one contact) and the same p within the stresses the rate itself
// causes. Those are the dashpots': gamma_n times the relative normal
// velocities, bounded per contact by twice the particles' rms non-affine
// speed sqrt(2 E_k / M), over the contact virial's 1 / (3V) times the
// largest contact distance d_max. (The first loading from the relaxed
// preparation is not retraced: it makes contacts near phi_start that stay.)
TEST_F(CycleRun, ReloadingRetracesTheUnloadingWithinTheDashpotStresses) {
  const Profile p = parse_profile(kCycle, "<cycle>");
  const Column phi = column(series, "phi"), pressure = column(series, "pressure"),
               cstar = column(series, "coordination_nonrattler"), ek = column(series, "kinetic_energy"),
               contacts = column(series, "contacts", true), L = column(series, "box_length"),
               rattlers = column(series, "rattler_fraction");
  const auto [u0, u1] = rows_of(1);
  const auto [r0, r1] = rows_of(2);
  const double N = static_cast<double>(p.scene.particles), d_max = p.scene.d_max();
  const double mass = N * std::acos(-1.0) / 6 * p.scene.material.density *
                      std::pow(p.scene.mean_diameter, 3);  // within 10%: <d^3> of the sizes vs <d>^3, a bound's scale
  auto dashpot = [&](std::size_t i) {
    return p.scene.material.viscosity * 2 * std::sqrt(2 * ek[i] / mass) * contacts[i] * d_max / (3 * std::pow(L[i], 3));
  };
  std::size_t compared = 0;
  for (std::size_t r = r0; r <= r1; ++r) {
    // The unloading row at the same phi level (both legs' rows are at the
    // multiples of every_phi), if any.
    for (std::size_t u = u0; u <= u1; ++u) {
      if (std::abs(phi[u] - phi[r]) > 1e-6) continue;
      ++compared;
      EXPECT_LE(std::abs(pressure[r] - pressure[u]), 3 * (dashpot(r) + dashpot(u)))
          << "phi " << phi[r] << ": p " << pressure[r] << " reloading, " << pressure[u] << " unloading";
      const double one_contact = 2 / (N * (1 - rattlers[r]));
      EXPECT_LE(std::abs(cstar[r] - cstar[u]), one_contact * 1.01) << "phi " << phi[r];
    }
  }
  EXPECT_GE(compared, 15u);
}

}  // namespace
}  // namespace jamdem::test
