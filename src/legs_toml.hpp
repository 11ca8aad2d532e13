#pragma once
// Reading [[protocol.legs]] from a profile's TOML (src/legs.hpp): for
// src/profile.cpp, the one reader, and kept apart so that toml++ stays out
// of every other file.
#include <functional>
#include <string>
#include <toml++/toml.h>
#include <vector>

#include "src/legs.hpp"

namespace jamdem {

// What the legs inherit from [protocol], already checked.
struct LegDefaults {
  double phi_start = 0, phi_end = 0;
  double rate = 0;  // |edot_v| of protocol.rate
  std::string rate_label;
  std::int64_t repeat = 1;
};

// The legs of `protocol` (the [protocol] table), each checked against the
// one before it and the list expanded protocol.repeat times; without
// protocol.legs, one leg to phi_end. `rate_of` reads a leg's rate (a label
// or a number) as |edot_v|. Throws ProfileError naming the leg and the key.
std::vector<Leg> parse_legs(const toml::table& protocol, const LegDefaults& d, const std::string& source,
                            const std::function<double(const toml::node&, const std::string& path)>& rate_of);

}  // namespace jamdem
