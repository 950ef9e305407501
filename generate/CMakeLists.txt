# generate: synthetic SPH scenes with analytic answers (Plummer sphere, stiff two-cluster scene,
# dam-break water column).
sphstream_library(sphstream_generate PUBLIC sphstream_formats sphstream_core TBB::tbb)
