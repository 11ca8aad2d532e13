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

struct Particles {
  AlignedVector<double> sx, sy, sz;     // reduced position in [0, 1)
  AlignedVector<double> dsx, dsy, dsz;  // reduced displacement over the last step
  AlignedVector<double> fx, fy, fz;     // contact force at the current step
  AlignedVector<double> diameter;
  AlignedVector<double> inv_mass;
  AlignedVector<std::int32_t> imx, imy, imz;  // periodic images crossed (for unwrapping)
  AlignedVector<std::uint32_t> id;            // stable id, survives reordering

  std::size_t size() const { return id.size(); }

  void resize(std::size_t n) {
    for (auto* a : real_arrays()) a->assign(n, 0.0);
    for (auto* a : image_arrays()) a->assign(n, 0);
    id.resize(n);
    for (std::size_t i = 0; i < n; ++i) id[i] = static_cast<std::uint32_t>(i);
  }

  // The same velocities at another time step: a step's displacement is
  // v dt / L, so each scales by dt_new / dt_old.
  void carry_velocities(double dt_old, double dt_new) {
    const double ratio = dt_new / dt_old;
    for (auto* ds : {&dsx, &dsy, &dsz})
      for (double& u : *ds) u *= ratio;
  }

  // Reorder every array: new[i] = old[order[i]].
  void permute(const std::vector<std::uint32_t>& order) {
    AlignedVector<double> tmp(order.size());
    for (auto* a : real_arrays()) {
      for (std::size_t i = 0; i < order.size(); ++i) tmp[i] = (*a)[order[i]];
      a->swap(tmp);
    }
    AlignedVector<std::int32_t> itmp(order.size());
    for (auto* a : image_arrays()) {
      for (std::size_t i = 0; i < order.size(); ++i) itmp[i] = (*a)[order[i]];
      a->swap(itmp);
    }
    AlignedVector<std::uint32_t> idtmp(order.size());
    for (std::size_t i = 0; i < order.size(); ++i) idtmp[i] = id[order[i]];
    id.swap(idtmp);
  }

  // Index of each id: index_of[id[i]] = i.
  std::vector<std::uint32_t> index_of_id() const {
    std::vector<std::uint32_t> index(size());
    for (std::size_t i = 0; i < size(); ++i) index[id[i]] = static_cast<std::uint32_t>(i);
    return index;
  }

  std::vector<AlignedVector<double>*> real_arrays() {
    return {&sx, &sy, &sz, &dsx, &dsy, &dsz, &fx, &fy, &fz, &diameter, &inv_mass};
  }
  std::vector<AlignedVector<std::int32_t>*> image_arrays() { return {&imx, &imy, &imz}; }
};

// Minimum-image reduced separation: a in [-1/2, 1/2].
inline double minimum_image(double a) { return a - __builtin_rint(a); }

}  // namespace jamdem
