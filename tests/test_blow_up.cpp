// Blow-up detection: the engine's message says what the failing block saw,
// and a campaign checks overlaps in every phase, not only on output rows.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <limits>
#include <regex>

#include "src/checkpoint.hpp"
#include "src/material.hpp"
#include "src/prepare.hpp"
#include "src/run.hpp"
#include "src/run_directory.hpp"
#include "src/series_writer.hpp"
#include "tests/support.hpp"

namespace jamdem::test {
namespace {

namespace fs = std::filesystem;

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

TEST(BlowUp, AnOverlapIsCaughtInThePreparationThatHasNoOutputRows) {
  const fs::path dir = fs::temp_directory_path() / ("jamdem-blow-up-" + std::to_string(::getpid()));
  fs::remove_all(dir);
  // Background damping strong enough that an overlap relaxes over ~500 t_c
  // (a = gamma_b dt / 2m = 50 for the mean sphere): it outlasts the mix's
  // first overlap check (5000 steps in), not the preparation (the first row
  // is 21651 steps in).
  // At the paper's dt = t_c/50, for which the step counts below are written.
  const Profile base = parse_profile("[numerics]\ndt_over_tc = 0.02\n", "<blow-up test>");
  const double gamma_b = 100 * sphere_mass(base.scene.material.density, base.scene.mean_diameter) / base.dt();
  const Profile profile = parse_profile(
      "[scene]\nparticles = 100\nseed = 3\n[contact]\nbackground_viscosity = " + std::to_string(gamma_b) +
          "\n[protocol]\nmix_time = 250.0\nprepare_rate = -1e-2\nrelax_time = 10.0\nphi_start = 0.55\n"
          "phi_end = 0.56\nrate = -1e-3\n[numerics]\ndt_over_tc = 0.02\n[output]\nevery_phi = 1e-3\n"
          "progress_every_s = 1000.0\n",
      "<blow-up test>");
  // A run directory at the start of the mix, as `jamdem run` leaves it.
  State st = prepare(profile);
  st.phase = Phase::Mix;
  st.phase_steps =
      static_cast<std::int64_t>(std::ceil(profile.protocol.mix_time * profile.contact_time() / profile.dt()));
  {
    RunDirectory run(dir, RunDirectory::Mode::Create);
    run.write_profile(profile.resolved);
    SeriesWriter series((dir / "series.h5").string(), SeriesAttributes{});
  }
  // Particle 1 pushed into particle 0 by 0.9 of the smaller diameter.
  Particles& p = st.particles;
  const double L = st.box_length(profile.dt());
  const double sigma = 0.5 * (p.diameter[0] + p.diameter[1]), small = std::min(p.diameter[0], p.diameter[1]);
  p.sx[1] = p.sx[0] + (sigma - 0.9 * small) / L;
  p.sx[1] -= std::floor(p.sx[1]);
  p.sy[1] = p.sy[0];
  p.sz[1] = p.sz[0];
  write_checkpoint(dir, st, profile.resolved);
  try {
    resume_run(dir);
    FAIL() << "the overlap was never caught";
  } catch (const BlowUp& e) {
    std::smatch at;
    const std::string what = e.what();
    ASSERT_TRUE(std::regex_search(what, at, std::regex("overlap of [0-9.]+ diameters at step ([0-9]+)"))) << what;
    EXPECT_LT(std::stoll(at[1]), st.phase_steps) << "caught only after the mix: " << what;
  }
  fs::remove_all(dir);
}

}  // namespace
}  // namespace jamdem::test
