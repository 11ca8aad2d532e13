#pragma once
// A binary built for instructions this CPU lacks (a JAMDEM_NATIVE build,
// -march=native, on another machine) refuses to start with a
// message that names the missing instructions and the fix, instead of dying
// of SIGILL somewhere in a campaign. The check runs before main and before
// any static initializer of the engine (src/cpu_check.cpp, compiled for
// baseline x86-64). JAMDEM_TEST_CPU_LACKS=avx2 (say) pretends the CPU lacks
// that set, for the test of the refusal.
namespace jamdem {

enum CpuFeature : unsigned {
  kAvx512f = 1u << 0,
  kAvx512vl = 1u << 1,
  kAvx512bw = 1u << 2,
  kAvx512dq = 1u << 3,
  kAvx2 = 1u << 4,
  kAvx = 1u << 5,
  kFma = 1u << 6,
  kBmi2 = 1u << 7,
  kSse42 = 1u << 8,
};

extern const unsigned kCompiledFeatures;  // src/cpu_needs.cpp
extern const char kCompiledArch[];

}  // namespace jamdem
