file(GLOB SPHSTREAM_CORE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(sphstream_core STATIC ${SPHSTREAM_CORE_SOURCES})
target_include_directories(sphstream_core PUBLIC ${SPHSTREAM_INCLUDE})
target_link_libraries(sphstream_core PUBLIC sphstream_formats glm::glm nlohmann_json::nlohmann_json
                                            TBB::tbb fmt::fmt PNG::PNG)
