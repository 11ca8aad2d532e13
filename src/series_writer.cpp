#include "src/series_writer.hpp"

#include <unistd.h>

#include <algorithm>


namespace jamdem {

namespace {

constexpr hsize_t kChunkRows = 256;

// A column: its name, values per row, type, and where a Sample holds it.
struct ColumnSpec {
  const char* name;
  int width;  // 1, or 9 for the stress tensor
  bool integer;
  const void* (*field)(const Sample&);
};

#define JAMDEM_COLUMN(member, width, integer) \
  ColumnSpec { #member, width, integer, [](const Sample& s) -> const void* { return &s.member; } }

const ColumnSpec kColumns[] = {
    JAMDEM_COLUMN(step, 1, true),
    JAMDEM_COLUMN(time, 1, false),
    JAMDEM_COLUMN(box_length, 1, false),
    JAMDEM_COLUMN(phi, 1, false),
    JAMDEM_COLUMN(strain_rate, 1, false),
    JAMDEM_COLUMN(pressure, 1, false),
    JAMDEM_COLUMN(pressure_kinetic, 1, false),
    JAMDEM_COLUMN(stress, 9, false),
    JAMDEM_COLUMN(kinetic_energy, 1, false),
    JAMDEM_COLUMN(potential_energy, 1, false),
    JAMDEM_COLUMN(energy_ratio, 1, false),
    JAMDEM_COLUMN(affine_kinetic_energy, 1, false),
    JAMDEM_COLUMN(affine_energy_ratio, 1, false),
    JAMDEM_COLUMN(contacts, 1, true),
    JAMDEM_COLUMN(coordination, 1, false),
    JAMDEM_COLUMN(coordination_nonrattler, 1, false),
    JAMDEM_COLUMN(rattler_fraction, 1, false),
    JAMDEM_COLUMN(bulk_modulus, 1, false),
    JAMDEM_COLUMN(overlap_max, 1, false),
    JAMDEM_COLUMN(overlap_mean, 1, false),
};
#undef JAMDEM_COLUMN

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

  h5::Handle group(h5::check(H5Gcreate2(file_, "series", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT),
                             "create /series in " + path),
                   H5Gclose);
  for (const ColumnSpec& spec : kColumns) {
    const int rank = spec.width == 1 ? 1 : 3;
    const hsize_t dims[3] = {0, 3, 3}, maxdims[3] = {H5S_UNLIMITED, 3, 3}, chunk[3] = {kChunkRows, 3, 3};
    h5::Handle space(h5::check(H5Screate_simple(rank, dims, maxdims), "dataspace"), H5Sclose);
    h5::Handle dcpl(h5::check(H5Pcreate(H5P_DATASET_CREATE), "dataset creation list"), H5Pclose);
    h5::check(H5Pset_chunk(dcpl, rank, chunk), "chunking");
    const hid_t type = spec.integer ? H5T_NATIVE_INT64 : H5T_NATIVE_DOUBLE;
    h5::check(H5Dclose(h5::check(H5Dcreate2(group, spec.name, type, space, H5P_DEFAULT, dcpl, H5P_DEFAULT),
                                 std::string("create /series/") + spec.name)),
              "close");
  }
  open_columns();
  h5::check(H5Fstart_swmr_write(file_), "start single-writer/multiple-reader mode on " + path);
}

namespace {

// Open a series file for writing. A writer killed in single-writer/multiple-
// reader mode leaves the file marked as still open; that mark is cleared
// here, the file itself is consistent (which is what the mode is for).
h5::Handle open_for_writing(const std::string& path) {
  h5::quiet();
  h5::Handle fapl(h5::check(H5Pcreate(H5P_FILE_ACCESS), "file access list"), H5Pclose);
  h5::check(H5Pset_libver_bounds(fapl, H5F_LIBVER_LATEST, H5F_LIBVER_LATEST), "library version bounds");
  hid_t id = H5Fopen(path.c_str(), H5F_ACC_RDWR, fapl);
  if (id < 0) {
    hbool_t clear = true;
    h5::check(H5Pset(fapl, "clear_status_flags", &clear), "clear the open-for-writing mark");
    id = H5Fopen(path.c_str(), H5F_ACC_RDWR, fapl);
  }
  return h5::Handle(h5::check(id, "open " + path + " for writing"), H5Fclose);
}

}  // namespace

SeriesWriter::SeriesWriter(const std::string& path, std::int64_t rows) : path_(path), rows_(rows) {
  file_ = open_for_writing(path);
  open_columns();
  for (Column& c : columns_) {
    const hsize_t extent[3] = {static_cast<hsize_t>(rows), 3, 3};
    h5::check(H5Dset_extent(c.dataset, extent), "cut back /series/" + c.name + " in " + path);
  }
  h5::check(H5Fstart_swmr_write(file_), "start single-writer/multiple-reader mode on " + path);
}

void SeriesWriter::open_columns() {
  for (const ColumnSpec& spec : kColumns) {
    const std::string name = std::string("series/") + spec.name;
    columns_.push_back({spec.name,
                        h5::Handle(h5::check(H5Dopen2(file_, name.c_str(), H5P_DEFAULT), "open /" + name + " in " + path_),
                                   H5Dclose),
                        spec.width, spec.integer});
  }
}

std::int64_t SeriesWriter::rows_in(const std::string& path) {
  h5::quiet();
  h5::Handle fapl(h5::check(H5Pcreate(H5P_FILE_ACCESS), "file access list"), H5Pclose);
  hbool_t clear = true;  // read a file a killed writer left marked open
  H5Pset(fapl, "clear_status_flags", &clear);
  h5::Handle file(h5::check(H5Fopen(path.c_str(), H5F_ACC_RDONLY, fapl), "open " + path), H5Fclose);
  std::int64_t rows = -1;
  for (const ColumnSpec& spec : kColumns) {
    const std::string name = std::string("series/") + spec.name;
    h5::Handle ds(h5::check(H5Dopen2(file, name.c_str(), H5P_DEFAULT), "open /" + name), H5Dclose);
    h5::Handle space(h5::check(H5Dget_space(ds), "dataspace"), H5Sclose);
    hsize_t dims[3] = {0, 0, 0};
    H5Sget_simple_extent_dims(space, dims, nullptr);
    rows = rows < 0 ? static_cast<std::int64_t>(dims[0]) : std::min(rows, static_cast<std::int64_t>(dims[0]));
  }
  return rows;
}

SeriesWriter::~SeriesWriter() {
  if (file_.valid()) H5Fflush(file_, H5F_SCOPE_GLOBAL);
}

void SeriesWriter::append(const Sample& s) {
  for (std::size_t k = 0; k < columns_.size(); ++k) {
    Column& c = columns_[k];
    const int rank = c.width == 1 ? 1 : 3;
    const hsize_t extent[3] = {static_cast<hsize_t>(rows_ + 1), 3, 3};
    h5::check(H5Dset_extent(c.dataset, extent), "extend /series/" + c.name);
    h5::Handle file_space(h5::check(H5Dget_space(c.dataset), "dataspace"), H5Sclose);
    const hsize_t start[3] = {static_cast<hsize_t>(rows_), 0, 0}, count[3] = {1, 3, 3};
    h5::check(H5Sselect_hyperslab(file_space, H5S_SELECT_SET, start, nullptr, count, nullptr), "select row");
    h5::Handle mem_space(h5::check(H5Screate_simple(rank, count, nullptr), "memory space"), H5Sclose);
    h5::check(H5Dwrite(c.dataset, c.integer ? H5T_NATIVE_INT64 : H5T_NATIVE_DOUBLE, mem_space, file_space,
                       H5P_DEFAULT, kColumns[k].field(s)),
              "write /series/" + c.name + " in " + path_);
  }
  ++rows_;
}

void SeriesWriter::flush(bool durable) {
  h5::check(H5Fflush(file_, H5F_SCOPE_GLOBAL), "flush " + path_);
  if (!durable) return;
  void* handle = nullptr;
  h5::check(H5Fget_vfd_handle(file_, H5P_DEFAULT, &handle), "file handle of " + path_);
  if (::fsync(*static_cast<int*>(handle)) != 0) throw h5::Error("cannot sync " + path_ + " to disk");
}

}  // namespace jamdem
