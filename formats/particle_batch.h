// ParticleBatch: the structure-of-arrays particle set every reader produces and every consumer
// (generator, preprocess, renderers) takes.
//
// Invariants (the SPH conventions of DESIGN.md; a classic source of silent error):
// - Positions are double, in the input's length unit, as stored in the file; they only become
//   float once made camera-relative by the renderer (coordinates offset by 1e9 must survive).
// - `h` is the smoothing length in the DESIGN.md convention: the kernel's support radius is 2h.
//   Readers convert (GADGET's SmoothingLength/HSML is the support radius, so h = HSML/2) and say
//   which conversion they applied in SnapshotInfo::hsml_convention.
// - `mass` is always filled (from a Masses/MASS column or the header's mass table).
// - `density` may be empty when the input has none; consumers that need m/rho check for it.
#pragma once

#include <cstddef>
#include <map>
#include <string>
#include <vector>

namespace sphstream::formats {

struct ParticleBatch {
  std::vector<double> x, y, z;  // position, input length unit
  std::vector<double> h;        // smoothing length; support radius 2h
  std::vector<double> mass;     // input mass unit
  std::vector<double> density;  // input density unit; empty if the input has none
  // Further per-particle scalars by name, e.g. "InternalEnergy". A vector dataset of the input
  // (N,3) is stored as three scalars "Name.x", "Name.y", "Name.z".
  std::map<std::string, std::vector<double>> fields;

  std::size_t size() const { return x.size(); }
  bool has_density() const { return !density.empty(); }

  // Resizes every column (including each named field) to n particles.
  void resize(std::size_t n);
  // Appends all columns of `other`; both batches must carry the same set of columns.
  void append(const ParticleBatch& other);
  // The column called `name`: "Density", "SmoothingLength" (h, as stored here), "Masses" or one
  // of `fields`; nullptr if there is none.
  const std::vector<double>* column(const std::string& name) const;
};

}  // namespace sphstream::formats
