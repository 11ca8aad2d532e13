// LAMMPS data files (src/lammps_data.hpp): an export imported and exported
// again gives the same positions, diameters and box to the last digit
// written; files as other writers make them (an origin off zero, atoms
// outside the box, no image flags, no velocities) read as the same
// packing; bad files are refused naming the line, and nothing is written.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <fstream>
#include <sstream>

#include "src/checkpoint.hpp"
#include "src/lammps_data.hpp"
#include "src/run.hpp"
#include "tests/run_binary.hpp"

namespace jamdem::test {
namespace {

namespace fs = std::filesystem;

const char* kSmall = R"(
[scene]
particles = 120
seed = 4
[protocol]
mix_time = 10.0
prepare_rate = -1e-2
relax_time = 10.0
phi_start = 0.55
phi_end = 0.56
rate = -1e-3
)";

std::vector<std::string> lines_of(const fs::path& file) {
  std::ifstream in(file);
  std::vector<std::string> out;
  for (std::string line; std::getline(in, line);) out.push_back(line);
  return out;
}

struct LammpsData : ::testing::Test {
  fs::path dir = fs::temp_directory_path() / ("jamdem-lammps-" + std::to_string(::getpid()));
  void SetUp() override { fs::create_directories(dir); }
  void TearDown() override { fs::remove_all(dir); }
  std::string refusal(const std::string& text) {
    std::ofstream(dir / "bad.data") << text;
    try {
      import_lammps(dir / "bad.data", "", {}, dir / "imported");
    } catch (const LammpsDataError& e) {
      EXPECT_FALSE(fs::exists(dir / "imported"));
      return e.what();
    }
    return "(accepted)";
  }
};

TEST_F(LammpsData, AnExportImportedAndExportedAgainIsTheSameToTheLastDigit) {
  start_run(parse_profile(kSmall, "<lammps test>"), dir / "run", false);
  export_lammps(parse_branch_point((dir / "run").string()), dir / "a.data");
  import_lammps(dir / "a.data", "", {}, dir / "imported");
  export_lammps(parse_branch_point((dir / "imported").string()), dir / "b.data");
  const auto a = lines_of(dir / "a.data"), b = lines_of(dir / "b.data");
  ASSERT_EQ(a.size(), b.size());
  std::size_t velocities = 0;
  for (std::size_t k = 1; k < a.size(); ++k) {  // line 0: the title, which names the source
    if (a[k] == "Velocities") velocities = k;
    if (velocities == 0) {
      EXPECT_EQ(a[k], b[k]) << "line " << k + 1;  // header, box, and every atom: id type d rho x y z images
      continue;
    }
    // v -> ds = v dt / L -> L ds / dt: within a few ulp.
    std::istringstream ia(a[k]), ib(b[k]);
    for (double x, y; ia >> x && ib >> y;) EXPECT_NEAR(x, y, 1e-14 * std::abs(x) + 1e-300) << "line " << k + 1;
  }
  EXPECT_GT(velocities, 120u);

  // The imported state is the run's: the same reduced positions to an ulp,
  // the same images and diameters, and a branch can run from it.
  const State original = read_checkpoint(list_checkpoints(dir / "run").front(), parse_profile(kSmall, "<t>").resolved);
  const fs::path imported_file = list_checkpoints(dir / "imported").front();
  const State imported = read_checkpoint(imported_file, checkpoint_profile(imported_file));
  const std::vector<std::uint32_t> index = original.particles.index_of_id();
  for (std::size_t k = 0; k < index.size(); ++k) {
    const std::uint32_t i = index[k];
    EXPECT_NEAR(imported.particles.sx[k], original.particles.sx[i], 0x1p-52) << k;
    EXPECT_EQ(imported.particles.imz[k], original.particles.imz[i]) << k;
    EXPECT_EQ(imported.particles.diameter[k], original.particles.diameter[i]) << k;
  }
  const Result r = jamdem("run --from " + (dir / "imported").string() + " --set protocol.phi_end=0.565 --threads 1 --out " +
                          (dir / "onward").string());
  EXPECT_EQ(r.status, 0) << r.output;
  // An imported state is no run to resume; status and resume say what to do.
  const Result resumed = jamdem("resume " + (dir / "imported").string());
  EXPECT_EQ(resumed.status, 2) << resumed.output;
  EXPECT_NE(resumed.output.find("jamdem run --from"), std::string::npos) << resumed.output;
  EXPECT_NE(jamdem("status " + (dir / "imported").string()).output.find("start a run from it with `jamdem run --from"),
            std::string::npos);
}

TEST_F(LammpsData, FilesAsOtherWritersMakeThemReadAsTheSamePacking) {
  // Origin at -1, one atom beyond xhi and one below ylo, no image flags,
  // no Velocities, comments and a Pair Coeffs section.
  std::ofstream(dir / "other.data") << "written elsewhere\n\n2 atoms\n1 atom types\n\n-1 9 xlo xhi\n-1 9 ylo yhi\n"
                                       "-1 9 zlo zhi\n0 0 0 xy xz yz\n\nPair Coeffs # granular\n\n1 hooke 1 0\n\n"
                                       "Atoms # sphere\n\n2 1 1.5 2000 9.5 0 0  # wrapped to 0.5\n"
                                       "1 1 1.0 2000 2 -1.5 3\n";
  const LammpsAtoms atoms = read_lammps_data(dir / "other.data");
  EXPECT_EQ(atoms.box_length, 10);
  ASSERT_EQ(atoms.diameter.size(), 2u);
  EXPECT_EQ(atoms.diameter[0], 1.0);  // id 1 first
  EXPECT_EQ(atoms.position[0][0], 3.0);
  EXPECT_NEAR(atoms.position[1][0], 9.5, 1e-12);
  EXPECT_EQ(atoms.image[1][0], -1);
  EXPECT_NEAR(atoms.position[0][1], 0.5, 1e-12);
  EXPECT_EQ(atoms.image[0][1], 1);
  EXPECT_EQ(atoms.velocity[2][1], 0.0);
  const Profile p = parse_profile(profile_for(atoms), "<made>");
  EXPECT_DOUBLE_EQ(p.scene.d_min(), 1.0);
  EXPECT_DOUBLE_EQ(p.scene.d_max(), 1.5);
}

TEST_F(LammpsData, BadFilesAreRefusedNamingTheProblem) {
  const std::string box = "t\n\n1 atoms\n\n0 4 xlo xhi\n0 4 ylo yhi\n0 4 zlo zhi\n\n";
  auto has = [](const std::string& message, const std::string& part) {
    EXPECT_NE(message.find(part), std::string::npos) << message;
  };
  has(refusal("t\n\n1 atoms\n\n0 4 xlo xhi\n0 5 ylo yhi\n0 4 zlo zhi\n\nAtoms\n\n1 1 1 1 0 0 0\n"), "not cubic");
  has(refusal(box + "Atoms # atomic\n\n1 1 0 0 0\n"), "atom_style atomic");
  has(refusal(box + "Atoms # sphere\n\n1 1 1 1 0 0\n"), ":11: an atom of atom_style sphere has 7 or 10 columns");
  has(refusal(box + "Atoms # sphere\n\n1 1 1 1 0 0 0\n1 1 1 1 1 1 1\n"), "atom id 1 appears twice");
  has(refusal("t\n\n2 atoms\n\n0 4 xlo xhi\n0 4 ylo yhi\n0 4 zlo zhi\n\nAtoms\n\n1 1 1 1 0 0 0\n"),
      "the header says 2 atoms, the Atoms section holds 1");
  has(refusal(box + "Atoms # sphere\n\n1 1 1 x 0 0 0\n"), "'x' is not a number");
  has(refusal("t\n\n1 atoms\n3 bonds\n"), "jamdem reads atoms only");
  has(refusal("t\n\n1 atoms\n\n0 4 xlo xhi\n0 4 ylo yhi\n0 4 zlo zhi\n0.5 0 0 xy xz yz\n"), "tilted");
  // Under a given profile, the atoms must be its scene.
  std::ofstream(dir / "two.data") << "t\n\n2 atoms\n\n0 4 xlo xhi\n0 4 ylo yhi\n0 4 zlo zhi\n\nAtoms # sphere\n\n"
                                     "1 1 2 2000 0 0 0\n2 1 2 2000 2 2 2\n";
  std::ofstream(dir / "p.toml") << kSmall;
  const Result r = jamdem("import " + (dir / "two.data").string() + " --profile " + (dir / "p.toml").string() +
                          " --out " + (dir / "imported").string());
  EXPECT_EQ(r.status, 2) << r.output;
  has(r.output, "holds 2 atoms and the profile says scene.particles = 120");
  EXPECT_FALSE(fs::exists(dir / "imported"));
  const Result d = jamdem("import " + (dir / "two.data").string() + " --profile " + (dir / "p.toml").string() +
                          " --set scene.particles=2 --set scene.density=1000 --out " + (dir / "imported").string());
  has(d.output, "has density 2000, the profile's scene.density is 1000");
}

}  // namespace
}  // namespace jamdem::test
