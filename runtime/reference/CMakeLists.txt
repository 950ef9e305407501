sphstream_library(sphstream_reference PUBLIC sphstream_core TBB::tbb)
