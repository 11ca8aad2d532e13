#pragma once
// A profile (TOML) parsed and validated once into plain structs: the Scene
// (what is simulated), the Protocol (how it is driven), the numerics and the
// output. Every key, its type, default and meaning is in the table in
// profile.cpp; the README's profile section is generated from the same words.
#include <cstdint>
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

#include "src/legs.hpp"
#include "src/material.hpp"

namespace jamdem {

struct ProfileError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

struct Scene {
  std::int64_t particles = 0;
  double size_ratio = 0;     // w = d_max / d_min
  std::string distribution;  // "uniform" (in diameter) or "bidisperse" (half d_min, half d_max)
  double mean_diameter = 0;
  std::uint64_t seed = 0;
  Material material;
  double d_min() const;
  double d_max() const;
};

struct Protocol {
  double phi_prepare = 0;   // dilute volume fraction of the initial placement
  double mix_time = 0;      // collisions at fixed box, in units of t_c
  double prepare_rate = 0;  // edot_v of the fast compression to phi_start (< 0)
  double relax_time = 0;    // at fixed box at phi_start, in units of t_c
  double phi_start = 0;
  // Where the production ends: protocol.phi_end, or with [[protocol.legs]]
  // the target (or limit) of the last leg that moves the box.
  double phi_end = 0;
  double rate = 0;          // edot_v of the production run, profile time units
  std::string rate_label;   // "S" ... "XXXXS", or empty for a number
  std::int64_t repeat = 1;  // of the legs as given
  std::vector<Leg> legs;    // the production, expanded: at least one
  bool legs_given = false;  // as [[protocol.legs]] (else one leg, to phi_end at rate)
  std::string driving;      // "strain", "growth" (src/engine.hpp) or "quasistatic" (src/quasistatic.hpp)
  bool quasistatic() const { return driving == "quasistatic"; }
};

// Quasi-static legs (protocol.driving = "quasistatic", src/quasistatic.hpp).
struct Quasistatic {
  double step_phi = 0;             // the strain step in phi
  double force_tolerance = 0;      // minimised when max |F_i| <= this k_n <d>
  std::int64_t max_iterations = 0;  // FIRE iterations a minimisation may take
  bool stop_unconverged = true;    // at the cap: stop the run (else go on, flagged)
  std::int64_t refine = 0;         // halvings of a step with an event
  double dissipation = 0;          // an event dissipates more than this E_p
};

struct Numerics {
  double dt_over_tc = 0;
  double prepare_dt_over_tc = 0;  // the preparation's (mix, fast compression, relax)
  double skin = 0;  // in units of <d>
  bool force_dt = false;
};

struct Output {
  double every_phi = 0;
  double flush_every_s = 0;
  double progress_every_s = 0;
  double elastic_K0 = 0;  // bulk modulus only while K < K0
  double checkpoint_every_s = 0;         // 0: off
  std::int64_t checkpoint_every_steps = 0;  // 0: off
};

// Event detection criteria (src/events.hpp).
struct EventCriteria {
  double rise = 100;
  double fall = 10;
  double displacement = 0.1;  // in units of <d>
};

// When snapshots are taken (src/snapshots.hpp).
struct SnapshotSchedule {
  double every_phi = 0;  // 0: none by phi
  bool events = true;    // before and after every event
};

struct Profile {
  Scene scene;
  Protocol protocol;
  Numerics numerics;
  EventCriteria events;
  Quasistatic quasistatic;
  Output output;
  SnapshotSchedule snapshots;
  std::string source;    // where it came from (path or "<text>")
  std::string resolved;  // the complete profile, defaults filled in, as TOML

  double contact_time() const;  // t_c of the two smallest spheres
  double dt() const { return numerics.dt_over_tc * contact_time(); }  // the compression's
  double prepare_dt() const { return numerics.prepare_dt_over_tc * contact_time(); }
};

// Parse profile text; `overrides` are "key=value" strings (--set).
Profile parse_profile(const std::string& text, const std::string& source,
                      const std::vector<std::string>& overrides = {});
Profile load_profile(const std::string& path, const std::vector<std::string>& overrides = {});

// The paper's rate labels: volumetric strain rate magnitudes at t_u = 0.4.
double rate_from_label(const std::string& label, double time_unit);

// Is `path` (e.g. "scene.seed") a profile key? If not, the message that
// says so and names the keys of its section.
bool is_profile_key(const std::string& path);
std::string unknown_key_message(const std::string& path);

// Every key of a resolved profile ("scene.seed") with its value as TOML
// text, for saying which keys two profiles differ in.
std::map<std::string, std::string> profile_values(const std::string& resolved);

// The keys whose values differ from `before` to `after` (resolved profiles),
// as "key old -> new, ..." ("?" for a key `before` lacks); only keys of
// `sections` ("scene", ...) when given, and without the result-neutral ones
// when `skip_result_neutral`; empty when none differ.
std::string profile_differences(const std::string& before, const std::string& after,
                                const std::vector<std::string>& sections = {}, bool skip_result_neutral = false);

// The key no result depends on, bit for bit: the neighbour skin (it sets
// only when lists are rebuilt and how many pairs they hold;
// tests/test_determinism.cpp holds the bits equal across skins). A plan may
// change it in a running campaign (open_campaign).
inline constexpr const char* kResultNeutralKey = "numerics.skin";

// Markdown table of every key (for the README).
std::string profile_reference();

}  // namespace jamdem
