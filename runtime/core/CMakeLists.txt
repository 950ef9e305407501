file(GLOB SPHSTREAM_CORE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(sphstream_core STATIC ${SPHSTREAM_CORE_SOURCES})
target_include_directories(sphstream_core PUBLIC ${SPHSTREAM_INCLUDE})
target_link_libraries(sphstream_core PUBLIC sphstream_formats glm::glm nlohmann_json::nlohmann_json
                                            TBB::tbb fmt::fmt PNG::PNG)
# The column preparation's block loops (column_splats.cpp) vectorise only where sqrt need not set
# errno and floating-point code may be if-converted, as runtime/cpu's.
target_compile_options(sphstream_core PRIVATE -fno-math-errno -fno-trapping-math)
# WorldParticles::load_block's AVX2 clone must transform positions as make_view_particles does,
# bit for bit (tests/cpu/world_frame_test.cpp): no fused multiply-adds there.
set_source_files_properties(world_particles.cpp PROPERTIES COMPILE_OPTIONS -ffp-contract=off)
