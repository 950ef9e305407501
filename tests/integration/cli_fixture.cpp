#include "integration/cli_fixture.h"

#include <hdf5.h>
#include <sys/wait.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <stdexcept>

namespace sphstream::test {

namespace fs = std::filesystem;

static std::string slurp(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

CommandResult run_sphstream(const std::string& args) {
  TempDir tmp;
  const std::string cmd = std::string(SPHSTREAM_BINARY) + " " + args + " >" + tmp.file("out") +
                          " 2>" + tmp.file("err") + " </dev/null";
  const int status = std::system(cmd.c_str());
  CommandResult r;
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.out = slurp(tmp.file("out"));
  r.err = slurp(tmp.file("err"));
  return r;
}

TempDir::TempDir() {
  std::random_device rd;
  path_ = (fs::temp_directory_path() / ("sphstream-test-" + std::to_string(rd()))).string();
  fs::create_directories(path_);
}

TempDir::~TempDir() {
  std::error_code ec;
  fs::remove_all(path_, ec);
}

std::vector<std::string> TempDir::entries() const {
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(path_)) names.push_back(e.path().filename());
  return names;
}

namespace {

void write_attr(hid_t group, const char* name, hid_t type, std::size_t n, const void* data) {
  const hsize_t dims = n;
  const hid_t space = H5Screate_simple(1, &dims, nullptr);
  const hid_t attr = H5Acreate2(group, name, type, space, H5P_DEFAULT, H5P_DEFAULT);
  H5Awrite(attr, type, data);
  H5Aclose(attr);
  H5Sclose(space);
}

}  // namespace

void write_gadget_hdf5(const std::string& path, std::size_t n,
                       const std::map<std::string, std::vector<double>>& datasets,
                       double mass_table0) {
  const hid_t file = H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  if (file < 0) throw std::runtime_error("cannot create " + path);
  const hid_t header = H5Gcreate2(file, "Header", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  std::array<unsigned, 6> counts{unsigned(n), 0, 0, 0, 0, 0}, high{};
  std::array<double, 6> masses{mass_table0, 0, 0, 0, 0, 0};
  const int files = 1;
  const double zero = 0.0;
  write_attr(header, "NumPart_ThisFile", H5T_NATIVE_UINT, 6, counts.data());
  write_attr(header, "NumPart_Total", H5T_NATIVE_UINT, 6, counts.data());
  write_attr(header, "NumPart_Total_HighWord", H5T_NATIVE_UINT, 6, high.data());
  write_attr(header, "MassTable", H5T_NATIVE_DOUBLE, 6, masses.data());
  write_attr(header, "NumFilesPerSnapshot", H5T_NATIVE_INT, 1, &files);
  write_attr(header, "BoxSize", H5T_NATIVE_DOUBLE, 1, &zero);
  write_attr(header, "Time", H5T_NATIVE_DOUBLE, 1, &zero);
  write_attr(header, "Redshift", H5T_NATIVE_DOUBLE, 1, &zero);
  H5Gclose(header);
  const hid_t gas = H5Gcreate2(file, "PartType0", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  for (const auto& [name, values] : datasets) {
    const bool vec = values.size() == 3 * n && n > 0;
    const hsize_t dims[2] = {n, 3};
    const hid_t space = H5Screate_simple(vec ? 2 : 1, dims, nullptr);
    const hid_t ds = H5Dcreate2(gas, name.c_str(), H5T_NATIVE_DOUBLE, space, H5P_DEFAULT,
                                H5P_DEFAULT, H5P_DEFAULT);
    H5Dwrite(ds, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, values.data());
    H5Dclose(ds);
    H5Sclose(space);
  }
  H5Gclose(gas);
  H5Fclose(file);
}

std::map<std::string, std::vector<double>> small_scene(std::size_t n) {
  std::map<std::string, std::vector<double>> d;
  auto& pos = d["Coordinates"];
  for (std::size_t i = 0; i < n; ++i) {
    pos.push_back(0.01 * double(i));
    pos.push_back(0.02 * std::sin(double(i)));
    pos.push_back(0.0);
  }
  d["SmoothingLength"].assign(n, 0.1);
  d["Masses"].assign(n, 1.0 / double(n));
  d["Density"].assign(n, 1.0);
  return d;
}

}  // namespace sphstream::test
