#pragma once
// The driver: prepares the state, walks it through the protocol's phases
// (mix, fast compression, relax, compression at the profile's rate) and
// hands each output step's sample to the series writer.
#include <filesystem>

#include "src/profile.hpp"

namespace jamdem {

struct CampaignResult {
  std::int64_t steps = 0;
  std::int64_t rows = 0;
  double wall_seconds = 0;
  double particle_steps_per_second = 0;
};

CampaignResult run_campaign(const Profile& profile, const std::filesystem::path& out, bool overwrite);

}  // namespace jamdem
