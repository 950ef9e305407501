// GADGET binary format 1 writer (little endian, gas only), the layout SPLASH reads with
// `splash -f gadget`:
//   [256-byte header] POS(3) VEL(3) ID MASS U RHO HSML
// each block a Fortran record: int32 byte count, payload, the same int32 again. Float blocks are
// all float32 or all float64 (readers take the element size from the record length); IDs are
// uint32 (uint64 past 2^32 particles). massarr is all zero so the MASS block is explicit. HSML
// is GADGET's support radius 2h. Block sizes are known when a file opens, so append() writes each
// column's slice in place with pwrite (streaming, one file open at a time).
#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <bit>
#include <cerrno>
#include <cstdint>
#include <cstring>
#include <limits>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "formats/multi_file_writer.h"

namespace sphstream::formats {
namespace {

static_assert(std::endian::native == std::endian::little,
              "the GADGET-1 writer assumes a "
              "little-endian host");

// The 256-byte GADGET-1 header (io_header_1 of GADGET-2's allvars.h, in file order).
#pragma pack(push, 4)
struct Header {
  std::int32_t npart[6];
  double massarr[6];
  double time, redshift;
  std::int32_t flag_sfr, flag_feedback;
  std::uint32_t npart_total[6];
  std::int32_t flag_cooling, num_files;
  double box_size, omega0, omega_lambda, hubble_param;
  std::int32_t flag_stellarage, flag_metals;
  std::uint32_t npart_total_high_word[6];
  std::int32_t flag_entropy_instead_u;
  char fill[60];
};
#pragma pack(pop)
static_assert(sizeof(Header) == 256, "GADGET-1 header must be 256 bytes");

enum Block { kPos, kVel, kId, kMass, kU, kRho, kHsml, kBlocks };
constexpr int kComponents[kBlocks] = {3, 3, 1, 1, 1, 1, 1};

class Gadget1Writer final : public MultiFileWriter {
 public:
  Gadget1Writer(const std::string& path, const SnapshotWriteOptions& options)
      : MultiFileWriter(path, options) {
    if (!options.has_density)
      throw std::invalid_argument(path +
                                  ": GADGET-1 needs a RHO block but the batches carry no "
                                  "density");
    for (const auto& f : options.fields)  // the only extra columns GADGET-1 has room for
      if (f == "InternalEnergy" || f == "Velocities") extra_.push_back(f);
    real_size_ = options.double_precision ? 8 : 4;
    id_size_ = options.total_count >= (std::uint64_t{1} << 32) ? 8 : 4;
  }

  ~Gadget1Writer() override {
    if (fd_ >= 0) ::close(fd_);
  }

 private:
  void check_batch(const ParticleBatch& b) override {
    check_batch_columns(b, paths()[0], true, extra_);
  }

  const std::string& temp() const { return current_temp(); }

  void pwrite_all(const void* data, std::size_t bytes, std::uint64_t offset) {
    const char* p = static_cast<const char*>(data);
    while (bytes > 0) {
      const ssize_t n = ::pwrite(fd_, p, bytes, static_cast<off_t>(offset));
      if (n < 0 && errno == EINTR) continue;
      if (n <= 0) throw std::runtime_error(temp() + ": write failed: " + std::strerror(errno));
      p += n;
      bytes -= static_cast<std::size_t>(n);
      offset += static_cast<std::uint64_t>(n);
    }
  }

  void write_record_markers(std::uint64_t payload_offset, std::uint64_t bytes) {
    if (bytes > static_cast<std::uint64_t>(std::numeric_limits<std::int32_t>::max()))
      throw std::invalid_argument(temp() + ": a block of " + std::to_string(bytes) +
                                  " bytes exceeds the int32 record marker; use more files");
    const auto marker = static_cast<std::int32_t>(bytes);
    pwrite_all(&marker, 4, payload_offset - 4);
    pwrite_all(&marker, 4, payload_offset + bytes);
  }

  void begin_file(int) override {
    const SnapshotWriteOptions& o = options();
    const std::uint64_t count = file_count();
    fd_ = ::open(temp().c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (fd_ < 0) throw std::runtime_error(temp() + ": cannot create: " + std::strerror(errno));

    Header h{};
    h.npart[0] = static_cast<std::int32_t>(count);
    h.time = o.time;
    h.redshift = o.redshift;
    h.npart_total[0] = static_cast<std::uint32_t>(o.total_count & 0xffffffffu);
    h.npart_total_high_word[0] = static_cast<std::uint32_t>(o.total_count >> 32);
    h.num_files = o.files;
    h.box_size = o.box_size;
    h.hubble_param = 1.0;
    std::uint64_t offset = 4;
    write_record_markers(offset, sizeof(Header));
    pwrite_all(&h, sizeof(Header), offset);
    offset += sizeof(Header) + 4;
    for (int blk = 0; blk < kBlocks; ++blk) {
      const std::uint64_t elem = blk == kId ? id_size_ : real_size_;
      const std::uint64_t bytes = count * kComponents[blk] * elem;
      block_offset_[blk] = offset + 4;
      write_record_markers(block_offset_[blk], bytes);
      offset += bytes + 8;
    }
  }

  // Particles [first, first + n) of `b` into rows [in_file(), in_file() + n) of every block.
  void write_slice(const ParticleBatch& b, std::size_t first, std::size_t n) override {
    // Columns not promised in options.fields are written as zeros (checked in append()).
    auto listed = [&](const char* name) {
      return std::find(extra_.begin(), extra_.end(), name) != extra_.end();
    };
    auto field = [&](const char* name) { return &b.fields.at(name); };
    const bool v = listed("Velocities");
    const std::vector<double>* vel[3] = {v ? field("Velocities.x") : nullptr,
                                         v ? field("Velocities.y") : nullptr,
                                         v ? field("Velocities.z") : nullptr};
    const std::vector<double>* u = listed("InternalEnergy") ? field("InternalEnergy") : nullptr;
    const std::vector<double>* columns[kBlocks][3] = {{&b.x, &b.y, &b.z},
                                                      {vel[0], vel[1], vel[2]},
                                                      {nullptr},
                                                      {&b.mass},
                                                      {u},
                                                      {&b.density},
                                                      {&b.h}};
    for (int blk = 0; blk < kBlocks; ++blk) {
      const int comps = kComponents[blk];
      const std::uint64_t elem = blk == kId ? id_size_ : real_size_;
      const std::uint64_t offset = block_offset_[blk] + in_file() * comps * elem;
      if (blk == kId) {
        write_ids(n, offset);
        continue;
      }
      const double scale = blk == kHsml ? 2.0 : 1.0;  // GADGET support radius H = 2h
      std::vector<double> v(n * comps, 0.0);
      for (int k = 0; k < comps; ++k) {
        if (columns[blk][k] == nullptr) continue;
        const double* s = columns[blk][k]->data() + first;
        for (std::size_t i = 0; i < n; ++i) v[i * comps + k] = scale * s[i];
      }
      if (real_size_ == 8) {
        pwrite_all(v.data(), v.size() * 8, offset);
      } else {
        std::vector<float> f(v.begin(), v.end());
        pwrite_all(f.data(), f.size() * 4, offset);
      }
    }
  }

  void write_ids(std::size_t n, std::uint64_t offset) {
    if (id_size_ == 8) {
      std::vector<std::uint64_t> ids(n);
      for (std::size_t i = 0; i < n; ++i) ids[i] = written() + i + 1;
      pwrite_all(ids.data(), n * 8, offset);
    } else {
      std::vector<std::uint32_t> ids(n);
      for (std::size_t i = 0; i < n; ++i) ids[i] = static_cast<std::uint32_t>(written() + i + 1);
      pwrite_all(ids.data(), n * 4, offset);
    }
  }

  void end_file() override {
    const int fd = fd_;
    fd_ = -1;
    if (::close(fd) != 0)
      throw std::runtime_error(temp() + ": close failed: " + std::strerror(errno));
  }

  std::vector<std::string> extra_;  // "InternalEnergy" / "Velocities" when promised
  int fd_ = -1;
  std::uint64_t real_size_ = 4, id_size_ = 4;
  std::array<std::uint64_t, kBlocks> block_offset_{};
};

}  // namespace

std::unique_ptr<SnapshotWriter> open_gadget1_writer(const std::string& path,
                                                    const SnapshotWriteOptions& options) {
  return std::make_unique<Gadget1Writer>(path, options);
}

}  // namespace sphstream::formats
