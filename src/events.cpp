#include "src/events.hpp"

#include <cmath>
#include <numbers>
#include <tuple>

#include "src/contact_set.hpp"

namespace jamdem {

void measure_participants(const std::vector<double> (&before)[3], const std::vector<double> (&after)[3], double L,
                          double threshold, Event& e) {
  const std::size_t n = before[0].size();
  // Centre by circular means per axis (the box is periodic), then the
  // radius of gyration with minimum-image distances to it.
  double c[3][2] = {{0, 0}, {0, 0}, {0, 0}};
  std::vector<std::size_t> moved;
  for (std::size_t i = 0; i < n; ++i) {
    double d2 = 0;
    for (int a = 0; a < 3; ++a) d2 += std::pow(L * (after[a][i] - before[a][i]), 2);
    if (d2 <= threshold * threshold) continue;
    moved.push_back(i);
    for (int a = 0; a < 3; ++a) {
      const double angle = 2 * std::numbers::pi * (after[a][i] - std::floor(after[a][i]));
      c[a][0] += std::cos(angle);
      c[a][1] += std::sin(angle);
    }
  }
  e.participants = static_cast<std::int64_t>(moved.size());
  e.participant_fraction = n ? static_cast<double>(moved.size()) / static_cast<double>(n) : 0;
  e.radius_of_gyration = 0;
  e.center = {0, 0, 0};
  if (moved.empty()) return;
  double centre[3];
  for (int a = 0; a < 3; ++a) {
    const double angle = std::atan2(c[a][1], c[a][0]);
    centre[a] = angle / (2 * std::numbers::pi) + (angle < 0 ? 1 : 0);
    e.center[a] = L * centre[a];
  }
  double r2 = 0;
  for (std::size_t i : moved)
    for (int a = 0; a < 3; ++a) r2 += std::pow(L * minimum_image(after[a][i] - centre[a]), 2);
  e.radius_of_gyration = std::sqrt(r2 / static_cast<double>(moved.size()));
}

namespace {

// This row is elastic: it is the "before" of the next event.
void remember_elastic_row(EventMemory& m, const Sample& row) {
  m.current.start_step = row.step;
  m.current.phi_start = row.phi;
  m.current.pressure_before = row.pressure;
  m.current.coordination_before = row.coordination_nonrattler;
}

}  // namespace

Detection detect_event(EventMemory& m, const EventCriteria& criteria, const Sample& row, const Frame& frame,
                       const std::vector<double>& diameter, double mean_diameter, bool last_row) {
  // The baseline follows the quiet level between events: it falls to a
  // lower K/K_a within about ten rows but rises only over about a hundred,
  // so the slowly decaying tails of events (and many small ones in a large
  // system) do not lift it and hide the next event.
  constexpr double kFallWeight = 0.1, kRiseWeight = 0.01;
  const double log_ratio = std::log(row.energy_ratio / row.affine_energy_ratio);
  if (!m.jammed) {
    if (!(row.energy_ratio < 1)) return {};
    m.jammed = true;
    m.log_baseline = log_ratio;
  }
  if (!m.active) {
    if (m.baseline_rows >= 3 && log_ratio > m.log_baseline + std::log(criteria.rise)) {
      m.active = true;  // the reference positions stay those of the last elastic row
      m.current.peak_energy_ratio = row.energy_ratio;
      m.current.pressure_after = row.pressure;
      m.current.coordination_after = row.coordination_nonrattler;
      return {.started = true, .ended = std::nullopt};
    }
    if (std::isfinite(log_ratio)) {
      const double weight = !m.baseline_rows ? 1.0 : log_ratio < m.log_baseline ? kFallWeight : kRiseWeight;
      m.log_baseline += weight * (log_ratio - m.log_baseline);
      ++m.baseline_rows;
    }
    remember_elastic_row(m, row);
    m.reference = frame;
    return {};
  }
  m.current.peak_energy_ratio = std::max(m.current.peak_energy_ratio, row.energy_ratio);
  if (row.pressure < m.current.pressure_after) {  // "after": the relaxed state, before reloading
    m.current.pressure_after = row.pressure;
    m.current.coordination_after = row.coordination_nonrattler;
  }
  const bool relaxed = log_ratio < m.log_baseline + std::log(criteria.fall);
  if (!relaxed && !last_row) return {};
  Event e = m.current;
  e.truncated = !relaxed;
  e.end_step = row.step;
  e.phi_end = row.phi;
  measure_participants(m.reference.position, frame.position, row.box_length, criteria.displacement * mean_diameter, e);
  // The "before" row's box: L / d goes as phi^(-1/3), whether the box
  // shrinks (strain) or, in the engine's units, the particles grow.
  const double box_before = row.box_length * std::cbrt(row.phi / e.phi_start);
  std::tie(e.contacts_broken, e.contacts_made) = contact_changes(
      frame_contacts(m.reference.position, diameter, box_before), frame_contacts(frame.position, diameter, row.box_length));
  m.active = false;
  ++m.events;
  m.reference = frame;  // this row is elastic again
  remember_elastic_row(m, row);
  return {.ended = e};
}

}  // namespace jamdem
