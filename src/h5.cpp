#include "src/h5.hpp"

#include <cstring>

namespace jamdem::h5 {

hid_t check(hid_t id, const std::string& what) {
  if (id < 0) throw Error("HDF5: " + what + " failed");
  return id;
}

void quiet() { H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr); }

Handle open_file(const std::string& path, unsigned flags, hid_t fapl) {
  quiet();
  hid_t id = H5Fopen(path.c_str(), flags, fapl);
  if (id < 0) {
    Handle clearing(check(fapl == H5P_DEFAULT ? H5Pcreate(H5P_FILE_ACCESS) : H5Pcopy(fapl), "file access list"),
                    H5Pclose);
    hbool_t clear = true;
    check(H5Pset(clearing, "clear_status_flags", &clear), "clear the open-for-writing mark");
    id = H5Fopen(path.c_str(), flags, clearing);
  }
  return Handle(check(id, "open " + path), H5Fclose);
}

namespace {

void write_raw(hid_t object, const std::string& name, hid_t type, const void* data) {
  Handle space(check(H5Screate(H5S_SCALAR), "scalar space"), H5Sclose);
  if (H5Aexists(object, name.c_str()) > 0) H5Adelete(object, name.c_str());
  Handle attr(check(H5Acreate2(object, name.c_str(), type, space, H5P_DEFAULT, H5P_DEFAULT),
                    "create attribute " + name),
              H5Aclose);
  check(H5Awrite(attr, type, data), "write attribute " + name);
}

}  // namespace

void write_attribute(hid_t object, const std::string& name, double value) {
  write_raw(object, name, H5T_NATIVE_DOUBLE, &value);
}

void write_attribute(hid_t object, const std::string& name, std::int64_t value) {
  write_raw(object, name, H5T_NATIVE_INT64, &value);
}

void write_attribute(hid_t object, const std::string& name, const std::string& value) {
  Handle type(check(H5Tcopy(H5T_C_S1), "string type"), H5Tclose);
  check(H5Tset_size(type, value.size() + 1), "string size");  // with the terminating NUL
  check(H5Tset_strpad(type, H5T_STR_NULLTERM), "string padding");
  write_raw(object, name, type, value.c_str());
}

std::string read_text_attribute(hid_t object, const char* name) {
  Handle a(check(H5Aopen(object, name, H5P_DEFAULT), std::string("attribute ") + name), H5Aclose);
  Handle type(check(H5Aget_type(a), "type"), H5Tclose);
  std::string s(H5Tget_size(type), '\0');
  check(H5Aread(a, type, s.data()), std::string("read attribute ") + name);
  s.resize(std::strlen(s.c_str()));
  return s;
}

}  // namespace jamdem::h5
