// Compiled for baseline x86-64 whatever the engine's -march (CMakeLists.txt),
// so that it can run on any CPU and say what is missing. The default build's
// engine is baseline x86-64 (its kernels dispatched: kernels/dispatch.hpp),
// so only a JAMDEM_NATIVE build can lack instructions here; then the ISA
// path is chosen, before main, so that a JAMDEM_ISA this CPU cannot run is
// refused before anything is run or written.
#include "src/cpu_check.hpp"

#include "kernels/dispatch.hpp"

#include <unistd.h>

#include <cstdlib>
#include <cstring>

namespace jamdem {
namespace {

struct Named {
  unsigned feature;
  const char* name;
  bool present;
};

// Priority 101: before every other constructor of the binary.
__attribute__((constructor(101))) void refuse_a_cpu_without_the_compiled_instructions() {
  __builtin_cpu_init();
  // __builtin_cpu_supports takes only literal names.
  const Named table[] = {
      {kAvx512f, "avx512f", __builtin_cpu_supports("avx512f") != 0},
      {kAvx512vl, "avx512vl", __builtin_cpu_supports("avx512vl") != 0},
      {kAvx512bw, "avx512bw", __builtin_cpu_supports("avx512bw") != 0},
      {kAvx512dq, "avx512dq", __builtin_cpu_supports("avx512dq") != 0},
      {kAvx2, "avx2", __builtin_cpu_supports("avx2") != 0},
      {kAvx, "avx", __builtin_cpu_supports("avx") != 0},
      {kFma, "fma", __builtin_cpu_supports("fma") != 0},
      {kBmi2, "bmi2", __builtin_cpu_supports("bmi2") != 0},
      {kSse42, "sse4.2", __builtin_cpu_supports("sse4.2") != 0},
  };
  // For the test of this refusal: pretend the CPU lacks one instruction set.
  const char* pretend = std::getenv("JAMDEM_TEST_CPU_LACKS");
  char missing[256] = "";
  for (const Named& n : table)
    if ((kCompiledFeatures & n.feature) && (!n.present || (pretend && std::strcmp(pretend, n.name) == 0))) {
      std::strncat(missing, " ", sizeof missing - std::strlen(missing) - 1);
      std::strncat(missing, n.name, sizeof missing - std::strlen(missing) - 1);
    }
  if (!missing[0]) {
    (void)active_isa();
    return;
  }
  char message[1024] = "jamdem: error: this binary was built with -march=";
  std::strncat(message, kCompiledArch, sizeof message - std::strlen(message) - 1);
  std::strncat(message, " and needs instructions this CPU lacks:", sizeof message - std::strlen(message) - 1);
  std::strncat(message, missing, sizeof message - std::strlen(message) - 1);
  std::strncat(message,
               ". Nothing was run or written. Use a build for this CPU: tools/setup on this machine builds one, "
               "or configure without -DJAMDEM_NATIVE=ON for a binary that runs on every x86-64 node\n",
               sizeof message - std::strlen(message) - 1);
  (void)!::write(2, message, std::strlen(message));
  ::_exit(2);
}

}  // namespace
}  // namespace jamdem
