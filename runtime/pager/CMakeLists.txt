# pager: pages the nodes of a LOD store in and out for a sequence of frames (host node cache,
# asynchronous decoding on the TBB pool, resident ancestors as stand-ins). Depends on core.
sphstream_library(sphstream_pager PUBLIC sphstream_core TBB::tbb)
