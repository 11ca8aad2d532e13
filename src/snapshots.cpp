#include "src/snapshots.hpp"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <numeric>

#include "src/durable.hpp"
#include "src/h5.hpp"

namespace jamdem {

namespace fs = std::filesystem;

namespace {

const char* const kXdmf = "snapshots.xdmf";

std::string name_of(std::int64_t index) {
  char name[64];
  std::snprintf(name, sizeof name, "snapshot-%06lld.h5", static_cast<long long>(index));
  return name;
}

// A dataset of n rows of `width` values (width 1: a 1-D dataset) of HDF5 type `type`.
template <class T>
void write_table(hid_t file, const char* name, hid_t type, const std::vector<T>& data, hsize_t n, hsize_t width) {
  const hsize_t dims[2] = {n, width};
  h5::Handle space(h5::check(H5Screate_simple(width == 1 ? 1 : 2, dims, nullptr), "dataspace"), H5Sclose);
  h5::Handle ds(h5::check(H5Dcreate2(file, name, type, space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT),
                          std::string("create ") + name),
                H5Dclose);
  h5::check(H5Dwrite(ds, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data.data()), std::string("write ") + name);
}

// n x 3 rows of value(axis, particle) for the n particles of `c`.
std::vector<double> rows_of(const std::vector<double> (&c)[3], auto value) {
  const std::size_t n = c[0].size();
  std::vector<double> out(3 * n);
  for (std::size_t i = 0; i < n; ++i)
    for (int a = 0; a < 3; ++a) out[3 * i + a] = value(a, i);
  return out;
}

}  // namespace

fs::path SnapshotWriter::file_of(const fs::path& run, std::int64_t index) { return run / "snapshots" / name_of(index); }

void SnapshotWriter::remove_all(const fs::path& run) {
  std::error_code ec;
  for (std::int64_t k = 0; fs::exists(file_of(run, k), ec); ++k) fs::remove(file_of(run, k), ec);
  fs::remove(run / "snapshots", ec);  // only if it is now empty
  fs::remove(run / kXdmf, ec);
}

SnapshotWriter::SnapshotWriter(const fs::path& run, std::int64_t count) : run_(run) {
  h5::quiet();
  std::error_code ec;
  for (std::int64_t k = count; fs::exists(file_of(run, k), ec); ++k) fs::remove(file_of(run, k), ec);
  for (std::int64_t k = 0; k < count; ++k) {
    const fs::path f = file_of(run, k);
    if (!fs::exists(f, ec)) continue;
    h5::Handle file(h5::check(H5Fopen(f.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), "open " + f.string()), H5Fclose);
    h5::Handle time(h5::check(H5Aopen(file, "time", H5P_DEFAULT), "attribute time of " + f.string()), H5Aclose);
    h5::Handle diameter(h5::check(H5Dopen2(file, "diameter", H5P_DEFAULT), "diameter of " + f.string()), H5Dclose);
    h5::Handle space(h5::check(H5Dget_space(diameter), "dataspace"), H5Sclose);
    Entry e{k, H5Sget_simple_extent_npoints(space), 0.0};
    h5::check(H5Aread(time, H5T_NATIVE_DOUBLE, &e.time), "read time of " + f.string());
    entries_.push_back(e);
  }
  if (count > 0) write_xdmf();
}

std::int64_t SnapshotWriter::write(SnapshotMemory& m, const SnapshotRow& row, const Particles& particles,
                                   const char* kind, std::int64_t event) {
  const Frame& f = *row.frame;
  const std::size_t n = f.size();
  const double L = row.box_length;
  const std::vector<double> diameter = diameters_of(particles);
  const std::int64_t index = m.count;
  const fs::path dir = run_ / "snapshots", final_path = file_of(run_, index);
  const fs::path tmp = final_path.string() + ".tmp";
  try {
    fs::create_directories(dir);
    h5::Handle file(h5::check(H5Fcreate(tmp.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT), "create " + tmp.string()),
                    H5Fclose);
    write_table(file, "position", H5T_NATIVE_DOUBLE, rows_of(f.position, [&](int a, std::size_t i) {
                  return L * (f.position[a][i] - std::floor(f.position[a][i]));
                }), n, 3);
    write_table(file, "diameter", H5T_NATIVE_DOUBLE, diameter, n, 1);
    std::vector<std::int32_t> id(n);
    std::iota(id.begin(), id.end(), 0);
    write_table(file, "id", H5T_NATIVE_INT32, id, n, 1);
    write_table(file, "nonaffine_velocity", H5T_NATIVE_DOUBLE, rows_of(f.velocity, [&](int a, std::size_t i) { return f.velocity[a][i]; }),
                n, 3);
    write_table(file, "nonaffine_displacement", H5T_NATIVE_DOUBLE, rows_of(f.position, [&](int a, std::size_t i) {
                  return L * (f.position[a][i] - m.reference[a][i]);
                }), n, 3);
    h5::write_attribute(file, "index", index);
    h5::write_attribute(file, "step", row.step);
    h5::write_attribute(file, "previous_step", m.previous_step);
    h5::write_attribute(file, "time", row.time);
    h5::write_attribute(file, "phi", row.phi);
    h5::write_attribute(file, "box_length", L);
    h5::write_attribute(file, "pressure", row.pressure);
    h5::write_attribute(file, "kind", std::string(kind));
    h5::write_attribute(file, "event", event);
    h5::check(H5Fclose(file.release()), "close " + tmp.string());
    publish(tmp, final_path);
    entries_.push_back({index, static_cast<std::int64_t>(n), row.time});
    write_xdmf();
  } catch (const std::exception& e) {
    std::error_code ec;
    fs::remove(tmp, ec);
    throw h5::Error("could not write snapshot " + final_path.string() + " (" + e.what() + ")");
  }
  ++m.count;
  m.previous_step = row.step;
  for (int a = 0; a < 3; ++a) m.reference[a] = f.position[a];
  return index;
}

// XDMF 2: a temporal collection of point sets, one vertex cell per particle
// (the connectivity is the id dataset: without it ParaView's reader makes
// points but no cells), every array read from the snapshot's HDF5 file.
void SnapshotWriter::write_xdmf() const {
  const fs::path final_path = run_ / kXdmf, tmp = run_ / (std::string(kXdmf) + ".tmp");
  {
    std::ofstream x(tmp);
    x << "<?xml version=\"1.0\" ?>\n<!DOCTYPE Xdmf SYSTEM \"Xdmf.dtd\" []>\n<Xdmf Version=\"2.0\">\n <Domain>\n"
         "  <Grid Name=\"snapshots\" GridType=\"Collection\" CollectionType=\"Temporal\">\n";
    for (const Entry& e : entries_) {
      const std::string file = "snapshots/" + name_of(e.index), n = std::to_string(e.particles);
      auto item = [&](const std::string& dims, const char* dataset, const char* type = "Float\" Precision=\"8") {
        return "<DataItem Dimensions=\"" + dims + "\" NumberType=\"" + type + "\" Format=\"HDF\">" + file + ":/" +
               dataset + "</DataItem>";
      };
      char time[64];
      std::snprintf(time, sizeof time, "%.17g", e.time);
      x << "   <Grid Name=\"" << name_of(e.index).substr(0, 15) << "\" GridType=\"Uniform\">\n"
        << "    <Time Value=\"" << time << "\"/>\n"
        << "    <Topology TopologyType=\"Polyvertex\" NumberOfElements=\"" << n << "\" NodesPerElement=\"1\">"
        << item(n, "id", "Int\" Precision=\"4") << "</Topology>\n"
        << "    <Geometry GeometryType=\"XYZ\">" << item(n + " 3", "position") << "</Geometry>\n"
        << "    <Attribute Name=\"diameter\" AttributeType=\"Scalar\" Center=\"Node\">" << item(n, "diameter")
        << "</Attribute>\n";
      for (const char* v : {"nonaffine_velocity", "nonaffine_displacement"})
        x << "    <Attribute Name=\"" << v << "\" AttributeType=\"Vector\" Center=\"Node\">" << item(n + " 3", v)
          << "</Attribute>\n";
      x << "   </Grid>\n";
    }
    x << "  </Grid>\n </Domain>\n</Xdmf>\n";
    if (!x) throw h5::Error("cannot write " + tmp.string());
  }
  publish(tmp, final_path);
}

}  // namespace jamdem
