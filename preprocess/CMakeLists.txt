# preprocess: out-of-core conversion of snapshots into the chunked, compressed LOD store, as its
# passes (count, distribute, build, merge, write). Depends on formats only.
sphstream_library(sphstream_preprocess PUBLIC sphstream_formats TBB::tbb)
