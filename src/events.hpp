#pragma once
// Online detection of plastic events (SPEC section 7) from the time series.
//
// Criteria. The elastic baseline of K = E_k/E_p scales with the affine
// K_a (both go as the rate squared), so the detector follows the ratio
// K/K_a: its baseline is a running mean of log(K/K_a) over elastic rows
// after jamming (the first row with K < 1) that follows the quiet level: it
// falls towards a lower value within about ten rows and rises towards a
// higher one over about a hundred, so the decaying tails of events do not
// lift it. An event starts at the first row
// where K/K_a exceeds the baseline by the factor `rise` (default 100: two
// orders of magnitude), and ends at the first later row where it is back
// within the factor `fall` (default 10). A renewed rise before the fall
// extends the same event (overlapping events merge). Participants are the
// particles whose non-affine displacement between the last elastic row
// before the event and its end exceeds `displacement` <d>; the contacts
// broken and made are those between the same two rows (the compression
// alone changes a few across the event's strain too: compare with an
// elastic stretch of the same length). "Before" is that
// last elastic row; "after" (pressure, C*) is the row of lowest pressure
// within the event, the relaxed state before the compression reloads it
// (at the end of the decay the compression has already raised p again).
// The time resolution is the series' (output.every_phi). An event still in
// progress at the end of the compression is catalogued there, truncated.
#include <optional>
#include <vector>

#include "src/event_record.hpp"
#include "src/observables.hpp"
#include "src/profile.hpp"

namespace jamdem {

// What one row changed: an event started at it (its "before" is the last
// elastic row, memory.reference), or the event in progress ended at it.
struct Detection {
  bool started = false;
  std::optional<Event> ended;
};

// Feed one row of the series with the particles at that row and their
// diameters (id order). At the `last_row` of the compression an event in
// progress ends, truncated.
Detection detect_event(EventMemory& memory, const EventCriteria& criteria, const Sample& row, const Frame& frame,
                       const std::vector<double>& diameter, double mean_diameter, bool last_row = false);

// Participants of the displacement between two unwrapped snapshots at box
// side L, and their extent (used by detect_event, tested on its own).
void measure_participants(const std::vector<double> (&before)[3], const std::vector<double> (&after)[3], double L,
                          double threshold, Event& event);

}  // namespace jamdem
