#pragma once
// Snapshots: the particles at chosen rows of the compression, one HDF5 file
// each (RUN/snapshots/snapshot-<index>.h5), and RUN/snapshots.xdmf, which
// lists them as a time series of points with attributes, so ParaView (or
// VisIt) opens the whole run at once.
//
// A snapshot holds, in id order and the profile's units:
//   position                (N x 3)  in [0, L)
//   id                      (N)      0 .. N-1 (the particles' ids; the
//                                    XDMF file's vertex connectivity)
//   diameter                (N)
//   nonaffine_velocity      (N x 3)  v(t) in the co-deforming frame
//   nonaffine_displacement  (N x 3)  since the previous snapshot, SPEC
//                                    section 7: L(t2) (s(t2) - s(t1)),
//                                    unwrapped; the first is relative to the
//                                    start of the compression
// and the attributes index, step, time, phi, box_length, pressure,
// previous_step, kind ("phi", "before_event" or "after_event") and event
// (the event's index in /events for the event kinds, else -1).
//
// When: at the first row of the compression and at the first row past each
// multiple of snapshots.every_phi from phi_start; with snapshots.events, also
// at the last elastic row before every event and at the row that ends it. A
// phi snapshot that falls due during an event waits for the event's end, so
// an "after_event" snapshot always holds the event's whole non-affine
// displacement field.
//
// Each file is written under a temporary name, synced and renamed, and the
// XDMF file is rewritten the same way: a crash leaves both consistent. A
// resume removes the snapshots written after its checkpoint.
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "kernels/particles.hpp"
#include "src/frame.hpp"

namespace jamdem {

// What the snapshot schedule carries between rows (part of the State).
struct SnapshotMemory {
  std::int64_t count = 0;           // snapshots written
  double next_phi = 0;              // the next phi level due
  std::int64_t previous_step = -1;  // step of the previous snapshot (or of the compression's start)
  std::vector<double> reference[3];  // unwrapped reduced positions then, id order
};

// The row a snapshot is taken of.
struct SnapshotRow {
  std::int64_t step = 0;
  double time = 0, phi = 0, box_length = 0, pressure = 0;
  const Frame* frame = nullptr;
};

class SnapshotWriter {
 public:
  // RUN's snapshots as a checkpoint counts them: later ones are removed and
  // the XDMF file is rewritten to list exactly snapshots 0 .. count - 1.
  SnapshotWriter(const std::filesystem::path& run, std::int64_t count);

  // Write a snapshot of `row` (diameters from `particles`) and make it the
  // reference of the next one; returns its index.
  std::int64_t write(SnapshotMemory& memory, const SnapshotRow& row, const Particles& particles, const char* kind,
                     std::int64_t event);

  static std::filesystem::path file_of(const std::filesystem::path& run, std::int64_t index);
  // Remove every snapshot and the XDMF file (an overwritten run).
  static void remove_all(const std::filesystem::path& run);

 private:
  struct Entry {
    std::int64_t index, particles;
    double time;
  };
  void write_xdmf() const;
  std::filesystem::path run_;
  std::vector<Entry> entries_;
};

}  // namespace jamdem
