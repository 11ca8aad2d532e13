// Blow-up detection: the engine's message says what the failing block saw.
#include <gtest/gtest.h>

#include <limits>

#include "tests/support.hpp"

namespace jamdem::test {
namespace {

TEST(BlowUp, NonFinitePositionsAreNamedAsSuch) {
  // A finite block, then a velocity turns NaN in the middle of the next one.
  const Profile profile = reduced_profile();
  State st = hand_built({1.0, 1.0}, {0.25, 0.25, 0.25, 0.75, 0.75, 0.75}, 40.0, 1.0);
  st.strain_rate = 0;
  Engine engine(profile, st);
  engine.run(10, false);
  st.particles.dsx[0] = std::numeric_limits<double>::quiet_NaN();
  try {
    engine.run(10, false);
    FAIL() << "a NaN position was not caught";
  } catch (const BlowUp& e) {
    EXPECT_NE(std::string(e.what()).find("positions are not finite"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace jamdem::test
