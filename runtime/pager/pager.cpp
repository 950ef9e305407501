#include "runtime/pager/pager.h"

#include <oneapi/tbb/parallel_for.h>

#include <algorithm>
#include <chrono>
#include <unordered_set>

#include "formats/input_error.h"

namespace sphstream::runtime {

std::uint64_t FrameNodes::particles() const {
  std::uint64_t n = 0;
  for (const auto& b : batches) n += b ? b->size() : 0;
  return n;
}

Pager::Pager(const formats::StoreReader& store, PagerOptions options)
    : store_(store), options_(std::move(options)), cache_(options_.cache_bytes) {
  // Pin whole levels from the root down while they fit resident_bytes (the node table is
  // breadth-first, so a level is a contiguous range); the root always. Bytes are estimated
  // from the counts: 8 bytes per value, position counting three.
  const auto& nodes = store_.nodes();
  if (nodes.empty()) return;
  const std::size_t columns =
      options_.columns.empty() ? store_.header().columns.size() : options_.columns.size();
  const std::uint64_t per_particle = 8 * (columns + 2);
  std::size_t end = 0;
  std::uint64_t bytes = 0;
  while (end < nodes.size()) {
    std::size_t level_end = end;
    std::uint64_t level_bytes = 0;
    while (level_end < nodes.size() && nodes[level_end].level == nodes[end].level)
      level_bytes += nodes[level_end++].count * per_particle;
    if (end > 0 && bytes + level_bytes > options_.resident_bytes) break;
    bytes += level_bytes;
    end = level_end;
  }
  std::vector<NodeBatch> batches(end);
  tbb::parallel_for(std::size_t{0}, end, [&](std::size_t i) {
    batches[i] = std::make_shared<const formats::ParticleBatch>(
        store_.read_node(std::uint32_t(i), options_.columns));
  });
  for (std::size_t i = 0; i < end; ++i) {
    stats_.resident_bytes_used += batch_bytes(*batches[i]);
    pinned_.emplace(std::uint32_t(i), std::move(batches[i]));
  }
  stats_.resident_nodes = end;
}

Pager::~Pager() { loads_.wait(); }

NodeBatch Pager::resident(std::uint32_t node) {
  if (auto it = pinned_.find(node); it != pinned_.end()) return it->second;
  return cache_.find(node);
}

void Pager::start_load(std::uint32_t node) {
  in_flight_.insert(node);
  loads_.run([this, node] {
    NodeBatch batch;
    try {
      batch =
          std::make_shared<const formats::ParticleBatch>(store_.read_node(node, options_.columns));
    } catch (...) {  // left for acquire() to read again and report
    }
    finish_load(node, std::move(batch));
  });
}

void Pager::finish_load(std::uint32_t node, NodeBatch batch) {
  // The cache has it now; a failed load is retried, and reported, by acquire().
  std::lock_guard lock(mutex_);
  in_flight_.erase(node);
  if (!batch) return;
  ++stats_.nodes_read;
  stats_.bytes_decoded += batch_bytes(*batch);
  stats_.evictions += cache_.insert(node, std::move(batch));
}

void Pager::request(std::span<const std::uint32_t> nodes) {
  std::lock_guard lock(mutex_);
  for (std::uint32_t n : nodes) {
    if (pinned_.count(n) || cache_.contains(n) || in_flight_.count(n)) continue;
    start_load(n);
  }
}

FrameNodes Pager::acquire(std::span<const std::uint32_t> cut) {
  FrameNodes f;
  f.nodes.assign(cut.begin(), cut.end());
  f.batches.resize(cut.size());
  const auto t0 = std::chrono::steady_clock::now();
  std::vector<std::size_t> missing;
  bool prefetched = false;
  {
    std::lock_guard lock(mutex_);
    for (std::size_t k = 0; k < cut.size(); ++k) {
      if ((f.batches[k] = resident(cut[k]))) {
        ++f.hits;
        continue;
      }
      prefetched |= in_flight_.count(cut[k]) != 0;
      missing.push_back(k);
    }
  }
  // Prefetches of these nodes land in the cache: wait for them (the waiting thread runs queued
  // loads itself, so this also completes where TBB has no worker threads), lock released.
  if (prefetched) {
    loads_.wait();
    std::lock_guard lock(mutex_);
    std::erase_if(missing, [&](std::size_t k) {
      f.batches[k] = resident(cut[k]);
      f.loaded += f.batches[k] != nullptr;
      return f.batches[k] != nullptr;
    });
  }
  // The rest (never requested, evicted, or failed as a prefetch) is read here, in parallel.
  std::vector<std::exception_ptr> errors(missing.size());
  tbb::parallel_for(std::size_t{0}, missing.size(), [&](std::size_t m) {
    try {
      f.batches[missing[m]] = std::make_shared<const formats::ParticleBatch>(
          store_.read_node(cut[missing[m]], options_.columns));
    } catch (...) {
      errors[m] = std::current_exception();
    }
  });
  std::string first_error;
  {
    std::lock_guard lock(mutex_);
    for (std::size_t m = 0; m < missing.size(); ++m) {
      const std::size_t k = missing[m];
      ++f.loaded;
      if (errors[m]) {
        try {
          std::rethrow_exception(errors[m]);
        } catch (const formats::InputError& e) {
          if (first_error.empty()) first_error = e.what();
          f.skipped.push_back(cut[k]);
        }
        continue;
      }
      ++stats_.nodes_read;
      stats_.bytes_decoded += batch_bytes(*f.batches[k]);
      stats_.evictions += cache_.insert(cut[k], f.batches[k]);
    }
  }
  f.wait_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (!first_error.empty() && !options_.skip_bad) throw formats::InputError(first_error);
  // Skipped nodes stay listed with an empty batch, so the frame says what it left out.
  for (auto& b : f.batches)
    if (!b) b = std::make_shared<const formats::ParticleBatch>();
  return f;
}

FrameNodes Pager::acquire_resident(std::span<const std::uint32_t> cut) {
  const auto& nodes = store_.nodes();
  FrameNodes f;
  std::lock_guard lock(mutex_);
  std::vector<std::uint32_t> present;
  std::unordered_set<std::uint32_t> stand_ins;
  for (std::uint32_t n : cut) {
    if (pinned_.count(n) || cache_.contains(n)) {
      ++f.hits;
      present.push_back(n);
      continue;
    }
    ++f.missing;
    if (!in_flight_.count(n)) start_load(n);
    std::uint32_t a = nodes[n].parent;
    while (a != formats::kNoNode && !pinned_.count(a) && !cache_.contains(a)) a = nodes[a].parent;
    if (a != formats::kNoNode) stand_ins.insert(a);  // the root is pinned: always found
  }
  auto under_stand_in = [&](std::uint32_t n) {
    for (std::uint32_t p = nodes[n].parent; p != formats::kNoNode; p = nodes[p].parent)
      if (stand_ins.count(p)) return true;
    return false;
  };
  for (std::uint32_t n : present) {
    if (under_stand_in(n)) {
      ++f.dropped;
      continue;
    }
    f.nodes.push_back(n);
  }
  for (std::uint32_t a : stand_ins) {
    if (under_stand_in(a)) continue;  // nested: the outer stand-in represents it
    f.nodes.push_back(a);
    ++f.stand_ins;
  }
  std::sort(f.nodes.begin(), f.nodes.end());
  f.batches.reserve(f.nodes.size());
  for (std::uint32_t n : f.nodes) f.batches.push_back(resident(n));
  return f;
}

void Pager::wait_idle() { loads_.wait(); }

PagerStats Pager::stats() const {
  std::lock_guard lock(mutex_);
  PagerStats s = stats_;
  s.cache_bytes = cache_.bytes();
  s.cache_nodes = cache_.size();
  return s;
}

}  // namespace sphstream::runtime
