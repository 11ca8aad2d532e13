#include "src/checkpoint.hpp"

#include <algorithm>
#include <cstring>
#include <type_traits>

#include "src/durable.hpp"
#include "src/h5.hpp"
#include "src/phase_plan.hpp"
#include "src/profile.hpp"
#include "revision.hpp"

namespace jamdem {

namespace fs = std::filesystem;

namespace {

// The checkpoint format's version: raise it with every change to what a
// checkpoint holds or how (README, "Long campaigns": the promise). 5: the
// attribute is format_version (it was format, 1 to 4), and the revision.
// 6: the protocol's legs (leg, legs_start_step, legs_start_box,
// series_next_output_step); a version 5 checkpoint is read as one leg.
// 7: quasi-static legs (the FIRE minimisation in progress, the accepted
// state); older checkpoints have none.
constexpr std::int64_t kFormatVersion = 7;
constexpr std::int64_t kOldestReadable = 5;

// FNV-1a, 64 bit, over everything a checkpoint holds.
struct Hash {
  std::uint64_t value = 0xcbf29ce484222325ull;
  void add(const void* data, std::size_t bytes) {
    const auto* p = static_cast<const unsigned char*>(data);
    for (std::size_t i = 0; i < bytes; ++i) value = (value ^ p[i]) * 0x100000001b3ull;
  }
  template <class T>
  void add(const T& v) {
    add(&v, sizeof v);
  }
};

// The particle arrays of a checkpoint: the fields the table in
// kernels/particles.hpp marks checkpointed, in its order, in id order (the
// other fields of Columns stay empty).
using Columns = Particles;

// A field's element type, from its member pointer.
template <class Member>
struct Element;
template <class T>
struct Element<AlignedVector<T> Particles::*> {
  using type = T;
};
template <class Member>
using ElementOf = typename Element<Member>::type;

// The first checkpointed field's name: its dataset's length is the particle count.
const char* first_column() {
  const char* first = nullptr;
  for_each_checkpointed_field([&](const char* name, auto) { first = first ? first : name; });
  return first;
}

// The arrays of the event detector's, the snapshot schedule's and the
// quasi-static steps' memories (id order, N or 0 long), named, with the
// format version that added each; for a State or a const State.
template <class S>
auto memory_arrays(S& st) {
  using Vector = std::conditional_t<std::is_const_v<S>, const std::vector<double>, std::vector<double>>;
  struct Array {
    const char* name;
    Vector* values;
    std::int64_t since;
    std::size_t per_particle = 1;  // its length is at most this many times N
  };
  auto& reference = st.events.reference;
  auto& snapshot = st.snapshots.reference;
  auto& q = st.quasistatic;
  return std::vector<Array>{
      {"event_reference_x", &reference.position[0], 5},  {"event_reference_y", &reference.position[1], 5},
      {"event_reference_z", &reference.position[2], 5},  {"event_reference_vx", &reference.velocity[0], 5},
      {"event_reference_vy", &reference.velocity[1], 5}, {"event_reference_vz", &reference.velocity[2], 5},
      {"snapshot_reference_x", &snapshot[0], 5},         {"snapshot_reference_y", &snapshot[1], 5},
      {"snapshot_reference_z", &snapshot[2], 5},         {"quasistatic_accepted_sx", &q.accepted_s[0], 7},
      {"quasistatic_accepted_sy", &q.accepted_s[1], 7},  {"quasistatic_accepted_sz", &q.accepted_s[2], 7},
      {"quasistatic_accepted_imx", &q.accepted_image[0], 7}, {"quasistatic_accepted_imy", &q.accepted_image[1], 7},
      {"quasistatic_accepted_imz", &q.accepted_image[2], 7},
      // N C / 2 contacts, and the mean coordination C stays far below 128
      {"quasistatic_accepted_contacts", &q.accepted_contacts, 7, 64}};
}

Columns columns_of(const State& st) {
  const Particles& p = st.particles;
  const std::vector<std::uint32_t> index = p.index_of_id();
  Columns c;
  for_each_checkpointed_field([&](const char*, auto member) {
    auto& column = c.*member;
    column.resize(p.size());
    for (std::size_t k = 0; k < p.size(); ++k) column[k] = (p.*member)[index[k]];
  });
  return c;
}

// The scalars of a State: the one table that writing, hashing and reading
// walk, f(name, member, since) in a fixed order (the hash's), `since` the
// format version that added it (a checkpoint of an older version has
// neither the attribute nor its part of the hash). Members are
// std::int64_t, bool or Phase (stored as int64 attributes) or double.
template <class S, class F>
void for_each_scalar(S& st, F&& f) {
  auto& e = st.events;
  f("step", st.step, 5);
  f("phase", st.phase, 5);
  f("phase_start_step", st.phase_start_step, 5);
  f("phase_steps", st.phase_steps, 5);
  f("series_rows", st.series.rows, 5);
  f("series_has_previous", st.series.has_previous, 5);
  f("events_jammed", e.jammed, 5);
  f("events_active", e.active, 5);
  f("events_baseline_rows", e.baseline_rows, 5);
  f("events_count", e.events, 5);
  f("event_start_step", e.current.start_step, 5);
  f("event_snapshot_before", e.current.snapshot_before, 5);
  f("snapshots_count", st.snapshots.count, 5);
  f("snapshots_previous_step", st.snapshots.previous_step, 5);
  f("phase_start_box", st.phase_start_box, 5);
  f("strain_rate", st.strain_rate, 5);
  f("series_next_output_phi", st.series.next_output_phi, 5);
  f("series_previous_pressure", st.series.previous_pressure, 5);
  f("series_previous_box_length", st.series.previous_box_length, 5);
  f("series_previous_energy_ratio", st.series.previous_energy_ratio, 5);
  f("events_log_baseline", e.log_baseline, 5);
  f("event_phi_start", e.current.phi_start, 5);
  f("event_peak_energy_ratio", e.current.peak_energy_ratio, 5);
  f("event_pressure_before", e.current.pressure_before, 5);
  f("event_coordination_before", e.current.coordination_before, 5);
  f("event_pressure_after", e.current.pressure_after, 5);
  f("event_coordination_after", e.current.coordination_after, 5);
  f("snapshots_next_phi", st.snapshots.next_phi, 5);
  f("leg", st.leg, 6);
  f("legs_start_step", st.legs_start_step, 6);
  f("legs_start_box", st.legs_start_box, 6);
  f("series_next_output_step", st.series.next_output_step, 6);
  auto& q = st.quasistatic;
  f("fire_tau", st.fire.tau, 7);
  f("fire_alpha", st.fire.alpha, 7);
  f("fire_positive", st.fire.positive, 7);
  f("fire_iterations", st.fire.iterations, 7);
  f("quasistatic_step_phi", q.step_phi, 7);
  f("quasistatic_trial_phi", q.trial_phi, 7);
  f("quasistatic_target_phi", q.target_phi, 7);
  f("quasistatic_accepted_phi", q.accepted_phi, 7);
  f("quasistatic_homing", q.homing, 7);
  f("quasistatic_has_accepted", q.has_accepted, 7);
  f("quasistatic_accepted_step", q.accepted_step, 7);
  f("quasistatic_accepted_box", q.accepted_box, 7);
  f("quasistatic_accepted_pressure", q.accepted_pressure, 7);
  f("quasistatic_accepted_energy", q.accepted_energy, 7);
  f("quasistatic_accepted_coordination", q.accepted_coordination, 7);
}

// A scalar as its attribute holds it.
template <class T>
auto stored(const T& v) {
  if constexpr (std::is_same_v<T, double>)
    return v;
  else
    return static_cast<std::int64_t>(v);
}

std::uint64_t content_hash(const State& st, const Columns& c, const std::array<std::uint64_t, 4>& rng,
                           const std::string& profile, std::int64_t version) {
  Hash h;
  for_each_checkpointed_field([&](const char*, auto member) {
    const auto& v = c.*member;
    h.add(v.data(), v.size() * sizeof(ElementOf<decltype(member)>));
  });
  for (const auto& a : memory_arrays(st))
    if (a.since <= version) h.add(a.values->data(), a.values->size() * sizeof(double));
  for_each_scalar(st, [&](const char*, const auto& v, std::int64_t since) {
    if (since <= version) h.add(stored(v));
  });
  h.add(rng.data(), sizeof rng);
  h.add(profile.data(), profile.size());
  return h.value;
}

void write_dataset(hid_t file, const char* name, hid_t type, hsize_t n, const void* data) {
  h5::Handle space(h5::check(H5Screate_simple(1, &n, nullptr), "dataspace"), H5Sclose);
  h5::Handle dcpl(h5::check(H5Pcreate(H5P_DATASET_CREATE), "dataset creation"), H5Pclose);
  const hsize_t chunk = std::max<hsize_t>(n, 1);
  h5::check(H5Pset_chunk(dcpl, 1, &chunk), "chunk");
  h5::check(H5Pset_fletcher32(dcpl), "fletcher32");
  h5::Handle ds(h5::check(H5Dcreate2(file, name, type, space, H5P_DEFAULT, dcpl, H5P_DEFAULT), name), H5Dclose);
  h5::check(H5Dwrite(ds, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data), std::string("write ") + name);
}

// The number of elements a dataset holds, from its shape.
std::size_t dataset_length(hid_t ds) {
  h5::Handle space(h5::check(H5Dget_space(ds), "dataspace"), H5Sclose);
  return static_cast<std::size_t>(H5Sget_simple_extent_npoints(space));
}

h5::Handle open_dataset(hid_t file, const char* name) {
  return h5::Handle(h5::check(H5Dopen2(file, name, H5P_DEFAULT), std::string("open dataset ") + name), H5Dclose);
}

// Is dataset `ds` of `stored` elements laid out as write_dataset writes
// one: a single chunk of its own length, Fletcher32 its only filter, and the
// class and size of `type`? HDF5 1.10 trusts a file's chunk dimensions: where
// a garbled file's exceed the chunk it stores, H5Dread copies past the end
// of its own buffer (found by tests/fuzz/fuzz_checkpoint). So nothing else is
// read.
bool written_by_jamdem(hid_t ds, hid_t type, std::size_t stored) {
  const h5::Handle dcpl(h5::check(H5Dget_create_plist(ds), "dataset creation"), H5Pclose);
  const h5::Handle file_type(h5::check(H5Dget_type(ds), "dataset type"), H5Tclose);
  hsize_t chunk = 0;
  unsigned flags = 0, options = 0;
  std::size_t values = 0;
  return H5Pget_layout(dcpl) == H5D_CHUNKED && H5Pget_chunk(dcpl, 1, &chunk) == 1 &&
         chunk == std::max<hsize_t>(stored, 1) && H5Pget_nfilters(dcpl) == 1 &&
         H5Pget_filter2(dcpl, 0, &flags, &values, &options, 0, nullptr, nullptr) == H5Z_FILTER_FLETCHER32 &&
         H5Tget_class(file_type) == H5Tget_class(type) && H5Tget_size(file_type) == H5Tget_size(type);
}

// Read a dataset of length n (or, with `at_most`, of any length up to n),
// checking its shape and layout before allocating or reading anything.
template <class T>
std::vector<T> read_dataset(hid_t file, const char* name, hid_t type, std::size_t n, bool at_most = false) {
  const h5::Handle ds = open_dataset(file, name);
  const std::size_t stored = dataset_length(ds);
  if (stored != n && !(at_most && stored < n))
    throw CheckpointError(std::string("dataset ") + name + " has the wrong length");
  if (!written_by_jamdem(ds, type, stored))
    throw CheckpointError(std::string("dataset ") + name +
                          " is not laid out as jamdem writes it (one checksummed chunk; the file is corrupted)");
  n = stored;
  if (n == 0) return {};
  std::vector<T> v(n);
  h5::check(H5Dread(ds, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data()),
            std::string("read ") + name + " (checksum)");
  return v;
}

template <class T>
T read_attribute(hid_t object, const char* name, hid_t type) {
  h5::Handle a(h5::check(H5Aopen(object, name, H5P_DEFAULT), std::string("attribute ") + name), H5Aclose);
  T v{};
  h5::check(H5Aread(a, type, &v), std::string("read attribute ") + name);
  return v;
}

// A checkpoint's format version, under its old name (format) before 5.
std::int64_t format_version(hid_t file) {
  return read_attribute<std::int64_t>(file, H5Aexists(file, "format_version") > 0 ? "format_version" : "format",
                                      H5T_NATIVE_INT64);
}

std::int64_t step_of(const fs::path& p) {
  const std::string name = p.filename().string();  // checkpoint-<step>.h5
  return std::stoll(name.substr(11, name.size() - 14));
}

}  // namespace

std::vector<fs::path> list_checkpoints(const fs::path& run) {
  std::vector<fs::path> out;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(run, ec)) {
    const std::string name = e.path().filename().string();
    // 1 to 18 digits: a step std::stoll reads (jamdem writes 12; a longer
    // name is no checkpoint of jamdem's, and stoll threw out_of_range on it)
    if (name.rfind("checkpoint-", 0) == 0 && name.size() > 14 && name.size() <= 14 + 18 && name.ends_with(".h5") &&
        name.find_first_not_of("0123456789", 11) == name.size() - 3)
      out.push_back(e.path());
  }
  std::sort(out.begin(), out.end(), [](const fs::path& a, const fs::path& b) { return step_of(a) > step_of(b); });
  return out;
}

fs::path write_checkpoint(const fs::path& run, const State& st, const std::string& profile, int keep) {
  h5::quiet();
  char name[64];
  std::snprintf(name, sizeof name, "checkpoint-%012lld.h5", static_cast<long long>(st.step));
  const fs::path final_path = run / name, tmp = run / (std::string(name) + ".tmp");
  const Columns c = columns_of(st);
  const std::array<std::uint64_t, 4> rng = st.rng.state();
  try {
    h5::Handle file(h5::check(H5Fcreate(tmp.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT),
                              "create " + tmp.string()),
                    H5Fclose);
    const hsize_t n = st.particles.size();
    for_each_checkpointed_field([&](const char* name, auto member) {
      write_dataset(file, name, h5::native_type<ElementOf<decltype(member)>>(), n, (c.*member).data());
    });
    write_dataset(file, "rng", H5T_NATIVE_UINT64, 4, rng.data());
    for (const auto& a : memory_arrays(st))
      write_dataset(file, a.name, H5T_NATIVE_DOUBLE, a.values->size(), a.values->data());
    h5::write_attribute(file, "format_version", kFormatVersion);
    h5::write_attribute(file, "particles", static_cast<std::int64_t>(n));
    for_each_scalar(st, [&](const char* k, const auto& v, std::int64_t) { h5::write_attribute(file, k, stored(v)); });
    h5::write_attribute(file, "profile", profile);
    // For readers (bench/compare-lammps) and for a refusal's message: not
    // part of the state, not hashed.
    h5::write_attribute(file, "box_length", st.box_length(phase_dt(parse_profile(profile, "<checkpoint>"), st.phase)));
    h5::write_attribute(file, "revision", std::string(kRevision));
    h5::write_attribute(file, "content_hash", static_cast<std::int64_t>(content_hash(st, c, rng, profile, kFormatVersion)));
    h5::check(H5Fflush(file, H5F_SCOPE_GLOBAL), "flush " + tmp.string());
    h5::check(H5Fclose(file.release()), "close " + tmp.string());
    publish(tmp, final_path);
  } catch (const std::exception& e) {
    std::error_code ec;
    fs::remove(tmp, ec);
    throw CheckpointError("could not write checkpoint " + final_path.string() + " (" + e.what() +
                          "): is the disk full or the directory read-only? The previous checkpoints are intact");
  }
  std::error_code ec;
  const std::vector<fs::path> all = list_checkpoints(run);
  for (std::size_t k = static_cast<std::size_t>(keep); k < all.size(); ++k) fs::remove(all[k], ec);
  return final_path;
}

State read_checkpoint(const fs::path& file_path, const std::string& profile) {
  h5::quiet();
  try {
    h5::Handle file(h5::check(H5Fopen(file_path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), "open"), H5Fclose);
    const std::int64_t version = format_version(file);
    if (version < kOldestReadable || version > kFormatVersion) {
      const std::string by = H5Aexists(file, "revision") > 0 ? " by jamdem " + h5::read_text_attribute(file, "revision") : "";
      throw CheckpointError("written" + by + " in checkpoint format version " + std::to_string(version) +
                            "; this jamdem reads versions " + std::to_string(kOldestReadable) + " to " +
                            std::to_string(kFormatVersion) + " only: finish the run with the jamdem that wrote it, or start it again with "
                            "`jamdem run --overwrite`");
    }
    const std::string stored_profile = h5::read_text_attribute(file, "profile");
    if (stored_profile != profile)
      throw CheckpointError("it belongs to another profile than RUN/profile.toml");
    // Nothing is sized from the particle count before a dataset's shape
    // confirms it (read_dataset checks each one's): a garbled count is then
    // a CheckpointError, and a resume falls back to the previous checkpoint,
    // where a failed allocation would abort it.
    const auto n = static_cast<std::size_t>(read_attribute<std::int64_t>(file, "particles", H5T_NATIVE_INT64));
    if (dataset_length(open_dataset(file, first_column())) != n)
      throw CheckpointError("its particle count does not match its datasets (the file is corrupted)");
    State st;
    Particles& p = st.particles;
    p.resize(n);  // id order: id[i] = i
    for_each_checkpointed_field([&](const char* name, auto member) {
      using T = ElementOf<decltype(member)>;
      const auto v = read_dataset<T>(file, name, h5::native_type<T>(), n);
      std::copy(v.begin(), v.end(), (p.*member).begin());
    });
    const auto rng = read_dataset<std::uint64_t>(file, "rng", H5T_NATIVE_UINT64, 4);
    for (const auto& a : memory_arrays(st))
      if (a.since <= version)
        *a.values = read_dataset<double>(file, a.name, H5T_NATIVE_DOUBLE, a.per_particle * n, true);
    st.rng.set_state({rng[0], rng[1], rng[2], rng[3]});
    for_each_scalar(st, [&](const char* k, auto& v, std::int64_t since) {
      using T = std::remove_reference_t<decltype(v)>;
      if (since > version) return;
      if constexpr (std::is_same_v<T, double>)
        v = read_attribute<double>(file, k, H5T_NATIVE_DOUBLE);
      else
        v = static_cast<T>(read_attribute<std::int64_t>(file, k, H5T_NATIVE_INT64));
    });
    const auto hash = static_cast<std::uint64_t>(read_attribute<std::int64_t>(file, "content_hash", H5T_NATIVE_INT64));
    if (hash != content_hash(st, columns_of(st), st.rng.state(), profile, version))
      throw CheckpointError("its content hash does not match (the file is corrupted)");
    if (version < 6) {  // one leg, begun where the compression phase began
      st.legs_start_step = st.phase_start_step;
      st.legs_start_box = st.phase_start_box;
    }
    return st;
  } catch (const h5::Error& e) {
    throw CheckpointError(std::string("unreadable: ") + e.what() + " (truncated or corrupted)");
  }
}

CheckpointOrigin checkpoint_origin(const fs::path& file_path) {
  h5::quiet();
  try {
    h5::Handle file(h5::check(H5Fopen(file_path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), "open"), H5Fclose);
    return {h5::read_text_attribute(file, "profile"), h5::read_text_attribute(file, "revision"),
            read_attribute<std::int64_t>(file, "content_hash", H5T_NATIVE_INT64)};
  } catch (const h5::Error& e) {
    throw CheckpointError("cannot read " + file_path.string() + ": " + e.what());
  }
}

std::string checkpoint_profile(const fs::path& file_path) { return checkpoint_origin(file_path).profile; }

std::optional<Loaded> load_newest_checkpoint(const fs::path& run, const std::string& profile,
                                             const std::function<void(const std::string&)>& report,
                                             const std::function<std::string(const State&)>& accept) {
  for (const fs::path& file : list_checkpoints(run)) {
    try {
      State st = read_checkpoint(file, profile);
      const std::string why_not = accept(st);
      if (why_not.empty()) return Loaded{std::move(st), file};
      report("passing over " + file.filename().string() + ": " + why_not);
    } catch (const CheckpointError& e) {
      report("passing over " + file.filename().string() + ": " + e.what());
    }
  }
  return std::nullopt;
}

}  // namespace jamdem
