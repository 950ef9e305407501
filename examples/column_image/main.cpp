// Column density of a snapshot through the installed sphstream library: the frame pipeline of
// `sphstream render` (runtime/stream) with its backend choice, in a program of its own.
//   column_image SNAPSHOT OUT.npy [SIZE]
// looks down −z at the centre of the particles' supports from 2.5 times their extent (40° field
// of view, SIZE × SIZE pixels, 256 by default), writes the image as .npy and prints the camera,
// so that `sphstream render SNAPSHOT --eye … --look-at … --fov 40` can check it.
#include <algorithm>
#include <cstdio>
#include <exception>
#include <string>

#include "runtime/core/image.h"
#include "runtime/stream/auto_renderer.h"
#include "runtime/stream/frame_pipeline.h"
#include "runtime/stream/frame_source.h"

int main(int argc, char** argv) {
  using namespace sphstream::runtime;
  if (argc < 3) {
    std::fprintf(stderr, "usage: %s SNAPSHOT OUT.npy [SIZE]\n", argv[0]);
    return 2;
  }
  try {
    const std::string input = argv[1];
    FrameSource source({input}, SourceOptions{});
    glm::dvec3 lo, hi;
    source.support_bounds(lo, hi);
    const glm::dvec3 centre = 0.5 * (lo + hi);
    const double extent = std::max({hi.x - lo.x, hi.y - lo.y, hi.z - lo.z});

    Camera camera;
    camera.look_at = centre;
    camera.eye = centre + glm::dvec3(0.0, 0.0, 2.5 * extent);
    camera.fov_y_deg = 40.0;
    camera.width = camera.height = argc > 3 ? std::stoi(argv[3]) : 256;
    const ViewTransform view(camera);

    FrameRequest request{view, RenderSettings{}, 0.0, 0.0, input};  // column density
    AutoRenderer renderer;
    const FrameResult result =
        render_frame(renderer, request, source.acquire(view, Fidelity::Exact));
    write_npy(argv[2], result.render.image);
    std::printf("eye %.17g,%.17g,%.17g look_at %.17g,%.17g,%.17g size %d\n", camera.eye.x,
                camera.eye.y, camera.eye.z, centre.x, centre.y, centre.z, camera.width);
    std::printf("%llu particles in view, backend %s\n",
                static_cast<unsigned long long>(result.particles_in_view),
                result.render.stats.backend.c_str());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "column_image: error: %s\n", e.what());
    return 1;
  }
  return 0;
}
