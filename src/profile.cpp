#include "src/profile.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <fstream>
#include <limits>
#include <map>
#include <numbers>
#include <sstream>
#include <toml++/toml.h>

#include "src/format.hpp"
#include "src/legs_toml.hpp"

namespace jamdem {

namespace {

enum class Kind { Integer, Real, String, Boolean, Rate };

struct Key {
  const char* path;
  Kind kind;
  const char* fallback;  // default as TOML text; empty: derived from other keys
  const char* help;
};

// Every key a profile may hold. Defaults are the paper's simulation values.
const Key kKeys[] = {
    {"scene.particles", Kind::Integer, "1000", "number of spheres N (2 to 2^25)"},
    {"scene.size_ratio", Kind::Real, "2.0", "polydispersity w = d_max / d_min (>= 1)"},
    {"scene.distribution", Kind::String, "\"uniform\"",
     "diameter distribution: \"uniform\" in [d_min, d_max], or \"bidisperse\" (half each)"},
    {"scene.mean_diameter", Kind::Real, "2.0", "mean diameter <d> (length unit of the profile)"},
    {"scene.density", Kind::Real, "2000.0", "material density rho"},
    {"scene.seed", Kind::Integer, "1", "seed of the one random generator (>= 0)"},
    {"contact.stiffness", Kind::Real, "1e5", "normal stiffness k_n (force per length)"},
    {"contact.viscosity", Kind::Real, "1e3", "normal contact viscosity gamma_n (force per velocity)"},
    {"contact.background_viscosity", Kind::Real, "1e2",
     "background viscosity gamma_b (force per particle velocity)"},
    {"protocol.phi_prepare", Kind::Real, "0.3", "dilute volume fraction of the random placement"},
    {"protocol.mix_time", Kind::Real, "100.0", "collisions at fixed box before compressing, in t_c"},
    {"protocol.prepare_rate", Kind::Rate, "",
     "strain rate edot_v of the fast compression to phi_start (default: the paper's -1e-3 at t_u = 0.4)"},
    {"protocol.relax_time", Kind::Real, "500.0", "relaxation at fixed box at phi_start, in t_c"},
    {"protocol.phi_start", Kind::Real, "0.60", "volume fraction where the production compression starts"},
    {"protocol.phi_end", Kind::Real, "0.70",
     "volume fraction where it ends (one leg; with [[protocol.legs]], give each leg its target instead)"},
    {"protocol.rate", Kind::Rate, "\"S\"",
     "label S, XS, XXS, XXXS, XXXXS (compression), or edot_v as a number (negative compresses); with "
     "[[protocol.legs]], the magnitude of every leg's rate that gives none"},
    {"protocol.repeat", Kind::Integer, "1", "run [[protocol.legs]] this many times over (loading cycles)"},
    {"protocol.driving", Kind::String, "\"strain\"",
     "how the legs change phi: \"strain\" (the box deforms, the particles follow affinely) or \"growth\" (a "
     "fixed box, every diameter and mass growing at the rate that gives the same dphi/dt; README, Growth) or "
     "\"quasistatic\" (affine strain steps, each followed by FIRE energy minimisation; README, Quasi-static)"},
    {"numerics.dt_over_tc", Kind::Real, "0.1",
     "time step as a fraction of t_c of the two smallest spheres (the speed-accuracy ensembles' choice; the paper's is 0.02)"},
    {"numerics.prepare_dt_over_tc", Kind::Real, "",
     "time step of the preparation (mix, fast compression, relax) as a fraction of t_c (default: dt_over_tc)"},
    {"numerics.skin", Kind::Real, "",
     "neighbour-list skin, in units of <d>: the thinnest the engine uses, thickened where lists are used up fast "
     "(src/skin_rule.hpp); changes no result, only the speed (default: what measured fastest at the fastest leg's "
     "rate: 0.1 at S and XS, 0.05 at XXS, 0.03 slower; 0.1 for quasi-static driving)"},
    {"numerics.force_dt", Kind::Boolean, "false", "allow dt beyond the stability limit (0.184 t_c)"},
    {"output.every_phi", Kind::Real, "1e-4", "time-series row every this change of phi"},
    {"output.flush_every_s", Kind::Real, "10.0", "flush the series to disk at least this often (wall s)"},
    {"output.progress_every_s", Kind::Real, "5.0", "progress line on stderr this often (wall s)"},
    {"output.elastic_K0", Kind::Real, "4e-7", "bulk modulus is reported only while E_k/E_p < K0"},
    {"events.rise", Kind::Real, "100.0", "an event starts where K/K_a exceeds its elastic baseline by this factor"},
    {"events.fall", Kind::Real, "10.0", "and ends where K/K_a is back within this factor of the baseline"},
    {"events.displacement", Kind::Real, "0.1",
     "participants moved (non-affinely) more than this over the event, in <d>"},
    {"quasistatic.dphi", Kind::Real, "1e-4", "strain step in phi of quasi-static legs (refined around events)"},
    {"quasistatic.force_tolerance", Kind::Real, "1e-10",
     "a state is minimised when every particle's net force is at most this times k_n <d>"},
    {"quasistatic.max_iterations", Kind::Integer, "1000000", "FIRE iterations a minimisation may take"},
    {"quasistatic.unconverged", Kind::String, "\"stop\"",
     "a minimisation that reaches max_iterations: \"stop\" the run (checkpointed), or \"continue\" with "
     "the state flagged in the series"},
    {"quasistatic.refine", Kind::Integer, "4", "halve a step that holds an event up to this many times (dphi / 2^refine)"},
    {"quasistatic.dissipation", Kind::Real, "1e-6",
     "an event is a step whose work -p dV exceeds the gain in E_p by more than this fraction of E_p"},
    {"output.checkpoint_every_s", Kind::Real, "600.0", "checkpoint at least this often (wall s); 0: never by time"},
    {"output.checkpoint_every_steps", Kind::Integer, "0", "checkpoint every this many steps; 0: never by steps"},
    {"snapshots.every_phi", Kind::Real, "0.005",
     "particle snapshot (HDF5 + XDMF) at the start and every this change of phi; 0: none"},
    {"snapshots.events", Kind::Boolean, "true", "snapshots at the last elastic row before and at the end of every event"},
};

const Key* find_key(const std::string& path) {
  for (const Key& k : kKeys)
    if (path == k.path) return &k;
  return nullptr;
}

std::string known_keys_of(const std::string& section) {
  std::string out;
  for (const Key& k : kKeys) {
    const std::string p = k.path;
    if (p.substr(0, p.find('.')) == section) out += (out.empty() ? "" : ", ") + p;
  }
  return out;
}

// "[scene], [contact], ...": every section, in the order of the key table.
std::string known_sections() {
  std::string out;
  for (const Key& k : kKeys) {
    const std::string section = std::string(k.path).substr(0, std::string(k.path).find('.'));
    if (out.find("[" + section + "]") == std::string::npos) out += (out.empty() ? "[" : ", [") + section + "]";
  }
  return out;
}

std::string kind_name(Kind k) {
  switch (k) {
    case Kind::Integer: return "an integer";
    case Kind::Real: return "a number";
    case Kind::String: return "a string";
    case Kind::Boolean: return "true or false";
    case Kind::Rate: return "a rate label (S, XS, XXS, XXXS, XXXXS) or a number";
  }
  return "";
}

bool has_kind(const toml::node& n, Kind k) {
  switch (k) {
    case Kind::Integer: return n.is_integer();
    case Kind::Real: return n.is_number();
    case Kind::String: return n.is_string();
    case Kind::Boolean: return n.is_boolean();
    case Kind::Rate: return n.is_string() || n.is_number();
  }
  return false;
}

toml::table parse_toml(const std::string& text, const std::string& source) {
  try {
    return toml::parse(text, source);
  } catch (const toml::parse_error& e) {
    std::ostringstream msg;
    msg << source << ":" << e.source().begin.line << ":" << e.source().begin.column
        << ": not valid TOML: " << e.description();
    throw ProfileError(msg.str());
  }
}

// Reject unknown sections and keys, and keys of the wrong type.
void check_keys(const toml::table& t, const std::string& source) {
  for (const auto& [section, node] : t) {
    const std::string name(section.str());
    if (known_keys_of(name).empty())
      throw ProfileError(source + ": unknown section [" + name +
                         "]; the sections are " + known_sections());
    if (!node.is_table())
      throw ProfileError(source + ": '" + name + "' must be a section [" + name + "], not a value");
    for (const auto& [key, value] : *node.as_table()) {
      const std::string path = name + "." + std::string(key.str());
      if (path == "protocol.legs") continue;  // [[protocol.legs]]: parse_legs checks them
      const Key* spec = find_key(path);
      if (!spec)
        throw ProfileError(source + ": unknown key '" + path + "'; the keys of [" + name +
                           "] are: " + known_keys_of(name));
      if (!has_kind(value, spec->kind))
        throw ProfileError(source + ": '" + path + "' must be " + kind_name(spec->kind) + " (" +
                           spec->help + ")");
      // A real written as an integer must be one a double holds exactly
      // (|n| <= 2^53): toml++ converts no other (found by tests/fuzz).
      if (value.is_integer() && (spec->kind == Kind::Real || spec->kind == Kind::Rate) && !value.value<double>())
        throw ProfileError(source + ": '" + path + "' = " + std::to_string(*value.value<std::int64_t>()) +
                           " is an integer beyond 2^53, which no real number holds exactly; write it as a real, "
                           "with a decimal point or an exponent (e.g. 5e16)");
    }
  }
}

// --set key=value: the value is read as TOML, or taken as a string if it is not TOML.
void apply_override(toml::table& t, const std::string& assignment) {
  const auto eq = assignment.find('=');
  if (eq == std::string::npos || eq == 0)
    throw ProfileError("--set '" + assignment + "': write it as key=value, e.g. --set scene.particles=500");
  const std::string path = assignment.substr(0, eq), text = assignment.substr(eq + 1);
  if (!is_profile_key(path)) throw ProfileError("--set: " + unknown_key_message(path));
  const std::string section = path.substr(0, path.find('.')), key = path.substr(path.find('.') + 1);
  if (!t.contains(section)) t.insert(section, toml::table{});
  toml::table* sec = t[section].as_table();
  if (!sec) throw ProfileError("--set " + path + ": '" + section + "' is not a section in the profile");
  try {
    toml::table parsed = toml::parse("v = " + text);
    sec->insert_or_assign(key, *parsed.get("v"));
  } catch (const toml::parse_error&) {
    sec->insert_or_assign(key, text);
  }
}

// With [[protocol.legs]], protocol.phi_end has no default: the legs say
// where the protocol goes.
void fill_defaults(toml::table& t) {
  const bool legs = t.at_path("protocol.legs").node() != nullptr;
  for (const Key& k : kKeys) {
    if (!*k.fallback) continue;
    const std::string p = k.path;
    if (legs && p == "protocol.phi_end") continue;
    const std::string section = p.substr(0, p.find('.')), key = p.substr(p.find('.') + 1);
    if (!t.contains(section)) t.insert(section, toml::table{});
    toml::table* sec = t[section].as_table();
    if (!sec->contains(key)) sec->insert(key, *toml::parse(std::string("v = ") + k.fallback).get("v"));
  }
}

double number(const toml::table& t, const char* path) {
  return t.at_path(path).value<double>().value();
}

struct Checker {
  const std::string& source;
  void require(bool ok, const std::string& path, const std::string& what) const {
    if (!ok) throw ProfileError(source + ": '" + path + "' " + what);
  }
};

// The skin that ran fastest at each rate (bench/README.md, step 8). A
// thicker skin means longer lists, a thinner one more rebuilds; at slow
// rates the particles barely move between rebuilds, so thin lists pay.
// The fastest leg decides: it is the one a thin skin would slow down most.
double default_skin(const Protocol& pr, double time_unit) {
  if (pr.driving == "quasistatic") return 0.1;  // FIRE's moves are not a rate's; not measured thinner
  double fastest = 0;
  for (const Leg& l : pr.legs) fastest = std::max(fastest, l.rate);
  const double label = fastest * time_unit / 0.4;  // in the rate labels' units: S is 1.05e-4
  return label > 3e-6 ? 0.1 : label > 3e-7 ? 0.05 : 0.03;
}

}  // namespace

bool is_profile_key(const std::string& path) { return find_key(path) != nullptr; }

std::string unknown_key_message(const std::string& path) {
  const std::string section = path.substr(0, path.find('.'));
  const std::string known = known_keys_of(section);
  return "unknown key '" + path + "'" +
         (known.empty() ? "; keys look like scene.particles or protocol.rate (see `jamdem keys`)"
                        : "; the keys of [" + section + "] are: " + known);
}

double Scene::d_min() const { return 2 * mean_diameter / (1 + size_ratio); }
double Scene::d_max() const { return size_ratio * d_min(); }

double Profile::contact_time() const {
  return collision(scene.material, scene.d_min(), scene.d_min()).contact_time;
}

double rate_from_label(const std::string& label, double time_unit) {
  static const std::map<std::string, double> kRates = {
      {"S", 1.05e-4}, {"XS", 1.05e-5}, {"XXS", 1.05e-6}, {"XXXS", 1.05e-7}, {"XXXXS", 1.05e-8}};
  const auto it = kRates.find(label);
  if (it == kRates.end())
    throw ProfileError("unknown rate label '" + label + "'; use S, XS, XXS, XXXS or XXXXS, or a number");
  return -it->second * 0.4 / time_unit;  // the paper's values are per 0.4 time units' worth
}

Profile parse_profile(const std::string& text, const std::string& source,
                      const std::vector<std::string>& overrides) {
  toml::table t = parse_toml(text, source);
  check_keys(t, source);
  for (const auto& o : overrides) apply_override(t, o);
  check_keys(t, source + " with --set");
  if (t.at_path("protocol.legs") && t.at_path("protocol.phi_end"))
    throw ProfileError(source + ": 'protocol.phi_end' gives the end of a single leg; with [[protocol.legs]] give "
                       "each leg its target (phi, pressure or hold) and leave phi_end out");
  fill_defaults(t);

  const Checker check{source};
  Profile p;
  p.source = source;
  Scene& s = p.scene;
  // The neighbour lists (kernels/neighbours.hpp) offset their entries in
  // 32 bits: 2^32 - 1 entries in all, CSR and sliced-ELL alike. A particle
  // lists the others within sigma_ij + skin: for uncorrelated positions at
  // phi, 8 phi <(sigma_ij + skin)^3> / <d^3> of them, below 64 phi (skin <
  // <d> and Minkowski's inequality, for any size distribution). Allowing
  // twice that, for the contact shell of a packing and the sliced form's
  // padding, 128 entries a particle fit 2^25 particles.
  constexpr std::int64_t kMaxParticles = std::int64_t{1} << 25;
  s.particles = t.at_path("scene.particles").value<std::int64_t>().value();
  check.require(s.particles >= 2 && s.particles <= kMaxParticles, "scene.particles",
                "must be between 2 and " + std::to_string(kMaxParticles) + " (2^25: the neighbour lists' 32-bit " +
                    "offsets hold about 128 entries a particle for that many; got " + std::to_string(s.particles) + ")");
  s.size_ratio = number(t, "scene.size_ratio");
  check.require(s.size_ratio >= 1, "scene.size_ratio", "must be at least 1 (d_max / d_min)");
  s.distribution = t.at_path("scene.distribution").value<std::string>().value();
  check.require(s.distribution == "uniform" || s.distribution == "bidisperse", "scene.distribution",
                "must be \"uniform\" or \"bidisperse\" (got \"" + s.distribution + "\")");
  s.mean_diameter = number(t, "scene.mean_diameter");
  check.require(s.mean_diameter > 0, "scene.mean_diameter", "must be positive");
  const std::int64_t seed = t.at_path("scene.seed").value<std::int64_t>().value();
  check.require(seed >= 0, "scene.seed", "must be zero or positive");
  s.seed = static_cast<std::uint64_t>(seed);
  Material& m = s.material;
  m.density = number(t, "scene.density");
  check.require(m.density > 0, "scene.density", "must be positive");
  m.stiffness = number(t, "contact.stiffness");
  check.require(m.stiffness > 0, "contact.stiffness", "must be positive");
  m.viscosity = number(t, "contact.viscosity");
  check.require(m.viscosity >= 0, "contact.viscosity", "must be zero or positive");
  m.background_viscosity = number(t, "contact.background_viscosity");
  check.require(m.background_viscosity >= 0, "contact.background_viscosity", "must be zero or positive");
  try {
    (void)p.contact_time();
  } catch (const std::invalid_argument& e) {
    throw ProfileError(source + ": " + e.what());
  }

  const double tu = time_unit(m, s.mean_diameter);
  auto read_rate = [&](const char* path, std::string* label) {
    const toml::node& n = *t.at_path(path).node();
    if (n.is_string()) {
      const std::string l = n.value<std::string>().value();
      if (label) *label = l;
      try {
        return rate_from_label(l, tu);
      } catch (const ProfileError& e) {
        throw ProfileError(source + ": '" + path + "': " + e.what());
      }
    }
    const double r = n.value<double>().value();
    check.require(r != 0 && std::isfinite(r), path, "must be a non-zero finite strain rate");
    return r;
  };
  Protocol& pr = p.protocol;
  const bool legs = t.at_path("protocol.legs").node() != nullptr;
  for (const char* key : {"protocol.phi_prepare", "protocol.phi_start", "protocol.phi_end"})
    if (t.at_path(key)) check.require(number(t, key) > 0 && number(t, key) < 1, key, "must lie strictly between 0 and 1");
  pr.phi_prepare = number(t, "protocol.phi_prepare");
  pr.phi_start = number(t, "protocol.phi_start");
  check.require(pr.phi_prepare <= pr.phi_start, "protocol.phi_prepare",
                "must not exceed protocol.phi_start (preparation compresses from it to phi_start)");
  pr.mix_time = number(t, "protocol.mix_time");
  check.require(pr.mix_time >= 0, "protocol.mix_time", "must be zero or positive");
  pr.relax_time = number(t, "protocol.relax_time");
  check.require(pr.relax_time >= 0, "protocol.relax_time", "must be zero or positive");
  pr.rate = read_rate("protocol.rate", &pr.rate_label);
  pr.repeat = t.at_path("protocol.repeat").value<std::int64_t>().value();
  check.require(pr.repeat >= 1, "protocol.repeat", "must be at least 1");
  check.require(legs || pr.repeat == 1, "protocol.repeat",
                "repeats [[protocol.legs]]: give the legs of one cycle (for example phi = 0.70, then phi = 0.62)");
  if (!legs) {
    pr.phi_end = number(t, "protocol.phi_end");
    check.require(pr.phi_end != pr.phi_start, "protocol.phi_end", "must differ from protocol.phi_start");
    check.require((pr.rate < 0) == (pr.phi_end > pr.phi_start), "protocol.phi_end",
                  pr.rate < 0 ? "must exceed protocol.phi_start: a negative rate compresses"
                              : "must be below protocol.phi_start: a positive rate decompresses");
  }
  pr.driving = t.at_path("protocol.driving").value<std::string>().value();
  check.require(pr.driving == "strain" || pr.driving == "growth" || pr.driving == "quasistatic", "protocol.driving",
                "must be \"strain\", \"growth\" or \"quasistatic\" (got \"" + pr.driving + "\")");
  {
    LegDefaults d{pr.phi_start, pr.phi_end, std::abs(pr.rate), pr.rate_label, pr.repeat};
    const toml::table& protocol = *t["protocol"].as_table();
    pr.legs = parse_legs(protocol, d, source, [&](const toml::node& n, const std::string& path) {
      if (n.is_string()) {
        try {
          return rate_from_label(n.value<std::string>().value(), tu);
        } catch (const ProfileError& e) {
          throw ProfileError(source + ": '" + path + "': " + e.what());
        }
      }
      return n.value<double>().value();
    });
    pr.legs_given = legs;
    if (legs) pr.phi_end = final_phi(pr.legs, pr.phi_start);
  }
  if (t.at_path("protocol.prepare_rate")) {
    pr.prepare_rate = read_rate("protocol.prepare_rate", nullptr);
    check.require(pr.prepare_rate < 0, "protocol.prepare_rate", "must be negative (it compresses)");
  } else {
    pr.prepare_rate = -1e-3 * 0.4 / tu;
    t["protocol"].as_table()->insert("prepare_rate", pr.prepare_rate);
  }

  Numerics& nu = p.numerics;
  nu.dt_over_tc = number(t, "numerics.dt_over_tc");
  nu.force_dt = t.at_path("numerics.force_dt").value<bool>().value();
  check.require(nu.dt_over_tc > 0, "numerics.dt_over_tc", "must be positive");
  check.require(nu.dt_over_tc <= kStableDtOverTc || nu.force_dt, "numerics.dt_over_tc",
                "= " + std::to_string(nu.dt_over_tc) + " is beyond the stability limit " +
                    std::to_string(kStableDtOverTc) +
                    " of the Verlet integrator in a packing; use a smaller value (0.1 is the "
                    "default) or set numerics.force_dt = true to run anyway");
  if (t.at_path("numerics.prepare_dt_over_tc")) {
    nu.prepare_dt_over_tc = number(t, "numerics.prepare_dt_over_tc");
    check.require(nu.prepare_dt_over_tc > 0, "numerics.prepare_dt_over_tc", "must be positive");
    check.require(nu.prepare_dt_over_tc <= kStableDtOverTc || nu.force_dt, "numerics.prepare_dt_over_tc",
                  "= " + std::to_string(nu.prepare_dt_over_tc) + " is beyond the stability limit " +
                      std::to_string(kStableDtOverTc) + "; use a smaller value or set numerics.force_dt = true");
  } else {
    nu.prepare_dt_over_tc = nu.dt_over_tc;
    t["numerics"].as_table()->insert("prepare_dt_over_tc", nu.prepare_dt_over_tc);
  }
  if (pr.driving == "growth") {
    // Under growth t_c goes as m^(1/2) ~ d^(3/2) ~ phi^(1/2): below the
    // legs' start phi the step is a larger share of it.
    double phi_min = pr.phi_start;
    for (const Leg& l : pr.legs)
      if (l.kind != Leg::Kind::Hold) phi_min = std::min(phi_min, l.phi);
    const double dt_there = nu.dt_over_tc * std::sqrt(pr.phi_start / phi_min);
    check.require(dt_there <= kStableDtOverTc || nu.force_dt, "numerics.dt_over_tc",
                  format("= %g is t_c/%.4g at phi %.4g, where growth from phi_start has shrunk the particles, beyond "
                         "the stability limit %g; use a smaller value or set numerics.force_dt = true",
                         nu.dt_over_tc, 1 / dt_there, phi_min, kStableDtOverTc));
  }
  if (t.at_path("numerics.skin")) {
    nu.skin = number(t, "numerics.skin");
    check.require(nu.skin > 0 && nu.skin < 1, "numerics.skin", "must lie between 0 and 1 (units of <d>)");
  } else {
    nu.skin = default_skin(pr, tu);
    t["numerics"].as_table()->insert("skin", nu.skin);
  }

  Output& o = p.output;
  o.every_phi = number(t, "output.every_phi");
  check.require(o.every_phi > 0, "output.every_phi", "must be positive");
  o.flush_every_s = number(t, "output.flush_every_s");
  check.require(o.flush_every_s > 0, "output.flush_every_s", "must be positive");
  o.progress_every_s = number(t, "output.progress_every_s");
  check.require(o.progress_every_s > 0, "output.progress_every_s", "must be positive");
  o.elastic_K0 = number(t, "output.elastic_K0");
  check.require(o.elastic_K0 > 0, "output.elastic_K0", "must be positive");

  o.checkpoint_every_s = number(t, "output.checkpoint_every_s");
  check.require(o.checkpoint_every_s >= 0, "output.checkpoint_every_s", "must be zero (off) or positive");
  o.checkpoint_every_steps = t.at_path("output.checkpoint_every_steps").value<std::int64_t>().value();
  check.require(o.checkpoint_every_steps >= 0, "output.checkpoint_every_steps", "must be zero (off) or positive");

  EventCriteria& ev = p.events;
  ev.rise = number(t, "events.rise");
  ev.fall = number(t, "events.fall");
  ev.displacement = number(t, "events.displacement");
  check.require(ev.fall >= 1, "events.fall", "must be at least 1");
  check.require(ev.rise > ev.fall, "events.rise", "must exceed events.fall");
  check.require(ev.displacement > 0, "events.displacement", "must be positive");

  Quasistatic& q = p.quasistatic;
  q.step_phi = number(t, "quasistatic.dphi");
  check.require(q.step_phi > 0 && q.step_phi <= 0.01, "quasistatic.dphi",
                "must be positive and at most 0.01 (a strain step in phi; 1e-4 is the default)");
  q.force_tolerance = number(t, "quasistatic.force_tolerance");
  {
    // A force is known to about k_n times the rounding of a position, eps L:
    // a tolerance within a few dozen of that no double can reach.
    double phi_min = pr.phi_start;
    for (const Leg& l : pr.legs)
      if (l.kind != Leg::Kind::Hold) phi_min = std::min(phi_min, l.phi);
    const double box = std::cbrt(static_cast<double>(s.particles) * std::numbers::pi / 6 / phi_min);  // in <d>
    const double floor = 64 * std::numeric_limits<double>::epsilon() * box;
    check.require(q.force_tolerance > 0, "quasistatic.force_tolerance", "must be positive (1e-10 is the default)");
    check.require(q.force_tolerance >= floor, "quasistatic.force_tolerance",
                  format("= %g is below what double positions resolve in this box (forces are known to about k_n "
                         "eps L, here %.2g k_n <d>): use at least %.2g",
                         q.force_tolerance, floor / 64, floor));
  }
  q.max_iterations = t.at_path("quasistatic.max_iterations").value<std::int64_t>().value();
  check.require(q.max_iterations >= 1, "quasistatic.max_iterations", "must be at least 1 (1000000 is the default)");
  const std::string unconverged = t.at_path("quasistatic.unconverged").value<std::string>().value();
  check.require(unconverged == "stop" || unconverged == "continue", "quasistatic.unconverged",
                "must be \"stop\" or \"continue\" (got \"" + unconverged + "\")");
  q.stop_unconverged = unconverged == "stop";
  q.refine = t.at_path("quasistatic.refine").value<std::int64_t>().value();
  check.require(q.refine >= 0 && q.refine <= 30, "quasistatic.refine", "must lie between 0 and 30 (halvings of dphi)");
  q.dissipation = number(t, "quasistatic.dissipation");
  check.require(q.dissipation > 0, "quasistatic.dissipation", "must be positive (a fraction of E_p; 1e-6 is the default)");
  if (pr.quasistatic())
    for (const Leg& l : pr.legs)
      check.require(l.kind != Leg::Kind::Hold, l.source + ".hold",
                    "has no meaning in a quasi-static protocol (every state is at rest): leave the hold out");

  SnapshotSchedule& sn = p.snapshots;
  sn.every_phi = number(t, "snapshots.every_phi");
  check.require(sn.every_phi >= 0, "snapshots.every_phi", "must be zero (none) or positive");
  sn.events = t.at_path("snapshots.events").value<bool>().value();

  std::ostringstream resolved;
  resolved << toml::toml_formatter(t) << "\n";
  p.resolved = resolved.str();
  return p;
}

Profile load_profile(const std::string& path, const std::vector<std::string>& overrides) {
  std::ifstream in(path);
  if (!in)
    throw ProfileError("cannot read profile '" + path +
                       "': check the path (shipped profiles are in profiles/, e.g. profiles/demo.toml)");
  std::ostringstream text;
  text << in.rdbuf();
  return parse_profile(text.str(), path, overrides);
}

std::map<std::string, std::string> profile_values(const std::string& resolved) {
  std::map<std::string, std::string> out;
  const toml::table t = toml::parse(resolved);
  for (const auto& [section, node] : t)
    if (const toml::table* sec = node.as_table())
      for (const auto& [key, value] : *sec) {
        std::ostringstream v;
        value.visit([&](const auto& x) { v << x; });
        // a real as its shortest exact text (0.1, not 0.10000000000000001)
        if (const auto real = value.value_exact<double>()) {
          char text[32];
          v.str(std::string(text, std::to_chars(text, text + sizeof text, *real).ptr));
        }
        out[std::string(section.str()) + "." + std::string(key.str())] = v.str();
      }
  return out;
}

std::string profile_differences(const std::string& before, const std::string& after,
                                const std::vector<std::string>& sections, bool skip_result_neutral) {
  const auto a = profile_values(before), b = profile_values(after);
  std::string out;
  for (const auto& [key_, value] : b) {
    const std::string& key = key_;  // clang 14 (the sanitizer builds) captures no structured binding
    const bool wanted = sections.empty() || std::any_of(sections.begin(), sections.end(), [&](const std::string& s) {
                          return key.rfind(s + ".", 0) == 0;
                        });
    if (skip_result_neutral && key == kResultNeutralKey) continue;
    const auto it = a.find(key);
    if (wanted && (it == a.end() || it->second != value))
      out += (out.empty() ? "" : ", ") + key + " " + (it == a.end() ? "?" : it->second) + " -> " + value;
  }
  return out;
}

std::string profile_reference() {
  std::string out = "| key | type | default | meaning |\n|---|---|---|---|\n";
  for (const Key& k : kKeys)
    out += std::string("| `") + k.path + "` | " + kind_name(k.kind) + " | " +
           (*k.fallback ? std::string("`") + k.fallback + "`" : std::string("derived")) + " | " +
           k.help + " |\n";
  return out;
}

}  // namespace jamdem
