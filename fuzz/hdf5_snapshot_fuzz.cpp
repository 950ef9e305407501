// libFuzzer target: a GADGET/SWIFT/EAGLE HDF5 snapshot, opened from memory through HDF5's core
// driver (formats::hdf5::MemoryImage), read whole.
#include "formats/hdf5_reader.h"
#include "formats/hdf5_util.h"
#include "fuzz/snapshot_fuzz.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace sphstream;
  const std::string name = "fuzz-input.hdf5";
  const formats::hdf5::MemoryImage image(name, data, size);
  fuzz::read_whole_snapshot(
      name, [&](const formats::ReadOptions& o) { return formats::open_hdf5_snapshot({name}, o); });
  return 0;
}
