// libFuzzer target: a sphstream raw snapshot (formats/RAW_FORMAT.md), read whole.
#include "formats/raw_format.h"
#include "fuzz/snapshot_fuzz.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace sphstream;
  const fuzz::ScratchFile file("snapshot.raw", data, size);
  fuzz::read_whole_snapshot(file.path(), [&](const formats::ReadOptions& o) {
    return formats::open_raw_snapshot({file.path()}, o);
  });
  return 0;
}
