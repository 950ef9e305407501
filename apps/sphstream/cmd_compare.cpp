// `sphstream compare A.npy B.npy`: error of image A against the reference image B, the figures
// the benchmarks quote (relative L2, max abs, mean abs; per channel set as a whole).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <string>

#include "apps/sphstream/commands.h"
#include "runtime/core/image.h"

namespace sphstream::app {
namespace {

struct CompareOptions {
  std::string a, b;
  bool json = false;
};

void run_compare(const CompareOptions& o) {
  const runtime::Image a = runtime::read_npy(o.a), b = runtime::read_npy(o.b);
  if (a.width != b.width || a.height != b.height || a.channels != b.channels)
    throw std::invalid_argument(o.a + " and " + o.b + " differ in shape");
  const double rel_l2 = runtime::relative_l2(a, b);
  double max_abs = 0.0, sum_abs = 0.0, sum_a = 0.0, sum_b = 0.0;
  for (std::size_t p = 0; p < a.pixels.size(); ++p) {
    const double d = double(a.pixels[p]) - double(b.pixels[p]);
    max_abs = std::max(max_abs, std::fabs(d));
    sum_abs += std::fabs(d);
    sum_a += a.pixels[p];
    sum_b += b.pixels[p];
  }
  const double mean_abs = sum_abs / double(a.pixels.size());
  if (o.json)
    std::printf(
        "{\"rel_l2\": %.9g, \"max_abs\": %.9g, \"mean_abs\": %.9g, \"sum_a\": %.9g, "
        "\"sum_b\": %.9g}\n",
        rel_l2, max_abs, mean_abs, sum_a, sum_b);
  else
    std::printf("rel_l2 %.6g  max_abs %.6g  mean_abs %.6g  sum ratio %.9g\n", rel_l2, max_abs,
                mean_abs, sum_b != 0 ? sum_a / sum_b : 0.0);
}

}  // namespace

void add_compare_command(CLI::App& app) {
  auto o = std::make_shared<CompareOptions>();
  CLI::App* c = app.add_subcommand(
      "compare", "Error of a float32 .npy image against a reference image of the same shape");
  c->add_option("image", o->a, "Image to assess")->required()->check(CLI::ExistingFile);
  c->add_option("reference", o->b, "Reference image")->required()->check(CLI::ExistingFile);
  c->add_flag("--json", o->json, "Print one JSON object");
  c->callback([o] { run_compare(*o); });
}

}  // namespace sphstream::app
