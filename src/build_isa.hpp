#pragma once
// What this binary was compiled for, named in every log and series file and
// in each campaign task's record: the -march it was built with ("native",
// "x86-64-v3" for the portable twin, "x86-64" for a JAMDEM_NATIVE=OFF build)
// and the vector instructions that matter to the kernels.
namespace jamdem {

inline const char* build_isa() {
  return JAMDEM_ARCH " ("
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
}

}  // namespace jamdem
