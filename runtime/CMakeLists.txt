# runtime: camera and perspective grid, kernels (core); the double-precision CPU reference
# renderer (reference); the OpenGL 4.5 renderer over EGL (gl). gl and reference both depend on
# core and never on each other.
add_subdirectory(core)
add_subdirectory(reference)
add_subdirectory(gl)
