// The instructions this binary's engine was compiled to use, as constants
// (no code runs to set them): compiled with the engine's -march, read by
// src/cpu_check.cpp, which is not.
#include "src/cpu_check.hpp"

namespace jamdem {

extern const unsigned kCompiledFeatures = 0u
#if defined(__AVX512F__)
                                          | kAvx512f
#endif
#if defined(__AVX512VL__)
                                          | kAvx512vl
#endif
#if defined(__AVX512BW__)
                                          | kAvx512bw
#endif
#if defined(__AVX512DQ__)
                                          | kAvx512dq
#endif
#if defined(__AVX2__)
                                          | kAvx2
#endif
#if defined(__AVX__)
                                          | kAvx
#endif
#if defined(__FMA__)
                                          | kFma
#endif
#if defined(__BMI2__)
                                          | kBmi2
#endif
#if defined(__SSE4_2__)
                                          | kSse42
#endif
    ;
extern const char kCompiledArch[] = JAMDEM_ARCH;

}  // namespace jamdem
