#include "src/lammps_data.hpp"

#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <numbers>
#include <sstream>

#include "src/format.hpp"
#include "src/frame.hpp"
#include "src/prepare.hpp"

namespace jamdem {

namespace fs = std::filesystem;

void write_lammps_data(const fs::path& out, const State& st, double L, double dt, double density,
                       const std::string& title) {
  const Particles& p = st.particles;
  const std::vector<std::uint32_t> index = p.index_of_id();
  const fs::path tmp = out.string() + ".tmp";
  {
    std::FILE* f = std::fopen(tmp.c_str(), "w");
    if (!f) throw LammpsDataError("cannot write '" + tmp.string() + "': does its directory exist and is it writable?");
    std::fprintf(f, "%s\n\n%zu atoms\n1 atom types\n\n", title.c_str(), p.size());
    for (const char* a : {"x", "y", "z"}) std::fprintf(f, "0 %.17g %slo %shi\n", L, a, a);
    std::fprintf(f, "\nAtoms # sphere\n\n");
    const double s_max = std::nextafter(1.0, 0.0);  // L s stays below L
    for (std::size_t k = 0; k < index.size(); ++k) {
      const std::uint32_t i = index[k];
      std::fprintf(f, "%zu 1 %.17g %.17g %.17g %.17g %.17g %d %d %d\n", k + 1, p.diameter[i], density,
                   L * std::min(p.sx[i], s_max), L * std::min(p.sy[i], s_max), L * std::min(p.sz[i], s_max), p.imx[i],
                   p.imy[i], p.imz[i]);
    }
    std::fprintf(f, "\nVelocities\n\n");
    for (std::size_t k = 0; k < index.size(); ++k) {
      const std::uint32_t i = index[k];
      std::fprintf(f, "%zu %.17g %.17g %.17g 0 0 0\n", k + 1, L * p.dsx[i] / dt, L * p.dsy[i] / dt, L * p.dsz[i] / dt);
    }
    const bool ok = std::ferror(f) == 0;
    if (std::fclose(f) != 0 || !ok) {
      fs::remove(tmp);
      throw LammpsDataError("could not write '" + tmp.string() + "' (is the disk full?)");
    }
  }
  fs::rename(tmp, out);
}

namespace {

std::vector<std::string> words_of(const std::string& line) {
  std::istringstream in(line.substr(0, line.find('#')));
  std::vector<std::string> w;
  for (std::string s; in >> s;) w.push_back(s);
  return w;
}

double number_of(const std::string& text, const std::string& where) {
  try {
    std::size_t used = 0;
    const double v = std::stod(text, &used);
    if (used == text.size() && std::isfinite(v)) return v;
  } catch (const std::exception&) {
  }
  throw LammpsDataError(where + ": '" + text + "' is not a number");
}

// A whole number in [lo, hi] (ids, counts, image flags), refused before
// any cast could overflow.
long long integer_of(const std::string& text, const std::string& where, double lo, double hi) {
  const double v = number_of(text, where);
  if (v != std::floor(v) || v < lo || v > hi)
    throw LammpsDataError(where + ": '" + text + "' is not a whole number in [" + format("%.0f", lo) + ", " +
                          format("%.0f", hi) + "]");
  return static_cast<long long>(v);
}

constexpr double kMostAtoms = 33554432;  // 2^25, jamdem's limit (scene.particles)
constexpr double kLargestId = 9007199254740992;  // 2^53: every id exact in a double
constexpr double kLargestImage = 1 << 29;  // plus as many wraps: an int32 still

bool is_section_header(const std::vector<std::string>& w) {
  return !w.empty() && std::isalpha(static_cast<unsigned char>(w[0][0]));
}

}  // namespace

LammpsAtoms read_lammps_data(const fs::path& file) {
  std::ifstream in(file);
  if (!in) throw LammpsDataError("cannot read '" + file.string() + "': no such file, or not readable");
  std::vector<std::string> lines;
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  const auto where = [&](std::size_t k) { return file.string() + ":" + std::to_string(k + 1); };

  long long atoms = -1;
  double lo[3] = {0, 0, 0}, hi[3] = {0, 0, 0};
  bool bounds[3] = {false, false, false};
  std::size_t k = 1;  // line 0 is the title
  for (; k < lines.size(); ++k) {
    const std::vector<std::string> w = words_of(lines[k]);
    if (w.empty()) continue;
    if (is_section_header(w)) break;
    const std::string key = w.size() >= 2 ? w[w.size() - 2] + " " + w.back() : w.back();
    if (w.size() == 2 && w[1] == "atoms") {
      atoms = integer_of(w[0], where(k), 1, kMostAtoms);
    } else if (w.size() == 4 && (key == "xlo xhi" || key == "ylo yhi" || key == "zlo zhi")) {
      const int a = key[0] - 'x';
      lo[a] = number_of(w[0], where(k));
      hi[a] = number_of(w[1], where(k));
      bounds[a] = true;
    } else if (w.size() == 6 && w[3] == "xy") {
      for (int t = 0; t < 3; ++t)
        if (number_of(w[t], where(k)) != 0)
          throw LammpsDataError(where(k) + ": the box is tilted (xy xz yz); jamdem's box is cubic");
    } else if (number_of(w[0], where(k)) != 0 && w.back() != "types") {
      throw LammpsDataError(where(k) + ": '" + lines[k] + "': jamdem reads atoms only (atom_style sphere)");
    }
  }
  if (atoms <= 0) throw LammpsDataError(file.string() + ": no 'N atoms' line in the header");
  for (int a = 0; a < 3; ++a)
    if (!bounds[a]) throw LammpsDataError(file.string() + ": the header lacks the box bounds " + "xyz"[a] + "lo " + "xyz"[a] + "hi");
  const double L = hi[0] - lo[0];
  for (int a = 1; a < 3; ++a)
    if (std::abs((hi[a] - lo[a]) / L - 1) > 1e-12)
      throw LammpsDataError(file.string() + ": the box is not cubic (" + format("%.17g", L) + " by " +
                            format("%.17g", hi[a] - lo[a]) + "); jamdem's box is cubic");

  if (!(L > 0)) throw LammpsDataError(file.string() + ": the box has no positive side (xhi <= xlo)");
  std::map<long long, std::size_t> row_of_id;  // LAMMPS id -> its line in the Atoms section
  std::vector<std::array<double, 10>> atom_rows;
  std::map<long long, std::array<double, 3>> velocity_of_id;
  bool have_atoms = false;
  while (k < lines.size()) {
    const std::vector<std::string> header = words_of(lines[k]);
    const std::string comment = lines[k].find('#') == std::string::npos ? "" : lines[k].substr(lines[k].find('#') + 1);
    const std::string name = header.empty() ? "" : header[0];
    std::size_t first = k + 1;
    for (k = first; k < lines.size(); ++k)
      if (is_section_header(words_of(lines[k]))) break;
    if (name == "Atoms") {
      const std::vector<std::string> style = words_of(comment);
      if (!style.empty() && style[0] != "sphere")
        throw LammpsDataError(where(first - 1) + ": atom_style " + style[0] +
                              "; jamdem reads atom_style sphere (id type diameter density x y z)");
      have_atoms = true;
      for (std::size_t j = first; j < k; ++j) {
        const std::vector<std::string> w = words_of(lines[j]);
        if (w.empty()) continue;
        if (w.size() != 7 && w.size() != 10)
          throw LammpsDataError(where(j) + ": an atom of atom_style sphere has 7 or 10 columns "
                                "(id type diameter density x y z [ix iy iz]), this line " + std::to_string(w.size()));
        std::array<double, 10> r{};
        for (std::size_t c = 0; c < w.size(); ++c) r[c] = number_of(w[c], where(j));
        const long long id = integer_of(w[0], where(j), 1, kLargestId);
        for (std::size_t c = 7; c < w.size(); ++c) (void)integer_of(w[c], where(j), -kLargestImage, kLargestImage);
        if (!row_of_id.emplace(id, atom_rows.size()).second)
          throw LammpsDataError(where(j) + ": atom id " + std::to_string(id) + " appears twice");
        atom_rows.push_back(r);
      }
    } else if (name == "Velocities") {
      for (std::size_t j = first; j < k; ++j) {
        const std::vector<std::string> w = words_of(lines[j]);
        if (w.empty()) continue;
        if (w.size() != 4 && w.size() != 7)
          throw LammpsDataError(where(j) + ": a velocity line of atom_style sphere is id vx vy vz [wx wy wz]");
        velocity_of_id[integer_of(w[0], where(j), 1, kLargestId)] = {
            number_of(w[1], where(j)), number_of(w[2], where(j)), number_of(w[3], where(j))};
      }
    }  // other sections (Pair Coeffs, ...) say nothing jamdem keeps
  }
  if (!have_atoms) throw LammpsDataError(file.string() + ": no Atoms section");
  const std::size_t n = static_cast<std::size_t>(atoms);
  if (atom_rows.size() != n)
    throw LammpsDataError(file.string() + ": the header says " + std::to_string(n) + " atoms, the Atoms section holds " +
                          std::to_string(atom_rows.size()));
  LammpsAtoms out;
  out.box_length = L;
  out.diameter.assign(n, 0);
  out.density.assign(n, 0);
  for (int a = 0; a < 3; ++a) out.position[a].assign(n, 0), out.image[a].assign(n, 0), out.velocity[a].assign(n, 0);
  std::size_t i = 0;
  for (const auto& [id, row] : row_of_id) {  // ascending LAMMPS id: jamdem ids 0 .. N-1
    const std::array<double, 10>& r = atom_rows[row];
    out.diameter[i] = r[2];
    out.density[i] = r[3];
    if (!(r[2] > 0) || !(r[3] > 0))
      throw LammpsDataError(file.string() + ": atom " + std::to_string(id) + " has a diameter or density that is not positive");
    for (int a = 0; a < 3; ++a) {
      const double s = (r[4 + a] - lo[a]) / L;
      const double wraps = std::floor(s);
      if (!(std::abs(wraps) < kLargestImage))
        throw LammpsDataError(file.string() + ": atom " + std::to_string(id) + " lies " + format("%.3g", wraps) +
                              " box lengths outside the box");
      out.position[a][i] = L * (s - wraps);
      out.image[a][i] = static_cast<std::int32_t>(r[7 + a] + wraps);
    }
    if (const auto v = velocity_of_id.find(id); v != velocity_of_id.end())
      for (int a = 0; a < 3; ++a) out.velocity[a][i] = v->second[a];
    ++i;
  }
  return out;
}

std::string profile_for(const LammpsAtoms& atoms) {
  const auto [lo, hi] = std::minmax_element(atoms.diameter.begin(), atoms.diameter.end());
  double solid = 0;
  for (double d : atoms.diameter) solid += std::numbers::pi / 6 * d * d * d;
  // phi_start at the file's phi (to 1e-6, below it), so that a branch may
  // set any phi_end beyond it.
  const double phi = std::floor(solid / std::pow(atoms.box_length, 3) * 1e6) / 1e6;
  return format("[scene]\nparticles = %zu\nsize_ratio = %.17g\nmean_diameter = %.17g\ndensity = %.17g\n"
                "[protocol]\nphi_prepare = %.6f\nphi_start = %.6f\nphi_end = %.6f\n",
                atoms.diameter.size(), *hi / *lo, 0.5 * (*lo + *hi), atoms.density[0], std::min(0.3, phi), phi,
                phi + 0.05);
}

State state_of(const LammpsAtoms& atoms, const Profile& profile, const std::string& source) {
  const Scene& s = profile.scene;
  const std::size_t n = atoms.diameter.size();
  if (static_cast<std::size_t>(s.particles) != n)
    throw LammpsDataError(source + " holds " + std::to_string(n) + " atoms and the profile says scene.particles = " +
                          std::to_string(s.particles) + "; set --set scene.particles=" + std::to_string(n));
  const double slack = 1e-9 * s.d_max();
  for (std::size_t i = 0; i < n; ++i) {
    if (std::abs(atoms.density[i] / s.material.density - 1) > 1e-12)
      throw LammpsDataError(source + ": atom " + std::to_string(i + 1) + " has density " +
                            format("%.17g", atoms.density[i]) + ", the profile's scene.density is " +
                            format("%.17g", s.material.density) + "; jamdem's spheres share one density");
    if (atoms.diameter[i] < s.d_min() - slack || atoms.diameter[i] > s.d_max() + slack)
      throw LammpsDataError(source + ": atom " + std::to_string(i + 1) + " has diameter " +
                            format("%.17g", atoms.diameter[i]) + ", outside the profile's [d_min, d_max] = [" +
                            format("%.17g", s.d_min()) + ", " + format("%.17g", s.d_max()) +
                            "] (t_c and dt follow d_min): set scene.mean_diameter and scene.size_ratio to the file's");
  }
  State st;
  st.rng = Random(s.seed);
  Particles& p = st.particles;
  p.resize(n);  // id order
  const double L = atoms.box_length, dt = profile.dt();
  for (std::size_t i = 0; i < n; ++i) {
    p.diameter[i] = atoms.diameter[i];
    p.inv_mass[i] = 1.0 / sphere_mass(s.material.density, atoms.diameter[i]);
    double* pos[3] = {&p.sx[i], &p.sy[i], &p.sz[i]};
    double* ds[3] = {&p.dsx[i], &p.dsy[i], &p.dsz[i]};
    std::int32_t* im[3] = {&p.imx[i], &p.imy[i], &p.imz[i]};
    for (int a = 0; a < 3; ++a) {
      *pos[a] = std::min(atoms.position[a][i] / L, std::nextafter(1.0, 0.0));
      *im[a] = atoms.image[a][i];
      *ds[a] = atoms.velocity[a][i] * dt / L;
    }
  }
  st.phase = Phase::Done;  // a finished state at a fixed box: what a branch starts from
  st.phase_start_box = L;
  const Frame start = frame_of(p, nullptr);
  for (int a = 0; a < 3; ++a) st.snapshots.reference[a] = start.position[a];
  return st;
}

}  // namespace jamdem
