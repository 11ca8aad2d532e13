#pragma once
// Structure-of-arrays particle storage: the one place the data layout is decided.
//
// Positions are reduced coordinates s = x / L in [0, 1): the isotropic affine
// strain is then a change of L alone and never has to be added to (and lost
// in the rounding of) the positions. Velocity lives in ds = s(t) - s(t - dt),
// the reduced displacement over the last step in the co-deforming frame
// (Verlet in "summed" form: it carries the non-affine velocity without the
// cancellation of 2 s(t) - s(t - dt)).
//
// The arrays are permuted into Morton order at neighbour rebuilds; `id` is the
// stable particle id, and everything written to disk is in id order.
#include <cstddef>
#include <cstdint>
#include <new>
#include <vector>

namespace jamdem {

template <class T, std::size_t Alignment = 64>
struct AlignedAllocator {
  using value_type = T;
  template <class U>
  struct rebind {
    using other = AlignedAllocator<U, Alignment>;
  };
  AlignedAllocator() = default;
  template <class U>
  AlignedAllocator(const AlignedAllocator<U, Alignment>&) {}
  T* allocate(std::size_t n) {
    return static_cast<T*>(::operator new(n * sizeof(T), std::align_val_t(Alignment)));
  }
  void deallocate(T* p, std::size_t) { ::operator delete(p, std::align_val_t(Alignment)); }
  bool operator==(const AlignedAllocator&) const { return true; }
};

template <class T>
using AlignedVector = std::vector<T, AlignedAllocator<T>>;

// The particle fields, each one row: the one table that the particle arrays,
// the force pass's records (kernels/packed_particles.hpp, published ones
// included) and the checkpoint's arrays (src/checkpoint.cpp) are derived
// from. Adding a field is adding a row.
//   X(name, type, record slot, checkpointed)
// name: the member of Particles (an AlignedVector<type>) and its dataset in
// a checkpoint. record slot: its place in the 64-byte record of the force
// pass, -1 for none. checkpointed: whether a checkpoint holds it, in id
// order; checkpointed fields go into the file and its content hash in this
// table's order (the version 5 format), so a new row goes at the end, and a
// checkpointed one raises the format version (src/checkpoint.cpp).
#define JAMDEM_PARTICLE_FIELDS(X)                                                           \
  X(sx, double, 0, true) /* reduced position in [0, 1) */                                   \
  X(sy, double, 1, true)                                                                    \
  X(sz, double, 2, true)                                                                    \
  X(dsx, double, 4, true) /* reduced displacement over the last step */                     \
  X(dsy, double, 5, true)                                                                   \
  X(dsz, double, 6, true)                                                                   \
  X(fx, double, -1, false) /* contact force at the current step */                          \
  X(fy, double, -1, false)                                                                  \
  X(fz, double, -1, false)                                                                  \
  X(diameter, double, 3, true)                                                              \
  X(inv_mass, double, -1, true)                                                             \
  X(imx, std::int32_t, -1, true) /* periodic images crossed (for unwrapping) */             \
  X(imy, std::int32_t, -1, true)                                                            \
  X(imz, std::int32_t, -1, true)                                                            \
  X(id, std::uint32_t, -1, false) /* stable id, survives reordering (checkpoints are in id order) */

struct Particles {
#define JAMDEM_MEMBER(name, type, slot, checkpointed) AlignedVector<type> name;
  JAMDEM_PARTICLE_FIELDS(JAMDEM_MEMBER)
#undef JAMDEM_MEMBER

  std::size_t size() const { return id.size(); }

  void resize(std::size_t n);

  // The same velocities at another time step: a step's displacement is
  // v dt / L, so each scales by dt_new / dt_old.
  void carry_velocities(double dt_old, double dt_new) {
    const double ratio = dt_new / dt_old;
    for (auto* ds : {&dsx, &dsy, &dsz})
      for (double& u : *ds) u *= ratio;
  }

  // Reorder every array: new[i] = old[order[i]].
  void permute(const std::vector<std::uint32_t>& order);
  // The same into entries [begin, end) of `to`, sized like this one, for a
  // team that reorders in parallel, each thread its range, and then swaps.
  void reorder_into(const std::vector<std::uint32_t>& order, Particles& to, std::size_t begin,
                    std::size_t end) const;
  void swap(Particles& other);

  // Index of each id: index_of[id[i]] = i.
  std::vector<std::uint32_t> index_of_id() const {
    std::vector<std::uint32_t> index(size());
    for (std::size_t i = 0; i < size(); ++i) index[id[i]] = static_cast<std::uint32_t>(i);
    return index;
  }
};

// f(name, member) for each field of the table, in its order, `member` a
// pointer to the array's member of Particles; for_each_checkpointed_field
// for those a checkpoint holds.
template <class F>
void for_each_particle_field(F&& f) {
#define JAMDEM_VISIT(name, type, slot, checkpointed) f(#name, &Particles::name);
  JAMDEM_PARTICLE_FIELDS(JAMDEM_VISIT)
#undef JAMDEM_VISIT
}
template <class F>
void for_each_checkpointed_field(F&& f) {
#define JAMDEM_VISIT(name, type, slot, checkpointed) \
  if constexpr (checkpointed) f(#name, &Particles::name);
  JAMDEM_PARTICLE_FIELDS(JAMDEM_VISIT)
#undef JAMDEM_VISIT
}

inline void Particles::resize(std::size_t n) {
  for_each_particle_field([&](const char*, auto member) { (this->*member).assign(n, 0); });
  for (std::size_t i = 0; i < n; ++i) id[i] = static_cast<std::uint32_t>(i);
}

inline void Particles::permute(const std::vector<std::uint32_t>& order) {
  Particles to;
  to.resize(order.size());
  reorder_into(order, to, 0, order.size());
  swap(to);
}

inline void Particles::reorder_into(const std::vector<std::uint32_t>& order, Particles& to, std::size_t begin,
                                    std::size_t end) const {
  for_each_particle_field([&](const char*, auto member) {
    const auto& from = this->*member;
    auto& into = to.*member;
    for (std::size_t i = begin; i < end; ++i) into[i] = from[order[i]];
  });
}

inline void Particles::swap(Particles& other) {
  for_each_particle_field([&](const char*, auto member) { (this->*member).swap(other.*member); });
}

// Minimum-image reduced separation: a in [-1/2, 1/2].
inline double minimum_image(double a) { return a - __builtin_rint(a); }

}  // namespace jamdem
