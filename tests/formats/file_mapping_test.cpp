// FileMapping (formats/file_mapping.h): the bytes asked for at any offset; a range past the
// file's end refused naming the file; and a file truncated by another program while mapped
// ends the process with a line naming it, not a bare "Bus error".
#include <gtest/gtest.h>
#include <unistd.h>

#include <csignal>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include "formats/file_mapping.h"
#include "formats/snapshot_fixture.h"

namespace sphstream::formats {
namespace {

std::vector<unsigned char> pattern(std::size_t n) {
  std::vector<unsigned char> bytes(n);
  for (std::size_t i = 0; i < n; ++i) bytes[i] = static_cast<unsigned char>(i * 7 + 3);
  return bytes;
}

TEST(FileMapping, GivesTheBytesAtAnyOffset) {
  test::TempDir dir;
  const std::string path = dir.path("bytes");
  const std::vector<unsigned char> bytes = pattern(3 * 4096 + 100);
  test::write_bytes(path, bytes);
  for (const std::size_t offset :
       {std::size_t(0), std::size_t(1), std::size_t(4095), std::size_t(4097), std::size_t(9000)}) {
    const FileMapping m(path, offset, bytes.size() - offset);
    for (std::size_t i = 0; i < bytes.size() - offset; i += 97)
      ASSERT_EQ(m.data()[i], bytes[offset + i]) << offset << " " << i;
  }
  const std::string msg = test::input_error_message([&] { FileMapping(path, 100, bytes.size()); });
  EXPECT_NE(msg.find(path), std::string::npos) << msg;
  EXPECT_NE(msg.find("truncated"), std::string::npos) << msg;
}

#if defined(__has_feature)
#if __has_feature(address_sanitizer)
#define SPHSTREAM_TEST_ASAN 1
#endif
#endif

TEST(FileMappingDeathTest, AFileTruncatedWhileMappedIsNamed) {
#if defined(SPHSTREAM_TEST_ASAN) || defined(__SANITIZE_ADDRESS__)
  GTEST_SKIP() << "AddressSanitizer takes bus errors itself";
#endif
  GTEST_FLAG_SET(death_test_style, "threadsafe");
  test::TempDir dir;
  const std::string path = dir.path("growing.bin");
  test::write_bytes(path, pattern(4 * 4096));
  EXPECT_EXIT(
      {
        const FileMapping m(path, 0, 4 * 4096);
        std::filesystem::resize_file(path, 4096);  // another program truncates it
        volatile unsigned char sink = m.data()[3 * 4096 + 5];
        (void)sink;
        std::_Exit(0);  // not reached
      },
      testing::ExitedWithCode(1), "growing.bin: the file changed while it was being read");
  // Outside any mapping, a bus error is not ours: the default action, not our message.
  EXPECT_EXIT(
      {
        const FileMapping m(path, 0, 4096);
        ::raise(SIGBUS);
        std::_Exit(0);
      },
      testing::KilledBySignal(SIGBUS), "");
}

}  // namespace
}  // namespace sphstream::formats
