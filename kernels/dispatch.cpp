// The choice of ISA path (kernels/dispatch.hpp), and the engine's entry points
// into the chosen path's kernels. Compiled for baseline x86-64 in the default
// build: it runs before anything knows what the CPU has.
#include "kernels/dispatch.hpp"

#include <unistd.h>
#if defined(__clang__)
#include <cpuid.h>
#endif

#include <atomic>
#include <cstdlib>
#include <cstring>

namespace jamdem {

#if defined(JAMDEM_NATIVE_BUILD)
namespace isa_native {
extern const KernelTable kKernels;
}
#else
namespace isa_avx512 {
extern const KernelTable kKernels;
}
namespace isa_avx2 {
extern const KernelTable kKernels;
}
namespace isa_x86_64 {
extern const KernelTable kKernels;
}
#endif

namespace {

#if defined(JAMDEM_NATIVE_BUILD)
constexpr IsaPath kPaths[] = {{"native", "native", &isa_native::kKernels}};
#else
constexpr IsaPath kPaths[] = {{"avx512", "x86-64-v4", &isa_avx512::kKernels},
                              {"avx2", "x86-64-v3", &isa_avx2::kKernels},
                              {"x86-64", "x86-64", &isa_x86_64::kKernels}};
#endif

#if !defined(JAMDEM_NATIVE_BUILD)
struct Feature {
  const char* name;
  bool present;
};

#if defined(__clang__)
// Clang 14's __builtin_cpu_supports (the sanitizer and fuzzer builds of
// .ci/run) knows neither f16c, lzcnt, movbe nor GCC's x86-64-vN levels: CPUID
// answers for those, and the whole level is the rest of x86-64-v2 (cx16,
// sahf) that the lists below do not name.
bool cpuid_bit(unsigned leaf, bool ecx, int bit) {
  unsigned a = 0, b = 0, c = 0, d = 0;
  if (!__get_cpuid(leaf, &a, &b, &c, &d)) return false;
  return (((ecx ? c : d) >> bit) & 1u) != 0;
}
#define JAMDEM_HAS_F16C cpuid_bit(1u, true, 29)
#define JAMDEM_HAS_LZCNT cpuid_bit(0x80000001u, true, 5)
#define JAMDEM_HAS_MOVBE cpuid_bit(1u, true, 22)
#define JAMDEM_HAS_LEVEL(name) (cpuid_bit(1u, true, 13) && cpuid_bit(0x80000001u, true, 0))
#else
#define JAMDEM_HAS_F16C __builtin_cpu_supports("f16c")
#define JAMDEM_HAS_LZCNT __builtin_cpu_supports("lzcnt")
#define JAMDEM_HAS_MOVBE __builtin_cpu_supports("movbe")
#define JAMDEM_HAS_LEVEL(name) __builtin_cpu_supports(name)
#endif

// The instructions of GCC's x86-64-v2 to -v4 that the messages name;
// __builtin_cpu_supports("x86-64-vN") then checks the whole level (with
// cx16, sahf, xsave...). __builtin_cpu_supports takes only literal names.
std::string lacking(const char* arch) {
  __builtin_cpu_init();
  const Feature v2[] = {{"sse3", __builtin_cpu_supports("sse3") != 0},
                        {"ssse3", __builtin_cpu_supports("ssse3") != 0},
                        {"sse4.1", __builtin_cpu_supports("sse4.1") != 0},
                        {"sse4.2", __builtin_cpu_supports("sse4.2") != 0},
                        {"popcnt", __builtin_cpu_supports("popcnt") != 0}};
  const Feature v3[] = {{"avx", __builtin_cpu_supports("avx") != 0},
                        {"avx2", __builtin_cpu_supports("avx2") != 0},
                        {"bmi", __builtin_cpu_supports("bmi") != 0},
                        {"bmi2", __builtin_cpu_supports("bmi2") != 0},
                        {"f16c", JAMDEM_HAS_F16C != 0},
                        {"fma", __builtin_cpu_supports("fma") != 0},
                        {"lzcnt", JAMDEM_HAS_LZCNT != 0},
                        {"movbe", JAMDEM_HAS_MOVBE != 0}};
  const Feature v4[] = {{"avx512f", __builtin_cpu_supports("avx512f") != 0},
                        {"avx512bw", __builtin_cpu_supports("avx512bw") != 0},
                        {"avx512cd", __builtin_cpu_supports("avx512cd") != 0},
                        {"avx512dq", __builtin_cpu_supports("avx512dq") != 0},
                        {"avx512vl", __builtin_cpu_supports("avx512vl") != 0}};
  const int level = std::strcmp(arch, "x86-64-v4") == 0 ? 4 : std::strcmp(arch, "x86-64-v3") == 0 ? 3 : 1;
  const char* pretend = std::getenv("JAMDEM_TEST_CPU_LACKS");
  std::string missing;
  const auto check = [&](std::span<const Feature> features) {
    for (const Feature& f : features)
      if (!f.present || (pretend && std::strcmp(pretend, f.name) == 0)) {
        if (!missing.empty()) missing += ' ';
        missing += f.name;
      }
  };
  if (level >= 3) check(v2), check(v3);
  if (level >= 4) check(v4);
  const bool whole_level = level == 4 ? JAMDEM_HAS_LEVEL("x86-64-v4") != 0
                           : level == 3 ? JAMDEM_HAS_LEVEL("x86-64-v3") != 0
                                        : true;
  if (missing.empty() && !whole_level) missing = arch;  // a part of the level not named above
  return missing;
}
#endif

[[noreturn]] void refuse(const std::string& why) {
  // (appended piece by piece: GCC 12 warns falsely of overlapping copies in a + b + c)
  std::string message = "jamdem: error: JAMDEM_ISA=";
  message += std::getenv("JAMDEM_ISA");
  message += ": ";
  message += why;
  message += ". Nothing was run or written. Unset JAMDEM_ISA for the best path this CPU runs; this binary holds:";
  for (const IsaPath& p : kPaths) {
    message += ' ';
    message += p.name;
  }
  message += '\n';
  (void)!::write(2, message.data(), message.size());
  ::_exit(2);
}

struct Choice {
  const IsaPath* path;
  const char* how;
};

Choice choose() {
  const char* wanted = std::getenv("JAMDEM_ISA");
  if (wanted && *wanted) {
    for (const IsaPath& p : kPaths)
      if (std::strcmp(p.name, wanted) == 0) {
        const std::string missing = missing_instructions(p);
        if (!missing.empty()) refuse("this CPU lacks instructions that path needs: " + missing);
        return {&p, "forced by JAMDEM_ISA"};
      }
    refuse("no such path");
  }
  for (const IsaPath& p : kPaths)
    if (missing_instructions(p).empty()) return {&p, "the best this CPU runs"};
  return {&kPaths[std::size(kPaths) - 1], "the best this CPU runs"};  // baseline, or native (src/cpu_check.cpp checked it)
}

std::atomic<const IsaPath*> forced{nullptr};  // use_isa's

const Choice& chosen() {
  static const Choice choice = choose();
  return choice;
}

}  // namespace

std::span<const IsaPath> isa_paths() { return kPaths; }

std::string missing_instructions(const IsaPath& path) {
#if defined(JAMDEM_NATIVE_BUILD)
  (void)path;
  return "";  // the whole binary is for this CPU; src/cpu_check.cpp refuses another
#else
  return lacking(path.arch);
#endif
}

const IsaPath& active_isa() {
  const IsaPath* p = forced.load(std::memory_order_relaxed);
  return p ? *p : *chosen().path;
}

std::string isa_in_use() {
  const IsaPath& p = active_isa();
#if defined(JAMDEM_NATIVE_BUILD)
  // A native build names the vector instructions it was compiled with.
  return std::string(p.name) + " ("
#if defined(__AVX512F__)
         "avx512f "
#endif
#if defined(__AVX2__)
         "avx2 "
#endif
#if defined(__FMA__)
         "fma "
#endif
         "sse2)";
#else
  const char* how = forced.load(std::memory_order_relaxed) ? "chosen by a test" : chosen().how;
  std::string text = p.name;
  text += " (";
  text += p.arch;
  text += " kernels, ";
  text += how;
  text += ')';
  return text;
#endif
}

void use_isa(const IsaPath& path) { forced.store(&path, std::memory_order_relaxed); }

void compute_contact_forces(PackedParticles& packed, Particles& p, const NeighbourList& list,
                            const Decomposition& threads, const ContactLaw& law, double L, double dt,
                            ContactMeasurements* measure, ForcePass pass) {
  active_isa().kernels->compute_contact_forces(packed, p, list, threads, law, L, dt, measure, pass);
}

double integrate(Particles& p, const NeighbourList& list, const Decomposition& threads, PackedParticles& packed,
                 int buffer, double L, double dt, double background_viscosity, Velocities* velocity,
                 double inv_mass_scale) {
  return active_isa().kernels->integrate(p, list, threads, packed, buffer, L, dt, background_viscosity, velocity,
                                         inv_mass_scale);
}

}  // namespace jamdem
