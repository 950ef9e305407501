// StoreWriter: payload frames appended under a lock; header, table and preamble written last so
// that a file cut short anywhere lacks a valid preamble and never opens as a store.
#include "formats/store_writer.h"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <stdexcept>

#include "formats/store_checksum.h"
#include "formats/store_codec.h"

namespace sphstream::formats {
namespace {

void write_all(int fd, const void* data, std::size_t size, std::uint64_t offset,
               const std::string& path) {
  const auto* p = static_cast<const unsigned char*>(data);
  while (size > 0) {
    const ssize_t got = ::pwrite(fd, p, size, static_cast<off_t>(offset));
    if (got < 0) {
      if (errno == EINTR) continue;
      throw std::runtime_error(path + ": write failed: " + std::strerror(errno));
    }
    p += got;
    size -= static_cast<std::size_t>(got);
    offset += static_cast<std::uint64_t>(got);
  }
}

ValueRange range_of(const std::vector<double>& v) {
  const auto [lo, hi] = std::minmax_element(v.begin(), v.end());
  return v.empty() ? ValueRange{} : ValueRange{*lo, *hi};
}

}  // namespace

std::vector<ColumnSchema> schema_for(const ParticleBatch& batch) {
  std::vector<ColumnSchema> s = {{"position", 3, "float64x3", "input length unit"},
                                 {"SmoothingLength", 1, "float", "input length unit"},
                                 {"Masses", 1, "float", "input mass unit"}};
  if (batch.has_density()) s.push_back({"Density", 1, "float", "input density unit"});
  for (const auto& [name, column] : batch.fields) s.push_back({name, 1, "float", "unknown"});
  return s;
}

StoreWriter::StoreWriter(const std::string& path, std::vector<ColumnSchema> columns, int zstd_level,
                         bool lossless)
    : file_(path), columns_(std::move(columns)), level_(zstd_level), lossless_(lossless) {
  if (columns_.empty() || columns_[0].name != "position")
    throw std::invalid_argument(path + ": store schema must start with the position column");
  fd_ = ::open(file_.temp_path().c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd_ < 0)
    throw std::runtime_error(file_.temp_path() + ": cannot create: " + std::strerror(errno));
  const unsigned char zeros[kPreambleSize] = {};
  write_all(fd_, zeros, kPreambleSize, 0, file_.temp_path());
}

StoreWriter::~StoreWriter() {
  if (fd_ >= 0) ::close(fd_);
}

void StoreWriter::append(const std::vector<unsigned char>& bytes, ColumnRef& ref) {
  ref.xxh64 = xxh64(bytes.data(), bytes.size());
  ref.size = bytes.size();
  std::lock_guard lock(mutex_);
  ref.offset = offset_;
  write_all(fd_, bytes.data(), bytes.size(), offset_, file_.temp_path());
  offset_ += bytes.size();
  raw_bytes_ += ref.raw_size;
}

void StoreWriter::write_node(const ParticleBatch& p, NodeRecord& rec) {
  const std::size_t n = p.size();
  rec.count = n;
  rec.columns.assign(columns_.size(), ColumnRef{});
  rec.ranges.assign(columns_.size() + 2, ValueRange{});
  rec.ranges[0] = range_of(p.x);
  rec.ranges[1] = range_of(p.y);
  rec.ranges[2] = range_of(p.z);
  // h_min = 0 makes the position bound unreachable: float64.
  const double h_min = n && !lossless_ ? *std::min_element(p.h.begin(), p.h.end()) : 0.0;
  EncodedFrame pos =
      encode_positions(p.x.data(), p.y.data(), p.z.data(), n, rec.ranges.data(), h_min, level_);
  rec.columns[0].raw_size = pos.raw_size;
  rec.columns[0].encoding = pos.encoding;
  rec.columns[0].bits = pos.bits;
  append(pos.bytes, rec.columns[0]);
  for (std::size_t c = 1; c < columns_.size(); ++c) {
    const std::vector<double>* v = p.column(columns_[c].name);
    if (v == nullptr || v->size() != n)
      throw std::invalid_argument(path() + ": node particles lack column " + columns_[c].name);
    rec.ranges[c + 2] = range_of(*v);
    EncodedFrame f = encode_scalars(v->data(), n, level_, lossless_);
    rec.columns[c].raw_size = f.raw_size;
    rec.columns[c].encoding = f.encoding;
    append(f.bytes, rec.columns[c]);
  }
}

void StoreWriter::finish(StoreHeader header, const std::vector<NodeRecord>& nodes) {
  header.columns = columns_;
  header.node_count = nodes.size();
  const std::string json = header_to_json(header);
  Preamble pre;
  pre.column_count = static_cast<std::uint32_t>(columns_.size());
  pre.record_size = static_cast<std::uint32_t>(node_record_size(columns_.size()));
  pre.header_offset = offset_;
  pre.header_size = json.size();
  pre.header_xxh64 = xxh64(json.data(), json.size());
  write_all(fd_, json.data(), json.size(), pre.header_offset, file_.temp_path());
  std::vector<unsigned char> table(nodes.size() * pre.record_size);
  for (std::size_t i = 0; i < nodes.size(); ++i)
    encode_node_record(nodes[i], columns_.size(), table.data() + i * pre.record_size);
  pre.table_offset = pre.header_offset + pre.header_size;
  pre.table_size = table.size();
  pre.table_xxh64 = xxh64(table.data(), table.size());
  pre.node_count = nodes.size();
  pre.file_size = pre.table_offset + pre.table_size;
  write_all(fd_, table.data(), table.size(), pre.table_offset, file_.temp_path());
  unsigned char bytes[kPreambleSize];
  encode_preamble(pre, bytes);
  write_all(fd_, bytes, kPreambleSize, 0, file_.temp_path());
  if (::close(fd_) != 0)
    throw std::runtime_error(file_.temp_path() + ": close failed: " + std::strerror(errno));
  fd_ = -1;
  file_.commit();
  // Make the rename itself durable.
  std::string dir = path();
  const std::size_t slash = dir.rfind('/');
  dir = slash == std::string::npos ? "." : (slash == 0 ? "/" : dir.substr(0, slash));
  const int dfd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (dfd >= 0) {
    ::fsync(dfd);
    ::close(dfd);
  }
}

}  // namespace sphstream::formats
