// Distribution into chunk files and their lifetime.
#include "preprocess/chunk_files.h"

#include <fcntl.h>
#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <stdexcept>

namespace sphstream::preprocess {
namespace fs = std::filesystem;

ChunkDirectory::ChunkDirectory(const std::string& store_path)
    : path_(store_path + ".chunks-" + std::to_string(::getpid())) {
  fs::remove_all(path_);
  fs::create_directories(path_);
}

ChunkDirectory::ChunkDirectory(const ChunkDirectory& parent, std::size_t chunk)
    : path_(parent.path_ + "/sub-" + std::to_string(chunk)) {
  fs::remove_all(path_);
  fs::create_directories(path_);
}

ChunkDirectory::~ChunkDirectory() {
  std::error_code ec;
  fs::remove_all(path_, ec);
}

std::string ChunkDirectory::file(std::size_t chunk) const {
  return path_ + "/chunk-" + std::to_string(chunk) + ".f64";
}

std::string ChunkDirectory::root_file(std::size_t chunk) const {
  return path_ + "/root-" + std::to_string(chunk) + ".f64";
}

int remove_stale_temporaries(const std::string& store_path) {
  const fs::path store(store_path);
  const fs::path dir = store.has_parent_path() ? store.parent_path() : fs::path(".");
  const std::string base = store.filename().string();
  int removed = 0;
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator(dir, ec)) {
    const std::string name = entry.path().filename().string();
    for (const std::string tag : {".chunks-", ".tmp-"}) {
      if (name.rfind(base + tag, 0) != 0) continue;
      const std::string pid = name.substr(base.size() + tag.size());
      if (pid.empty() || pid.find_first_not_of("0123456789") != std::string::npos) continue;
      const long p = std::stol(pid);
      if (p == ::getpid()) continue;
      if (::kill(static_cast<pid_t>(p), 0) == 0 || errno == EPERM) continue;  // still running
      fs::remove_all(entry.path(), ec);
      ++removed;
    }
  }
  return removed;
}

namespace {

void append_file(const std::string& path, const std::vector<double>& rows) {
  std::FILE* f = std::fopen(path.c_str(), "ab");
  if (!f) throw std::runtime_error(path + ": cannot open chunk file: " + std::strerror(errno));
  const std::size_t wrote = std::fwrite(rows.data(), sizeof(double), rows.size(), f);
  const bool ok = wrote == rows.size() && std::fclose(f) == 0;
  if (!ok) throw std::runtime_error(path + ": chunk write failed (disk full?)");
}

}  // namespace

void distribute_pass(formats::SnapshotReader& input, const RootCube& cube,
                     const std::vector<Chunk>& chunks, const ChunkLayout& layout,
                     const ChunkDirectory& dir, const DistributeConfig& config) {
  const std::size_t cols = layout.columns();
  std::vector<std::uint64_t> starts(chunks.size());
  for (std::size_t c = 0; c < chunks.size(); ++c)
    starts[c] = key_begin(chunks[c].level, chunks[c].code);
  const std::size_t rows_per_buffer =
      std::max<std::size_t>(64, config.buffer_bytes / (chunks.size() * cols * sizeof(double)));
  std::vector<std::vector<double>> buffers(chunks.size());
  const std::uint64_t count = input.info().count;
  Progress progress(config.progress, "distribute", count);
  for (std::uint64_t first = 0; first < count; first += config.batch_particles) {
    const std::uint64_t n = std::min<std::uint64_t>(config.batch_particles, count - first);
    const formats::ParticleBatch b = input.read(first, n);
    std::vector<const std::vector<double>*> columns = {&b.x, &b.y, &b.z, &b.h, &b.mass};
    if (layout.density) columns.push_back(&b.density);
    for (const auto& name : layout.fields) columns.push_back(&b.fields.at(name));
    for (std::size_t i = 0; i < b.size(); ++i) {
      const std::uint64_t key = morton_key(cube, b.x[i], b.y[i], b.z[i]);
      const std::size_t c =
          std::upper_bound(starts.begin(), starts.end(), key) - starts.begin() - 1;
      std::vector<double>& buf = buffers[c];
      for (const auto* col : columns) buf.push_back((*col)[i]);
      if (buf.size() >= rows_per_buffer * cols) {
        append_file(dir.file(c), buf);
        buf.clear();
      }
    }
    progress.advance(n);
  }
  for (std::size_t c = 0; c < chunks.size(); ++c)
    if (!buffers[c].empty()) append_file(dir.file(c), buffers[c]);
}

namespace {

std::vector<std::vector<double>*> batch_columns(formats::ParticleBatch& b,
                                                const ChunkLayout& layout) {
  std::vector<std::vector<double>*> columns = {&b.x, &b.y, &b.z, &b.h, &b.mass};
  if (layout.density) columns.push_back(&b.density);
  for (const auto& name : layout.fields) columns.push_back(&b.fields[name]);
  return columns;
}

// Reads `count` rows of columns.size() float64 into the columns (resized), removes the file.
void read_rows(const std::string& path, std::uint64_t count,
               const std::vector<std::vector<double>*>& columns) {
  const std::size_t cols = columns.size();
  for (auto* c : columns) c->resize(count);
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (!f) throw std::runtime_error(path + ": cannot open chunk file: " + std::strerror(errno));
  std::vector<double> rows(std::min<std::uint64_t>(std::max<std::uint64_t>(count, 1), 1 << 14) *
                           cols);
  for (std::uint64_t done = 0; done < count;) {
    const std::size_t want = std::min<std::uint64_t>(count - done, rows.size() / cols);
    if (std::fread(rows.data(), sizeof(double) * cols, want, f) != want) {
      std::fclose(f);
      throw std::runtime_error(path + ": chunk file shorter than its count");
    }
    for (std::size_t i = 0; i < want; ++i)
      for (std::size_t k = 0; k < cols; ++k) (*columns[k])[done + i] = rows[i * cols + k];
    done += want;
  }
  std::fclose(f);
  std::remove(path.c_str());
}

}  // namespace

ChunkFileSource::ChunkFileSource(std::string path, std::uint64_t count, ChunkLayout layout)
    : layout_(std::move(layout)) {
  fd_ = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd_ < 0) throw std::runtime_error(path + ": cannot open chunk file: " + std::strerror(errno));
  info_.files = {std::move(path)};
  info_.format = "chunk";
  info_.count = count;
}

ChunkFileSource::~ChunkFileSource() {
  if (fd_ >= 0) ::close(fd_);
}

formats::ParticleBatch ChunkFileSource::read(std::uint64_t first, std::uint64_t n) {
  const std::size_t cols = layout_.columns();
  std::vector<double> rows(n * cols);
  const std::size_t want = rows.size() * sizeof(double);
  std::size_t got = 0;
  while (got < want) {
    const ssize_t r = ::pread(fd_, reinterpret_cast<char*>(rows.data()) + got, want - got,
                              static_cast<off_t>(first * cols * sizeof(double) + got));
    if (r < 0 && errno == EINTR) continue;
    if (r <= 0) throw std::runtime_error(info_.files[0] + ": chunk file shorter than its count");
    got += static_cast<std::size_t>(r);
  }
  formats::ParticleBatch b;
  const auto columns = batch_columns(b, layout_);
  for (auto* c : columns) c->resize(n);
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t k = 0; k < cols; ++k) (*columns[k])[i] = rows[i * cols + k];
  return b;
}

formats::ParticleBatch read_chunk_file(const std::string& path, std::uint64_t count,
                                       const ChunkLayout& layout) {
  formats::ParticleBatch b;
  read_rows(path, count, batch_columns(b, layout));
  return b;
}

void write_node_particles(const std::string& path, const NodeParticles& np,
                          const ChunkLayout& layout) {
  std::vector<const std::vector<double>*> columns = {&np.p.x, &np.p.y, &np.p.z, &np.p.h,
                                                     &np.p.mass};
  if (layout.density) columns.push_back(&np.p.density);
  for (const auto& name : layout.fields) columns.push_back(&np.p.fields.at(name));
  columns.push_back(&np.spread);
  std::vector<double> rows;
  rows.reserve(np.size() * columns.size());
  for (std::size_t i = 0; i < np.size(); ++i)
    for (const auto* c : columns) rows.push_back((*c)[i]);
  append_file(path, rows);
}

NodeParticles read_node_particles(const std::string& path, std::uint64_t count,
                                  const ChunkLayout& layout) {
  NodeParticles np;
  std::vector<std::vector<double>*> columns = batch_columns(np.p, layout);
  columns.push_back(&np.spread);
  read_rows(path, count, columns);
  return np;
}

}  // namespace sphstream::preprocess
