// Reader for HDF5 snapshots in the GADGET / SWIFT / EAGLE layout (/Header attributes,
// /PartType<N>/<Dataset> with one row per particle), single- or multi-file.
//
// Smoothing-length conventions (DESIGN.md: our h has kernel support 2h):
// - GADGET and EAGLE "SmoothingLength" is the support radius H, so h = H/2.
// - SWIFT "SmoothingLengths" is h_SWIFT with support gamma*h_SWIFT, gamma from the
//   /HydroScheme attribute "Kernel gamma" (1.825742, the cubic spline's, when absent), so
//   h = gamma*h_SWIFT/2.
// Masses come from PartType<N>/Masses (EAGLE: Mass) or, when absent, Header/MassTable[N].
// Rows are read by hyperslab, so read(first, n) streams through arbitrarily large files.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "formats/snapshot_reader.h"

namespace sphstream::formats {

// The HDF5 snapshot made of `paths` (all parts in order, or only part 0: its siblings are found
// by replacing the ".0." part index). Checks headers and datasets of every part; throws
// InputError naming the file and dataset on anything missing or inconsistent.
std::unique_ptr<SnapshotReader> open_hdf5_snapshot(const std::vector<std::string>& paths,
                                                   const ReadOptions& options);

}  // namespace sphstream::formats
