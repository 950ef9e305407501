# The Python module (pybind11-dev): _sphstream is built into build/python/sphstream/ beside the
# package's .py files, so that PYTHONPATH=build/python imports it (the tests do); `pip install
# --no-build-isolation .` (setup.py) builds this same target and installs the package. It links
# the static libraries into one shared object, so the whole build is position-independent (top
# CMakeLists.txt).
# The system's Python (/usr/bin/python3, where Debian's numpy and pytest are), not one that a
# version manager put first on PATH.
if(NOT DEFINED Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python3_EXECUTABLE /usr/bin/python3)
endif()
find_package(Python3 COMPONENTS Interpreter Development.Module)
find_package(pybind11 CONFIG QUIET)
if(NOT Python3_FOUND OR NOT pybind11_FOUND)
  message(STATUS "pybind11 or the Python headers not found: no Python module "
                 "(apt-get install pybind11-dev python3-dev)")
  return()
endif()

# NO_EXTRAS: no link-time optimisation of the whole static libraries (slow, and no gain measured).
pybind11_add_module(_sphstream MODULE NO_EXTRAS module.cpp ${SPHSTREAM_ROOT}/apps/sphstream/frame_stats.cpp)
target_include_directories(_sphstream PRIVATE ${SPHSTREAM_ROOT})
target_link_libraries(_sphstream PRIVATE sphstream_runtime sphstream_preprocess
                                         nlohmann_json::nlohmann_json)
set(SPHSTREAM_PYTHON_DIR ${CMAKE_BINARY_DIR}/python/sphstream)
set(SPHSTREAM_PYTHON ${Python3_EXECUTABLE} CACHE INTERNAL "the Python the module is built for")
set_target_properties(_sphstream PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${SPHSTREAM_PYTHON_DIR})
file(MAKE_DIRECTORY ${SPHSTREAM_PYTHON_DIR})
file(GLOB package_files CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/sphstream/*.py)
foreach(f IN LISTS package_files)
  get_filename_component(name ${f} NAME)
  configure_file(${f} ${SPHSTREAM_PYTHON_DIR}/${name} COPYONLY)
endforeach()
