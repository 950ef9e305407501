// Building a store from an in-memory particle set for the tests, and reading back every leaf.
#pragma once

#include <string>
#include <vector>

#include "formats/particle_batch.h"
#include "formats/store_reader.h"
#include "preprocess/builder.h"

namespace sphstream::test {

preprocess::PreprocessStats build_from_batch(const formats::ParticleBatch& p,
                                             const std::string& path,
                                             preprocess::PreprocessConfig config = {});

// The original particles under node `node`: the concatenation of its leaves' particles.
formats::ParticleBatch subtree_originals(const formats::StoreReader& store, std::uint32_t node);

}  // namespace sphstream::test
