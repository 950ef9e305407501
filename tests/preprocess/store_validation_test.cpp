// A store whose checksums are valid but whose header and node table disagree (a wrong writer, or
// a deliberate edit) is refused on opening with the node and the field named, before the LOD cut
// or a decoder can trust it: each case rewrites a real store's table or header with fresh
// checksums, so only the consistency checks stand between it and a crash.
#include <gtest/gtest.h>

#include <cstring>
#include <fstream>
#include <functional>
#include <iterator>
#include <limits>

#include "formats/input_error.h"
#include "formats/store_checksum.h"
#include "formats/store_reader.h"
#include "particles_fixture.h"
#include "store_build_fixture.h"

namespace sphstream::test {
namespace {

using formats::NodeRecord;
using formats::StoreHeader;
using Edit = std::function<void(StoreHeader&, std::vector<NodeRecord>&)>;

// Copies the store at `from` to `to` with `edit` applied to its header and node table, every
// checksum and offset recomputed.
void rewrite_store(const std::string& from, const std::string& to, const Edit& edit) {
  std::ifstream in(from, std::ios::binary);
  std::vector<unsigned char> bytes{std::istreambuf_iterator<char>(in), {}};
  formats::Preamble p = formats::decode_preamble(bytes.data(), from);
  StoreHeader h = formats::header_from_json(
      std::string(bytes.begin() + p.header_offset, bytes.begin() + p.table_offset), from);
  std::vector<NodeRecord> nodes;
  for (std::uint64_t i = 0; i < p.node_count; ++i)
    nodes.push_back(formats::decode_node_record(bytes.data() + p.table_offset + i * p.record_size,
                                                p.column_count));
  edit(h, nodes);
  const std::string json = formats::header_to_json(h);
  std::vector<unsigned char> table(nodes.size() * p.record_size);
  for (std::size_t i = 0; i < nodes.size(); ++i)
    formats::encode_node_record(nodes[i], p.column_count, table.data() + i * p.record_size);
  bytes.resize(p.header_offset);
  bytes.insert(bytes.end(), json.begin(), json.end());
  bytes.insert(bytes.end(), table.begin(), table.end());
  p.header_size = json.size();
  p.header_xxh64 = formats::xxh64(json.data(), json.size());
  p.table_offset = p.header_offset + p.header_size;
  p.table_xxh64 = formats::xxh64(table.data(), table.size());
  p.file_size = bytes.size();
  formats::encode_preamble(p, bytes.data());
  std::ofstream(to, std::ios::binary | std::ios::trunc)
      .write(reinterpret_cast<const char*>(bytes.data()), std::streamsize(bytes.size()));
}

class StoreValidation : public ::testing::Test {
 protected:
  void SetUp() override {
    preprocess::PreprocessConfig cfg;
    cfg.tree.leaf_capacity = 200;
    build_from_batch(make_particles({.n = 4000, .seed = 9}), good_, cfg);
    // Unedited, it opens: the checks refuse only what is wrong.
    rewrite_store(good_, dir_.file("same.store"), [](auto&, auto&) {});
    formats::StoreReader same(dir_.file("same.store"));
    nodes_ = same.nodes();
    ASSERT_GT(nodes_.size(), 9u);
    for (std::uint32_t i = 0; i < nodes_.size(); ++i) (nodes_[i].leaf() ? leaf_ : inner_) = i;
  }

  // The message of the refusal of the store `edit` makes, or "" when it opens.
  std::string refusal(const Edit& edit) {
    const std::string bad = dir_.file("bad.store");
    rewrite_store(good_, bad, edit);
    try {
      formats::StoreReader store(bad);
    } catch (const formats::InputError& e) {
      EXPECT_FALSE(formats::verify_store(bad).ok);
      return e.what();
    }
    return "";
  }

  // The store `edit` makes is refused with each of `needles` in the message.
  void expect_refused(const Edit& edit, const std::vector<std::string>& needles) {
    const std::string m = refusal(edit);
    for (const std::string& needle : needles)
      EXPECT_NE(m.find(needle), std::string::npos) << "'" << needle << "' in '" << m << "'";
  }

  ScratchDir dir_;
  std::string good_ = dir_.file("good.store");
  std::vector<NodeRecord> nodes_;
  std::uint32_t leaf_ = 0, inner_ = 0;  // the last leaf and inner node
};

TEST_F(StoreValidation, ChildrenOutOfRangeOrBeforeTheirParent) {
  const std::uint32_t i = inner_, n = std::uint32_t(nodes_.size());
  const std::string node = "node[" + std::to_string(i) + "]: first_child";
  expect_refused([&](auto&, auto& t) { t[i].first_child = n + 5; }, {node});
  expect_refused([&](auto&, auto& t) { t[i].first_child = 0xFFFFFFF0u; }, {node});
  expect_refused([&](auto&, auto& t) { t[i].first_child = i; }, {node});
}

TEST_F(StoreValidation, CountsThatCannotBe) {
  const std::string leaf = "node[" + std::to_string(leaf_) + "]: count";
  expect_refused([&](auto&, auto& t) { t[leaf_].count = ~std::uint64_t(0); }, {leaf});
  expect_refused([&](auto&, auto& t) { t[inner_].subtree_count += 1; }, {"subtree_count"});
  expect_refused([&](auto& h, auto&) { h.particle_count += 1; }, {"particle_count"});
}

TEST_F(StoreValidation, FrameBytesOutsideThePayload) {
  // The size that wrapped read_frame's `offset + size > end` check.
  expect_refused([&](auto&, auto& t) { t[leaf_].columns[1].size = ~std::uint64_t(0); },
                 {"node[" + std::to_string(leaf_) + "]: column SmoothingLength", "outside"});
  expect_refused([&](auto&, auto& t) { t[0].columns[0].raw_size *= 2; },
                 {"node[0]: column position"});
}

TEST_F(StoreValidation, ColumnsDuplicatedOrRenamed) {
  expect_refused([](auto& h, auto&) { h.columns[2].name = h.columns[1].name; },
                 {"header.columns[2]", "duplicate"});
  expect_refused(
      [](auto& h, auto&) {
        for (auto& c : h.columns)
          if (c.name == "Masses") c.name = "Mass";
      },
      {"header.columns", "no Masses"});
}

TEST_F(StoreValidation, ValuesVerifyUsedToPass) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  expect_refused([&](auto&, auto& t) { t[inner_].mass = nan; },
                 {"node[" + std::to_string(inner_) + "]: mass"});
  expect_refused([&](auto&, auto& t) { t[leaf_].scale = -1.0; },
                 {"node[" + std::to_string(leaf_) + "]: scale"});
  expect_refused([&](auto&, auto& t) { t[leaf_].ranges[0].max = inf; },
                 {"node[" + std::to_string(leaf_) + "]: ranges[0]"});
  expect_refused([](auto& h, auto&) { h.kernel = "bogus"; }, {"header.kernel"});
  expect_refused([](auto& h, auto&) { h.total_mass *= 2; }, {"header.total_mass"});
  expect_refused([](auto& h, auto&) { h.root_hi[0] += 1.0; }, {"header.root_bounds"});
  expect_refused([&](auto& h, auto&) { h.box_size = inf; }, {"header.box_size"});
}

}  // namespace
}  // namespace sphstream::test
