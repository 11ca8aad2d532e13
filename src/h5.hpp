#pragma once
// Small RAII and attribute helpers over the HDF5 C API. Every failure throws
// with the file and object named, instead of HDF5's own stack dump.
#include <hdf5.h>

#include <cstdint>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <utility>

namespace jamdem::h5 {

struct Error : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// An owned hid_t, closed with the matching H5?close.
class Handle {
 public:
  Handle() = default;
  Handle(hid_t id, herr_t (*close)(hid_t)) : id_(id), close_(close) {}
  Handle(Handle&& o) noexcept : id_(std::exchange(o.id_, -1)), close_(o.close_) {}
  Handle& operator=(Handle&& o) noexcept {
    reset();
    id_ = std::exchange(o.id_, -1);
    close_ = o.close_;
    return *this;
  }
  ~Handle() { reset(); }
  operator hid_t() const { return id_; }
  bool valid() const { return id_ >= 0; }
  hid_t release() { return std::exchange(id_, -1); }
  void reset() {
    if (id_ >= 0 && close_) close_(id_);
    id_ = -1;
  }

 private:
  hid_t id_ = -1;
  herr_t (*close_)(hid_t) = nullptr;
};

// Check an HDF5 return value (negative id or status is failure).
hid_t check(hid_t id, const std::string& what);

// Silence HDF5's automatic error printing (we report errors ourselves).
void quiet();

// The native HDF5 type of T.
template <class T>
hid_t native_type() {
  if constexpr (std::is_same_v<T, double>)
    return H5T_NATIVE_DOUBLE;
  else if constexpr (std::is_same_v<T, std::int32_t>)
    return H5T_NATIVE_INT32;
  else if constexpr (std::is_same_v<T, std::uint32_t>)
    return H5T_NATIVE_UINT32;
  else if constexpr (std::is_same_v<T, std::int64_t>)
    return H5T_NATIVE_INT64;
  else if constexpr (std::is_same_v<T, std::uint64_t>)
    return H5T_NATIVE_UINT64;
  else
    static_assert(sizeof(T) == 0, "no native HDF5 type for T here");
}

// Open the file at `path` with `flags` and the file access list `fapl`. A
// writer killed in single-writer/multiple-reader mode leaves the file marked
// as still open, and a plain open then fails: it is opened once more with
// the mark cleared (the file itself is consistent, which is what the mode
// is for).
Handle open_file(const std::string& path, unsigned flags, hid_t fapl = H5P_DEFAULT);

// A scalar attribute of `object`.
template <class T>
T read_attribute(hid_t object, const char* name) {
  Handle a(check(H5Aopen(object, name, H5P_DEFAULT), std::string("attribute ") + name), H5Aclose);
  T v{};
  check(H5Aread(a, native_type<T>(), &v), std::string("read attribute ") + name);
  return v;
}

// A text attribute of `object`.
std::string read_text_attribute(hid_t object, const char* name);

void write_attribute(hid_t object, const std::string& name, double value);
void write_attribute(hid_t object, const std::string& name, std::int64_t value);
void write_attribute(hid_t object, const std::string& name, const std::string& value);

}  // namespace jamdem::h5
