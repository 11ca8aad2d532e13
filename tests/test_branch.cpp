// Branching (src/branch.hpp): a branch with the parent's profile is the
// parent's continuation bit for bit; one at another rate starts a fresh
// compression at the branch point and says where it came from; bad branch
// points are refused before anything is written.
#include <gtest/gtest.h>
#include <hdf5.h>
#include <unistd.h>

#include <cmath>
#include <fstream>
#include <tuple>

#include "src/branch.hpp"
#include "src/checkpoint.hpp"
#include "src/h5.hpp"
#include "src/phase_plan.hpp"
#include "src/run.hpp"
#include "src/run_directory.hpp"
#include "src/snapshots.hpp"
#include "tests/run_binary.hpp"
#include "tests/support.hpp"

namespace jamdem::test {
namespace {

namespace fs = std::filesystem;

const char* kParent = R"(
[scene]
particles = 300
seed = 11
[protocol]
mix_time = 20.0
prepare_rate = -1e-2
relax_time = 20.0
phi_start = 0.62
phi_end = 0.665
rate = -3e-4
[output]
every_phi = 2e-4
checkpoint_every_steps = 3000
)";

// One parent run for all the tests; each test's branches go in its own directory.
struct Branching : ::testing::Test {
  static inline const fs::path root = fs::temp_directory_path() / ("jamdem-branch-" + std::to_string(::getpid()));
  static inline const fs::path parent = root / "parent";
  const Profile parent_profile = parse_profile(kParent, "<branch test>");
  fs::path dir = root / ::testing::UnitTest::GetInstance()->current_test_info()->name();
  static void SetUpTestSuite() { start_run(parse_profile(kParent, "<branch test>"), parent, false); }
  static void TearDownTestSuite() { fs::remove_all(root); }
  void SetUp() override { fs::create_directories(dir); }
  // The older of the parent's two kept checkpoints, mid-compression.
  State older_checkpoint() {
    const std::vector<fs::path> kept = list_checkpoints(parent);
    EXPECT_EQ(kept.size(), 2u);
    return read_checkpoint(kept.back(), parent_profile.resolved);
  }
  std::string refusal(const std::string& spec, const Profile& child) {
    try {
      load_branch(parse_branch_point(spec), child);
    } catch (const BranchError& e) {
      return e.what();
    }
    return "(accepted)";
  }
};

TEST_F(Branching, WithTheParentsProfileItIsTheParentsContinuationBitForBit) {
  const State at = older_checkpoint();
  ASSERT_EQ(at.phase, Phase::Compression);
  ASSERT_GT(at.series.rows, 3);
  Branch b = load_branch(parse_branch_point(parent.string() + ":step=" + std::to_string(at.step)), parent_profile);
  EXPECT_TRUE(b.continues_clock);
  start_branch(parent_profile, std::move(b), dir / "branch", false);

  // The branch's rows are the parent's rows after the checkpoint.
  const auto whole = read_datasets(parent / "series.h5"), branch = read_datasets(dir / "branch" / "series.h5");
  const std::size_t parent_rows = doubles(whole.at("phi")).size();
  const std::size_t skip = static_cast<std::size_t>(at.series.rows);
  ASSERT_EQ(doubles(branch.at("phi")).size(), parent_rows - skip);
  for (const auto& [name, raw] : whole) {
    const std::size_t row_bytes = raw.size() / parent_rows;
    const std::vector<char> tail(raw.begin() + static_cast<std::ptrdiff_t>(skip * row_bytes), raw.end());
    EXPECT_EQ(tail, branch.at(name)) << name;
  }
  const State a = read_checkpoint(list_checkpoints(parent).front(), parent_profile.resolved);
  const State c = read_checkpoint(list_checkpoints(dir / "branch").front(), parent_profile.resolved);
  ASSERT_EQ(c.phase, Phase::Done);
  EXPECT_EQ(a.step, c.step);
  EXPECT_EQ(a.particles.sx, c.particles.sx);
  EXPECT_EQ(a.particles.dsz, c.particles.dsz);
}

TEST_F(Branching, AtAnotherRateANewCompressionStartsAtTheBranchPointAndSaysWhereItCameFrom) {
  const Profile onward = parse_profile(kParent, "<child>", {"protocol.rate=-1e-3", "protocol.phi_end=0.675"});
  Branch b = load_branch(parse_branch_point(parent.string()), onward);  // the final state, phi 0.665
  EXPECT_FALSE(b.continues_clock);
  const std::int64_t step = b.step;
  const double phi = b.phi;
  // The parent ends within a step of its fast compression past phi_end
  // (where the fast compression overshot phi_start, the rest follows).
  EXPECT_NEAR(phi, 0.665, 1e-2 * onward.dt() * 0.665);
  // Its progress counts its own steps from the branch point on, not the
  // profile's from phi_start (which the parent took at another rate).
  const std::int64_t own = steps_between(phi, 0.675, -1e-3, onward.dt());
  EXPECT_EQ(planned_steps(onward, b.state, phi), step + own);
  EXPECT_GT(std::abs(protocol_steps(onward) - (step + own)), own / 10);  // the planned total it had said
  start_branch(onward, std::move(b), dir / "faster", false);
  EXPECT_EQ(read_checkpoint(list_checkpoints(dir / "faster").front(), onward.resolved).step, step + own);
  const auto s = read_datasets(dir / "faster" / "series.h5");
  const std::vector<double> p = doubles(s.at("phi")), t = doubles(s.at("time"));
  ASSERT_GT(p.size(), 10u);
  EXPECT_DOUBLE_EQ(p.front(), phi);  // the first row is the branch point itself
  EXPECT_NEAR(p.back(), 0.675, 2e-3 * onward.dt() * 0.675);  // the last row is a step before the end
  // phi(t) = phi_b exp(-edot_v (t - t_b)) at the branch's rate
  EXPECT_NEAR(p.back(), phi * std::exp(1e-3 * (t.back() - t.front())), 1e-12);
  h5::Handle file(H5Fopen((dir / "faster" / "series.h5").c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose);
  h5::Handle attr(H5Aopen(file, "branch_step", H5P_DEFAULT), H5Aclose);
  std::int64_t recorded = -1;
  H5Aread(attr, H5T_NATIVE_INT64, &recorded);
  EXPECT_EQ(recorded, step);

  // A branch of that branch at its rate and dt goes on with its clock, which
  // began at the first branch point (not at the profile's phi_start), and
  // ends where its own phi_end says.
  const Profile further = parse_profile(kParent, "<child>", {"protocol.rate=-1e-3", "protocol.phi_end=0.68"});
  Branch again = load_branch(parse_branch_point((dir / "faster").string()), further);
  EXPECT_TRUE(again.continues_clock);
  const std::int64_t planned = planned_steps(further, again.state, again.phi);
  start_branch(further, std::move(again), dir / "further", false);
  EXPECT_EQ(read_checkpoint(list_checkpoints(dir / "further").front(), further.resolved).step, planned);
  const std::vector<double> q = doubles(read_datasets(dir / "further" / "series.h5").at("phi"));
  EXPECT_NEAR(q.back(), 0.68, 2e-3 * further.dt() * 0.68);
}

TEST_F(Branching, AnotherDrivingStartsItsOwnCompressionAtTheBranchPoint) {
  // At the parent's rate and dt, a quasi-static or growth branch once went on
  // with the parent's strain clock: AQS wrote no row, growth scaled the
  // masses from the parent's phi_start.
  for (const char* driving : {"quasistatic", "growth"}) {
    const Profile child = parse_profile(kParent, "<child>", {std::string("protocol.driving=") + driving,
                                                             "protocol.phi_end=0.667", "quasistatic.dphi=5e-4"});
    Branch b = load_branch(parse_branch_point(parent.string()), child);
    EXPECT_FALSE(b.continues_clock) << driving;
  }
  const Profile aqs = parse_profile(kParent, "<child>", {"protocol.driving=quasistatic", "protocol.phi_end=0.667",
                                                         "quasistatic.dphi=5e-4", "quasistatic.force_tolerance=1e-8"});
  Branch b = load_branch(parse_branch_point(parent.string()), aqs);
  const double phi = b.phi;
  start_branch(aqs, std::move(b), dir / "aqs", false);
  const auto s = read_datasets(dir / "aqs" / "series.h5");
  const std::vector<double> p = doubles(s.at("phi"));
  const std::vector<std::int64_t> converged = integers(s.at("minimisation_converged"));
  ASSERT_GE(p.size(), 4u) << "a minimised state at the branch point and at every strain step";
  EXPECT_DOUBLE_EQ(p.front(), phi);
  EXPECT_NEAR(p.back(), 0.667, 1e-12);
  for (std::int64_t c : converged) EXPECT_EQ(c, 1);
}

TEST_F(Branching, FromASnapshotTheCompressionStartsAtItsParticlesAndBox) {
  const fs::path snapshot = SnapshotWriter::file_of(parent, 2);
  ASSERT_TRUE(fs::exists(snapshot));
  h5::Handle file(H5Fopen(snapshot.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose);
  double L = 0, phi = 0;
  std::int64_t step = 0;
  for (auto [name, type, to] : {std::tuple{"box_length", H5T_NATIVE_DOUBLE, static_cast<void*>(&L)},
                                std::tuple{"phi", H5T_NATIVE_DOUBLE, static_cast<void*>(&phi)},
                                std::tuple{"step", H5T_NATIVE_INT64, static_cast<void*>(&step)}}) {
    h5::Handle a(H5Aopen(file, name, H5P_DEFAULT), H5Aclose);
    H5Aread(a, type, to);
  }
  std::vector<double> x(3 * 300);
  h5::Handle set(H5Dopen2(file, "position", H5P_DEFAULT), H5Dclose);
  H5Dread(set, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, x.data());

  Branch b = load_branch(parse_branch_point(parent.string() + ":snapshot=2"), parent_profile);
  EXPECT_FALSE(b.continues_clock);
  EXPECT_EQ(b.step, step);
  EXPECT_NEAR(b.phi, phi, 1e-12);
  const Particles& p = b.state.particles;
  for (std::size_t i = 0; i < 300; ++i) EXPECT_NEAR(L * p.sx[i], x[3 * i], 1e-15 * L) << i;  // id order
  start_branch(parent_profile, std::move(b), dir / "from-snapshot", false);
  const auto s = read_datasets(dir / "from-snapshot" / "series.h5");
  EXPECT_NEAR(doubles(s.at("phi")).front(), phi, 1e-12);  // its first row is the snapshot's state
  EXPECT_NE(refusal(parent.string() + ":snapshot=999", parent_profile).find("holds no snapshot 999 (it holds 0 to"),
            std::string::npos);
  // RUN:phi=X takes the snapshot nearest X: snapshot 2's phi, a little off, gives snapshot 2.
  const BranchPoint near = parse_branch_point(parent.string() + ":phi=" + std::to_string(phi + 4e-4));
  EXPECT_EQ(snapshot_nearest(parent, *near.phi), 2);
  const Branch by_phi = load_branch(near, parent_profile);
  EXPECT_EQ(by_phi.checkpoint, snapshot);
  EXPECT_EQ(by_phi.step, step);
  EXPECT_NE(refusal(parent.string() + ":phi=0.3", parent_profile).find("no snapshot lies within 0.005 of it"),
            std::string::npos);
  EXPECT_NE(refusal(parent.string() + ":phi=1.5", parent_profile).find("is not a volume fraction"), std::string::npos);
}

TEST_F(Branching, BadBranchPointsAreRefusedNamingTheProblem) {
  auto has = [](const std::string& message, const std::string& part) {
    EXPECT_NE(message.find(part), std::string::npos) << message;
  };
  has(refusal((dir / "absent").string(), parent_profile), "no such run directory");
  has(refusal(parent.string() + ":step=12", parent_profile), "keeps no intact checkpoint of step 12");
  has(refusal(parent.string() + ":step=x", parent_profile), "not a step number");
  has(refusal(parent.string(), parse_profile(kParent, "<c>", {"scene.particles=200"})),
      "scene.particles 300 -> 200");
  has(refusal(parent.string(), parse_profile(kParent, "<c>", {"contact.stiffness=2e5"})), "contact.stiffness");
  has(refusal(parent.string(), parse_profile(kParent, "<c>", {"protocol.phi_end=0.64", "protocol.rate=-1e-3"})),
      "cannot be reached from there");
  {
    RunDirectory busy(parent, RunDirectory::Mode::Resume);  // holds the lock, as a running resume does
    has(refusal(parent.string(), parent_profile), "writing that run now");
  }
  // And the CLI: the same refusal as an error, and nothing written.
  const Result r = jamdem("run --from " + parent.string() + " --set scene.particles=200 --out " + (dir / "b").string());
  EXPECT_EQ(r.status, 2) << r.output;
  has(r.output, "scene.particles 300 -> 200");
  EXPECT_FALSE(fs::exists(dir / "b"));
  const Result self = jamdem("run --from " + parent.string() + " --set protocol.phi_end=0.67 --overwrite --out " +
                             parent.string());
  EXPECT_EQ(self.status, 2) << self.output;
  has(self.output, "is the parent run itself");
  EXPECT_TRUE(fs::exists(parent / "series.h5"));
}

TEST_F(Branching, TheCommandLineInheritsTheParentsProfile) {
  const auto read_file = [](const fs::path& p) {
    std::ifstream in(p);
    return std::string(std::istreambuf_iterator<char>(in), {});
  };
  const Result r = jamdem("run --from " + parent.string() + " --set protocol.phi_end=0.667 --threads 1 --out " +
                          (dir / "onward").string());
  ASSERT_EQ(r.status, 0) << r.output;
  const fs::path final_checkpoint = list_checkpoints(dir / "onward").front();
  const State last = read_checkpoint(final_checkpoint, checkpoint_profile(final_checkpoint));
  EXPECT_EQ(last.phase, Phase::Done);
  EXPECT_NE(r.output.find("the parent's compression goes on"), std::string::npos) << r.output;
  EXPECT_EQ(parse_profile(read_file(dir / "onward" / "profile.toml"), "onward").resolved,
            parse_profile(kParent, "<branch test>", {"protocol.phi_end=0.667"}).resolved);

  // At a slow rate the branch derives its own skin (the parent's was its
  // rate's), and keeps one it is given.
  for (const auto& [set, skin] : {std::pair{"", 0.03}, std::pair{" --set numerics.skin=0.2", 0.2}}) {
    const fs::path slow = dir / ("slow" + std::to_string(skin));
    const Result s = jamdem("run --from " + parent.string() + " --set protocol.rate=XXXS --set protocol.phi_end=0.6655" +
                            set + " --threads 1 --out " + slow.string());
    ASSERT_EQ(s.status, 0) << s.output;
    EXPECT_EQ(parse_profile(read_file(slow / "profile.toml"), "slow").numerics.skin, skin);
  }
}

}  // namespace
}  // namespace jamdem::test
