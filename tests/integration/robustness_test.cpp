// What the program refuses, end to end, and what it leaves behind: no command writes over its own
// inputs (by file identity) or over a file of another kind without --force; every numeric option
// is checked and refused by name; a header's BoxSize must be finite; a render's outputs are all
// written or none.
#include <gtest/gtest.h>
#include <hdf5.h>
#include <unistd.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>

#include "integration/cli_fixture.h"

namespace sphstream::test {
namespace {

namespace fs = std::filesystem;

std::string bytes_of(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), {}};
}

// small_scene(64) (cli_fixture.h) written to dir/name.
std::string small_snapshot(const TempDir& dir, const std::string& name = "snap.hdf5") {
  const std::string file = dir.file(name);
  write_gadget_hdf5(file, 64, small_scene(64));
  return file;
}

std::string quoted(const std::string& s) { return "'" + s + "'"; }

TEST(NoOverwrite, RenderRefusesItsOwnInputAsOutput) {
  TempDir dir;
  const std::string snap = small_snapshot(dir);
  const std::string before = bytes_of(snap);
  const CommandResult r =
      run_sphstream("render " + quoted(snap) + " -o " + quoted(snap) + " --width 16 --height 16");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("-o " + snap), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("is the input"), std::string::npos) << r.err;
  EXPECT_EQ(bytes_of(snap), before);
  EXPECT_EQ(dir.entries().size(), 1u);
}

TEST(NoOverwrite, SameFileUnderAnotherNameIsCaught) {
  TempDir dir;
  const std::string snap = small_snapshot(dir);
  const std::string before = bytes_of(snap);
  fs::create_hard_link(snap, dir.file("hard.png"));
  fs::create_symlink(snap, dir.file("soft.npy"));
  // --force replaces files of another kind, never an input.
  for (const std::string& args : {"-o " + quoted(dir.file("hard.png")) + " --force",
                                  "--raw " + quoted(dir.file("soft.npy")) + " --force",
                                  "--stats " + quoted(dir.file("./snap.hdf5"))}) {
    const CommandResult r = run_sphstream("render " + quoted(snap) + " " + args);
    EXPECT_NE(r.exit_code, 0) << args;
    EXPECT_NE(r.err.find("is the input"), std::string::npos) << args << ": " << r.err;
  }
  EXPECT_EQ(bytes_of(snap), before);
}

TEST(NoOverwrite, PreprocessRefusesItsInputAsTheStore) {
  TempDir dir;
  const std::string snap = small_snapshot(dir);
  const std::string before = bytes_of(snap);
  const CommandResult r = run_sphstream("preprocess " + quoted(snap) + " -o " + quoted(snap));
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("is the input"), std::string::npos) << r.err;
  EXPECT_EQ(bytes_of(snap), before);
}

TEST(NoOverwrite, AFileOfAnotherKindNeedsForce) {
  TempDir dir;
  const std::string snap = small_snapshot(dir);
  const std::string notes = dir.file("notes.png");
  { std::ofstream(notes) << "my notes, not an image\n"; }
  const std::string render =
      "render " + quoted(snap) + " --width 16 --height 16 -o " + quoted(notes);
  const CommandResult refused = run_sphstream(render);
  EXPECT_NE(refused.exit_code, 0);
  EXPECT_NE(refused.err.find("not a PNG image"), std::string::npos) << refused.err;
  EXPECT_EQ(bytes_of(notes), "my notes, not an image\n");
  // An earlier image of the same kind is replaced without asking; another kind with --force.
  ASSERT_EQ(run_sphstream(render + " --force").exit_code, 0);
  EXPECT_EQ(bytes_of(notes).substr(1, 3), "PNG");
  EXPECT_EQ(run_sphstream(render).exit_code, 0);
  // Two outputs may not name one file.
  const CommandResult twice = run_sphstream(render + " --stats " + quoted(notes));
  EXPECT_NE(twice.exit_code, 0);
  EXPECT_NE(twice.err.find("two outputs"), std::string::npos) << twice.err;
}

TEST(AllOutputsOrNone, AFailedStatsWriteLeavesNoImage) {
  TempDir dir;
  const std::string snap = small_snapshot(dir);
  const std::string png = dir.file("out.png"), npy = dir.file("out.npy");
  const CommandResult r = run_sphstream("render " + quoted(snap) + " --width 16 --height 16 -o " +
                                        quoted(png) + " --raw " + quoted(npy) + " --stats " +
                                        quoted(dir.file("missing/dir/stats.json")));
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("stats.json"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(png));
  EXPECT_FALSE(fs::exists(npy));
  EXPECT_EQ(dir.entries().size(), 1u) << "a temporary was left behind";
}

// Each bad value is refused at parsing with the option named; nothing is written.
TEST(NumericOptions, NanInfAndOutOfRangeAreRefusedByName) {
  TempDir dir;
  const std::string snap = small_snapshot(dir);
  const std::string png = dir.file("out.png");
  const std::vector<std::pair<std::string, std::string>> cases = {{"--min-h-cells", "nan"},
                                                                  {"--quality", "nan"},
                                                                  {"--quality", "-1"},
                                                                  {"--near", "-1"},
                                                                  {"--near", "nan"},
                                                                  {"--far", "inf"},
                                                                  {"--absorption", "-1"},
                                                                  {"--emission", "nan"},
                                                                  {"--eye", "nan,0,1"},
                                                                  {"--look-at", "0,inf,0"},
                                                                  {"--up", "0,nan,0"},
                                                                  {"--fov", "0"},
                                                                  {"--fov", "180"},
                                                                  {"--iso-opacity", "2"},
                                                                  {"--min-transmittance", "nan"},
                                                                  {"--range", "0,inf"},
                                                                  {"--splat-max-radius", "-3"},
                                                                  {"--grid-cell", "0"},
                                                                  {"--resample-max-radius", "nan"},
                                                                  {"--memory", "1e30G"},
                                                                  {"--memory", "nan"},
                                                                  {"--memory", "100000T"}};
  for (const auto& [option, value] : cases) {
    const CommandResult r = run_sphstream("render " + quoted(snap) + " -o " + quoted(png) + " " +
                                          option + " " + value + " --width 16 --height 16");
    EXPECT_NE(r.exit_code, 0) << option << " " << value;
    EXPECT_NE(r.err.find(option), std::string::npos) << option << " " << value << ": " << r.err;
    EXPECT_FALSE(fs::exists(png)) << option << " " << value;
  }
}

TEST(NumericOptions, MemoryAboveTheRamIsRefused) {
  TempDir dir;
  const std::string snap = small_snapshot(dir);
  const double ram = double(::sysconf(_SC_PHYS_PAGES)) * double(::sysconf(_SC_PAGE_SIZE));
  const std::string twice_ram = std::to_string(std::uint64_t(2 * ram / 1048576.0)) + "M";
  const CommandResult r = run_sphstream("render " + quoted(snap) + " --memory " + twice_ram);
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("--memory " + twice_ram + ": more than"), std::string::npos) << r.err;
  const CommandResult p = run_sphstream("preprocess " + quoted(snap) + " -o " +
                                        quoted(dir.file("s.store")) + " --memory " + twice_ram);
  EXPECT_NE(p.exit_code, 0);
  EXPECT_NE(p.err.find("--memory"), std::string::npos) << p.err;
  EXPECT_FALSE(fs::exists(dir.file("s.store")));
}

void set_box_size(const std::string& file, double value) {
  const hid_t f = H5Fopen(file.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
  ASSERT_GE(f, 0);
  ASSERT_GE(H5Adelete_by_name(f, "Header", "BoxSize", H5P_DEFAULT), 0);
  const hid_t space = H5Screate(H5S_SCALAR);
  const hid_t a = H5Acreate_by_name(f, "Header", "BoxSize", H5T_NATIVE_DOUBLE, space, H5P_DEFAULT,
                                    H5P_DEFAULT, H5P_DEFAULT);
  ASSERT_GE(a, 0);
  ASSERT_GE(H5Awrite(a, H5T_NATIVE_DOUBLE, &value), 0);
  H5Aclose(a);
  H5Sclose(space);
  ASSERT_GE(H5Fclose(f), 0);
}

TEST(HeaderValues, BoxSizeInfOrNanIsRefused) {
  for (const double box :
       {std::numeric_limits<double>::infinity(), std::numeric_limits<double>::quiet_NaN(), -1.0}) {
    TempDir dir;
    const std::string snap = small_snapshot(dir);
    set_box_size(snap, box);
    const std::string store = dir.file("s.store");
    const CommandResult p = run_sphstream("preprocess " + quoted(snap) + " -o " + quoted(store));
    EXPECT_NE(p.exit_code, 0) << box;
    EXPECT_NE(p.err.find(snap + ": Header/BoxSize"), std::string::npos) << p.err;
    EXPECT_FALSE(fs::exists(store));
    const CommandResult r = run_sphstream("render " + quoted(snap) + " -o " +
                                          quoted(dir.file("o.png")) + " --width 16 --height 16");
    EXPECT_NE(r.exit_code, 0) << box;
    EXPECT_NE(r.err.find("Header/BoxSize"), std::string::npos) << r.err;
  }
}

// Overwrites the 6-entry unsigned header attribute `name` with counts {gas, 0, 0, 0, 0, 0}.
void set_gas_count(const std::string& file, const char* name, unsigned gas) {
  const hid_t f = H5Fopen(file.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
  ASSERT_GE(f, 0);
  ASSERT_GE(H5Adelete_by_name(f, "Header", name, H5P_DEFAULT), 0);
  const hsize_t six = 6;
  const hid_t space = H5Screate_simple(1, &six, nullptr);
  const hid_t a = H5Acreate_by_name(f, "Header", name, H5T_NATIVE_UINT, space, H5P_DEFAULT,
                                    H5P_DEFAULT, H5P_DEFAULT);
  ASSERT_GE(a, 0);
  const unsigned counts[6] = {gas, 0, 0, 0, 0, 0};
  ASSERT_GE(H5Awrite(a, H5T_NATIVE_UINT, counts), 0);
  H5Aclose(a);
  H5Sclose(space);
  ASSERT_GE(H5Fclose(f), 0);
}

// A small HDF5 file whose header declares 2^30 gas particles (its datasets hold 64) gave
// `error: std::bad_alloc` without the file's name; a coordinate of −1.6e308 gave `camera: up is
// parallel to the viewing direction` without it. Both are refused in one line naming the file.
TEST(ErrorsNameTheFile, DeclaredCountPastTheDatasetsAndAHugeCoordinate) {
  TempDir dir;
  const std::string counted = small_snapshot(dir, "counted.hdf5");
  set_gas_count(counted, "NumPart_ThisFile", 1u << 30);
  set_gas_count(counted, "NumPart_Total", 1u << 30);
  auto d = small_scene(64);
  d["Coordinates"][3 * 5] = -1.6e308;
  const std::string huge = dir.file("huge_x.hdf5");
  write_gadget_hdf5(huge, 64, d);
  for (const std::string& snap : {counted, huge}) {
    const std::string png = dir.file("o.png");
    const CommandResult r =
        run_sphstream("render " + quoted(snap) + " -o " + quoted(png) + " --width 16 --height 16");
    EXPECT_EQ(r.exit_code, 1) << snap;
    EXPECT_EQ(r.err.find(snap), r.err.find("sphstream: error: ") + 18) << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    EXPECT_EQ(r.err.find("bad_alloc"), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(png));
  }
}

// Every float of the .npy image (header skipped) is finite.
bool all_finite(const std::string& npy) {
  const std::string b = bytes_of(npy);
  const std::size_t header = 10 + (unsigned char)b[8] + 256 * (unsigned char)b[9];
  for (std::size_t o = header; o + 4 <= b.size(); o += 4) {
    float v;
    std::memcpy(&v, b.data() + o, 4);
    if (!std::isfinite(v)) return false;
  }
  return true;
}

// A finite but huge smoothing length (1e39: past float32) made the GL image 35 % NaN with exit
// 0. Now every image written is finite, or the render is refused naming the input, the field and
// the particle.
TEST(NoNonFiniteImage, HugeSmoothingLength) {
  TempDir dir;
  const std::string snap = dir.file("huge_h.hdf5");
  const std::size_t n = 64;
  std::map<std::string, std::vector<double>> d;
  for (std::size_t i = 0; i < n; ++i)
    d["Coordinates"].insert(d["Coordinates"].end(), {0.01 * double(i), 0.0, 0.0});
  d["SmoothingLength"].assign(n, 0.1);
  d["SmoothingLength"][7] = 1e39;
  d["Masses"].assign(n, 1.0 / double(n));
  d["Density"].assign(n, 1.0);
  write_gadget_hdf5(snap, n, d);
  for (const char* backend : {"gl", "cpu", "reference"}) {
    const std::string npy = dir.file(std::string(backend) + ".npy");
    const CommandResult r = run_sphstream("render " + quoted(snap) + " --raw " + quoted(npy) +
                                          " --width 32 --height 32 --backend " + backend);
    if (r.exit_code == 0) {
      EXPECT_TRUE(all_finite(npy)) << backend;
    } else {
      EXPECT_NE(r.err.find(snap), std::string::npos) << backend << ": " << r.err;
      // h = H/2 = 5e38 of particle 7, past float: named as the value that overflowed.
      EXPECT_NE(r.err.find("SmoothingLength (h)[7] = 5e+38"), std::string::npos)
          << backend << ": " << r.err;
      EXPECT_FALSE(fs::exists(npy)) << backend;
    }
  }
}

// Six bytes overwritten inside a block of a real GADGET binary file (the mutation that gave 1444
// of 4096 pixels NaN with exit 0), at several places: the render is either refused naming the
// file, or its image is finite.
TEST(NoNonFiniteImage, MutatedGadgetFile) {
  TempDir dir;
  const std::string original =
      bytes_of(std::string(SPHSTREAM_SHARED_DATA) + "/phantom-sedov-t0.1.gadget");
  for (const std::size_t offset : {300000, 700000, 1200000, 1900000, 2600000, 3400000}) {
    std::string bytes = original;
    for (std::size_t k = 0; k < 6; ++k) bytes[offset + k] = char(0x7f);
    const std::string snap = dir.file("mutated.gadget"), npy = dir.file("m.npy");
    std::ofstream(snap, std::ios::binary | std::ios::trunc)
        .write(bytes.data(), std::streamsize(bytes.size()));
    const CommandResult r = run_sphstream("render " + quoted(snap) + " --raw " + quoted(npy) +
                                          " --width 64 --height 64");
    if (r.exit_code == 0) {
      EXPECT_TRUE(all_finite(npy)) << "offset " << offset;
    } else {
      EXPECT_NE(r.err.find(snap), std::string::npos) << offset << ": " << r.err;
      EXPECT_FALSE(fs::exists(npy)) << offset;
    }
    fs::remove(npy);
  }
}

// A mutated GADGET HDF5 file from the fuzz campaign (tests/regression/) whose corrupt local heap
// makes libhdf5 1.10 allocate 278 GB, fail, and memcpy from NULL: the program died of SIGSEGV
// inside the library. Now the crash guard (formats/hdf5_util.h) names the file and exits 1, and
// an earlier output at the path is left as it was. Sanitizer builds leave the report to ASan.
TEST(LibraryCrash, CorruptLocalHeapNamesTheFile) {
  TempDir dir;
  const std::string snap = std::string(SPHSTREAM_SHARED_DATA) +
                           "/../regression/hdf5_corrupt_local_heap.hdf5",
                    png = dir.file("out.png");
  std::ofstream(png) << "earlier";
  const CommandResult r = run_sphstream("render " + quoted(snap) + " -o " + quoted(png) +
                                        " --width 16 --height 16 --force");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_EQ(bytes_of(png), "earlier");
#ifndef SPHSTREAM_SANITIZED
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_NE(r.err.find(snap + ": libhdf5 crashed reading it"), std::string::npos) << r.err;
#endif
}

}  // namespace
}  // namespace sphstream::test
