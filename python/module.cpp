// sphstream._sphstream: the frame pipeline (runtime/stream) for Python. The Python layer
// (sphstream/__init__.py) converts smoothing-length conventions, cameras and transfer functions
// and calls these with plain values; everything a render does happens here, with the GIL
// released, through the same functions as `sphstream render`, so an image equals the command
// line's `--raw` for the same settings. Errors keep the command line's one-line messages:
// InputError (file, field, first bad index) and std::invalid_argument (the option) become
// ValueError.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <fmt/format.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdio>
#include <exception>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "apps/sphstream/frame_stats.h"
#include "formats/huge_pages.h"
#include "formats/input_error.h"
#include "formats/output_guard.h"
#include "formats/particle_columns.h"
#include "formats/snapshot_reader.h"
#include "formats/validate.h"
#include "preprocess/builder.h"
#include "runtime/core/image.h"
#include "runtime/stream/frame_pipeline.h"
#include "runtime/stream/frame_source.h"
#include "runtime/stream/look.h"

namespace py = pybind11;
using namespace sphstream;

namespace {

// The look and camera of one render, as the Python layer hands them over.
struct Look {
  runtime::LookNames names;
  std::map<std::string, double> numbers;  // look_numbers() by name ("min-h-cells")
};

runtime::RenderSettings settings_of(const Look& look) {
  runtime::RenderSettings s;
  for (const auto& [name, value] : look.numbers) {
    const runtime::LookNumber* number = nullptr;
    for (const runtime::LookNumber& n : runtime::look_numbers())
      if (name == n.name) number = &n;
    if (!number) throw std::invalid_argument("no setting called " + name);
    runtime::set_look_number(s, *number, value);
  }
  runtime::resolve_look(look.names, s);
  return s;
}

runtime::Camera camera_of(const py::dict& c) {
  runtime::Camera cam;
  auto vec = [](const py::handle& h) {
    const auto v = h.cast<std::vector<double>>();
    if (v.size() != 3) throw std::invalid_argument("camera vectors have 3 components");
    return glm::dvec3(v[0], v[1], v[2]);
  };
  cam.eye = vec(c["eye"]);
  cam.look_at = vec(c["look_at"]);
  cam.up = vec(c["up"]);
  cam.fov_y_deg = c["fov"].cast<double>();
  cam.width = c["width"].cast<int>();
  cam.height = c["height"].cast<int>();
  return cam;
}

// Renderers are kept per thread and backend: a GL context belongs to the thread that made it
// current, and AutoRenderer probes EGL once.
runtime::Renderer& renderer_for(const std::string& backend) {
  thread_local std::map<std::string, std::unique_ptr<runtime::Renderer>> renderers;
  auto& r = renderers[backend];
  if (!r) r = runtime::make_renderer(backend);
  return *r;
}

py::array image_array(runtime::Image&& image) {
  std::vector<py::ssize_t> shape{image.height, image.width};
  if (image.channels > 1) shape.push_back(image.channels);
  auto* pixels = new std::vector<float>(std::move(image.pixels));
  py::capsule owner(pixels, [](void* p) { delete static_cast<std::vector<float>*>(p); });
  return py::array_t<float>(shape, pixels->data(), owner);
}

py::object json_to_python(const nlohmann::json& j) {
  return py::module_::import("json").attr("loads")(j.dump());
}

// One frame from `source`, rendered as `sphstream render` renders it; returns (image, stats).
py::tuple render_source(
    const std::function<runtime::SourceFrame(const runtime::ViewTransform&)>& acquire,
    const std::string& name, const py::dict& camera, const Look& look, double z_near,
    double z_far) {
  const runtime::RenderSettings settings = settings_of(look);
  const runtime::ViewTransform view(camera_of(camera));
  runtime::FrameResult result;
  runtime::SourceFrame frame;
  {
    py::gil_scoped_release release;
    frame = acquire(view);
    const runtime::FrameRequest request{view, settings, z_near, z_far, name};
    result = runtime::render_frame(renderer_for(look.names.backend), request, frame);
  }
  const nlohmann::json stats = app::frame_stats(result, frame, view);
  return py::make_tuple(image_array(std::move(result.render.image)), json_to_python(stats));
}

// Throws unless `a` is one-dimensional with the positions' length n.
void check_length(const py::array& a, std::size_t n, const char* name) {
  if (a.ndim() != 1 || std::size_t(a.shape(0)) != n)
    throw std::invalid_argument(std::string(name) + ": expected shape (" + std::to_string(n) +
                                ",), the positions' length");
}

// A column of `n` doubles from a 1-D array of any float type (converted once, as the readers
// convert a float32 file), times `scale`.
std::vector<double> column(const py::array_t<double, py::array::forcecast>& a, std::size_t n,
                           const char* name, double scale = 1.0) {
  check_length(a, n, name);
  const auto v = a.unchecked<1>();
  std::vector<double> out;
  formats::resize_on_huge_pages(out, n);
  for (std::size_t i = 0; i < n; ++i) out[i] = scale * v(i);
  return out;
}

// `a` as float64 values, converted when it holds another type.
py::array_t<double, py::array::forcecast> as_doubles(const py::handle& a, const char* name) {
  auto d = py::array_t<double, py::array::forcecast>::ensure(a);
  if (!d) {
    PyErr_Clear();
    throw std::invalid_argument(std::string(name) + ": not an array of numbers");
  }
  return d;
}

// Whether `a` holds float32 or float64 values in this machine's byte order: what ColumnView reads
// where it lies.
// (By kind and size: dtype objects equal to float32 need not be NumPy's own, h5py's are not.)
bool borrowable(const py::array& a) {
  const py::dtype d = a.dtype();
  const char order = d.attr("byteorder").cast<std::string>().front();
  return d.kind() == 'f' && (d.itemsize() == 4 || d.itemsize() == 8) &&
         (order == '=' || order == '|' ||
          order == (std::endian::native == std::endian::little ? '<' : '>'));
}

// Component `component` of each row of a (n, k) array, or the values of a 1-D array of n
// (component < 0), as a column read where it lies; `a` must be borrowable.
formats::ColumnView view_of(const py::array& a, int component, double scale) {
  const auto* base = static_cast<const unsigned char*>(a.data());
  const std::size_t stride = std::size_t(a.strides(0));
  if (component > 0) base += std::size_t(component) * std::size_t(a.strides(1));
  if (a.dtype().itemsize() == 4)
    return formats::ColumnView::of(reinterpret_cast<const float*>(base), stride, scale);
  return formats::ColumnView::of(reinterpret_cast<const double*>(base), stride, scale);
}

// The arrays' particles read where they lie (no copy): when every array is float32 or float64
// in native byte order with non-negative strides, and nothing but positions, h and masses is
// needed (no values, no densities) and no periodic box wraps them.
std::optional<formats::ParticleColumns> borrow(const py::array& positions, const py::array& h,
                                               double h_scale, const py::object& masses,
                                               double mass) {
  const py::array* arrays[] = {&positions, &h};
  for (const py::array* a : arrays)
    if (!borrowable(*a)) return std::nullopt;
  for (int d = 0; d < positions.ndim(); ++d)
    if (positions.strides(d) < 0) return std::nullopt;
  if (h.strides(0) < 0) return std::nullopt;
  formats::ParticleColumns c;
  c.count = std::size_t(positions.shape(0));
  c.x = view_of(positions, 0, 1.0);
  c.y = view_of(positions, 1, 1.0);
  c.z = view_of(positions, 2, 1.0);
  c.h = view_of(h, -1, h_scale);
  if (masses.is_none()) {
    c.mass = formats::ColumnView::constant(mass);
  } else {
    const py::array m = masses.cast<py::array>();
    if (!borrowable(m) || m.strides(0) < 0) return std::nullopt;
    c.mass = view_of(m, -1, 1.0);
  }
  return c;
}

// `masses` None: every particle has the mass `mass` (one number given, GADGET's MassTable).
py::tuple render_arrays(const py::array& positions, const py::array& h, double h_scale,
                        const py::object& masses, double mass, const py::object& values,
                        const py::object& densities, const py::dict& camera, Look look,
                        double z_near, double z_far, double box_size, const std::string& periodic) {
  if (positions.ndim() != 2 || positions.shape(1) != 3)
    throw std::invalid_argument("positions: expected shape (N, 3)");
  const std::size_t n = positions.shape(0);
  check_length(h, n, "smoothing_lengths");
  if (!masses.is_none()) check_length(masses.cast<py::array>(), n, "masses");
  formats::ColumnLabels labels;
  labels.position = "positions";
  labels.h = "smoothing_lengths";
  labels.mass = "masses";
  labels.density = "densities";
  const std::string name = "arrays";
  // The arrays as a snapshot whose BoxSize is box_size: FrameSource locates the box as it does
  // a file's (runtime/core/periodic.h) and wraps the supports crossing a face, or tiles space
  // with the box's copies.
  if (!(box_size >= 0.0) || !std::isfinite(box_size))
    throw std::invalid_argument("box_size: " + std::to_string(box_size) + " is not >= 0");
  if (periodic != "auto" && periodic != "off" && periodic != "tile")
    throw std::invalid_argument("periodic: '" + periodic + "' is none of auto, off, tile");
  if (periodic == "tile" && !(box_size > 0.0))
    throw std::invalid_argument("periodic='tile' needs the box: box_size > 0");
  formats::SnapshotInfo info;
  info.files = {name};
  info.format = "arrays";
  info.count = n;
  info.box_size = box_size;
  runtime::SourceOptions options;
  options.field = values.is_none() ? look.names.field : "values";
  options.periodic = periodic != "off";
  options.tile = periodic == "tile";
  options.tile_far = z_far;
  if (!values.is_none()) look.names.field = "values";

  // Read where they lie when they can be: a column frame of them then takes no copy at all.
  const bool wrapped = options.tile || (options.periodic && box_size > 0.0);
  if (values.is_none() && densities.is_none() && !wrapped)
    if (const auto columns = borrow(positions, h, h_scale, masses, mass)) {
      std::unique_ptr<runtime::FrameSource> source;
      {
        py::gil_scoped_release release;
        formats::validate_columns(*columns, name, labels);
        source = std::make_unique<runtime::FrameSource>(*columns, nullptr, info, options);
      }
      return render_source(
          [&](const runtime::ViewTransform& view) {
            return source->acquire(view, runtime::Fidelity::Exact);
          },
          name, camera, look, z_near, z_far);
    }

  auto batch = std::make_shared<formats::ParticleBatch>();
  const auto positions_d = as_doubles(positions, "positions");  // alive while p reads it
  const auto p = positions_d.unchecked<2>();
  for (std::vector<double>* c : {&batch->x, &batch->y, &batch->z})
    formats::resize_on_huge_pages(*c, n);
  for (std::size_t i = 0; i < n; ++i)
    batch->x[i] = p(i, 0), batch->y[i] = p(i, 1), batch->z[i] = p(i, 2);
  batch->h = column(as_doubles(h, "smoothing_lengths"), n, "smoothing_lengths", h_scale);
  if (masses.is_none()) {
    formats::resize_on_huge_pages(batch->mass, n);
    std::fill(batch->mass.begin(), batch->mass.end(), mass);
  } else {
    batch->mass = column(as_doubles(masses, "masses"), n, "masses");
  }
  if (!densities.is_none())
    batch->density = column(as_doubles(densities, "densities"), n, "densities");
  if (!values.is_none()) {
    batch->fields["values"] = column(as_doubles(values, "values"), n, "values");
    labels.fields["values"] = "values";
  }
  formats::validate_particles(*batch, 0, n, name, 0, labels);
  // A box that does not hold the positions: named with their span (found only then).
  auto outside_the_box = [&] {
    glm::dvec3 lo(batch->x[0], batch->y[0], batch->z[0]), hi = lo;
    for (std::size_t i = 0; i < n; ++i) {
      const glm::dvec3 q(batch->x[i], batch->y[i], batch->z[i]);
      lo = glm::min(lo, q);
      hi = glm::max(hi, q);
    }
    return std::invalid_argument(fmt::format(
        "box_size: the positions span [{}, {}] x [{}, {}] x [{}, {}], inside neither [0, {})^3 "
        "nor [-{}, {})^3",
        lo.x, hi.x, lo.y, hi.y, lo.z, hi.z, box_size, box_size / 2, box_size / 2));
  };
  std::unique_ptr<runtime::FrameSource> source;
  try {
    py::gil_scoped_release release;
    source = std::make_unique<runtime::FrameSource>(batch, info, options);
  } catch (const std::invalid_argument&) {
    if (options.tile && n > 0) throw outside_the_box();  // FrameSource: no box to tile with
    throw;
  }
  if (options.periodic && box_size > 0.0 && n > 0 && !source->periodic_box().enabled())
    throw outside_the_box();
  return render_source(
      [&](const runtime::ViewTransform& view) {
        return source->acquire(view, runtime::Fidelity::Exact);
      },
      name, camera, look, z_near, z_far);
}

// A snapshot or store, opened once and rendered from any camera.
class Source {
 public:
  Source(const std::vector<std::string>& inputs, const runtime::SourceOptions& options)
      : name_(inputs.front()) {
    py::gil_scoped_release release;
    source_ = std::make_unique<runtime::FrameSource>(inputs, options);
  }
  py::dict info() const {
    const formats::SnapshotInfo& i = source_->info();
    py::dict d;
    d["files"] = i.files;
    d["format"] = i.format;
    d["smoothing_length_convention"] = i.hsml_convention;
    d["count"] = i.count;
    d["box_size"] = i.box_size;
    d["time"] = i.time;
    d["redshift"] = i.redshift;
    d["fields"] = i.available_fields;
    d["is_store"] = source_->is_store();
    glm::dvec3 lo, hi;
    source_->support_bounds(lo, hi);
    d["bounds"] =
        py::make_tuple(py::make_tuple(lo.x, lo.y, lo.z), py::make_tuple(hi.x, hi.y, hi.z));
    return d;
  }
  py::tuple render(const py::dict& camera, const Look& look, double z_near, double z_far) {
    // One render at a time per source: its node cache and pager are not shared between frames
    // of different threads (open the source once per thread for that). The lock is waited for
    // without the GIL: the thread holding it needs the GIL to return.
    std::unique_lock lock(mutex_, std::defer_lock);
    {
      py::gil_scoped_release release;
      lock.lock();
    }
    return render_source(
        [&](const runtime::ViewTransform& view) {
          return source_->acquire(view, runtime::Fidelity::Exact);
        },
        name_, camera, look, z_near, z_far);
  }

 private:
  std::string name_;
  std::unique_ptr<runtime::FrameSource> source_;
  std::mutex mutex_;
};

// preprocess's progress lines to a Python callable (one call per line, with the GIL).
struct ProgressSink {
  py::object callback;
  std::string line;
  std::exception_ptr error;  // the callback's first exception, raised once the build is done
};
ssize_t write_progress(void* cookie, const char* data, size_t size) {
  auto* sink = static_cast<ProgressSink*>(cookie);
  for (size_t i = 0; i < size; ++i) {
    if (data[i] == '\n' || data[i] == '\r') {
      if (!sink->line.empty() && !sink->error) {
        // Called from the build's threads, inside stdio: nothing may be thrown through it.
        py::gil_scoped_acquire gil;
        try {
          sink->callback(sink->line);
        } catch (...) {
          sink->error = std::current_exception();
        }
      }
      sink->line.clear();
    } else {
      sink->line.push_back(data[i]);
    }
  }
  return ssize_t(size);
}

py::dict preprocess_inputs(const std::vector<std::string>& inputs, const std::string& output,
                           std::uint64_t memory, const std::string& kernel, int leaf_capacity,
                           bool lossless, bool force, const py::object& progress) {
  formats::OutputGuard(inputs, force).claim("output", output, formats::OutputKind::Store);
  preprocess::PreprocessConfig cfg;
  cfg.memory = memory;
  cfg.kernel = kernel;
  cfg.lossless = lossless;
  if (leaf_capacity > 0) cfg.tree.leaf_capacity = leaf_capacity;
  cfg.provenance.inputs = inputs;
  cfg.provenance.command = "sphstream.preprocess (Python)";
  ProgressSink sink{progress, {}, nullptr};
  std::FILE* stream = nullptr;
  if (!progress.is_none()) {
    stream = fopencookie(&sink, "w", {nullptr, write_progress, nullptr, nullptr});
    setvbuf(stream, nullptr, _IONBF, 0);
    cfg.progress = stream;
  }
  preprocess::PreprocessStats s;
  try {
    py::gil_scoped_release release;
    auto reader = formats::open_snapshot(inputs, formats::ReadOptions{});
    s = preprocess::build_store(*reader, output, cfg);
  } catch (...) {
    if (stream) std::fclose(stream);
    throw;
  }
  if (stream) std::fclose(stream);
  if (sink.error) std::rethrow_exception(sink.error);
  py::dict d;
  d["particles"] = s.particles;
  d["nodes"] = s.nodes;
  d["depth"] = s.depth;
  d["store_bytes"] = s.store_bytes;
  d["seconds"] = s.seconds;
  d["peak_rss"] = s.peak_rss;
  return d;
}

// An image array (H, W) or (H, W, C) as the program writes its PNG (image.h: one channel through
// log10 over [lo, hi] or four decades below the maximum and the colours of `tf`; RGBA over
// black).
void write_png(const std::string& path,
               const py::array_t<float, py::array::c_style | py::array::forcecast>& a, double lo,
               double hi, const std::string& tf) {
  if (a.ndim() != 2 && a.ndim() != 3)
    throw std::invalid_argument("image: expected (H, W) or (H, W, C)");
  runtime::Image image(int(a.shape(1)), int(a.shape(0)), a.ndim() == 3 ? int(a.shape(2)) : 1);
  std::copy_n(a.data(), image.pixels.size(), image.pixels.begin());
  runtime::write_png(path, image, lo, hi, tf);
}

}  // namespace

PYBIND11_MODULE(_sphstream, m) {
  m.doc() = "sphstream's frame pipeline (use the sphstream package, not this module)";
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const formats::InputError& e) {
      PyErr_SetString(PyExc_ValueError, e.what());
    }
  });

  py::class_<Look>(m, "Look")
      .def(py::init<>())
      .def_property(
          "mode", [](const Look& l) { return l.names.mode; },
          [](Look& l, const std::string& v) { l.names.mode = v; })
      .def_property(
          "kernel", [](const Look& l) { return l.names.kernel; },
          [](Look& l, const std::string& v) { l.names.kernel = v; })
      .def_property(
          "backend", [](const Look& l) { return l.names.backend; },
          [](Look& l, const std::string& v) { l.names.backend = v; })
      .def_property(
          "field", [](const Look& l) { return l.names.field; },
          [](Look& l, const std::string& v) { l.names.field = v; })
      .def_property(
          "tf", [](const Look& l) { return l.names.tf; },
          [](Look& l, const std::string& v) { l.names.tf = v; })
      .def_property(
          "grid", [](const Look& l) { return l.names.grid; },
          [](Look& l, const std::string& v) { l.names.grid = v; })
      .def_property(
          "iso", [](const Look& l) { return l.names.iso; },
          [](Look& l, const std::vector<double>& v) { l.names.iso = v; })
      .def_property(
          "range", [](const Look& l) { return l.names.range; },
          [](Look& l, const std::vector<double>& v) { l.names.range = v; })
      .def_property(
          "normalize", [](const Look& l) { return l.names.normalize; },
          [](Look& l, bool v) { l.names.normalize = v; })
      .def_property(
          "log", [](const Look& l) { return l.names.log_scale; },
          [](Look& l, bool v) { l.names.log_scale = v; })
      .def_property(
          "resample_max_radius", [](const Look& l) { return l.names.resample_max_radius; },
          [](Look& l, double v) { l.names.resample_max_radius = v; })
      .def_readwrite("numbers", &Look::numbers);

  m.def("setting_names", [] {
    std::vector<std::string> names;
    for (const runtime::LookNumber& n : runtime::look_numbers()) names.push_back(n.name);
    return names;
  });
  m.def("render_arrays", &render_arrays, py::arg("positions"), py::arg("smoothing_lengths"),
        py::arg("h_scale"), py::arg("masses"), py::arg("mass"), py::arg("values"),
        py::arg("densities"), py::arg("camera"), py::arg("look"), py::arg("near"), py::arg("far"),
        py::arg("box_size") = 0.0, py::arg("periodic") = "auto");

  py::class_<runtime::SourceOptions>(m, "SourceOptions")
      .def(py::init<>())
      .def_readwrite("particle_type", &runtime::SourceOptions::particle_type)
      .def_readwrite("field", &runtime::SourceOptions::field)
      .def_readwrite("quality", &runtime::SourceOptions::quality)
      .def_readwrite("frame_bytes", &runtime::SourceOptions::frame_bytes)
      .def_readwrite("cache_bytes", &runtime::SourceOptions::cache_bytes)
      .def_readwrite("periodic", &runtime::SourceOptions::periodic)
      .def_readwrite("tile", &runtime::SourceOptions::tile);
  py::class_<Source>(m, "Source")
      .def(py::init<const std::vector<std::string>&, const runtime::SourceOptions&>())
      .def_property_readonly("info", &Source::info)
      .def("render", &Source::render);

  m.def("write_png", &write_png, py::arg("path"), py::arg("image"), py::arg("lo") = 0.0,
        py::arg("hi") = 0.0, py::arg("tf") = "auto");
  m.def("preprocess", &preprocess_inputs, py::arg("inputs"), py::arg("output"), py::arg("memory"),
        py::arg("kernel"), py::arg("leaf_capacity"), py::arg("lossless"), py::arg("force"),
        py::arg("progress"));
}
