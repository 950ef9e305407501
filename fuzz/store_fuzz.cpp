// libFuzzer target: a LOD store, opened (preamble, header and node-table checks), every node read
// and a LOD cut taken through the table, as `render` would; then verify_store over it all. A
// store that opens must never crash the cut or the decoders, whatever its table says.
#include "formats/input_error.h"
#include "formats/store_reader.h"
#include "fuzz/fuzz_input.h"
#include "runtime/core/lod_cut.h"

namespace {

using namespace sphstream;

// A camera outside the root cube looking at its centre, and the cut for it (with the store's
// periodic box when it has one, which tests the images path of the cut).
void cut_through(const formats::StoreReader& store) {
  const formats::StoreHeader& h = store.header();
  const glm::dvec3 lo(h.root_lo[0], h.root_lo[1], h.root_lo[2]);
  const glm::dvec3 hi(h.root_hi[0], h.root_hi[1], h.root_hi[2]);
  runtime::Camera cam;
  cam.look_at = 0.5 * (lo + hi);
  cam.eye = cam.look_at + glm::dvec3(0.3, 0.2, 2.0) * glm::length(hi - lo);
  cam.width = cam.height = 64;
  const runtime::ViewTransform view(cam);
  const runtime::PeriodicBox box =
      runtime::locate_periodic_box(h.box_size, glm::dvec3(h.data_lo[0], h.data_lo[1], h.data_lo[2]),
                                   glm::dvec3(h.data_hi[0], h.data_hi[1], h.data_hi[2]));
  for (const double quality : {0.0, 1.0, 100.0})
    runtime::lod_cut(store.nodes(), view, quality, nullptr, box);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const fuzz::ScratchFile file("lod.store", data, size);
  try {
    const formats::StoreReader store(file.path());
    cut_through(store);
    for (std::uint32_t i = 0; i < store.nodes().size() && i < 256; ++i) {
      try {
        store.read_node(i);
      } catch (const formats::InputError& e) {
        fuzz::expect_named(e, file.path());
      }
    }
  } catch (const std::exception& e) {
    fuzz::expect_named(e, file.path());
  }
  const formats::VerifyReport report = formats::verify_store(file.path());
  (void)report;
  return 0;
}
