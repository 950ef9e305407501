#include "generate/plummer_stream.h"

#include <oneapi/tbb/task_group.h>

#include <algorithm>
#include <stdexcept>
#include <utility>

namespace sphstream::gen {

formats::SnapshotWriteOptions plummer_stream_write_options(const PlummerOptions& o,
                                                           formats::SnapshotWriteOptions base) {
  base.total_count = o.n;
  base.has_density = true;
  base.fields = {"InternalEnergy"};
  return base;
}

void stream_plummer(const PlummerOptions& o, formats::SnapshotWriter& writer,
                    const PlummerStreamOptions& s) {
  if (s.block == 0) throw std::invalid_argument("plummer stream: block must be > 0");
  auto make_block = [&](std::uint64_t first) {
    const auto count = static_cast<std::size_t>(std::min<std::uint64_t>(s.block, o.n - first));
    formats::ParticleBatch b = sample_plummer_range(o, first, count);
    fill_analytic_h_and_density(b, o);
    return b;
  };
  formats::ParticleBatch current = make_block(0);
  std::uint64_t first = 0;
  while (true) {
    const std::uint64_t next_first = first + current.size();
    formats::ParticleBatch next;
    tbb::task_group group;
    if (next_first < o.n) group.run([&] { next = make_block(next_first); });
    try {
      writer.append(current);
    } catch (...) {
      group.wait();  // `next` and the lambda's captures must outlive the task
      throw;
    }
    group.wait();
    if (s.progress) s.progress(next_first);
    if (next_first == o.n) break;
    first = next_first;
    current = std::move(next);
  }
}

}  // namespace sphstream::gen
