// Checksums of the LOD store (STORE_FORMAT.md): XXH64, implemented here from Yann Collet's public
// algorithm description (xxhash.com, "XXH64 algorithm"), so the store needs no extra library.
// Every zstd frame, the JSON header, the node table and the preamble carry one (seed 0).
#pragma once

#include <cstddef>
#include <cstdint>

namespace sphstream::formats {

std::uint64_t xxh64(const void* data, std::size_t size, std::uint64_t seed = 0);

}  // namespace sphstream::formats
