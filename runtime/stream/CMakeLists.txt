# The frame pipeline render, fly and view share with the tests and benchmarks: frames of particles
# from a snapshot or a paged LOD store (FrameSource), a frame from particles to image
# (prepare_frame, render_frame), and the backend choice (AutoRenderer).
sphstream_library(sphstream_stream PUBLIC sphstream_core sphstream_pager sphstream_formats
                  sphstream_cpu sphstream_gl sphstream_reference PRIVATE fmt::fmt)
