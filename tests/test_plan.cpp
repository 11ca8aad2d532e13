// Campaign plans: the cross product of the axes, run names, the base profile
// and the plan's own sections; every bad plan refused before anything is
// written; a changed plan refused with the runs and keys that would change.
#include <gtest/gtest.h>

#include <fstream>

#include "src/campaign_dir.hpp"
#include "src/plan.hpp"

namespace jamdem::test {
namespace {

namespace fs = std::filesystem;

class Plans : public ::testing::Test {
 protected:
  fs::path dir = fs::temp_directory_path() / ("jamdem-plan-" + std::to_string(::getpid()) + "-" +
                                              ::testing::UnitTest::GetInstance()->current_test_info()->name());
  void SetUp() override {
    fs::create_directories(dir);
    std::ofstream(dir / "base.toml") << "[scene]\nparticles = 300\nseed = 9\n[protocol]\nrate = \"XS\"\n";
  }
  void TearDown() override { fs::remove_all(dir); }
  Plan parse(const std::string& text) { return parse_plan(text, "plan.toml", dir); }
  std::string error_of(const std::string& text) {
    try {
      parse(text);
    } catch (const ProfileError& e) {
      return e.what();
    }
    return "(accepted)";
  }
  void refused(const std::string& text, const std::string& needle) {
    const std::string e = error_of(text);
    EXPECT_NE(e.find(needle), std::string::npos) << "plan:\n" << text << "\nsaid: " << e;
  }
};

TEST_F(Plans, ExpandToTheCrossProductWithReadableUniqueNames) {
  const Plan p = parse(
      "[plan]\nprofile = \"base.toml\"\nthreads = 2\n"
      "[axes]\nscene.seed = [1, 2, 3]\nprotocol.rate = [\"XS\", -2.5e-5]\n"
      "[protocol]\nphi_start = 0.62\n");
  EXPECT_EQ(p.threads, 2);
  ASSERT_EQ(p.runs.size(), 6u);
  // Axes in key order, the last fastest.
  EXPECT_EQ(p.runs[0].name, "rate-XS_seed-1");
  EXPECT_EQ(p.runs[1].name, "rate-XS_seed-2");
  EXPECT_EQ(p.runs[3].name, "rate--2.5e-05_seed-1");
  for (const PlannedRun& r : p.runs) {
    EXPECT_EQ(r.profile.scene.particles, 300);      // from the base profile
    EXPECT_EQ(r.profile.protocol.phi_start, 0.62);  // from the plan's own section
  }
  EXPECT_EQ(p.runs[4].profile.scene.seed, 2u);
  EXPECT_EQ(p.runs[4].profile.protocol.rate, -2.5e-5);
  EXPECT_EQ(p.runs[0].profile.protocol.rate_label, "XS");
  // The resolved profile is what `jamdem run base.toml --set ...` resolves.
  const Profile direct = load_profile((dir / "base.toml").string(),
                                      {"scene.seed=2", "protocol.rate=-2.5e-5", "protocol.phi_start=0.62"});
  EXPECT_EQ(p.runs[4].profile.resolved, direct.resolved);
}

TEST_F(Plans, DerivedKeysFollowTheAxes) {
  // prepare_rate is derived from the time unit, which the stiffness changes.
  const Plan p = parse("[plan]\nprofile = \"base.toml\"\n[axes]\ncontact.stiffness = [1e5, 4e5]\n");
  ASSERT_EQ(p.runs.size(), 2u);
  EXPECT_NEAR(p.runs[1].profile.protocol.prepare_rate / p.runs[0].profile.protocol.prepare_rate, 2.0, 1e-12);
}

TEST_F(Plans, AxesSharingALastNameUseTheirWholeKeys) {
  const Plan p = parse("[axes]\noutput.every_phi = [1e-4]\nsnapshots.every_phi = [0.01, 0.02]\n");
  EXPECT_EQ(p.runs[1].name, "output.every_phi-1e-04_snapshots.every_phi-0.02");
}

TEST_F(Plans, BadPlansAreRefusedNamingTheProblem) {
  refused("[axes]\nscene.particels = [1, 2]\n", "unknown key 'scene.particels'");
  refused("[scene]\nparticels = 5\n[axes]\nscene.seed = [1]\n", "unknown key 'scene.particels'");
  refused("[plan]\nthreds = 2\n", "unknown key 'plan.threds'");
  refused("[axes]\nscene.seed = []\n", "axis 'scene.seed' is empty");
  refused("[axes]\nscene.seed = 3\n", "axis 'scene.seed' must be a list");
  refused("[axes]\nscene.seed = [1, -2]\n", "run 'seed--2' (scene.seed = -2)");
  refused("[axes]\nscene.seed = [1, -2]\n", "'scene.seed' must be zero or positive");
  refused("[axes]\nscene.seed = [1, 2]\n[scene]\nseed = 4\n", "'scene.seed' is both an axis and fixed");
  refused("[axes]\n\"scene.seed\" = [1]\nscene.seed = [2]\n", "axis 'scene.seed' is given twice");
  refused("[axes]\nscene.size_ratio = [2, 2.0]\n", "would share the directory name 'size_ratio-2'");
  refused("[plan]\nprofile = \"missing.toml\"\n", "cannot read profile");
  refused("[plan]\nthreads = 0\n", "'plan.threads' must be an integer between 1 and 4096");
  refused("[axes\n", "not valid TOML");
}

TEST_F(Plans, AChangedPlanIsRefusedNamingTheRunsAndKeys) {
  const fs::path out = dir / "campaign";
  const Plan first = parse("[axes]\nscene.seed = [1, 2]\n[scene]\nparticles = 100\n");
  const Campaign c = open_campaign(first, out, false);
  ASSERT_EQ(c.runs.size(), 2u);
  EXPECT_TRUE(fs::exists(out / "campaign.toml"));
  EXPECT_EQ(read_campaign(out).runs[1].profile, first.runs[1].profile.resolved);
  EXPECT_NO_THROW(open_campaign(first, out, false));  // the same plan again: continue

  const auto listing = [&] {
    std::vector<std::string> files;
    for (const auto& e : fs::recursive_directory_iterator(out))
      files.push_back(e.path().string() + std::to_string(fs::last_write_time(e.path()).time_since_epoch().count()));
    return files;
  };
  const auto before = listing();
  auto error_of_open = [&](const std::string& text, bool add) {
    try {
      open_campaign(parse(text), out, add);
    } catch (const CampaignError& e) {
      return std::string(e.what());
    }
    return std::string("(accepted)");
  };
  const std::string changed = error_of_open("[axes]\nscene.seed = [1, 2]\n[scene]\nparticles = 200\n", false);
  EXPECT_NE(changed.find("these runs would change"), std::string::npos) << changed;
  EXPECT_NE(changed.find("seed-2: scene.particles 100 -> 200"), std::string::npos) << changed;
  const std::string dropped = error_of_open("[axes]\nscene.seed = [1]\n[scene]\nparticles = 100\n", true);
  EXPECT_NE(dropped.find("not in the plan any more:\n  seed-2"), std::string::npos) << dropped;
  const std::string grown = "[axes]\nscene.seed = [1, 2, 3]\n[scene]\nparticles = 100\n";
  EXPECT_NE(error_of_open(grown, false).find("pass --add"), std::string::npos);
  EXPECT_EQ(listing(), before);  // nothing written by any refusal

  const Campaign added = open_campaign(parse(grown), out, true);
  ASSERT_EQ(added.runs.size(), 3u);
  EXPECT_EQ(added.runs[2].name, "seed-3");
  EXPECT_EQ(read_campaign(out).runs.size(), 3u);
}

// A campaign begun by an older jamdem stored its runs' profiles without the
// keys added since: under today's defaults they are the same profiles, and
// re-running the plan continues it.
TEST_F(Plans, AKeyAddedToJamdemSinceTheCampaignBeganChangesNoRun) {
  const fs::path out = dir / "campaign";
  const Plan plan = parse("[axes]\nscene.seed = [1, 2]\n");
  open_campaign(plan, out, false);
  for (const char* name : {"seed-1", "seed-2"}) {
    const fs::path stored = out / "profiles" / (std::string(name) + ".toml");
    std::ifstream in(stored);
    std::string text, line;
    while (std::getline(in, line))
      if (line.find("prepare_dt_over_tc") == std::string::npos) text += line + "\n";
    ASSERT_NE(text, read_campaign(out).runs[0].profile);
    std::ofstream(stored) << text;
  }
  EXPECT_NO_THROW(open_campaign(plan, out, false));
  const std::string changed = [&] {
    try {
      open_campaign(parse("[axes]\nscene.seed = [1, 2]\n[numerics]\nprepare_dt_over_tc = 0.01\n"), out, false);
    } catch (const CampaignError& e) {
      return std::string(e.what());
    }
    return std::string("(accepted)");
  }();
  EXPECT_NE(changed.find("seed-1: numerics.prepare_dt_over_tc 0.1"), std::string::npos) << changed;
  EXPECT_NE(changed.find("-> 0.01"), std::string::npos) << changed;
}

// The skin changes no result (tests/test_determinism.cpp): a plan that
// changes only it continues the campaign, and every run takes the new skin
// (a started one from its next sitting: tests/test_campaign.cpp). Any other
// numerics key is a change.
TEST_F(Plans, ANewSkinIsTakenByEveryRunAndChangesNothingElse) {
  const fs::path out = dir / "campaign";
  open_campaign(parse("[axes]\nscene.seed = [1, 2]\n"), out, false);
  const Plan thin = parse("[axes]\nscene.seed = [1, 2]\n[numerics]\nskin = 0.03\n");
  const Campaign c = open_campaign(thin, out, false);
  for (std::size_t k = 0; k < 2; ++k) {
    EXPECT_EQ(c.runs[k].profile, thin.runs[k].profile.resolved);
    EXPECT_EQ(read_campaign(out).runs[k].profile, thin.runs[k].profile.resolved);  // stored for its task
  }
  EXPECT_NO_THROW(open_campaign(thin, out, false));

  try {
    open_campaign(parse("[axes]\nscene.seed = [1, 2]\n[numerics]\nskin = 0.03\ndt_over_tc = 0.05\n"), out, false);
    FAIL() << "a new time step was accepted";
  } catch (const CampaignError& e) {
    EXPECT_NE(std::string(e.what()).find("seed-2: numerics.dt_over_tc 0.1 -> 0.05,"), std::string::npos) << e.what();
  }
}

TEST_F(Plans, ADirectoryHoldingOtherFilesIsRefused) {
  std::ofstream(dir / "other.txt") << "mine";
  try {
    open_campaign(parse("[axes]\nscene.seed = [1]\n"), dir, false);
    FAIL() << "accepted";
  } catch (const CampaignError& e) {
    EXPECT_NE(std::string(e.what()).find("already holds files but no campaign"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(fs::exists(dir / "campaign.toml"));
}

TEST(ShippedPlans, EveryOneExpandsWithEveryRunsProfileValid) {
  int count = 0;
  for (const auto& entry : fs::directory_iterator(JAMDEM_SOURCE_DIR "/plans")) {
    if (entry.path().extension() != ".toml") continue;
    try {
      EXPECT_GE(load_plan(entry.path()).runs.size(), 1u) << entry.path();
    } catch (const std::exception& e) {
      ADD_FAILURE() << entry.path() << ": " << e.what();
    }
    ++count;
  }
  EXPECT_GE(count, 10);
}

}  // namespace
}  // namespace jamdem::test
