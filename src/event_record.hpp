#pragma once
// An event of the catalogue, and what the online detector (src/events.hpp)
// carries between rows: part of the State, so a resumed run detects the same
// events as one that never stopped.
#include <array>
#include <cstdint>
#include <limits>
#include <vector>

#include "src/frame.hpp"

namespace jamdem {

struct Event {
  std::int64_t start_step = 0, end_step = 0;
  double phi_start = 0, phi_end = 0;
  double peak_energy_ratio = 0;
  double pressure_before = 0, pressure_after = 0;  // last elastic row; lowest within the event
  double coordination_before = 0, coordination_after = 0;  // C*
  std::int64_t participants = 0;
  double participant_fraction = 0;
  double radius_of_gyration = 0;  // of the participants, in the profile's length unit
  std::array<double, 3> center{};  // their centre, in [0, L)
  // Snapshots (src/snapshots.hpp) of the last elastic row before and of the
  // row that ends the event; -1 when snapshots at events are off.
  std::int64_t snapshot_before = -1, snapshot_after = -1;
  // 1 when its leg ended during the event: it is catalogued at the leg's
  // last row, its "after" values are those reached by then.
  std::int64_t truncated = 0;
  std::int64_t leg = 0;  // of the protocol (src/legs.hpp)
  // Quasi-static events (src/quasistatic.hpp): the work done on the packing
  // across the step less its gain in E_p, the energy the rearrangement
  // dissipated; NaN for dynamic events.
  double energy_released = std::numeric_limits<double>::quiet_NaN();
  // Contacts of the state before that the state after has not, and the
  // reverse (src/contact_set.hpp); -1 where not measured (events of runs
  // made before these counts existed).
  std::int64_t contacts_broken = -1, contacts_made = -1;
};

// What the detector carries between rows (part of the State: checkpointed).
struct EventMemory {
  bool jammed = false;
  bool active = false;
  double log_baseline = 0;  // running mean of log(K/K_a) over elastic rows
  std::int64_t baseline_rows = 0;
  std::int64_t events = 0;  // events in the catalogue
  Event current;            // the event in progress: its "before" values
  // The particles at the last elastic row: before an event, and during one
  // (its start).
  Frame reference;
};

}  // namespace jamdem
