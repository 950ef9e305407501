// GPU resampling (resample_scatter.comp) against the double-precision reference_resample at the
// same discretisation: the numerator and the Shepard denominator at every vertex of a slab.
#include <gtest/gtest.h>

#include <cmath>

#include "gl/gl_fixture.h"
#include "runtime/core/perspective_grid.h"
#include "runtime/reference/reference_renderer.h"

namespace sphstream::test {
namespace {

struct ResampleCase {
  runtime::KernelType kernel;
  bool normalize;
};

class Resample : public ::testing::TestWithParam<ResampleCase> {};

// Float evaluation of W at a vertex: positions are camera-relative floats (relative rounding
// 6e-8 of |x| ≈ z), so r carries an absolute error of ~1e-7·z; h >= κz (widening) bounds the
// relative error of r/h by ~1e-7/κ ≈ 2e-5 at 128 rows, and W's relative error by a few times that
// where |w'/w| is large (the support edge, where W itself is small). The sums add ~1e3 terms in
// float (relative ~1e-6). In L2 over the slab this stays an order below the 1e-4 bound.
TEST_P(Resample, MatchesReferenceInL2) {
  const ResampleCase c = GetParam();
  runtime::RenderSettings s;
  s.mode = runtime::RenderMode::Dvr;
  s.kernel = c.kernel;
  s.field.normalize = c.normalize;
  s.resample_max_radius_cells = 0.0;  // exact resampling (the level of detail: lod_test.cpp)
  auto f = prepare(plummer(20000), make_camera(128, 128), s);
  const runtime::PerspectiveGrid grid(f->view, f->depth.z_near, f->depth.z_far);
  // A slab through the centre of the sphere (the densest part, z ≈ 8) and one at the front.
  for (const double z : {8.0, 5.5}) {
    const int k0 = int(grid.slice_of_depth(z));
    const int k1 = std::min(grid.slices(), k0 + 12);
    const runtime::GridSamples ref = runtime::reference_resample(f->frame(), grid, k0, k1);
    const runtime::GridSamples gpu = gl_renderer().resample(f->frame(), grid, k0, k1);
    ASSERT_EQ(gpu.numerator.size(), ref.numerator.size());
    const double e_num = rel_l2(gpu.numerator, ref.numerator);
    EXPECT_LT(e_num, 1e-4) << "numerator at z = " << z;
    if (c.normalize) {
      ASSERT_EQ(gpu.denominator.size(), ref.denominator.size());
      EXPECT_LT(rel_l2(gpu.denominator, ref.denominator), 1e-4) << "denominator at z = " << z;
      std::vector<double> a(ref.numerator.size()), b(a.size());
      for (std::size_t i = 0; i < a.size(); ++i) {
        a[i] = gpu.denominator[i] > 0 ? gpu.numerator[i] / gpu.denominator[i] : 0.0;
        b[i] = ref.denominator[i] > 0 ? ref.numerator[i] / ref.denominator[i] : 0.0;
      }
      EXPECT_LT(rel_l2(a, b), 1e-4) << "normalised field at z = " << z;
    } else {
      EXPECT_TRUE(gpu.denominator.empty());
    }
    // Not vacuous: the slab holds mass.
    double sum = 0;
    for (double v : ref.numerator) sum += v;
    EXPECT_GT(sum, 0.0);
    printf("z %.1f rel L2 numerator %.3g\n", z, e_num);
  }
}

INSTANTIATE_TEST_SUITE_P(Kernels, Resample,
                         ::testing::Values(ResampleCase{runtime::KernelType::CubicSplineM4, false},
                                           ResampleCase{runtime::KernelType::CubicSplineM4, true},
                                           ResampleCase{runtime::KernelType::WendlandC2, false},
                                           ResampleCase{runtime::KernelType::WendlandC2, true}));

}  // namespace
}  // namespace sphstream::test
