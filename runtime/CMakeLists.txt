# runtime: camera and perspective grid, kernels (core); the double-precision CPU reference
# renderer (reference); the float CPU renderer with levels of detail (cpu); the OpenGL 4.5
# renderer over EGL (gl). gl, cpu and reference each depend on core and never on each other. pager
# (the store nodes of a frame sequence) depends on core; stream (the frame pipeline: sources,
# frames, the backend choice) on all of them and on formats.
add_subdirectory(core)
add_subdirectory(reference)
add_subdirectory(cpu)
add_subdirectory(gl)
add_subdirectory(pager)
add_subdirectory(stream)
