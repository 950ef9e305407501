// See store_build_fixture.h.
#include "store_build_fixture.h"

#include "preprocess/batch_source.h"

namespace sphstream::test {

preprocess::PreprocessStats build_from_batch(const formats::ParticleBatch& p,
                                             const std::string& path,
                                             preprocess::PreprocessConfig config) {
  preprocess::BatchSource source(p);
  config.provenance.created = "2000-01-01T00:00:00Z";  // fixed, so stores compare equal
  return preprocess::build_store(source, path, config);
}

formats::ParticleBatch subtree_originals(const formats::StoreReader& store, std::uint32_t node) {
  const formats::NodeRecord& r = store.nodes()[node];
  if (r.leaf()) return store.read_node(node);
  formats::ParticleBatch out;
  for (int k = 0; k < r.child_count(); ++k) out.append(subtree_originals(store, r.first_child + k));
  return out;
}

}  // namespace sphstream::test
