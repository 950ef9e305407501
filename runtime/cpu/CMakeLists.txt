sphstream_library(sphstream_cpu PUBLIC sphstream_core TBB::tbb)
# The inner loops take square roots of non-negative values only; without errno they vectorise.
target_compile_options(sphstream_cpu PRIVATE -fno-math-errno)
