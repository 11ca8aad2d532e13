// Event detection on synthetic K and p series: separated, overlapping and
// no events; participants and their extent on hand-made displacements.
#include <gtest/gtest.h>

#include <cmath>

#include "src/events.hpp"
#include "tests/support.hpp"

namespace jamdem::test {
namespace {

// A synthetic series: K = K_a * baseline except for exponential bursts.
struct Synthetic {
  struct Burst {
    int row;         // first row above the elastic value
    double height;   // K / (K_a baseline) at the peak
    double decay;    // rows per e-fold of decay
  };
  std::vector<Burst> bursts;
  Sample row(int k) const {
    Sample s;
    s.step = 1000 * k;
    s.phi = 0.64 + 1e-4 * k;
    s.box_length = 10;
    s.affine_energy_ratio = 1e-6;
    double excess = 1;
    for (const Burst& b : bursts)
      if (k >= b.row) excess += (b.height - 1) * std::exp(-(k - b.row) / b.decay);
    s.energy_ratio = k < 5 ? 10.0 : 1e-4 * excess;  // unjammed for the first rows
    s.pressure = 1e-3 * k - 0.01 * (k > 50);           // a drop at row 50
    s.coordination_nonrattler = 6.0;
    return s;
  }
};

// Every event of `rows` rows, the last of them the end of the compression.
std::vector<Event> detect_all(const Synthetic& synthetic, int rows) {
  const Profile profile = reduced_profile();
  State st = hand_built({1.0, 1.0}, {0.1, 0.1, 0.1, 0.6, 0.6, 0.6}, 10.0, 1.0);
  const Frame frame = frame_of(st.particles, nullptr);
  EventMemory memory;
  std::vector<Event> events;
  for (int k = 0; k < rows; ++k)
    if (auto e = detect_event(memory, profile.events, synthetic.row(k), frame, diameters_of(st.particles), 1.0,
                              k == rows - 1).ended)
      events.push_back(*e);
  return events;
}

TEST(Events, NoneInAnElasticSeries) { EXPECT_TRUE(detect_all(Synthetic{}, 200).empty()); }

TEST(Events, NotBeforeJamming) {
  Synthetic s;
  s.bursts = {{2, 1e4, 1.0}};  // a burst while K > 1: a gas, not an event
  EXPECT_TRUE(detect_all(s, 100).empty());
}

TEST(Events, SeparatedEventsAreFoundWithTheirBoundsAndPeaks) {
  Synthetic s;
  s.bursts = {{50, 1e4, 2.0}, {120, 1e3, 3.0}};
  const std::vector<Event> e = detect_all(s, 200);
  ASSERT_EQ(e.size(), 2u);
  EXPECT_EQ(e[0].start_step, 49000);  // the last elastic row before the rise
  // K/K_a falls below 10 x baseline where 1 + 1e4 exp(-k/2) < 10: k = 2 ln(1e4/9) = 14.0 -> row 65
  EXPECT_EQ(e[0].end_step, 65000);
  EXPECT_NEAR(e[0].peak_energy_ratio, 1e-4 * 1e4, 1e-9);
  EXPECT_DOUBLE_EQ(e[0].pressure_before, s.row(49).pressure);
  EXPECT_DOUBLE_EQ(e[0].pressure_after, s.row(51).pressure);  // the lowest, just after the drop at row 50
  EXPECT_LT(e[0].pressure_after, e[0].pressure_before);
  EXPECT_EQ(e[1].start_step, 119000);
  EXPECT_NEAR(e[1].phi_start, 0.64 + 119e-4, 1e-12);
}

TEST(Events, OverlappingBurstsMergeIntoOneEvent) {
  Synthetic s;
  s.bursts = {{50, 1e4, 2.0}, {58, 1e4, 2.0}};  // the second rises before the first has decayed
  const std::vector<Event> e = detect_all(s, 200);
  ASSERT_EQ(e.size(), 1u);
  EXPECT_EQ(e[0].start_step, 49000);
  EXPECT_EQ(e[0].end_step, 73000);  // 58 + 2 ln(1e4/9)
}

TEST(Events, FrequentEventsDoNotLiftTheBaselineWithTheirTails) {
  // Bursts every 20 rows whose tails are still decaying when the next one
  // comes (as in N = 3375 at rate XS): a plain running mean would climb on
  // the tails and miss the later bursts.
  Synthetic s;
  for (int row = 50; row < 200; row += 20) s.bursts.push_back({row, 300.0, 4.0});
  const std::vector<Event> e = detect_all(s, 220);
  ASSERT_EQ(e.size(), s.bursts.size());
  for (std::size_t k = 0; k < e.size(); ++k) EXPECT_EQ(e[k].start_step, 1000 * (s.bursts[k].row - 1));
}

TEST(Events, OneInProgressAtTheEndIsCataloguedTruncated) {
  Synthetic s;
  s.bursts = {{50, 1e4, 2.0}, {190, 1e4, 20.0}};
  const std::vector<Event> e = detect_all(s, 200);
  ASSERT_EQ(e.size(), 2u);
  EXPECT_EQ(e[0].truncated, 0);
  EXPECT_EQ(e[1].truncated, 1);
  EXPECT_EQ(e[1].start_step, 189000);
  EXPECT_EQ(e[1].end_step, 199000);
  EXPECT_NEAR(e[1].peak_energy_ratio, 1.0, 1e-9);
}

TEST(Events, ParticipantsAndExtentOfALocalRearrangement) {
  // 1000 particles on a grid; the 8 around the box corner (across the
  // periodic boundary) move by 0.3 <d>, everything else by 0.01.
  std::vector<double> before[3], after[3];
  const double L = 10;
  for (int i = 0; i < 1000; ++i) {
    const double s[3] = {(i % 10 + 0.5) / 10, (i / 10 % 10 + 0.5) / 10, (i / 100 + 0.5) / 10};
    const bool corner = (i % 10 == 0 || i % 10 == 9) && (i / 10 % 10 == 0 || i / 10 % 10 == 9) &&
                        (i / 100 == 0 || i / 100 == 9);
    for (int a = 0; a < 3; ++a) {
      before[a].push_back(s[a]);
      after[a].push_back(s[a] + (a == 0 ? (corner ? 0.3 : 0.01) / L : 0.0));
    }
  }
  Event e;
  measure_participants(before, after, L, 0.1, e);
  EXPECT_EQ(e.participants, 8);
  EXPECT_DOUBLE_EQ(e.participant_fraction, 0.008);
  // Centre at the corner (x shifted by 0.3), radius sqrt(3) * 0.5 (cube of side 1 around it).
  EXPECT_NEAR(std::min(e.center[1], L - e.center[1]), 0.0, 1e-9);
  EXPECT_NEAR(e.radius_of_gyration, std::sqrt(3.0) * 0.5, 1e-9);
}

}  // namespace
}  // namespace jamdem::test
