# Google Benchmark suite: one file per stage; machine-readable output (--benchmark_format=json).
find_package(benchmark REQUIRED)
file(GLOB SPHSTREAM_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_bench.cpp
     ${CMAKE_CURRENT_SOURCE_DIR}/bench_scene.cpp)
if(SPHSTREAM_BENCH_SOURCES)
  add_executable(sphstream_bench ${SPHSTREAM_BENCH_SOURCES})
  target_link_libraries(sphstream_bench PRIVATE sphstream_stream sphstream_gl sphstream_reference sphstream_generate
                                                benchmark::benchmark benchmark::benchmark_main)
endif()

add_executable(plummer_error plummer_error.cpp)
target_link_libraries(plummer_error PRIVATE sphstream_generate)
