# generate: synthetic SPH scenes with analytic answers (Plummer sphere, stiff two-cluster scene).
sphstream_library(sphstream_generate PUBLIC sphstream_formats sphstream_core TBB::tbb)
