#include "src/analysis.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <map>
#include <sstream>
#include <toml++/toml.h>

#include "src/h5.hpp"
#include "src/leg_analysis.hpp"
#include "src/run_directory.hpp"

namespace jamdem {

namespace fs = std::filesystem;

StateLine fit_state_line(const std::vector<double>& phi, const std::vector<double>& p) {
  const auto n = static_cast<Eigen::Index>(phi.size());
  Eigen::MatrixXd A(n, 2);
  Eigen::VectorXd b(n);
  for (Eigen::Index i = 0; i < n; ++i) {
    A(i, 0) = phi[i];
    A(i, 1) = 1;
    b(i) = p[i];
  }
  const Eigen::Vector2d x = A.colPivHouseholderQr().solve(b);  // p = x0 phi + x1
  StateLine line;
  line.p0 = x(0);
  line.phi_J = -x(1) / x(0);
  line.phi_from = phi.front();
  line.phi_to = phi.back();
  line.rows = static_cast<int>(n);
  return line;
}

double first_jamming(const std::vector<double>& phi, const std::vector<double>& K) {
  for (std::size_t i = 1; i < K.size(); ++i)
    if (K[i] < 1 && K[i - 1] >= 1) {
      if (!std::isfinite(K[i - 1])) return phi[i];
      const double t = std::log(K[i - 1]) / (std::log(K[i - 1]) - std::log(K[i]));
      return phi[i - 1] + t * (phi[i] - phi[i - 1]);
    }
  return std::numeric_limits<double>::quiet_NaN();
}

double first_isostatic(const std::vector<double>& phi, const std::vector<double>& C, double from) {
  const std::size_t rows = std::min(phi.size(), C.size());
  for (std::size_t i = 1; i < rows && std::isfinite(from); ++i)
    if (phi[i] >= from && C[i] >= 6 && std::isfinite(C[i - 1]) && C[i - 1] < 6)
      return phi[i - 1] + (6 - C[i - 1]) / (C[i] - C[i - 1]) * (phi[i] - phi[i - 1]);
  return std::numeric_limits<double>::quiet_NaN();
}

namespace {

std::vector<double> read_column(hid_t file, const std::string& name) {
  if (H5Lexists(file, name.c_str(), H5P_DEFAULT) <= 0) return {};
  h5::Handle ds(h5::check(H5Dopen2(file, name.c_str(), H5P_DEFAULT), "open /" + name), H5Dclose);
  h5::Handle space(h5::check(H5Dget_space(ds), "dataspace"), H5Sclose);
  std::vector<double> v(static_cast<std::size_t>(H5Sget_simple_extent_npoints(space)));
  if (!v.empty()) h5::check(H5Dread(ds, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data()), "read /" + name);
  return v;
}

double median(std::vector<double> v) {
  if (v.empty()) return std::numeric_limits<double>::quiet_NaN();
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2), v.end());
  return v[v.size() / 2];
}

// A run's series.h5, for reading, while it is written or after a kill.
h5::Handle open_series(const fs::path& run) {
  const fs::path file_path = run / "series.h5";
  if (!fs::exists(file_path)) throw RunDirectoryError("'" + run.string() + "' holds no series.h5 to analyze");
  return h5::open_file(file_path.string(), H5F_ACC_RDONLY | H5F_ACC_SWMR_READ);
}

}  // namespace

std::vector<std::vector<double>> read_series_columns(const fs::path& run, const std::vector<std::string>& datasets) {
  const h5::Handle file = open_series(run);
  std::vector<std::vector<double>> columns;
  for (const std::string& d : datasets) columns.push_back(read_column(file, d));
  return columns;
}

std::string analyze_run(const fs::path& run) {
  const h5::Handle file = open_series(run);
  const auto all_phi = read_column(file, "series/phi"), all_p = read_column(file, "series/pressure"),
             all_K = read_column(file, "series/energy_ratio"), rate = read_column(file, "series/strain_rate");
  std::vector<double> leg = read_column(file, "series/leg"), event_leg = read_column(file, "events/leg");
  const std::vector<double> ev_phi = read_column(file, "events/phi_start");
  // A series written before legs has one: leg 0.
  if (leg.size() != all_phi.size()) leg.assign(all_phi.size(), 0.0);
  if (event_leg.size() != ev_phi.size()) event_leg.assign(ev_phi.size(), 0.0);
  // Jamming, the state lines and the event statistics below are those of
  // the first leg (the first loading); [[legs]] says what every leg did.
  auto first_leg = [](std::vector<double> v, const std::vector<double>& legs) {
    std::size_t kept = 0;
    for (std::size_t i = 0; i < v.size() && i < legs.size(); ++i)
      if (legs[i] == 0) v[kept++] = v[i];
    v.resize(std::min(kept, v.size()));
    return v;
  };
  const auto rows_of = [&](const char* name) { return first_leg(read_column(file, name), leg); };
  const auto events_of = [&](const char* name) { return first_leg(read_column(file, name), event_leg); };
  const auto phi = first_leg(all_phi, leg), p = first_leg(all_p, leg), K = first_leg(all_K, leg),
             C = rows_of("series/coordination_nonrattler"), Ka = rows_of("series/affine_energy_ratio"),
             B = rows_of("series/bulk_modulus");
  const auto ev_from = events_of("events/phi_start"), ev_to = events_of("events/phi_end"),
             ev_fraction = events_of("events/participant_fraction"), ev_rg = events_of("events/radius_of_gyration"),
             ev_truncated = events_of("events/truncated");
  const std::size_t rows = std::min({phi.size(), p.size(), K.size(), C.size(), Ka.size(), B.size()});
  const std::size_t events = std::min({ev_from.size(), ev_to.size(), ev_fraction.size(), ev_rg.size()});

  toml::table summary{{"run", run.string()}, {"rows", static_cast<std::int64_t>(rows)},
                      {"events", static_cast<std::int64_t>(events)}};
  // A quasi-static run is at rest (no K): its first jamming is where its
  // minimised states first become isostatic, C* = 6.
  const bool quasistatic = H5Aexists(file, "driving") > 0 && h5::read_text_attribute(file, "driving") ==
                                                                  "quasistatic";
  const double phi_J = quasistatic ? first_isostatic(phi, C, phi.empty() ? 0.0 : phi.front()) : first_jamming(phi, K);
  toml::table jamming{{"phi_J", phi_J}, {"criterion", quasistatic ? "C* = 6 (quasi-static: no K)" : "K = 1"}};
  // C* at jamming: the first defined value from phi_J on (right at jamming
  // every particle may still be a rattler).
  for (std::size_t i = 0; i < rows && std::isfinite(phi_J); ++i)
    if (phi[i] >= phi_J && std::isfinite(C[i])) {
      jamming.insert("coordination_nonrattler", C[i]);
      jamming.insert("coordination_nonrattler_at_phi", phi[i]);
      break;
    }
  if (const double iso = first_isostatic(phi, C, phi_J); std::isfinite(iso)) jamming.insert("phi_isostatic", iso);
  summary.insert("jamming", jamming);

  // Elastic stretches after jamming: the rows outside every event, each
  // between two events (or jamming, or the end of the run).
  auto event_of = [&](double x) -> std::int64_t {  // the event x lies within, or -1
    for (std::size_t e = 0; e < events; ++e)
      if (x > ev_from[e] && x < ev_to[e]) return static_cast<std::int64_t>(e);
    return -1;
  };
  struct Stretch {
    StateLine line;
    std::int64_t after_event, before_event;  // -1: jamming, the end of the run
  };
  std::vector<Stretch> fits;
  struct Decade {
    std::vector<double> K, K_over_Ka, B;
  };
  std::map<int, Decade> by_decade;
  std::vector<double> sphi, sp;
  std::int64_t after_event = -1;
  auto close_stretch = [&](std::int64_t ended_by) {
    if (sphi.size() >= 5) fits.push_back({fit_state_line(sphi, sp), after_event, ended_by});
    sphi.clear();
    sp.clear();
    after_event = ended_by;
  };
  for (std::size_t i = 0; i < rows; ++i) {
    if (!(phi[i] > phi_J)) continue;
    if (const std::int64_t e = event_of(phi[i]); e >= 0) {
      close_stretch(e);
      continue;
    }
    sphi.push_back(phi[i]);
    sp.push_back(p[i]);
    Decade& d = by_decade[static_cast<int>(std::floor(std::log10(phi[i] - phi_J)))];
    d.K.push_back(K[i]);
    d.K_over_Ka.push_back(K[i] / Ka[i]);
    if (std::isfinite(B[i])) d.B.push_back(B[i]);
  }
  close_stretch(-1);
  const double to_reduced =
      h5::read_attribute<double>(file, "mean_diameter") / h5::read_attribute<double>(file, "stiffness");
  toml::array lines;
  for (const Stretch& f : fits)
    lines.push_back(toml::table{{"phi_from", f.line.phi_from}, {"phi_to", f.line.phi_to}, {"rows", f.line.rows},
                                {"p0", f.line.p0}, {"p0_reduced", f.line.p0 * to_reduced}, {"phi_J", f.line.phi_J},
                                {"after_event", f.after_event}, {"before_event", f.before_event}});
  summary.insert("state_line", lines);
  // Each event's shift of phi_J: the fits of the stretches just before and
  // just after it (absent where either has fewer than 5 rows).
  toml::array shifts;
  for (std::size_t k = 1; k < fits.size(); ++k)
    if (fits[k].after_event >= 0 && fits[k - 1].before_event == fits[k].after_event)
      shifts.push_back(toml::table{{"event", fits[k].after_event},
                                   {"phi_J_before", fits[k - 1].line.phi_J},
                                   {"phi_J_after", fits[k].line.phi_J},
                                   {"shift", fits[k].line.phi_J - fits[k - 1].line.phi_J}});
  summary.insert("event_phi_J", shifts);
  toml::array baseline;
  for (const auto& [decade, d] : by_decade) {
    toml::table t{{"phi_minus_phi_J_decade", decade}, {"median_K", median(d.K)},
                  {"median_K_over_K_a", median(d.K_over_Ka)}, {"rows", static_cast<std::int64_t>(d.K.size())}};
    if (!d.B.empty()) t.insert("median_B_reduced", median(d.B) * to_reduced);
    baseline.push_back(t);
  }
  summary.insert("K_baseline", baseline);
  if (events > 0) {
    std::vector<double> f(ev_fraction.begin(), ev_fraction.begin() + static_cast<std::ptrdiff_t>(events));
    double intervals = 0;
    for (std::size_t e = 1; e < events; ++e) intervals += ev_from[e] - ev_to[e - 1];
    summary.insert("event_sizes",
                   toml::table{{"participant_fraction_median", median(f)},
                               {"participant_fraction_max", *std::max_element(f.begin(), f.end())},
                               {"system_spanning", static_cast<std::int64_t>(std::count_if(
                                                       f.begin(), f.end(), [](double x) { return x > 0.5; }))},
                               {"radius_of_gyration_median_over_d",
                                median({ev_rg.begin(), ev_rg.begin() + static_cast<std::ptrdiff_t>(events)}) /
                                    h5::read_attribute<double>(file, "mean_diameter")},
                               {"mean_phi_interval", events > 1 ? intervals / static_cast<double>(events - 1) : 0.0},
                               {"truncated", static_cast<std::int64_t>(std::count(
                                                 ev_truncated.begin(), ev_truncated.end(), 1.0))}});
  }
  if (leg.size() == all_phi.size() && !leg.empty() && leg.back() > 0) {
    const std::size_t n = std::min({all_phi.size(), all_p.size(), all_K.size(), rate.size()});
    toml::array legs, phi_J_loading, shift;
    double previous = std::numeric_limits<double>::quiet_NaN();
    for (const LegSummary& l : summarize_legs(all_phi, all_p, all_K, rate, {leg.begin(), leg.begin() + static_cast<std::ptrdiff_t>(n)}, event_leg)) {
      toml::table t{{"leg", l.leg}, {"kind", l.kind}, {"phi_from", l.phi_from}, {"phi_to", l.phi_to},
                    {"p_from", l.p_from}, {"p_to", l.p_to}, {"rows", l.rows}, {"events", l.events}};
      if (l.kind == "loading") {
        t.insert("phi_J", l.phi_J);
        phi_J_loading.push_back(l.phi_J);
        shift.push_back(l.phi_J - previous);
        previous = l.phi_J;
      }
      if (l.kind == "unloading") t.insert("phi_unjam_K", l.phi_unjam_K), t.insert("phi_unjam_p", l.phi_unjam_p);
      legs.push_back(t);
    }
    summary.insert("legs", legs);
    // phi_J of each loading leg, and its shift from the loading before (the
    // first is NaN: there is none before it).
    summary.insert("cycles", toml::table{{"phi_J_loading", phi_J_loading}, {"phi_J_shift", shift}});
  }
  std::ostringstream text;
  text << "# jamdem analyze: definitions in src/analysis.hpp\n" << summary << "\n";
  std::ofstream(run / "summary.toml") << text.str();
  return text.str();
}

}  // namespace jamdem
