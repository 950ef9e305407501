// StoreReader: opens a LOD store (STORE_FORMAT.md), validating the preamble, header and node
// table checksums and the file size, and decodes node payloads by column. read_node() is const
// and uses pread, so a pager may call it from many threads at once.
// verify_store(): every checksum and structural invariant; names the first bad node.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "formats/particle_batch.h"
#include "formats/store_layout.h"

namespace sphstream::formats {

class StoreReader {
 public:
  // Throws InputError naming the file for a foreign file, an unknown version, a truncated file
  // or a corrupt preamble, header or node table.
  explicit StoreReader(const std::string& path);
  ~StoreReader();
  StoreReader(const StoreReader&) = delete;
  StoreReader& operator=(const StoreReader&) = delete;

  const std::string& path() const { return path_; }
  const StoreHeader& header() const { return header_; }
  const Preamble& preamble() const { return preamble_; }
  const std::vector<NodeRecord>& nodes() const { return nodes_; }
  // Index of the column called `name` in header().columns, or -1.
  int column_index(const std::string& name) const;

  // The particles of node `node`, only the named columns ("position", "SmoothingLength",
  // "Masses", "Density", fields; empty = all). Columns not asked for stay empty. Throws
  // InputError "FILE: node[i]: column NAME: ..." when a frame fails its checksum or decoding.
  ParticleBatch read_node(std::uint32_t node, const std::vector<std::string>& columns = {}) const;
  // The compressed frame of one column, checksum verified.
  std::vector<unsigned char> read_frame(std::uint32_t node, std::size_t column) const;

 private:
  std::string path_;
  int fd_ = -1;
  Preamble preamble_;
  StoreHeader header_;
  std::vector<NodeRecord> nodes_;
};

struct VerifyReport {
  bool ok = false;
  std::string message;  // the first problem ("node 12 (level 3): ..."), or a summary when ok
  std::uint64_t nodes_checked = 0, frames_checked = 0, payload_bytes = 0;
};

// Opens the store and checks every frame checksum and decoding, and the tree's invariants
// (links, levels, bounds nesting, counts and masses adding up, scale monotone, ranges).
VerifyReport verify_store(const std::string& path);

}  // namespace sphstream::formats
