// Progress reporting: rate in particles/s, ETA from the mean rate so far.
#include "preprocess/progress.h"

#include <unistd.h>

namespace sphstream::preprocess {

Progress::Progress(std::FILE* stream, std::string phase, std::uint64_t total, double interval)
    : stream_(stream), phase_(std::move(phase)), total_(total), interval_(interval) {
  tty_ = stream_ && ::isatty(::fileno(stream_));
  start_ = last_ = std::chrono::steady_clock::now();
}

Progress::~Progress() { finish(); }

void Progress::advance(std::uint64_t n) {
  if (!stream_) return;
  std::lock_guard lock(mutex_);
  done_ += n;
  const auto now = std::chrono::steady_clock::now();
  const double since = std::chrono::duration<double>(now - last_).count();
  if (since >= (tty_ ? 0.2 : interval_)) {
    last_ = now;
    print(false);
  }
}

void Progress::finish() {
  if (!stream_ || finished_) return;
  std::lock_guard lock(mutex_);
  finished_ = true;
  print(true);
}

void Progress::print(bool final) {
  const double t = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  const double rate = t > 0 ? done_ / t : 0.0;
  const double frac = total_ ? double(done_) / double(total_) : 1.0;
  const double eta = rate > 0 && total_ > done_ ? (total_ - done_) / rate : 0.0;
  if (tty_) {
    constexpr int kWidth = 30;
    const int fill = static_cast<int>(frac * kWidth);
    std::fprintf(stream_, "\r%-12s [%.*s%*s] %5.1f%% %9.3g p/s ETA %5.0fs", phase_.c_str(), fill,
                 "##############################", kWidth - fill, "", 100 * frac, rate, eta);
    if (final) std::fprintf(stream_, "  %.1fs\n", t);
  } else {
    std::fprintf(stream_, "%s: %llu/%llu (%.1f%%) %.3g particles/s ETA %.0fs%s\n", phase_.c_str(),
                 static_cast<unsigned long long>(done_), static_cast<unsigned long long>(total_),
                 100 * frac, rate, eta, final ? " done" : "");
  }
  std::fflush(stream_);
}

}  // namespace sphstream::preprocess
