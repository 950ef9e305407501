sphstream_library(sphstream_cpu PUBLIC sphstream_core TBB::tbb)
# The inner loops take square roots of non-negative values only; without errno they vectorise.
# They also select between two evaluated branches (a kernel's inner and outer pieces), which
# GCC if-converts only when floating-point traps need not be preserved; nothing here traps.
target_compile_options(sphstream_cpu PRIVATE -fno-math-errno -fno-trapping-math)
