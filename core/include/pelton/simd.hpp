#pragma once
// Batched loops that the compiler vectorises get an AVX2 version next to the baseline
// x86-64 one (SSE2, which the build targets so that the binaries run on any x86-64):
// GCC's target_clones compiles the function twice and picks one at load time by
// the CPU (an ifunc). AVX2 without FMA: the same IEEE operations in the same order, so
// both versions, and the scalar code, give the same bits. Functions called from a clone
// and not inlined into it stay baseline code, so no AVX2 instruction can leak into code
// that runs on a CPU without it.
//
// Two things a loop needs to vectorise here (see riemann/linearized for an example):
// no branches GCC cannot turn into blends (compute both sides, select with ?: between
// values already computed, combine conditions with & and |), and -fno-trapping-math on
// the target (pelton_add_plugin(... SIMD)): otherwise GCC does not speculate the
// floating-point operations it sank into a branch. Pelton never unmasks FP traps.
//
// GCC only: Clang (14, the fuzzer's compiler) rejects target_clones on function
// templates; there the loops vectorise for the baseline only.
#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__) && !defined(PELTON_NO_SIMD_CLONES)
#define PELTON_SIMD_CLONES __attribute__((target_clones("avx2", "default")))
#else
#define PELTON_SIMD_CLONES
#endif
