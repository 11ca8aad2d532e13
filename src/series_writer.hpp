#pragma once
// RUN/series.h5: the time series, one extendable, chunked 1-D dataset per
// observable under /series/ (stress is n x 3 x 3), and the event catalogue,
// one dataset per field under /events/ (center is n x 3), appended row by
// row. The file is written in HDF5's single-writer/multiple-reader mode, so
// h5py, `jamdem status` and the plots can read it while the run appends, and
// a killed run leaves a file that opens, holding every row up to the last
// flush.
#include <map>
#include <filesystem>
#include <string>
#include <vector>

#include "src/events.hpp"
#include "src/h5.hpp"
#include "src/observables.hpp"

namespace jamdem {

// Root attributes: what a reader needs to reduce and reproduce the run.
struct SeriesAttributes {
  std::map<std::string, double> numbers;
  std::map<std::string, std::int64_t> integers;
  std::map<std::string, std::string> texts;
};

class SeriesWriter {
 public:
  // Create a new file (it must not exist).
  SeriesWriter(const std::string& path, const SeriesAttributes& attributes);
  // Reopen an existing file, cut back to its first `rows` rows and `events`
  // events (a resume: whatever was written after the checkpoint goes).
  SeriesWriter(const std::string& path, std::int64_t rows, std::int64_t events);
  ~SeriesWriter();
  SeriesWriter(const SeriesWriter&) = delete;
  SeriesWriter& operator=(const SeriesWriter&) = delete;

  // Complete rows and events in an existing file (what every dataset has).
  struct Counts {
    std::int64_t rows = 0, events = 0;
  };
  static Counts counts_in(const std::string& path);

  void append(const Sample& s);
  void append(const Event& e);
  // Flush to the operating system; `durable` also waits for the disk.
  void flush(bool durable = false);
  std::int64_t rows() const { return series_.rows; }

 private:
  struct Column {
    std::string path;  // e.g. "series/pressure"
    h5::Handle dataset;
    int width;  // values per row: 1, 3 or 9
    bool integer;
  };
  struct Table {
    std::vector<Column> columns;
    std::int64_t rows = 0;
  };
  void open_tables();
  void append_row(Table& t, const std::vector<const void*>& fields);
  std::string path_;
  h5::Handle file_;
  Table series_, events_;
};

// HDF5 has no journal: a writer killed in the middle of a metadata write (a
// SIGKILL can cut a write() short) may leave series.h5 unreadable, SWMR or
// not. So every checkpoint first copies the flushed series to
// RUN/series-at-checkpoint.h5 (durably, atomically), and a resume that cannot
// read series.h5 starts again from that copy, which holds at least every row
// the newest checkpoint counts.
void keep_series_copy(const std::filesystem::path& run);
// Put the copy back in place of a damaged series.h5; false when there is none.
bool restore_series_copy(const std::filesystem::path& run);

}  // namespace jamdem
