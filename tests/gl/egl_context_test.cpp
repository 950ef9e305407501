// Headless context, embedded shaders and program error reporting.
#include <gtest/gtest.h>

#include <string>

#include "gl/gl_fixture.h"
#include "runtime/gl/embedded_shaders.h"
#include "runtime/gl/gl_program.h"

namespace sphstream::test {
namespace {

TEST(EglContext, ReportsDeviceAndCoreExtensions) {
  auto& r = gl_renderer();
  EXPECT_FALSE(r.device().empty());
  r.context().check("test start");  // no pending error
}

TEST(EmbeddedShaders, IncludesAreResolved) {
  const char* src = runtime::gl::embedded_shader("raymarch_slab.comp");
  ASSERT_NE(src, nullptr);
  const std::string s(src);
  EXPECT_EQ(s.find("#include"), std::string::npos);
  EXPECT_NE(s.find("void composite_segment("), std::string::npos);  // from common/compositing
  EXPECT_NE(s.find("float tf_coordinate("), std::string::npos);     // from common/transfer
  EXPECT_EQ(runtime::gl::embedded_shader("no_such_shader.comp"), nullptr);
}

TEST(Program, ErrorsNameTheShader) {
  gl_renderer();  // context current
  try {
    runtime::gl::Program p({"no_such_shader.comp"});
    FAIL() << "expected an exception";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("no_such_shader.comp"), std::string::npos);
  }
  // The kernel include without KERNEL_TYPE must fail to compile, naming the file and the log.
  try {
    runtime::gl::Program p({"resample_scatter.comp"},
                           "#define DENOMINATOR 0\n#define ATOMIC_FLOAT 0\n");
    FAIL() << "expected a compile error";
  } catch (const std::runtime_error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("resample_scatter.comp"), std::string::npos) << what;
    EXPECT_NE(what.find("KERNEL_TYPE"), std::string::npos) << what;
  }
}

}  // namespace
}  // namespace sphstream::test
