// The checks a store's header and node table must pass before any node is used: checksums guard
// against bit rot, not against a wrong writer, and a node table that is internally inconsistent
// (a child index out of range, a count of 2^64-1, a renamed column) would otherwise crash the
// LOD cut or the decoders. StoreReader runs them on opening; verify_store adds the checks that
// need the payload decoded.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "formats/store_layout.h"

namespace sphstream::formats {

// Throws InputError naming `path` and the header field: the schema (position first, then
// SmoothingLength and Masses, names unique, scalars of 1 component), the kernel, finite bounds
// (root cube containing the data), box size, particle count and total mass.
void check_store_header(const StoreHeader& h, const std::string& path);

// The first problem of node `i` against the header and the rest of the table, as
// "FIELD: what" ("" when none): links (parent before the node, children in range, after it and
// naming it), levels, counts (count <= subtree count, raw sizes matching the count, children's
// subtree counts summing), finite bounds, ranges, scale, mass and displacement, and every
// frame's byte range inside [kPreambleSize, payload_end).
std::string node_problem(const StoreHeader& h, const std::vector<NodeRecord>& nodes,
                         std::uint32_t i, std::uint64_t payload_end);

// Every node, then the tree as a whole (leaves holding the header's particle count, the root
// mass its total mass, the root cell its root bounds). Throws InputError "PATH: node[I]: ...".
void check_node_table(const StoreHeader& h, const std::vector<NodeRecord>& nodes,
                      std::uint64_t payload_end, const std::string& path);

}  // namespace sphstream::formats
