#pragma once
// The production protocol as legs ([[protocol.legs]] in a profile): each
// compresses or decompresses to a volume fraction, or to a pressure (with a
// volume fraction it goes no further than), or holds the box for a time.
// A profile without legs has one: phi_start to phi_end at protocol.rate.
// protocol.repeat repeats the list (cycles); the legs here are expanded.
#include <string>
#include <vector>

namespace jamdem {

struct Leg {
  enum class Kind { Phi, Pressure, Hold };
  Kind kind = Kind::Phi;
  double phi = 0;          // Phi: the target; Pressure: the limit it goes no further than
  double pressure = 0;     // Pressure: ends at the first row where p has crossed it
  double hold_time = 0;    // Hold: in t_c
  double rate = 0;         // |edot_v| (0 for a hold); the sign follows from the direction at run time
  std::string rate_label;  // "XS", or empty for a number
  std::string source;      // "protocol.legs[2]" (of the list as given), for messages
};

// The target (or limit) of the last leg that moves the box; phi_start
// when none does.
double final_phi(const std::vector<Leg>& legs, double phi_start);

// "to phi 0.7 at rate XS": one leg, for the log.
std::string describe_leg(const Leg& leg);

// One line per leg ("leg 0: ..."), for the series attributes and the log.
std::string describe_legs(const std::vector<Leg>& legs);

// Markdown table of the keys of a leg (for the README).
std::string leg_reference();

}  // namespace jamdem
