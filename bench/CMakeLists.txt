# Google Benchmark suite: one file per stage; machine-readable output (--benchmark_format=json).
find_package(benchmark REQUIRED)
file(GLOB SPHSTREAM_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_bench.cpp)
if(SPHSTREAM_BENCH_SOURCES)
  add_executable(sphstream_bench ${SPHSTREAM_BENCH_SOURCES})
  target_link_libraries(sphstream_bench PRIVATE sphstream_gl sphstream_reference sphstream_generate
                                                benchmark::benchmark benchmark::benchmark_main)
endif()
