#pragma once
// The force pass's inputs: one 64-byte record per particle (reduced
// position, diameter, reduced displacement over the last step, one spare),
// so that a neighbour costs one cache line and one load instead of seven
// scattered loads (bench/README.md, step 9).
//
// Each thread has its own record array: first the particles of its share
// (kernels/decomposition.hpp), in memory order, then its ghosts, the other
// threads' particles that its lists name. Before each force pass its
// ghosts are copied afresh from the records their owners published: a line
// that one core has just rewritten costs the other core a transfer between
// them, and two threads reading one shared array which the integration had
// rewritten ran the force loop at half speed (bench/README.md, step 15). It
// is the ghost-atom exchange of a domain-decomposed MPI code, done by plain
// copies. Its share, which only this thread writes, is written by its
// integration (kernels/integrate.hpp), from registers and lines still in L1;
// packing it again from the particle arrays before each pass took a tenth of
// a two-thread step at N = 27000 (bench/README.md, step 25). After a build,
// or whatever else moved the particles, refresh() packs it from them.
//
// Publishing: each thread's exports (its particles that other threads'
// lists name) are written by its integration into a compact record buffer,
// one line each. No other core then reads a line of the particle arrays, and
// the integration rewrites none that another core holds (bench/README.md,
// step 19). There are two buffers, one per step parity: the force pass of
// step n reads buffer n % 2 while a thread that is ahead already integrates
// step n and publishes into the other, so a step needs one barrier, not two.
#include <type_traits>
#include <utility>
#include <vector>

#if defined(__x86_64__)
#include <immintrin.h>
#endif

#include "kernels/decomposition.hpp"
#include "kernels/particles.hpp"

namespace jamdem {

// The slots of a record, from the field table (kernels/particles.hpp):
// Record::sx is sx's place in a record (-1 for a field no record holds).
struct Record {
  enum Slot : int {
#define JAMDEM_SLOT(name, type, slot, checkpointed) name = slot,
    JAMDEM_PARTICLE_FIELDS(JAMDEM_SLOT)
#undef JAMDEM_SLOT
  };
  static constexpr int kFields = 8;  // doubles a record: one 64-byte line, the unused slots 0
  // No two fields in one slot, and every slot in the line.
  static constexpr bool valid() {
    int used[kFields] = {};
#define JAMDEM_COUNT(name, type, slot, checkpointed) \
  if (slot >= kFields || slot < -1) return false;    \
  if (slot >= 0 && used[slot]++) return false;
    JAMDEM_PARTICLE_FIELDS(JAMDEM_COUNT)
#undef JAMDEM_COUNT
    return true;
  }

  // Slot `S` of particle i's record, from p.
  template <int S>
  [[gnu::always_inline]] static double value(const Particles& p, std::size_t i) {
#define JAMDEM_VALUE(name, type, slot, checkpointed) \
  if constexpr (slot == S) return p.name[i];          \
  else
    JAMDEM_PARTICLE_FIELDS(JAMDEM_VALUE)
#undef JAMDEM_VALUE
    return 0.0;  // an unused slot
  }
  // The array of p that slot `S` holds (nullptr for an unused slot).
  template <int S>
  [[gnu::always_inline]] static const double* column(const Particles& p) {
#define JAMDEM_COLUMN(name, type, slot, checkpointed) \
  if constexpr (slot == S) return doubles(p.name.data()); \
  else
    JAMDEM_PARTICLE_FIELDS(JAMDEM_COLUMN)
#undef JAMDEM_COLUMN
    return nullptr;
  }

 private:
  // A column of doubles as itself: what a record slot holds (the other
  // fields' columns, in no slot, never get here).
  template <class T>
  [[gnu::always_inline]] static const double* doubles(const T* column) {
    if constexpr (std::is_same_v<T, double>) return column;
    else return nullptr;
  }
};
static_assert(Record::valid(), "two fields in one record slot, or a slot outside the record");

// An output step's scratch (kernels/block_forces.hpp, "Measurements"): one
// block's entries' parts of the pair law, as PairContact's
// (kernels/pair_contact.hpp), entry (row r, lane l) at r * kLanes + l.
struct BlockParts {
  AlignedVector<double> x, y, z, overlap, f_over_r;
  std::vector<std::uint8_t> touching;
};

struct PackedParticles {
  std::vector<AlignedVector<double>> local;  // thread t's records: its share, then its ghosts
  AlignedVector<double> published[2];      // the exports' records, by step parity (Decomposition::export_begin)
  // The pair-force kernels' (kernels/block_forces.hpp, "Pair forces"):
  // thread t's pair forces (x, y, z, 0) by their slots (NeighbourList::pair_slot).
  std::vector<AlignedVector<double>> pair_force;
  std::vector<BlockParts> parts;  // thread t's

  // Size each thread's records for `threads`, which this team built,
  // publish its exports from p into buffer `buffer`, the one the next force
  // pass reads, and refresh its records for that pass. A team function:
  // when it returns, every thread's exports are published.
  void resize(const Particles& p, const Decomposition& threads, int buffer);
  // Copy the calling thread's share from p and its ghosts from buffer
  // `buffer` into its records. Writes only the thread's own records.
  void refresh(const Particles& p, const Decomposition& threads, int buffer);
  // Only the ghosts: where the share's records already hold p's values
  // (the thread's integration wrote them, and nothing has moved a particle
  // since).
  void refresh_ghosts(const Decomposition& threads, int buffer);
  // The calling thread's records, indexed as its sliced list entries are.
  const double* records() const { return local[static_cast<std::size_t>(omp_get_thread_num())].data(); }
  double* records_of_mine() { return local[static_cast<std::size_t>(omp_get_thread_num())].data(); }
  // The calling thread's pair forces, `slots` of them, the last zero (the
  // padding's: the pass writes every other slot before it reads it). Grown
  // only: assigned afresh whenever the slot count changed, the buffer's
  // pages were faulted in and zeroed again at every build of a trial of
  // pair forces (src/force_pass_choice.hpp). Out of line, in the baseline
  // code, like every std::vector member the kernels call: an instantiation
  // compiled into an ISA path's objects could be the copy the linker keeps
  // for the baseline engine too (tests/check_isa_symbols).
  double* pair_forces_of_mine(std::size_t slots);
  // The calling thread's BlockParts, with room for `entries` (out of line
  // for the same reason).
  BlockParts& parts_of_mine(std::size_t entries);

  // Particle i's record, from p.
  static void pack(const Particles& p, std::size_t i, double* __restrict to) {
    [&]<int... S>(std::integer_sequence<int, S...>) {
      ((to[S] = Record::value<S>(p, i)), ...);
    }(std::make_integer_sequence<int, Record::kFields>{});
  }
  // The same into a published record (64-byte aligned) with streaming
  // stores, which write the line without first fetching it: the line was
  // last read by another core, and a plain store would wait on taking it
  // back from there (bench/README.md, step 19). Call publish_done() after
  // the last, before the barrier that makes the records visible: streaming
  // stores are weakly ordered.
  static void publish(const Particles& p, std::size_t i, double* to) {
    static_assert(Record::kFields == 8, "a record is one 512-bit store, or four 128-bit ones");
#if defined(__AVX512F__)
    _mm512_stream_pd(to, _mm512_set_pd(Record::value<7>(p, i), Record::value<6>(p, i), Record::value<5>(p, i),
                                       Record::value<4>(p, i), Record::value<3>(p, i), Record::value<2>(p, i),
                                       Record::value<1>(p, i), Record::value<0>(p, i)));
#elif defined(__x86_64__)
    _mm_stream_pd(to + 0, _mm_set_pd(Record::value<1>(p, i), Record::value<0>(p, i)));
    _mm_stream_pd(to + 2, _mm_set_pd(Record::value<3>(p, i), Record::value<2>(p, i)));
    _mm_stream_pd(to + 4, _mm_set_pd(Record::value<5>(p, i), Record::value<4>(p, i)));
    _mm_stream_pd(to + 6, _mm_set_pd(Record::value<7>(p, i), Record::value<6>(p, i)));
#else
    pack(p, i, to);
#endif
  }
  static void publish_done() {
#if defined(__x86_64__)
    _mm_sfence();
#endif
  }
};

}  // namespace jamdem
