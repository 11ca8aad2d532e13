#pragma once
// RUN/series.h5: one extendable, chunked 1-D dataset per observable under
// /series/ (stress is n x 3 x 3), appended row by row. The file is written in
// HDF5's single-writer/multiple-reader mode, so h5py, `jamdem status` and the
// plots can read it while the run appends, and a killed run leaves a file
// that opens, holding every row up to the last flush.
#include <map>
#include <string>
#include <vector>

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
  // Reopen an existing file, cut back to its first `rows` rows (a resume:
  // whatever was written after the checkpoint goes).
  SeriesWriter(const std::string& path, std::int64_t rows);
  ~SeriesWriter();
  // Complete rows in an existing file (rows every dataset has).
  static std::int64_t rows_in(const std::string& path);
  SeriesWriter(const SeriesWriter&) = delete;
  SeriesWriter& operator=(const SeriesWriter&) = delete;

  void append(const Sample& s);
  // Flush to the operating system; `durable` also waits for the disk.
  void flush(bool durable = false);
  std::int64_t rows() const { return rows_; }

 private:
  struct Column {
    std::string name;
    h5::Handle dataset;
    int width;  // values per row: 1, or 9 for the stress tensor
    bool integer;
  };
  void open_columns();
  std::string path_;
  h5::Handle file_;
  std::vector<Column> columns_;
  std::int64_t rows_ = 0;
};

}  // namespace jamdem
