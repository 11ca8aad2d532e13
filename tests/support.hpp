#pragma once
// Helpers shared by the tests: profiles from text, hand-built states, and an
// independent O(N^2) reference for the contact forces.
#include <cstdint>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "src/engine.hpp"
#include "src/profile.hpp"
#include "src/state.hpp"

namespace jamdem::test {

// The reduced-unit material of SPEC section 3: <d> = 1, rho = 1, k_n = 1,
// gamma_n = 0.025, no background damping, dt = t_c/50; `overrides` as for --set.
Profile reduced_profile(const std::vector<std::string>& overrides = {});

// A state of the given diameters and reduced positions, at rest, box side L.
State hand_built(const std::vector<double>& diameters, const std::vector<double>& positions, double L,
                 double density);

// From now on, strain `st` at volumetric rate `rate`: a phase that starts
// at the box side of this step (at time step dt).
void strain_from_now(State& st, double dt, double rate);

// Compress `st` at volumetric rate `rate` until phi reaches `phi`.
void compress_to(Engine& engine, State& st, double phi, double rate);

// Brute-force contact forces (indexed like st.particles), SPEC section 3.
struct Reference {
  std::vector<double> fx, fy, fz;
  long contacts = 0;
};
Reference brute_force_forces(const State& st, const ContactLaw& law, double L, double dt);

// Every dataset in a group of an HDF5 file (by default /series of a
// series.h5), as raw bytes.
std::map<std::string, std::vector<char>> read_datasets(const std::filesystem::path& file,
                                                       const std::string& group = "series");

// A dataset's raw bytes (from read_datasets) as doubles, or as 64-bit integers.
std::vector<double> doubles(const std::vector<char>& raw);
std::vector<std::int64_t> integers(const std::vector<char>& raw);

// Expect two groups of datasets to hold the same values, bit for bit.
void expect_identical_datasets(const std::map<std::string, std::vector<char>>& a,
                             const std::map<std::string, std::vector<char>>& b, const std::string& what);

}  // namespace jamdem::test
