// Function multiversioning for the hot loops of the cpu backend and of the column preparation
// (column_splats.cpp, shared with GL): the hot function is compiled once more for AVX2 + FMA
// (x86-64-v3) and chosen at run time; the loops it calls are forced inline so that each version
// holds its own vector code (a dispatch per row costs more than the row).
#pragma once

#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__)
#define SPHSTREAM_VECTOR_CLONES __attribute__((target_clones("arch=x86-64-v3", "default")))
#define SPHSTREAM_INLINE inline __attribute__((always_inline))
// A lambda inside a cloned function is a function of its own, compiled for the default target
// unless it is inlined into each clone.
#define SPHSTREAM_INLINE_LAMBDA __attribute__((always_inline))
#else
#define SPHSTREAM_INLINE_LAMBDA
#define SPHSTREAM_VECTOR_CLONES
#define SPHSTREAM_INLINE inline
#endif
