#pragma once
// `jamdem analyze RUN...`: what a run's series and event catalogue say about
// jamming and plasticity, printed and written to RUN/summary.toml.
//
// Definitions. First jamming phi_J: where K = E_k/E_p first falls through 1
// (log-linear interpolation between rows), with C* there, and phi_isostatic,
// where C* (without rattlers) first reaches 6 after it. A quasi-static run
// (no K: its states are at rest) jams where C* first reaches 6. The state line
// p = p0 (phi - phi_J) is fitted by least squares over each elastic stretch
// after jamming (the rows between catalogued events, at least 5 of them), so
// each event's shift of phi_J is the difference of the fits of the stretches
// just before and just after it ([[event_phi_J]], by event index in /events;
// an event with a stretch of fewer than 5 rows on either side has none). The K baseline is the median K (and K/K_a) of elastic rows per
// decade of phi - phi_J, with the median bulk modulus B there (reduced,
// B <d>/k_n; B is defined only while K < K0). p0 is given in the profile's
// units and reduced (p0 <d>/k_n). Events still running when the compression
// ended are counted as `truncated`.
#include <filesystem>
#include <string>
#include <vector>

namespace jamdem {

struct StateLine {
  double p0 = 0;      // slope dp/dphi
  double phi_J = 0;   // where the line reaches p = 0
  double phi_from = 0, phi_to = 0;
  int rows = 0;
};

// Least-squares p = p0 (phi - phi_J) over the given rows.
StateLine fit_state_line(const std::vector<double>& phi, const std::vector<double>& p);

// phi where K first falls through 1 (NaN if it never does).
double first_jamming(const std::vector<double>& phi, const std::vector<double>& K);

// phi where C* first reaches the isostatic 6 from below at or after `from`
// (linear interpolation between rows; NaN if it never does).
double first_isostatic(const std::vector<double>& phi, const std::vector<double>& C, double from);

// Datasets of RUN/series.h5 (e.g. "events/participant_fraction") as
// doubles, in the order asked, from one opening of the file; a dataset the
// run does not have comes back empty.
std::vector<std::vector<double>> read_series_columns(const std::filesystem::path& run,
                                                     const std::vector<std::string>& datasets);

// Analyze one run, write RUN/summary.toml, and return its text.
std::string analyze_run(const std::filesystem::path& run);

}  // namespace jamdem
