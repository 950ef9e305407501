sphstream_library(sphstream_gl PUBLIC sphstream_core PkgConfig::EPOXY TBB::tbb)
