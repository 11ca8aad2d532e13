#pragma once
// A campaign plan (TOML): a base profile plus axes, each axis a profile key
// and a list of values. It expands to the cross product of the axes, one
// run per combination, each with its resolved profile and a directory name
// made of its axis values. Every check (keys, values, collisions, names,
// each run's profile) runs here, before anything is written.
//
//   [plan]
//   profile = "../profiles/demo.toml"   # optional base, relative to the plan
//   threads = 1                          # optional: threads per run
//   [axes]
//   scene.seed = [1, 2, 3, 4]
//   protocol.rate = ["XS", "XXS"]
//   [protocol]                           # any profile section: every run
//   phi_start = 0.62
#include <cstdint>
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include "src/profile.hpp"

namespace jamdem {

struct PlannedRun {
  std::string name;  // directory name, e.g. "rate-XS_seed-1"
  // (profile key, value as TOML text), in the order of the axes.
  std::vector<std::pair<std::string, std::string>> axes;
  Profile profile;
};

struct Plan {
  std::string source;                // the plan file
  std::string text;                  // its contents
  int threads = 0;                   // [plan] threads; 0: not given
  std::vector<std::string> axis_keys;  // sorted
  std::vector<PlannedRun> runs;      // the cross product, last axis fastest
};

Plan load_plan(const std::filesystem::path& file);
Plan parse_plan(const std::string& text, const std::string& source, const std::filesystem::path& directory);

// Markdown table of the plan's own keys (`jamdem campaign keys`).
std::string plan_reference();

}  // namespace jamdem
