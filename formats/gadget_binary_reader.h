// Reader for GADGET binary snapshots, format 1 (SnapFormat 1: bare Fortran records) and format 2
// (each block preceded by an 8-byte record holding a 4-character label such as "POS " and the
// offset to the next label), single- or multi-file.
//
// Byte layout: every record is <uint32 n> <n bytes> <uint32 n>; the endianness is taken from the
// first marker (256 for the header, 8 for a format-2 label, in either byte order). The element size
// of every block is taken from its record length (4- or 8-byte floats, 4- or 8-byte IDs), never
// assumed. Format-1 block order: HEAD POS VEL ID [MASS] then, for gas, U RHO HSML; MASS exists only
// when some type has npart > 0 and massarr == 0, and holds entries for exactly those types.
// HSML is the kernel support radius H (GADGET, SPLASH), so h = HSML/2.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "formats/snapshot_reader.h"

namespace sphstream::formats {

// The GADGET binary snapshot made of `paths` (all parts in order, or only part 0: its siblings
// are found by replacing the ".0" part index). Throws InputError naming the file, the block and
// what was expected on a bad record marker, a truncated file or an inconsistent header.
std::unique_ptr<SnapshotReader> open_gadget_binary_snapshot(const std::vector<std::string>& paths,
                                                            const ReadOptions& options);

}  // namespace sphstream::formats
