// Snapshots: what one holds (positions in the box, diameters by id, the
// non-affine displacement since the previous one), the XDMF index, resume
// pruning, and, in a real run with events, the snapshots around each event.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <algorithm>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "src/h5.hpp"
#include "src/run.hpp"
#include "src/snapshots.hpp"
#include "tests/support.hpp"

namespace jamdem::test {
namespace {

namespace fs = std::filesystem;

std::vector<double> read_doubles(const fs::path& file, const char* name) {
  const auto bytes = read_datasets(file, "/").at(name);
  std::vector<double> v(bytes.size() / sizeof(double));
  std::memcpy(v.data(), bytes.data(), bytes.size());
  return v;
}

template <class T>
T attribute(const fs::path& file, const char* name, hid_t type) {
  h5::Handle f(h5::check(H5Fopen(file.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), "open"), H5Fclose);
  h5::Handle a(h5::check(H5Aopen(f, name, H5P_DEFAULT), name), H5Aclose);
  T v{};
  h5::check(H5Aread(a, type, &v), name);
  return v;
}

std::string read_text(const fs::path& p) {
  std::ostringstream s;
  s << std::ifstream(p).rdbuf();
  return s.str();
}

std::size_t count_of(const std::string& text, const std::string& what) {
  std::size_t n = 0;
  for (std::size_t at = text.find(what); at != std::string::npos; at = text.find(what, at + 1)) ++n;
  return n;
}

class Snapshots : public ::testing::Test {
 protected:
  fs::path dir = fs::temp_directory_path() / ("jamdem-snapshots-" + std::to_string(::getpid()) + "-" +
                                              ::testing::UnitTest::GetInstance()->current_test_info()->name());
  void SetUp() override { fs::create_directories(dir); }
  void TearDown() override { fs::remove_all(dir); }
};

TEST_F(Snapshots, HoldPositionsDiametersAndTheDisplacementSinceThePrevious) {
  // Three particles, stored out of id order, one of them unwrapped beyond
  // the box (it has crossed the boundary twice).
  State st = hand_built({1.0, 1.5, 2.0}, {0.1, 0.2, 0.3, 0.5, 0.5, 0.5, 0.9, 0.8, 0.7}, 10.0, 1.0);
  st.particles.permute({2, 0, 1});
  Frame first = frame_of(st.particles, nullptr);
  SnapshotMemory m;
  for (int a = 0; a < 3; ++a) m.reference[a] = first.position[a];
  m.previous_step = 100;
  Frame second = first;
  second.position[0][2] += 2.05;  // id 2 moves 2.05 box sides along x
  second.position[1][0] -= 0.01;
  second.velocity[2][1] = 0.25;
  SnapshotWriter writer(dir, 0);
  const double L = 10.0;
  EXPECT_EQ(writer.write(m, {200, 1.5, 0.61, L, 3.0, &first}, st.particles, "phi", -1), 0);
  EXPECT_EQ(writer.write(m, {300, 2.5, 0.62, 9.5, 4.0, &second}, st.particles, "after_event", 7), 1);
  EXPECT_EQ(m.count, 2);
  EXPECT_EQ(m.previous_step, 300);

  const fs::path f = SnapshotWriter::file_of(dir, 1);
  EXPECT_EQ(read_doubles(f, "diameter"), (std::vector<double>{1.0, 1.5, 2.0}));  // by id
  const std::vector<double> x = read_doubles(f, "position"), u = read_doubles(f, "nonaffine_displacement"),
                            v = read_doubles(f, "nonaffine_velocity");
  ASSERT_EQ(x.size(), 9u);
  EXPECT_NEAR(x[3 * 2 + 0], 9.5 * 0.95, 1e-12);  // wrapped into [0, L)
  EXPECT_NEAR(u[3 * 2 + 0], 9.5 * 2.05, 1e-12);  // unwrapped: L(t2) (s(t2) - s(t1))
  EXPECT_NEAR(u[3 * 0 + 1], -9.5 * 0.01, 1e-12);
  EXPECT_EQ(u[3 * 1 + 1], 0.0);
  EXPECT_EQ(v[3 * 1 + 2], 0.25);
  EXPECT_EQ(attribute<std::int64_t>(f, "previous_step", H5T_NATIVE_INT64), 200);
  EXPECT_EQ(attribute<std::int64_t>(f, "event", H5T_NATIVE_INT64), 7);
  EXPECT_EQ(attribute<double>(f, "phi", H5T_NATIVE_DOUBLE), 0.62);
  for (double c : read_doubles(SnapshotWriter::file_of(dir, 0), "nonaffine_displacement")) EXPECT_EQ(c, 0.0);

  const std::string xdmf = read_text(dir / "snapshots.xdmf");
  EXPECT_EQ(count_of(xdmf, "<Time Value="), 2u);
  EXPECT_EQ(count_of(xdmf, "snapshot-000001.h5:/nonaffine_displacement"), 1u);
  EXPECT_EQ(count_of(xdmf, "Dimensions=\"3 3\""), 6u);  // position and the two vectors, twice

  // A resume from a checkpoint that counted one snapshot drops the second.
  SnapshotWriter resumed(dir, 1);
  EXPECT_FALSE(fs::exists(SnapshotWriter::file_of(dir, 1)));
  EXPECT_TRUE(fs::exists(SnapshotWriter::file_of(dir, 0)));
  EXPECT_EQ(count_of(read_text(dir / "snapshots.xdmf"), "<Time Value="), 1u);
}

TEST_F(Snapshots, BracketEveryEventAndFollowThePhiSchedule) {
  const Profile profile = load_profile(JAMDEM_SOURCE_DIR "/tests/eventful.toml");
  start_run(profile, dir / "run", false);
  const fs::path series = dir / "run" / "series.h5";
  auto column = [&](const char* name) {
    const auto bytes = read_datasets(series, "events").at(name);
    std::vector<std::int64_t> v(bytes.size() / 8);
    std::memcpy(v.data(), bytes.data(), bytes.size());
    return v;
  };
  const auto before = column("snapshot_before"), after = column("snapshot_after"), start = column("start_step"),
             end = column("end_step"), participants = column("participants");
  ASSERT_GE(before.size(), 1u) << "the campaign no longer has an event: choose a slower rate";
  for (std::size_t k = 0; k < before.size(); ++k) {
    const fs::path b = SnapshotWriter::file_of(dir / "run", before[k]), a = SnapshotWriter::file_of(dir / "run", after[k]);
    EXPECT_EQ(attribute<std::int64_t>(b, "step", H5T_NATIVE_INT64), start[k]);
    EXPECT_EQ(attribute<std::int64_t>(a, "step", H5T_NATIVE_INT64), end[k]);
    EXPECT_EQ(attribute<std::int64_t>(a, "event", H5T_NATIVE_INT64), static_cast<std::int64_t>(k));
    EXPECT_EQ(after[k], before[k] + 1);  // no phi snapshot inside an event
    // The after snapshot's displacement is the event's: its participants.
    const std::vector<double> u = read_doubles(a, "nonaffine_displacement");
    std::int64_t moved = 0;
    const double threshold = profile.events.displacement * profile.scene.mean_diameter;
    for (std::size_t i = 0; i < u.size(); i += 3)
      moved += std::hypot(u[i], u[i + 1], u[i + 2]) > threshold;
    EXPECT_EQ(moved, participants[k]) << "event " << k;
  }
  // Phi snapshots: the start, then the first row past each 0.01; a level
  // that falls within an event is taken by the event's "after" snapshot.
  const auto bounds = read_datasets(series, "events");
  auto event_phi = [&](const char* name, std::size_t k) {
    double v;
    std::memcpy(&v, bounds.at(name).data() + 8 * k, 8);
    return v;
  };
  std::vector<double> snapshot_phi;
  std::int64_t previous = -1, count = 0;
  for (; fs::exists(SnapshotWriter::file_of(dir / "run", count)); ++count) {
    const fs::path f = SnapshotWriter::file_of(dir / "run", count);
    const std::int64_t step = attribute<std::int64_t>(f, "step", H5T_NATIVE_INT64);
    EXPECT_GT(step, previous);
    EXPECT_EQ(attribute<std::int64_t>(f, "previous_step", H5T_NATIVE_INT64), count ? previous : step);
    previous = step;
    snapshot_phi.push_back(attribute<double>(f, "phi", H5T_NATIVE_DOUBLE));
  }
  for (double level = 0.645; level < 0.70; level += 0.01) {
    bool in_event = false;
    for (std::size_t k = 0; k < before.size(); ++k)
      in_event |= event_phi("phi_start", k) < level && level <= event_phi("phi_end", k);
    if (in_event) continue;
    EXPECT_EQ(std::count_if(snapshot_phi.begin(), snapshot_phi.end(),
                            [&](double phi) { return phi >= level - 1e-12 && phi < level + 2e-4; }),
              1)
        << "phi level " << level;
  }
  EXPECT_EQ(count_of(read_text(dir / "run" / "snapshots.xdmf"), "<Time Value="), static_cast<std::size_t>(count));
}

}  // namespace
}  // namespace jamdem::test
