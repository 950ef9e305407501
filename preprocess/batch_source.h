// BatchSource: a SnapshotReader over particles already in memory, so that build_store() can
// convert a generated or filtered ParticleBatch (tests, the generator) through the same passes.
#pragma once

#include <algorithm>
#include <stdexcept>
#include <utility>

#include "formats/snapshot_reader.h"

namespace sphstream::preprocess {

class BatchSource : public formats::SnapshotReader {
 public:
  explicit BatchSource(formats::ParticleBatch batch, std::string name = "<memory>")
      : batch_(std::move(batch)) {
    info_.files = {std::move(name)};
    info_.format = "memory";
    info_.hsml_convention = "h as given (support radius 2h)";
    info_.count = batch_.size();
    for (const auto& [field, column] : batch_.fields) info_.available_fields.push_back(field);
  }
  const formats::SnapshotInfo& info() const override { return info_; }
  formats::ParticleBatch read(std::uint64_t first, std::uint64_t n) override {
    if (first + n > batch_.size()) throw std::out_of_range("BatchSource::read past the end");
    formats::ParticleBatch out;
    auto cut = [&](const std::vector<double>& src, std::vector<double>& dst) {
      dst.assign(src.begin() + first, src.begin() + first + n);
    };
    cut(batch_.x, out.x);
    cut(batch_.y, out.y);
    cut(batch_.z, out.z);
    cut(batch_.h, out.h);
    cut(batch_.mass, out.mass);
    if (batch_.has_density()) cut(batch_.density, out.density);
    for (const auto& [field, column] : batch_.fields) cut(column, out.fields[field]);
    return out;
  }

 private:
  formats::ParticleBatch batch_;
  formats::SnapshotInfo info_;
};

}  // namespace sphstream::preprocess
