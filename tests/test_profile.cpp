// Profiles: defaults, labels, --set overrides and every bad-input message.
#include <gtest/gtest.h>

#include <filesystem>

#include "src/profile.hpp"

namespace jamdem::test {
namespace {

// The message of the ProfileError that parsing `text` with `overrides` throws.
std::string error_of(const std::string& text, const std::vector<std::string>& overrides = {}) {
  try {
    parse_profile(text, "p.toml", overrides);
  } catch (const ProfileError& e) {
    return e.what();
  }
  return "(no error)";
}

// The paper's values, except the time step: t_c/10, where the paper's
// t_c/50 changed no observable beyond its noise (docs/results.md).
TEST(Profile, DefaultsAreThePapersValuesAndTheEnsemblesTimeStep) {
  const Profile p = parse_profile("", "p.toml");
  EXPECT_EQ(p.scene.particles, 1000);
  EXPECT_DOUBLE_EQ(p.scene.d_min(), 4.0 / 3);
  EXPECT_DOUBLE_EQ(p.scene.d_max(), 8.0 / 3);
  EXPECT_NEAR(p.dt(), 0.0350344, 1e-6);  // t_c/10 (SPEC section 4: the paper's t_c/50 = 0.00701)
  EXPECT_EQ(p.numerics.dt_over_tc, 0.1);
  EXPECT_EQ(p.numerics.prepare_dt_over_tc, 0.1);
  EXPECT_DOUBLE_EQ(p.protocol.rate, -1.05e-4);  // t_u = 0.4: label S is the paper's number
  EXPECT_NEAR(p.protocol.prepare_rate, -1e-3, 1e-15);
  EXPECT_NE(p.resolved.find("particles = 1000"), std::string::npos);
}

TEST(Profile, RateLabelsScaleWithTheTimeUnit) {
  // Reduced units: t_u = 1, so S is 1.05e-4 * 0.4 per unit time.
  const Profile p = parse_profile(
      "[scene]\nmean_diameter = 1.0\ndensity = 1.0\n[contact]\nstiffness = 1.0\nviscosity = 0.025\n"
      "background_viscosity = 0.0025\n[protocol]\nrate = \"XS\"\n",
      "p.toml");
  EXPECT_NEAR(p.protocol.rate, -1.05e-5 * 0.4, 1e-20);
  EXPECT_EQ(p.protocol.rate_label, "XS");
}

TEST(Profile, SetOverridesAnyKey) {
  const Profile p = parse_profile("[scene]\nparticles = 1000\n", "p.toml",
                                  {"scene.particles=500", "protocol.rate=XS", "numerics.skin=0.05"});
  EXPECT_EQ(p.scene.particles, 500);
  EXPECT_DOUBLE_EQ(p.protocol.rate, -1.05e-5);
  EXPECT_DOUBLE_EQ(p.numerics.skin, 0.05);
  const Profile q = parse_profile("", "p.toml", {"protocol.rate=2e-5", "protocol.phi_end=0.55"});
  EXPECT_DOUBLE_EQ(q.protocol.rate, 2e-5);  // a number with a sign: decompression
}

// The default skin follows the fastest leg's rate (what measured fastest,
// bench/README.md step 8), in the labels' units whatever the time unit; a
// given skin stands; quasi-static driving keeps 0.1.
TEST(Profile, TheDefaultSkinThinsWithTheRate) {
  const auto skin = [](const std::string& text) { return parse_profile(text, "p.toml").numerics.skin; };
  EXPECT_EQ(skin(""), 0.1);  // S
  EXPECT_EQ(skin("[protocol]\nrate = \"XS\"\n"), 0.1);
  EXPECT_EQ(skin("[protocol]\nrate = \"XXS\"\n"), 0.05);
  EXPECT_EQ(skin("[protocol]\nrate = \"XXXS\"\n"), 0.03);
  EXPECT_EQ(skin("[protocol]\nrate = \"XXXXS\"\n"), 0.03);
  EXPECT_EQ(skin("[protocol]\nrate = -1.05e-7\n"), 0.03);  // a number: XXXS at t_u = 0.4
  EXPECT_EQ(skin("[contact]\nstiffness = 4e5\n[protocol]\nrate = \"XXS\"\n"), 0.05);  // another time unit
  EXPECT_EQ(skin("[protocol]\nrate = \"XXXS\"\n[numerics]\nskin = 0.2\n"), 0.2);
  EXPECT_EQ(skin("[protocol]\nrate = \"XXXS\"\ndriving = \"quasistatic\"\n"), 0.1);
  // cycles: the fastest leg decides
  EXPECT_EQ(skin("[protocol]\nrate = \"XXXS\"\n[[protocol.legs]]\nphi = 0.66\n"
                 "[[protocol.legs]]\nphi = 0.62\nrate = \"XS\"\n"), 0.1);
  EXPECT_NE(parse_profile("[protocol]\nrate = \"XXS\"\n", "p.toml").resolved.find("skin = 0.05"), std::string::npos);
}

TEST(Profile, ParticleCountFitsTheNeighbourListsIndexWidths) {
  // 32-bit list offsets hold 2^32 - 1 entries: 2^25 particles at the 128
  // entries a particle the profile check allows for (src/profile.cpp).
  EXPECT_EQ(error_of("[scene]\nparticles = 33554432\n"), "(no error)");
  for (const char* n : {"33554433", "2147483648"}) {
    const std::string e = error_of(std::string("[scene]\nparticles = ") + n + "\n");
    EXPECT_NE(e.find("'scene.particles' must be between 2 and 33554432"), std::string::npos) << e;
    EXPECT_NE(e.find("32-bit"), std::string::npos) << e;
  }
}

// A real key given an integer no double holds exactly (beyond 2^53) was an
// uncaught std::bad_optional_access (libFuzzer, tests/fuzz/fuzz_profile).
TEST(Profile, AnIntegerBeyondTwoToThe53IsRefusedForARealKey) {
  EXPECT_EQ(error_of("[scene]\ndensity = 9007199254740992\n"), "(no error)");  // 2^53: exact
  const std::string big = "50000000000000001";
  for (const std::string& e : {error_of("[numerics]\ndt_over_tc = " + big + "\n"),
                               error_of("", {"numerics.dt_over_tc=" + big})}) {
    EXPECT_NE(e.find("'numerics.dt_over_tc' = " + big + " is an integer beyond 2^53"), std::string::npos) << e;
    EXPECT_NE(e.find("write it as a real"), std::string::npos) << e;
  }
  const std::string rate = error_of("[protocol]\nrate = -9007199254740993\n");
  EXPECT_NE(rate.find("'protocol.rate' = -9007199254740993 is an integer beyond 2^53"), std::string::npos) << rate;
}

TEST(Profile, BadInputNamesTheKeyAndTheFix) {
  EXPECT_NE(error_of("[scene]\nparticle = 5\n").find("unknown key 'scene.particle'"), std::string::npos);
  EXPECT_NE(error_of("[scene]\nparticle = 5\n").find("scene.particles"), std::string::npos);  // the fix
  EXPECT_NE(error_of("[scen]\n").find("unknown section [scen]"), std::string::npos);
  EXPECT_NE(error_of("[scene]\nparticles = \"many\"\n").find("'scene.particles' must be an integer"),
            std::string::npos);
  EXPECT_NE(error_of("[scene]\nparticles = 1\n").find("'scene.particles' must be between 2"), std::string::npos);
  EXPECT_NE(error_of("[scene]\nsize_ratio = 0.5\n").find("'scene.size_ratio' must be at least 1"),
            std::string::npos);
  EXPECT_NE(error_of("[protocol]\nphi_end = 1.2\n").find("'protocol.phi_end' must lie strictly between 0 and 1"),
            std::string::npos);
  EXPECT_NE(error_of("[protocol]\nphi_start = 0\n").find("'protocol.phi_start'"), std::string::npos);
  EXPECT_NE(error_of("[protocol]\nphi_end = 0.5\n").find("must exceed protocol.phi_start: a negative rate compresses"),
            std::string::npos);
  EXPECT_NE(error_of("[protocol]\nrate = 1e-4\n").find("must be below protocol.phi_start"), std::string::npos);
  EXPECT_NE(error_of("[protocol]\nrate = \"SLOW\"\n").find("unknown rate label 'SLOW'"), std::string::npos);
  EXPECT_NE(error_of("[numerics]\ndt_over_tc = 0.3\n").find("beyond the stability limit"), std::string::npos);
  EXPECT_EQ(error_of("[numerics]\ndt_over_tc = 0.3\nforce_dt = true\n"), "(no error)");
  EXPECT_NE(error_of("[contact]\nviscosity = 1e6\n").find("overdamped"), std::string::npos);
  EXPECT_NE(error_of("x = [1,\n").find("p.toml:"), std::string::npos);  // position of a syntax error
  EXPECT_NE(error_of("", {"scene.nope=3"}).find("unknown key 'scene.nope'"), std::string::npos);
  EXPECT_NE(error_of("", {"particles"}).find("key=value"), std::string::npos);
  EXPECT_NE(error_of("", {"scene.particles=lots"}).find("'scene.particles' must be an integer"),
            std::string::npos);
}

}  // namespace
}  // namespace jamdem::test

namespace jamdem::test {
namespace {

TEST(Profile, EveryShippedProfileIsValid) {
  int count = 0;
  for (const auto& entry : std::filesystem::directory_iterator(JAMDEM_SOURCE_DIR "/profiles")) {
    if (entry.path().extension() != ".toml") continue;
    EXPECT_NO_THROW(load_profile(entry.path().string())) << entry.path();
    ++count;
  }
  EXPECT_GE(count, 9);  // demo plus the paper's set
}

}  // namespace
}  // namespace jamdem::test
