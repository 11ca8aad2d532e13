// What users type and what other programs write, garbled: thousands of
// random mutations (seeded, so a failure repeats) of a valid profile, plan
// and LAMMPS data file. Each must parse or be refused with the reader's own
// error, never crash, hang or throw anything else (the ASan/UBSan leg of
// .ci/run runs this too, where an overflowing cast or a stray read fails).
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <functional>
#include <random>

#include "src/campaign_dir.hpp"
#include "src/lammps_data.hpp"
#include "src/plan.hpp"
#include "src/profile.hpp"

namespace jamdem::test {
namespace {

namespace fs = std::filesystem;

const char* kProfile = R"([scene]
particles = 1000
size_ratio = 2.0
seed = 3
[protocol]
rate = "XS"
phi_start = 0.60
phi_end = 0.70
[numerics]
dt_over_tc = 0.02
prepare_dt_over_tc = 0.02
[output]
every_phi = 1e-4
checkpoint_every_steps = 0
)";

const char* kPlan = R"([plan]
threads = 1
[axes]
scene.seed = [1, 2, 3]
protocol.rate = ["XS", "S"]
[scene]
particles = 300
)";

const char* kData = R"(title

3 atoms
1 atom types

0 10 xlo xhi
0 10 ylo yhi
0 10 zlo zhi

Atoms # sphere

1 1 1.0 2000 1 1 1 0 0 0
2 1 1.5 2000 5 5 5 0 1 0
3 1 2.0 2000 8 2 6 -1 0 0

Velocities

1 0.1 0 0 0 0 0
2 0 0.2 0 0 0 0
3 0 0 -0.3 0 0 0
)";

// One random edit of `text`: characters, numbers, lines or a cut.
std::string mutate(std::string text, std::mt19937_64& rng) {
  static const std::vector<std::string> pieces = {
      "0", "-1", "1e308", "-1e308", "1e-320", "nan", "inf", "99999999999999999999", "4294967297", "\"", "'", "[",
      "]", "[[", "=", "\n", "#", " ", ".", "e", "-", "x", "atoms", "Atoms", "Velocities", "xlo xhi", "0.5 0 0 xy xz yz",
      "true", "\"XXXXS\"", "[axes]", "scene.seed = []", "particles = 2", "rate = 0"};
  std::uniform_int_distribution<std::size_t> kind(0, 5);
  const auto at = [&] { return std::uniform_int_distribution<std::size_t>(0, text.size())(rng); };
  const auto piece = [&] { return pieces[std::uniform_int_distribution<std::size_t>(0, pieces.size() - 1)(rng)]; };
  switch (kind(rng)) {
    case 0: {  // delete a run of characters
      const std::size_t a = at();
      text.erase(a, std::uniform_int_distribution<std::size_t>(1, 8)(rng));
      break;
    }
    case 1: text.insert(at(), piece()); break;
    case 2: {  // replace a number (the next digit run) with a piece
      const std::size_t a = text.find_first_of("0123456789", at());
      if (a == std::string::npos) break;
      const std::size_t b = text.find_first_not_of("0123456789.e-", a);
      text.replace(a, b == std::string::npos ? std::string::npos : b - a, piece());
      break;
    }
    case 3: {  // duplicate a line
      const std::size_t a = text.rfind('\n', at());
      const std::size_t start = a == std::string::npos ? 0 : a + 1;
      const std::size_t end = text.find('\n', start);
      text.insert(start, text.substr(start, end == std::string::npos ? std::string::npos : end - start + 1));
      break;
    }
    case 4: text.resize(at()); break;  // truncated
    default: {  // swap two characters
      if (text.size() < 2) break;
      std::swap(text[at() % text.size()], text[at() % text.size()]);
    }
  }
  return text;
}

// `rounds` garbled versions of `valid` (1 to 3 edits each) through `parse`,
// which may accept or refuse with one of jamdem's input errors.
void fuzz(const char* valid, int rounds, std::uint64_t seed, const std::function<void(const std::string&)>& parse) {
  std::mt19937_64 rng(seed);
  int accepted = 0;
  for (int round = 0; round < rounds; ++round) {
    std::string text = valid;
    const int edits = std::uniform_int_distribution<int>(1, 3)(rng);
    for (int e = 0; e < edits; ++e) text = mutate(text, rng);
    try {
      parse(text);
      ++accepted;
    } catch (const ProfileError&) {
    } catch (const CampaignError&) {
    } catch (const LammpsDataError&) {
    } catch (const std::exception& e) {
      FAIL() << "round " << round << ": " << typeid(e).name() << ": " << e.what() << "\n--- input:\n" << text;
    }
  }
  // Both outcomes must occur, or the mutations test nothing.
  EXPECT_GT(accepted, rounds / 50);
  EXPECT_LT(accepted, rounds - rounds / 50);
}

TEST(FuzzInputs, GarbledProfilesAreParsedOrRefusedWithAProfileError) {
  fuzz(kProfile, 3000, 1, [](const std::string& t) { parse_profile(t, "<fuzz>"); });
}

TEST(FuzzInputs, GarbledPlansAreParsedOrRefusedWithTheirErrors) {
  const fs::path dir = fs::temp_directory_path() / ("jamdem-fuzz-plan-" + std::to_string(::getpid()));
  fs::create_directories(dir);
  fuzz(kPlan, 2000, 2, [&](const std::string& t) { parse_plan(t, "plan.toml", dir); });
  fs::remove_all(dir);
}

TEST(FuzzInputs, GarbledLammpsDataFilesAreReadOrRefusedNamingTheProblem) {
  const fs::path file = fs::temp_directory_path() / ("jamdem-fuzz-" + std::to_string(::getpid()) + ".data");
  fuzz(kData, 3000, 3, [&](const std::string& t) {
    std::ofstream(file) << t;
    const LammpsAtoms atoms = read_lammps_data(file);
    (void)state_of(atoms, parse_profile(profile_for(atoms), "<fuzz>"), "<fuzz>");
  });
  fs::remove(file);
}

}  // namespace
}  // namespace jamdem::test
