// libFuzzer target: a GADGET binary snapshot (format 1 or 2, either byte order), read whole.
#include "formats/gadget_binary_reader.h"
#include "fuzz/snapshot_fuzz.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace sphstream;
  const fuzz::ScratchFile file("snapshot.gadget", data, size);
  fuzz::read_whole_snapshot(file.path(), [&](const formats::ReadOptions& o) {
    return formats::open_gadget_binary_snapshot({file.path()}, o);
  });
  return 0;
}
