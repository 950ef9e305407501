# libFuzzer targets (clang, -DSPHSTREAM_BUILD_FUZZ=ON; scripts/fuzz.sh builds and runs them with
# seed corpora made from tests/data). Each links the instrumented libraries of this build.
function(sphstream_fuzz_target name)
  add_executable(${name} ${name}.cpp)
  target_link_libraries(${name} PRIVATE ${ARGN})
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
endfunction()

sphstream_fuzz_target(hdf5_snapshot_fuzz sphstream_formats)
sphstream_fuzz_target(gadget_snapshot_fuzz sphstream_formats)
sphstream_fuzz_target(raw_snapshot_fuzz sphstream_formats)
sphstream_fuzz_target(store_fuzz sphstream_formats sphstream_core)
# It registers the input as an in-memory HDF5 image (formats/hdf5_util.h includes hdf5.h).
target_include_directories(hdf5_snapshot_fuzz SYSTEM PRIVATE ${HDF5_INCLUDE_DIRS})
target_link_libraries(hdf5_snapshot_fuzz PRIVATE ${HDF5_C_LIBRARIES})

# The seed corpora (an ordinary program of this build, not a fuzz target).
add_executable(make_seeds make_seeds.cpp)
target_link_libraries(make_seeds PRIVATE sphstream_formats sphstream_preprocess)
