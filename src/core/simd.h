// The build's SIMD switch and the two attributes the core's kernels share. Private to src/core.
#pragma once

#ifndef SBD_CLOTH_SIMD
#error "SBD_CLOTH_SIMD must be defined (0 or 1) by the build: see the CMake option of the same name"
#endif

// Forces the kernel's helpers and lambdas inline: with SIMD they pass vector types, whose calling convention
// must never cross a function boundary (compiled once with AVX and once without).
#if defined(__GNUC__)
#define SBD_CLOTH_ALWAYS_INLINE __attribute__((always_inline))
#else
#define SBD_CLOTH_ALWAYS_INLINE
#endif

// A hot loop compiled three times, for x86-64-v4 (AVX-512), x86-64-v3 (AVX2: four doubles in one register)
// and any x86-64 (two SSE2 registers per four doubles); the loader picks the best one the CPU supports. The
// core is built without fused multiply-adds (CMakeLists.txt), so the three compute the same bits.
#if SBD_CLOTH_SIMD
#define SBD_CLOTH_CLONES __attribute__((target_clones("arch=x86-64-v4", "arch=x86-64-v3", "default")))
#else
#define SBD_CLOTH_CLONES
#endif
