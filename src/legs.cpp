#include "src/legs.hpp"

#include <cmath>
#include <optional>

#include "src/format.hpp"
#include "src/legs_toml.hpp"
#include "src/profile.hpp"

namespace jamdem {

namespace {

struct LegKey {
  const char* key;
  const char* help;
};
const LegKey kLegKeys[] = {
    {"phi", "compress or decompress to this volume fraction"},
    {"pressure", "compress or decompress until the pressure crosses this value (a row's p: rises to it "
                 "when phi_limit is above, falls to it when below; e.g. 1e-6 to unload to unjamming)"},
    {"phi_limit", "with pressure: the volume fraction the leg moves towards and goes no further than"},
    {"hold", "hold the box (fixed volume) for this time, in t_c"},
    {"rate", "the magnitude of edot_v: a label (S ... XXXXS) or a positive number; the sign follows from the target "
             "(default: protocol.rate's magnitude)"},
};

std::string leg_keys() {
  std::string out;
  for (const LegKey& k : kLegKeys) out += (out.empty() ? "" : ", ") + std::string(k.key);
  return out;
}

}  // namespace

std::vector<Leg> parse_legs(const toml::table& protocol, const LegDefaults& d, const std::string& source,
                            const std::function<double(const toml::node&, const std::string& path)>& rate_of) {
  std::vector<Leg> given;
  const toml::node* node = protocol.get("legs");
  if (!node) {
    Leg one;
    one.kind = Leg::Kind::Phi;
    one.phi = d.phi_end;
    one.rate = d.rate;
    one.rate_label = d.rate_label;
    one.source = "protocol.phi_end";
    return {one};
  }
  const toml::array* list = node->as_array();
  if (!list || list->empty() || !list->is_array_of_tables())
    throw ProfileError(source + ": 'protocol.legs' must be a list of tables, one [[protocol.legs]] per leg, "
                       "each with one of phi, pressure (with phi_limit) or hold");
  for (std::size_t k = 0; k < list->size(); ++k) {
    const toml::table& t = *list->get(k)->as_table();
    Leg leg;
    leg.source = "protocol.legs[" + std::to_string(k) + "]";
    const std::string at = source + ": " + leg.source;
    auto number = [&](const char* key) -> std::optional<double> {
      const toml::node* n = t.get(key);
      if (!n) return std::nullopt;
      if (!n->is_number()) throw ProfileError(at + ": '" + key + "' must be a number");
      const double v = n->value<double>().value();
      if (!std::isfinite(v)) throw ProfileError(at + ": '" + key + "' must be finite");
      return v;
    };
    for (const auto& [key, value] : t) {
      bool known = false;
      for (const LegKey& lk : kLegKeys) known = known || key.str() == lk.key;
      if (!known)
        throw ProfileError(at + ": unknown key '" + std::string(key.str()) + "'; a leg's keys are " + leg_keys());
    }
    const auto phi = number("phi"), pressure = number("pressure"), limit = number("phi_limit"), hold = number("hold");
    const int targets = !!phi + !!pressure + !!hold;
    if (targets != 1)
      throw ProfileError(at + (targets ? ": give one of phi, pressure or hold, not " + std::to_string(targets)
                                       : ": give it a target: phi (a volume fraction), pressure (with phi_limit) "
                                         "or hold (a time in t_c)"));
    auto fraction = [&](const char* key, double v) {
      if (!(v > 0 && v < 1)) throw ProfileError(at + ": '" + key + "' must lie strictly between 0 and 1");
    };
    if (phi) {
      fraction("phi", *phi);
      if (limit) throw ProfileError(at + ": 'phi_limit' goes with a pressure target, not with phi");
      leg.kind = Leg::Kind::Phi;
      leg.phi = *phi;
    } else if (pressure) {
      if (!(*pressure > 0)) throw ProfileError(at + ": 'pressure' must be positive");
      if (!limit)
        throw ProfileError(at + ": a pressure target needs 'phi_limit', the volume fraction the leg moves towards "
                           "(below the start to unload, above it to load) and goes no further than");
      fraction("phi_limit", *limit);
      leg.kind = Leg::Kind::Pressure;
      leg.pressure = *pressure;
      leg.phi = *limit;
    } else {
      if (!(*hold > 0)) throw ProfileError(at + ": 'hold' must be a positive time in t_c");
      if (limit) throw ProfileError(at + ": a hold keeps the box; 'phi_limit' goes with a pressure target");
      if (t.get("rate")) throw ProfileError(at + ": a hold keeps the box; it has no 'rate'");
      leg.kind = Leg::Kind::Hold;
      leg.hold_time = *hold;
    }
    if (leg.kind != Leg::Kind::Hold) {
      leg.rate = d.rate;
      leg.rate_label = d.rate_label;
      if (const toml::node* r = t.get("rate")) {
        if (!r->is_string() && !r->is_number())
          throw ProfileError(at + ": 'rate' must be a label (S ... XXXXS) or a positive number");
        if (r->is_number() && !(r->value<double>().value() > 0))
          throw ProfileError(at + ": 'rate' must be positive: give its magnitude, the direction follows from "
                             "the leg's target");
        leg.rate = std::abs(rate_of(*r, leg.source + ".rate"));
        leg.rate_label = r->is_string() ? r->value<std::string>().value() : "";
      }
    }
    given.push_back(leg);
  }
  // Each leg against the one before: where the volume fraction is known
  // (after a phi leg or a hold), a leg must move it.
  std::vector<Leg> legs;
  std::optional<double> phi = d.phi_start;
  for (std::int64_t cycle = 0; cycle < d.repeat; ++cycle)
    for (const Leg& leg : given) {
      if (leg.kind != Leg::Kind::Hold && phi && leg.phi == *phi)
        throw ProfileError(source + ": " + leg.source + ": " + (leg.kind == Leg::Kind::Phi ? "phi" : "phi_limit") +
                           " = " + format("%g", leg.phi) + " is where the leg starts" +
                           (cycle ? format(" (in repeat %lld)", static_cast<long long>(cycle + 1)) : "") +
                           "; give a volume fraction to move to");
      if (leg.kind == Leg::Kind::Phi) phi = leg.phi;
      if (leg.kind == Leg::Kind::Pressure) phi.reset();  // where p crosses: known at run time only
      legs.push_back(leg);
    }
  return legs;
}

double final_phi(const std::vector<Leg>& legs, double phi_start) {
  for (auto l = legs.rbegin(); l != legs.rend(); ++l)
    if (l->kind != Leg::Kind::Hold) return l->phi;
  return phi_start;
}

std::string describe_leg(const Leg& l) {
  const std::string rate = l.rate_label.empty() ? format("|edot_v| %.6g", l.rate) : "rate " + l.rate_label;
  switch (l.kind) {
    case Leg::Kind::Phi: return format("to phi %.6g at %s", l.phi, rate.c_str());
    case Leg::Kind::Pressure:
      return format("until p crosses %.6g, towards phi %.6g at %s", l.pressure, l.phi, rate.c_str());
    case Leg::Kind::Hold: return format("hold for %.6g t_c", l.hold_time);
  }
  return "";
}

std::string describe_legs(const std::vector<Leg>& legs) {
  std::string out;
  for (std::size_t k = 0; k < legs.size(); ++k) out += format("leg %zu: ", k) + describe_leg(legs[k]) + "\n";
  return out;
}

std::string leg_reference() {
  std::string out = "| leg key | meaning |\n|---|---|\n";
  for (const LegKey& k : kLegKeys) out += std::string("| `") + k.key + "` | " + k.help + " |\n";
  return out;
}

}  // namespace jamdem
