// MemoryBudget accounting, size parsing and resident-set queries.
#include "preprocess/memory_budget.h"

#include <malloc.h>

#include <cctype>
#include <cmath>
#include <fstream>
#include <stdexcept>

namespace sphstream::preprocess {

MemoryBudget::Grant& MemoryBudget::Grant::operator=(Grant&& o) noexcept {
  if (this != &o) {
    release();
    budget_ = o.budget_;
    bytes_ = o.bytes_;
    o.budget_ = nullptr;
  }
  return *this;
}

void MemoryBudget::Grant::release() {
  if (budget_) budget_->give_back(bytes_);
  budget_ = nullptr;
  bytes_ = 0;
}

void MemoryBudget::Grant::shrink_to(std::uint64_t bytes) {
  if (!budget_ || bytes >= bytes_) return;
  budget_->give_back(bytes_ - bytes);
  bytes_ = bytes;
}

MemoryBudget::Grant MemoryBudget::acquire(std::uint64_t bytes) {
  std::unique_lock lock(mutex_);
  if (bytes > total_) {
    freed_.wait(lock, [&] { return used_ == 0; });
    ++over_;
  } else {
    freed_.wait(lock, [&] { return used_ + bytes <= total_; });
  }
  used_ += bytes;
  if (used_ > peak_) peak_ = used_;
  return Grant(this, bytes);
}

MemoryBudget::Grant MemoryBudget::charge(std::uint64_t bytes) {
  std::lock_guard lock(mutex_);
  used_ += bytes;
  if (used_ > total_) ++over_;
  if (used_ > peak_) peak_ = used_;
  return Grant(this, bytes);
}

void tune_allocator_for_budget() {
  mallopt(M_MMAP_THRESHOLD, 256 * 1024);
  mallopt(M_TRIM_THRESHOLD, 1024 * 1024);
}

void MemoryBudget::give_back(std::uint64_t bytes) {
  {
    std::lock_guard lock(mutex_);
    used_ -= bytes;
  }
  freed_.notify_all();
}

std::uint64_t MemoryBudget::in_use() const {
  std::lock_guard lock(mutex_);
  return used_;
}
std::uint64_t MemoryBudget::peak() const {
  std::lock_guard lock(mutex_);
  return peak_;
}
std::uint64_t MemoryBudget::overcommitted() const {
  std::lock_guard lock(mutex_);
  return over_;
}

std::uint64_t parse_size(const std::string& text) {
  std::size_t used = 0;
  double value = 0;
  try {
    value = std::stod(text, &used);
  } catch (const std::exception&) {
    throw std::invalid_argument("not a size: '" + text + "' (use e.g. 512M or 2G)");
  }
  std::string unit = text.substr(used);
  if (unit.size() == 2 && (unit[1] == 'B' || unit[1] == 'b')) unit.pop_back();
  double scale = 1;
  if (unit.size() == 1) {
    switch (std::toupper(static_cast<unsigned char>(unit[0]))) {
      case 'K':
        scale = 1024.0;
        break;
      case 'M':
        scale = 1024.0 * 1024;
        break;
      case 'G':
        scale = 1024.0 * 1024 * 1024;
        break;
      case 'T':
        scale = 1024.0 * 1024 * 1024 * 1024;
        break;
      case 'B':
        break;
      default:
        throw std::invalid_argument("unknown size unit in '" + text + "'");
    }
  } else if (!unit.empty()) {
    throw std::invalid_argument("unknown size unit in '" + text + "'");
  }
  if (!(value > 0) || !std::isfinite(value))
    throw std::invalid_argument("size must be positive: '" + text + "'");
  // Converting a double at or above 2^64 to uint64 is undefined behaviour (it came out as 0).
  if (!(value * scale < 18446744073709551616.0))
    throw std::invalid_argument("size too large: '" + text + "'");
  return static_cast<std::uint64_t>(value * scale);
}

namespace {
std::uint64_t status_kb(const std::string& key) {
  std::ifstream in("/proc/self/status");
  std::string line;
  while (std::getline(in, line))
    if (line.rfind(key + ":", 0) == 0) return std::stoull(line.substr(key.size() + 1)) * 1024;
  return 0;
}
}  // namespace

std::uint64_t peak_rss_bytes() { return status_kb("VmHWM"); }
std::uint64_t current_rss_bytes() { return status_kb("VmRSS"); }

}  // namespace sphstream::preprocess
