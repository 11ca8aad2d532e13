#include "src/series_writer.hpp"

#include <unistd.h>

#include <algorithm>

#include "src/durable.hpp"

namespace jamdem {

namespace {

constexpr hsize_t kChunkRows = 256;

// A column of a table: its name, values per row, type, and where a record
// holds it.
template <class Record>
struct ColumnSpec {
  const char* name;
  int width;  // 1, 3 or 9
  bool integer;
  const void* (*field)(const Record&);
};

#define JAMDEM_COLUMN(Record, member, width, integer) \
  ColumnSpec<Record> { #member, width, integer, [](const Record& r) -> const void* { return &r.member; } }

const ColumnSpec<Sample> kSeries[] = {
    JAMDEM_COLUMN(Sample, step, 1, true),
    JAMDEM_COLUMN(Sample, time, 1, false),
    JAMDEM_COLUMN(Sample, box_length, 1, false),
    JAMDEM_COLUMN(Sample, phi, 1, false),
    JAMDEM_COLUMN(Sample, strain_rate, 1, false),
    JAMDEM_COLUMN(Sample, pressure, 1, false),
    JAMDEM_COLUMN(Sample, pressure_kinetic, 1, false),
    JAMDEM_COLUMN(Sample, stress, 9, false),
    JAMDEM_COLUMN(Sample, kinetic_energy, 1, false),
    JAMDEM_COLUMN(Sample, potential_energy, 1, false),
    JAMDEM_COLUMN(Sample, energy_ratio, 1, false),
    JAMDEM_COLUMN(Sample, affine_kinetic_energy, 1, false),
    JAMDEM_COLUMN(Sample, affine_energy_ratio, 1, false),
    JAMDEM_COLUMN(Sample, contacts, 1, true),
    JAMDEM_COLUMN(Sample, coordination, 1, false),
    JAMDEM_COLUMN(Sample, coordination_nonrattler, 1, false),
    JAMDEM_COLUMN(Sample, rattler_fraction, 1, false),
    JAMDEM_COLUMN(Sample, bulk_modulus, 1, false),
    JAMDEM_COLUMN(Sample, overlap_max, 1, false),
    JAMDEM_COLUMN(Sample, overlap_mean, 1, false),
    JAMDEM_COLUMN(Sample, leg, 1, true),
    JAMDEM_COLUMN(Sample, minimisation_iterations, 1, true),
    JAMDEM_COLUMN(Sample, minimisation_residual, 1, false),
    JAMDEM_COLUMN(Sample, minimisation_converged, 1, true),
};

const ColumnSpec<Event> kEvents[] = {
    JAMDEM_COLUMN(Event, start_step, 1, true),
    JAMDEM_COLUMN(Event, end_step, 1, true),
    JAMDEM_COLUMN(Event, phi_start, 1, false),
    JAMDEM_COLUMN(Event, phi_end, 1, false),
    JAMDEM_COLUMN(Event, peak_energy_ratio, 1, false),
    JAMDEM_COLUMN(Event, pressure_before, 1, false),
    JAMDEM_COLUMN(Event, pressure_after, 1, false),
    JAMDEM_COLUMN(Event, coordination_before, 1, false),
    JAMDEM_COLUMN(Event, coordination_after, 1, false),
    JAMDEM_COLUMN(Event, participants, 1, true),
    JAMDEM_COLUMN(Event, participant_fraction, 1, false),
    JAMDEM_COLUMN(Event, radius_of_gyration, 1, false),
    JAMDEM_COLUMN(Event, center, 3, false),
    JAMDEM_COLUMN(Event, snapshot_before, 1, true),
    JAMDEM_COLUMN(Event, snapshot_after, 1, true),
    JAMDEM_COLUMN(Event, truncated, 1, true),
    JAMDEM_COLUMN(Event, leg, 1, true),
    JAMDEM_COLUMN(Event, energy_released, 1, false),
    JAMDEM_COLUMN(Event, contacts_broken, 1, true),
    JAMDEM_COLUMN(Event, contacts_made, 1, true),
};
#undef JAMDEM_COLUMN

// The shape of one row of a column: {} for scalars, {3} or {3, 3}.
std::vector<hsize_t> row_shape(int width) {
  return width == 1 ? std::vector<hsize_t>{} : width == 3 ? std::vector<hsize_t>{3} : std::vector<hsize_t>{3, 3};
}

// One column of `rows` rows (zeros: HDF5's default fill) in `group`.
template <class Record>
void create_column(hid_t group, const char* group_name, const ColumnSpec<Record>& spec, hsize_t rows = 0) {
  std::vector<hsize_t> dims = {rows}, maxdims = {H5S_UNLIMITED}, chunk = {kChunkRows};
  for (hsize_t d : row_shape(spec.width)) dims.push_back(d), maxdims.push_back(d), chunk.push_back(d);
  const int rank = static_cast<int>(dims.size());
  h5::Handle space(h5::check(H5Screate_simple(rank, dims.data(), maxdims.data()), "dataspace"), H5Sclose);
  h5::Handle dcpl(h5::check(H5Pcreate(H5P_DATASET_CREATE), "dataset creation list"), H5Pclose);
  h5::check(H5Pset_chunk(dcpl, rank, chunk.data()), "chunking");
  const hid_t type = spec.integer ? H5T_NATIVE_INT64 : H5T_NATIVE_DOUBLE;
  h5::check(H5Dclose(h5::check(H5Dcreate2(group, spec.name, type, space, H5P_DEFAULT, dcpl, H5P_DEFAULT),
                               std::string("create /") + group_name + "/" + spec.name)),
            "close");
}

template <class Record, std::size_t K>
void create_table(hid_t file, const char* group_name, const ColumnSpec<Record> (&specs)[K]) {
  h5::Handle group(h5::check(H5Gcreate2(file, group_name, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT),
                             std::string("create /") + group_name),
                   H5Gclose);
  for (const auto& spec : specs) create_column(group, group_name, spec);
}

// A series written before a column existed (/series/leg, /events/leg: one
// leg, 0) gets the column, `rows` rows of zeros, so that it resumes.
template <class Record, std::size_t K>
void add_missing_columns(hid_t file, const char* group_name, const ColumnSpec<Record> (&specs)[K], hsize_t rows) {
  h5::Handle group(h5::check(H5Gopen2(file, group_name, H5P_DEFAULT), std::string("open /") + group_name), H5Gclose);
  for (const auto& spec : specs)
    if (H5Lexists(group, spec.name, H5P_DEFAULT) == 0) create_column(group, group_name, spec, rows);
}

template <class Record, std::size_t K>
std::vector<std::string> paths(const char* group, const ColumnSpec<Record> (&specs)[K]) {
  std::vector<std::string> out;
  for (const auto& spec : specs) out.push_back(std::string(group) + "/" + spec.name);
  return out;
}

template <class Record, std::size_t K>
std::vector<const void*> fields(const Record& r, const ColumnSpec<Record> (&specs)[K]) {
  std::vector<const void*> out;
  for (const auto& spec : specs) out.push_back(spec.field(r));
  return out;
}

// Open a series file for writing, in the newest file format (which
// single-writer/multiple-reader mode needs); h5::open_file clears the mark
// that a killed writer leaves.
h5::Handle open_file(const std::string& path, unsigned flags) {
  h5::quiet();
  h5::Handle fapl(h5::check(H5Pcreate(H5P_FILE_ACCESS), "file access list"), H5Pclose);
  h5::check(H5Pset_libver_bounds(fapl, H5F_LIBVER_LATEST, H5F_LIBVER_LATEST), "library version bounds");
  return h5::open_file(path, flags, fapl);
}

std::int64_t length(hid_t dataset) {
  h5::Handle space(h5::check(H5Dget_space(dataset), "dataspace"), H5Sclose);
  hsize_t dims[3] = {0, 0, 0};
  H5Sget_simple_extent_dims(space, dims, nullptr);
  return static_cast<std::int64_t>(dims[0]);
}

}  // namespace

SeriesWriter::SeriesWriter(const std::string& path, const SeriesAttributes& attributes) : path_(path) {
  h5::quiet();
  h5::Handle fapl(h5::check(H5Pcreate(H5P_FILE_ACCESS), "file access list"), H5Pclose);
  h5::check(H5Pset_libver_bounds(fapl, H5F_LIBVER_LATEST, H5F_LIBVER_LATEST), "library version bounds");
  file_ = h5::Handle(h5::check(H5Fcreate(path.c_str(), H5F_ACC_EXCL, H5P_DEFAULT, fapl), "create " + path),
                     H5Fclose);
  for (const auto& [k, v] : attributes.numbers) h5::write_attribute(file_, k, v);
  for (const auto& [k, v] : attributes.integers) h5::write_attribute(file_, k, v);
  for (const auto& [k, v] : attributes.texts) h5::write_attribute(file_, k, v);
  create_table(file_, "series", kSeries);
  create_table(file_, "events", kEvents);
  open_tables();
  h5::check(H5Fstart_swmr_write(file_), "start single-writer/multiple-reader mode on " + path);
}

SeriesWriter::SeriesWriter(const std::string& path, std::int64_t rows, std::int64_t events) : path_(path) {
  file_ = open_file(path, H5F_ACC_RDWR);
  add_missing_columns(file_, "series", kSeries, static_cast<hsize_t>(rows));
  add_missing_columns(file_, "events", kEvents, static_cast<hsize_t>(events));
  open_tables();
  for (auto [table, count] : {std::pair{&series_, rows}, std::pair{&events_, events}}) {
    table->rows = count;
    for (Column& c : table->columns) {
      const hsize_t extent[3] = {static_cast<hsize_t>(count), 3, 3};
      h5::check(H5Dset_extent(c.dataset, extent), "cut back /" + c.path + " in " + path);
    }
  }
  h5::check(H5Fstart_swmr_write(file_), "start single-writer/multiple-reader mode on " + path);
}

SeriesWriter::~SeriesWriter() {
  if (file_.valid()) H5Fflush(file_, H5F_SCOPE_GLOBAL);
}

void SeriesWriter::open_tables() {
  auto open = [&](Table& t, const std::vector<std::string>& names, auto& specs) {
    for (std::size_t k = 0; k < names.size(); ++k)
      t.columns.push_back({names[k],
                           h5::Handle(h5::check(H5Dopen2(file_, names[k].c_str(), H5P_DEFAULT),
                                                "open /" + names[k] + " in " + path_),
                                      H5Dclose),
                           specs[k].width, specs[k].integer});
  };
  open(series_, paths("series", kSeries), kSeries);
  open(events_, paths("events", kEvents), kEvents);
}

SeriesWriter::Counts SeriesWriter::counts_in(const std::string& path) {
  const h5::Handle file = open_file(path, H5F_ACC_RDONLY);
  Counts c{-1, -1};
  auto shortest = [&](const std::vector<std::string>& names, std::int64_t& out) {
    for (const std::string& name : names) {
      if (H5Lexists(file, name.c_str(), H5P_DEFAULT) == 0) continue;  // a column added since (add_missing_columns)
      h5::Handle ds(h5::check(H5Dopen2(file, name.c_str(), H5P_DEFAULT), "open /" + name + " in " + path), H5Dclose);
      out = out < 0 ? length(ds) : std::min(out, length(ds));
    }
  };
  shortest(paths("series", kSeries), c.rows);
  shortest(paths("events", kEvents), c.events);
  return c;
}

void SeriesWriter::append_row(Table& t, const std::vector<const void*>& values) {
  for (std::size_t k = 0; k < t.columns.size(); ++k) {
    Column& c = t.columns[k];
    std::vector<hsize_t> extent = {static_cast<hsize_t>(t.rows + 1)}, start = {static_cast<hsize_t>(t.rows)},
                         count = {1};
    for (hsize_t d : row_shape(c.width)) extent.push_back(d), start.push_back(0), count.push_back(d);
    h5::check(H5Dset_extent(c.dataset, extent.data()), "extend /" + c.path);
    h5::Handle file_space(h5::check(H5Dget_space(c.dataset), "dataspace"), H5Sclose);
    h5::check(H5Sselect_hyperslab(file_space, H5S_SELECT_SET, start.data(), nullptr, count.data(), nullptr),
              "select row");
    h5::Handle mem_space(h5::check(H5Screate_simple(static_cast<int>(count.size()), count.data(), nullptr),
                                   "memory space"),
                         H5Sclose);
    h5::check(H5Dwrite(c.dataset, c.integer ? H5T_NATIVE_INT64 : H5T_NATIVE_DOUBLE, mem_space, file_space,
                       H5P_DEFAULT, values[k]),
              "write /" + c.path + " in " + path_);
  }
  ++t.rows;
}

void SeriesWriter::append(const Sample& s) { append_row(series_, fields(s, kSeries)); }
void SeriesWriter::append(const Event& e) { append_row(events_, fields(e, kEvents)); }

void SeriesWriter::flush(bool durable) {
  h5::check(H5Fflush(file_, H5F_SCOPE_GLOBAL), "flush " + path_);
  if (!durable) return;
  void* handle = nullptr;
  h5::check(H5Fget_vfd_handle(file_, H5P_DEFAULT, &handle), "file handle of " + path_);
  if (::fsync(*static_cast<int*>(handle)) != 0) throw h5::Error("cannot sync " + path_ + " to disk");
}

void keep_series_copy(const std::filesystem::path& run) {
  const std::filesystem::path copy = run / "series-at-checkpoint.h5", tmp = run / "series-at-checkpoint.h5.tmp";
  try {
    std::filesystem::copy_file(run / "series.h5", tmp, std::filesystem::copy_options::overwrite_existing);
    publish(tmp, copy);
  } catch (const std::exception& e) {
    throw h5::Error(std::string("cannot keep a copy of series.h5 at the checkpoint (") + e.what() +
                    "): is the disk full or read-only? The last checkpoint and the output up to it are intact");
  }
}

bool restore_series_copy(const std::filesystem::path& run) {
  const std::filesystem::path copy = run / "series-at-checkpoint.h5", tmp = run / "series.h5.restoring";
  if (!std::filesystem::exists(copy)) return false;
  std::filesystem::copy_file(copy, tmp, std::filesystem::copy_options::overwrite_existing);
  publish(tmp, run / "series.h5");
  return true;
}

}  // namespace jamdem
