// MemoryBudget: the one place preprocess asks for memory. Each pass acquires a Grant for the bytes
// it is about to allocate and releases it (RAII) when done; an acquire that does not fit waits on
// a condition variable until other grants are released (no polling, no globals). The budget is an
// object the caller creates from --memory and passes down.
#pragma once

#include <condition_variable>
#include <cstdint>
#include <mutex>
#include <string>

namespace sphstream::preprocess {

class MemoryBudget {
 public:
  explicit MemoryBudget(std::uint64_t bytes) : total_(bytes) {}
  MemoryBudget(const MemoryBudget&) = delete;
  MemoryBudget& operator=(const MemoryBudget&) = delete;

  class Grant {
   public:
    Grant() = default;
    Grant(Grant&& o) noexcept : budget_(o.budget_), bytes_(o.bytes_) { o.budget_ = nullptr; }
    Grant& operator=(Grant&& o) noexcept;
    ~Grant() { release(); }
    std::uint64_t bytes() const { return bytes_; }
    void release();
    // Keeps only `bytes` (<= bytes()) and hands the rest back: e.g. a chunk's grant shrinks to
    // what its representatives still hold once its tree is built.
    void shrink_to(std::uint64_t bytes);

   private:
    friend class MemoryBudget;
    Grant(MemoryBudget* b, std::uint64_t bytes) : budget_(b), bytes_(bytes) {}
    MemoryBudget* budget_ = nullptr;
    std::uint64_t bytes_ = 0;
  };

  // Blocks until `bytes` are free. A request larger than the whole budget waits until nothing
  // else is granted and is then let through (counted in overcommitted()), so a single oversized
  // chunk slows the build instead of deadlocking it.
  Grant acquire(std::uint64_t bytes);

  // Counts `bytes` at once without waiting, for a phase that runs alone (nothing else would
  // release memory it could wait for); above the total it is counted in overcommitted().
  Grant charge(std::uint64_t bytes);

  std::uint64_t total() const { return total_; }
  std::uint64_t in_use() const;
  std::uint64_t peak() const;           // most bytes granted at once
  std::uint64_t overcommitted() const;  // requests let through above the total

 private:
  void give_back(std::uint64_t bytes);

  const std::uint64_t total_;
  mutable std::mutex mutex_;
  std::condition_variable freed_;
  std::uint64_t used_ = 0, peak_ = 0, over_ = 0;
};

// Makes glibc return freed large blocks to the system at once (a fixed mmap threshold of 256 KiB
// instead of the adaptive one, and trimming), so that resident memory follows the grants. A
// process-wide allocator setting: build_store() applies it.
void tune_allocator_for_budget();

// "512M", "2G", "64k", "1.5G", "1000000" (bytes; K/M/G/T are powers of 1024). Throws
// std::invalid_argument on anything else.
std::uint64_t parse_size(const std::string& text);

// From /proc/self/status: VmHWM (peak resident set) and VmRSS, in bytes; 0 if unavailable.
std::uint64_t peak_rss_bytes();
std::uint64_t current_rss_bytes();

}  // namespace sphstream::preprocess
