#pragma once
// LAMMPS data files (atom_style sphere), so that packings move between the
// two engines in both directions: `jamdem export RUN --lammps FILE` and
// `jamdem import FILE --out RUN` (then `jamdem run --from RUN`).
//
// What is written: a cubic periodic box [0, L)^3, one atom type, and per
// atom (in id order, LAMMPS id = jamdem id + 1) its diameter, density,
// position in [0, L) and image flags, and in the Velocities section the
// velocity of the last step, L ds / dt (the non-affine velocity of the
// co-deforming frame; no angular velocity), every number with 17
// significant digits so that reading it back gives the same doubles.
//
// What is read: the same layout, from any LAMMPS writer: header counts and
// box bounds (any origin; a tilted or non-cubic box is refused), an
// "Atoms # sphere" section (id type diameter density x y z [ix iy iz]) and
// an optional Velocities section (id vx vy vz [wx wy wz]; missing: at rest).
// Every problem is a LammpsDataError naming the file, the line and the fix.
#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

#include "src/profile.hpp"
#include "src/state.hpp"

namespace jamdem {

struct LammpsDataError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// `st` (box side L, time step dt) as a data file at `out`, titled `title`.
void write_lammps_data(const std::filesystem::path& out, const State& st, double L, double dt, double density,
                       const std::string& title);

// The atoms of a data file, in LAMMPS id order.
struct LammpsAtoms {
  double box_length = 0;
  std::vector<double> diameter, density;
  std::vector<double> position[3];  // in [0, L), relative to the box origin
  std::vector<std::int32_t> image[3];
  std::vector<double> velocity[3];
};
LammpsAtoms read_lammps_data(const std::filesystem::path& file);

// The profile text a data file implies where the user gives none: its N,
// density and its diameters' range as a uniform distribution (so that t_c,
// from the smallest diameter, is the file's own), phi_start at its phi and
// phi_end 0.05 beyond; every other key at its default.
std::string profile_for(const LammpsAtoms& atoms);

// A State of `atoms` under `profile`, ready for a branch (`--from`): at step
// 0, done, in a box at rest. Throws LammpsDataError where the atoms and the
// profile disagree (N, density, a diameter outside [d_min, d_max]).
State state_of(const LammpsAtoms& atoms, const Profile& profile, const std::string& source);

}  // namespace jamdem
