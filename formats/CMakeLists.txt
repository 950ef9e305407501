# formats: the on-disk contract. Snapshot readers (GADGET/SWIFT/EAGLE HDF5, GADGET binary 1/2, the
# sphstream raw format), the writers the generator uses, and input validation.
file(GLOB SPHSTREAM_FORMATS_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(sphstream_formats STATIC ${SPHSTREAM_FORMATS_SOURCES})
target_include_directories(sphstream_formats PUBLIC ${SPHSTREAM_INCLUDE})
target_include_directories(sphstream_formats SYSTEM PRIVATE ${HDF5_INCLUDE_DIRS})
target_link_libraries(sphstream_formats PUBLIC fmt::fmt PRIVATE ${HDF5_C_LIBRARIES} TBB::tbb PkgConfig::ZSTD)
target_compile_definitions(sphstream_formats PRIVATE ${HDF5_C_DEFINITIONS})
